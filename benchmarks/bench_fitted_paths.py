"""Fitted muscle paths against the wrapped ones on OpenSim, side by side in one run (issue 22).

``[numerics] muscle_paths = "fitted"`` replaces each muscle's wrapped path by a polynomial in
the arm's coordinates fitted about the posture (``armimpedance.model.opensim.fitted_paths``).
Three measurements:

1. **Consistency of the wrapped paths' forces**: OpenSim's moment arm of each muscle (the
   generalised force of a unit tension, ``computeMomentArm``) against the gradient of its own
   length, −∂L/∂q by central differences, every coordinate of the bare arm at the posture. A
   path whose force is not its tension times its length gradient is not conservative; the
   fitted paths are by construction.
2. **One posture, both ways, interleaved**: wall and CPU seconds of ``measure``, the
   polynomial fit's report, K, B, M of each, their relative difference (the decided numerics
   criterion: K, B within 0.5 %, M within 1 %) and each against its own reference.
3. ``--runs WRAPPED FITTED``: two ``armimpedance run`` outputs of the same postures compared
   condition by condition (K, B, M differences; seconds per posture).

    python benchmarks/bench_fitted_paths.py [--model PATH.osim] [--short] [--at X Y]
        (or ARMIMPEDANCE_MOBL=PATH; without either the project's 3-D test arm)
    python benchmarks/bench_fitted_paths.py --runs DIR_WRAPPED DIR_FITTED
    python benchmarks/bench_fitted_paths.py --quick   (3 directions × 0.2 s, each way once)

The machine is shared: CPU seconds are the steadier measure; both are printed.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import time
from datetime import date
from pathlib import Path

import numpy as np
import xarray as xr

from armimpedance.measurement import Holding, MeasureConfig, Measurement, measure
from armimpedance.model.arms.small_arm_3d import SMALL_ARM_3D_MODEL
from armimpedance.model.opensim.plant import OpenSimPlant
from armimpedance.model.params import Numerics, PlantConfig
from armimpedance.model.registry import build_engine
from armimpedance.perturb import PerturbationProtocol
from armimpedance.posture import solve_posture

SHORT = PerturbationProtocol(duration=0.8, n_directions=4, settle_time=0.5)
#: ``--quick``: a smoke run of every code path
SMOKE = PerturbationProtocol(duration=0.2, n_directions=3, settle_time=0.1)


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.linalg.norm(np.asarray(a) - b) / np.linalg.norm(b))


def consistency(plant: OpenSimPlant, u: np.ndarray, step: float = 1e-6) -> list[tuple]:
    """Per coordinate of the bare arm at ``u``: the muscle whose OpenSim moment arm is farthest
    from −∂L/∂q, with both (m)."""
    arm = plant.statics_arm(u)  # wrapped, or fitted about u
    arm.set(u)
    m, s = arm.model, arm.state
    ms = m.getMuscles()
    muscles = [ms.get(i) for i in range(ms.getSize())]
    rows = []
    for name in arm.names:
        c = m.getCoordinateSet().get(name)
        v = c.getValue(s)
        lengths = []
        for dv in (step, -step):
            c.setValue(s, v + dv, False)
            m.realizePosition(s)
            lengths.append(np.array([mu.getLength(s) for mu in muscles]))
        c.setValue(s, v, False)
        m.realizePosition(s)
        gradient = -(lengths[0] - lengths[1]) / (2 * step)
        solver = np.array([mu.computeMomentArm(s, c) for mu in muscles])
        k = int(np.argmax(np.abs(solver - gradient)))
        rows.append((name, muscles[k].getName(), gradient[k], solver[k]))
    return sorted(rows, key=lambda r: -abs(r[3] - r[2]))


def _measure(plant: OpenSimPlant, cfg: MeasureConfig, at: tuple[float, float]) -> tuple:
    w0, c0 = time.perf_counter(), time.process_time()
    res = measure(*at, cfg, engine=plant)
    return res, time.perf_counter() - w0, time.process_time() - c0


def side_by_side(
    model: str, protocol: PerturbationProtocol, at: tuple[float, float], rounds: int = 2
) -> None:
    wrapped = PlantConfig(engine="opensim", model=model)
    fitted = dataclasses.replace(wrapped, numerics=Numerics(muscle_paths="fitted"))
    plants = {name: build_engine(cfg) for name, cfg in (("wrapped", wrapped), ("fitted", fitted))}
    u = solve_posture(plants["wrapped"], *at).coordinates
    for name, plant in plants.items():
        assert isinstance(plant, OpenSimPlant)
        print(f"\n{name}: OpenSim moment arm vs −∂L/∂q at ({at[0]}, {at[1]}) m, worst first")
        print(f"  {'coordinate':<22} {'muscle':<8} {'−∂L/∂q m':>10} {'OpenSim m':>10} {'diff':>9}")
        for coord, mus, grad, solver in consistency(plant, u)[:8]:
            print(f"  {coord:<22} {mus:<8} {grad:10.5f} {solver:10.5f} {solver - grad:9.2e}")
    results: dict[str, list[tuple[Measurement, float, float]]] = {n: [] for n in plants}
    order = (("wrapped", "fitted"), ("fitted", "wrapped"))[:rounds]
    for first, second in order:  # interleaved: each goes first once
        for name in (first, second):
            plant = plants[name]
            assert isinstance(plant, OpenSimPlant)
            cfg = MeasureConfig(plant=plant.config, protocol=protocol, hold=Holding(0.02))
            results[name].append(_measure(plant, cfg, at))
            print(f"  {name}: {results[name][-1][1]:.1f} s wall, {results[name][-1][2]:.1f} s CPU")
    fit_plant = plants["fitted"]
    assert isinstance(fit_plant, OpenSimPlant) and fit_plant.path_fit is not None
    print(f"\nfit: {fit_plant.path_fit.describe()}")
    span = np.degrees(fit_plant.path_fit.span)
    print(
        f"largest excursion at a trial's end: {np.degrees(fit_plant.last_excursion):.3f}° "
        f"of ±{span:g}°"
    )
    head = f"{'wall s':>7} {'CPU s':>7}  {'K vs ref':>8} {'B vs ref':>8} {'M vs ref':>8}"
    print(f"\n{'paths':<8} {head}")
    for name, runs in results.items():
        res = runs[-1][0]
        wall = np.mean([r[1] for r in runs])
        cpu = np.mean([r[2] for r in runs])
        ref = res.reference
        print(
            f"{name:<8} {wall:7.1f} {cpu:7.1f}  {100 * _rel(res.K, ref.K):7.2f}% "
            f"{100 * _rel(res.B, ref.B):7.2f}% {100 * _rel(res.M, ref.M):7.2f}%"
        )
    w, f = results["wrapped"][-1][0], results["fitted"][-1][0]
    ratio = np.mean([r[2] for r in results["wrapped"]]) / np.mean([r[2] for r in results["fitted"]])
    print(
        f"\nfitted vs wrapped: K {100 * _rel(f.K, w.K):.2f} %, B {100 * _rel(f.B, w.B):.2f} %, "
        f"M {100 * _rel(f.M, w.M):.2f} % (criterion 0.5 / 0.5 / 1 %); CPU {ratio:.2f}× fewer"
    )
    for name, res in (("wrapped", w), ("fitted", f)):
        print(
            f"  {name} K {np.array2string(res.K, precision=4)} N/m; "
            f"Kref asymmetry {abs(res.reference.K[0, 1] - res.reference.K[1, 0]):.3g} N/m"
        )


def compare_runs(wrapped_dir: Path, fitted_dir: Path) -> None:
    a = xr.open_dataset(wrapped_dir / "impedance.nc")
    b = xr.open_dataset(fitted_dir / "impedance.nc")
    common = [c for c in a.condition.values if c in set(b.condition.values)]
    print(
        f"{len(common)} conditions in both; {a.attrs.get('model')} "
        f"(sha256 {str(a.attrs.get('model_sha256'))[:12]}…)"
    )
    head = f"{'K %':>6} {'B %':>6} {'M %':>6}  {'Kref %':>6}  {'CPU s wrapped':>13} {'fitted':>6}"
    print(f"{'cond':<5} {head}")
    diffs = []
    for c in common:
        pa, pb = a.sel(condition=c), b.sel(condition=c)
        d = [100 * _rel(pb[v].values, pa[v].values) for v in ("K", "B", "M", "Kref")]
        diffs.append(d)
        print(
            f"{c:<5} {d[0]:6.2f} {d[1]:6.2f} {d[2]:6.2f}  {d[3]:6.2f}  "
            f"{float(pa.cpu_seconds):13.1f} {float(pb.cpu_seconds):6.1f}"
        )
    arr = np.array(diffs)
    for name, col in zip(("K", "B", "M", "Kref"), arr.T, strict=True):
        print(f"{name}: median {np.median(col):.2f} %, max {col.max():.2f} %")
    print(
        f"CPU s per posture: wrapped {float(a.cpu_seconds.mean()):.1f}, "
        f"fitted {float(b.cpu_seconds.mean()):.1f}"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", default=os.environ.get("ARMIMPEDANCE_MOBL", SMALL_ARM_3D_MODEL))
    parser.add_argument("--short", action="store_true", help="4 directions × 0.8 s, 0.5 s settle")
    parser.add_argument("--at", nargs=2, type=float, default=(0.23, 0.33), metavar=("X", "Y"))
    parser.add_argument("--runs", nargs=2, type=Path, metavar=("WRAPPED", "FITTED"))
    parser.add_argument("--quick", action="store_true", help="smoke run, each way once")
    args = parser.parse_args()
    print(f"bench_fitted_paths {date.today()}, load {os.getloadavg()[0]:.1f}")
    if args.runs:
        compare_runs(*args.runs)
        return
    if args.quick:
        side_by_side(args.model, SMOKE, tuple(args.at), rounds=1)
        return
    protocol = SHORT if args.short else PerturbationProtocol()
    side_by_side(args.model, protocol, tuple(args.at))


if __name__ == "__main__":
    main()
