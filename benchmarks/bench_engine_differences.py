"""Issue 22, item 4: which differences between MoBL-ARMS on OpenSim and MyoArm on MuJoCo make
their K, B and M differ, by the models' own references (no trial is simulated).

``compare-engines --model FILE.osim`` measures each arm as ``run`` configures it: MyoArm with
its calibration (``srs_series`` springs, floor 0, joint damping × 0.15), the file with the
defaults of an uncalibrated arm (Hill muscles, floor 0.02, the file's own damping). This takes
the configuration apart, one change at a time, at the same postures:

* MyoArm as ``run`` measures it; with Hill muscles; with Hill and the floor 0.02 (the file's
  muscle model and floor, MyoArm's damping × 0.15 kept); the same with MyoArm's own damping
  (× 1); and with no joint damping (× 0: the muscles' share of B);
* the file as ``run`` measures it; with the damping of its ``CoordinateLimitForce`` elements
  set to 0 (what its joint damping adds to B); and also with its Millard muscles'
  ``fiber_damping`` set to 0 (copies in a temporary directory).

For each, the mean diagonal of K_ref (N/m), B_ref (N·s/m) and Λ (kg) at each posture, and the
file's over MyoArm's. The model properties behind them: ``compare-engines --model`` (its
``engines.md``) or :mod:`armimpedance.model.properties`.

    python benchmarks/bench_engine_differences.py [--model MOBL_ARMS.osim] [--quick]

(``--model`` or ``ARMIMPEDANCE_MOBL_ARMS``; without a file only MyoArm's rows are printed;
``--quick``: one posture, MyoArm's first and last rows.) Prints a markdown table;
docs/opensim.md quotes it with the date.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

from armimpedance.cli.engine_comparison import DEFAULT_POSTURES, MYOARM
from armimpedance.config import load_config
from armimpedance.measurement import MeasureConfig, prepare, with_hand_force
from armimpedance.model.reference import endpoint_reference
from armimpedance.model.registry import build_engine

#: (label, engine, configuration keys changed from what `run` uses)
MYOARM_VARIANTS = (
    ("MyoArm as run (srs_series, floor 0, damping × 0.15)", {}),
    ("MyoArm, Hill muscles", {"muscle_stiffness.model": "hill"}),
    (
        "MyoArm, Hill, floor 0.02",
        {"muscle_stiffness.model": "hill", "hold.activation_floor": 0.02},
    ),
    (
        "MyoArm, Hill, floor 0.02, MyoArm's own damping (× 1)",
        {"muscle_stiffness.model": "hill", "hold.activation_floor": 0.02, "arm.joint_damping": 1.0},
    ),
    (
        "MyoArm, Hill, floor 0.02, damping × 0",
        {"muscle_stiffness.model": "hill", "hold.activation_floor": 0.02, "arm.joint_damping": 0.0},
    ),
)


def references(cfg: MeasureConfig, postures: tuple[tuple[float, float], ...]) -> np.ndarray:
    """(posture, K/B/M) mean diagonals of the references as ``measure`` computes them."""
    eng = build_engine(cfg.plant)
    out = []
    for x, y in postures:
        settled, _ = prepare(x, y, cfg, engine=eng)
        u, a = settled.posture.coordinates, settled.hold.activations
        ref = endpoint_reference(with_hand_force(eng, eng.linearise(u, a), settled))
        out.append([np.trace(ref.K) / 2, np.trace(ref.B) / 2, np.trace(ref.M) / 2])
        if cfg.muscle_stiffness.adds_springs:
            eng.reset_muscles()
    return np.array(out)


def undamped_copy(model: Path, folder: Path, what: str) -> Path:
    """A copy of ``model`` under ``folder`` with ``what`` set to 0: "limits" every
    CoordinateLimitForce's damping, "fibres" every Millard2012EquilibriumMuscle's
    ``fiber_damping`` (as well)."""
    import opensim as osim
    from armimpedance.model.opensim.io import configure_logging, load_model

    configure_logging()
    m = load_model(model)
    fs = m.updForceSet()
    for i in range(fs.getSize()):
        force = osim.CoordinateLimitForce.safeDownCast(fs.get(i))
        if force is not None:
            force.setDamping(0.0)
        muscle = osim.Millard2012EquilibriumMuscle.safeDownCast(fs.get(i))
        if muscle is not None and what == "fibres":
            # rigid first, as the engine makes it (an undamped elastic-tendon Millard muscle
            # needs a minimum activation ≥ 0.01, which the file does not set)
            muscle.set_ignore_tendon_compliance(True)
            muscle.set_ignore_activation_dynamics(True)
            muscle.setFiberDamping(0.0)
    path = folder / f"{what}_{model.name}"
    m.printToXML(str(path))
    return path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", default=os.environ.get("ARMIMPEDANCE_MOBL_ARMS"))
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    postures = DEFAULT_POSTURES[:1] if args.quick else DEFAULT_POSTURES
    rows: list[tuple[str, np.ndarray]] = []
    t0 = time.process_time()
    variants = MYOARM_VARIANTS[::4] if args.quick else MYOARM_VARIANTS  # quick: first, last
    for label, keys in variants:
        overrides = {"engine.name": "mujoco", "engine.model": MYOARM, **keys}
        rows.append(
            (label, references(load_config(overrides=overrides).measure_config(), postures))
        )
    if args.model:
        with tempfile.TemporaryDirectory() as tmp:
            name, source = Path(args.model).name, Path(args.model)
            for label, path in (
                (f"{name} as run (Hill, floor 0.02, its damping)", args.model),
                (f"{name}, limit-force damping 0", undamped_copy(source, Path(tmp), "limits")),
                (
                    f"{name}, limit-force and fibre damping 0",
                    undamped_copy(source, Path(tmp), "fibres"),
                ),
            ):
                overrides = {"engine.name": "opensim", "engine.model": str(path)}
                rows.append(
                    (label, references(load_config(overrides=overrides).measure_config(), postures))
                )
    print(f"{datetime.now(UTC):%Y-%m-%d %H:%M} UTC, CPU {time.process_time() - t0:.0f} s")
    head = " | ".join(f"({x:.2f}, {y:.2f}) K / B / M" for x, y in postures)
    print(f"| references: mean diagonal, N/m / N·s/m / kg | {head} |")
    print("|---|" + "---|" * len(postures))
    for label, vals in rows:
        cells = " | ".join(f"{k:.1f} / {b:.2f} / {m:.3f}" for k, b, m in vals)
        print(f"| {label} | {cells} |")


if __name__ == "__main__":
    main()
