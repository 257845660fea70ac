"""OpenSim trials integrated in the engine against the stepped loop, side by side in one run.

On the 3-D test arm (MoBL-ARMS layout, placeholder bodies, paths over a cylinder, an
ellipsoid and a torus) at (0.23, 0.33) m, activation floor 0.02, the seed protocol (3 s settle,
null + 8 directions × 1.2 s): wall and CPU seconds per simulated second of the stepped loop
(``Stepping.stepped()``: a new Manager and a Python PD update every 0.5 ms) and of the
integrated trials (``Stepping()``: the PD law as force elements, one Manager per trial), their
ratio, and the fitted K, B, M of both with their relative difference.
Targets (issue 13): ≥ 10× fewer seconds per simulated second, K, B, M unchanged to 0.5 %.

Then an integrator study (shortened protocol) and the cost of one dynamics evaluation as the
arm grows to MoBL-ARMS's size (muscles and wrapped paths replicated), from which
docs/opensim.md extrapolates the time per posture on a MoBL-ARMS-sized model.

    python benchmarks/bench_opensim.py [--quick]
        --quick: 3 directions × 0.2 s, 0.1 s settle; two integrators; 0.2 s scaling trials
    python benchmarks/bench_opensim.py --model PATH.osim [--seed]   (or ARMIMPEDANCE_MOBL=PATH)
        a file of your own (e.g. MoBL-ARMS 4.1, never part of the project): the formulation
        before issue 22 (braces as springs in the trials) against the default (braces held)
        and against held braces with ``muscle_paths = "fitted"``, interleaved, on the short
        protocol (4 directions × 0.8 s, 0.5 s settle) or --seed's

The machine is shared: CPU seconds are the steadier measure; both are printed.
"""

from __future__ import annotations

import dataclasses
import os
import sys
import tempfile
import time
from datetime import date
from pathlib import Path

import numpy as np

from armimpedance.hold import holding_activations
from armimpedance.measurement import (
    Holding,
    MeasureConfig,
    Measurement,
    Settled,
    conclude,
    measure,
)
from armimpedance.model.arms.small_arm_3d import SMALL_ARM_3D_MODEL, SmallArm3D
from armimpedance.model.opensim.experiment import fill_state
from armimpedance.model.opensim.plant import OpenSimPlant
from armimpedance.model.opensim.small_arm_3d import build_small_arm_3d
from armimpedance.model.opensim.trial import Stepping
from armimpedance.model.params import Numerics, PlantConfig
from armimpedance.perturb import (
    PerturbationProtocol,
    concatenate_trials,
    minimum_jerk,
    perturbation_result,
    plan_trials,
    settle,
)
from armimpedance.posture import solve_posture

PLANT = PlantConfig(engine="opensim", model=SMALL_ARM_3D_MODEL)
SEED = PerturbationProtocol()
QUICK = PerturbationProtocol(duration=0.8, n_directions=4, settle_time=0.3)
#: ``--quick``: the shortest protocol that still fits, a smoke run of every code path
SMOKE = PerturbationProtocol(duration=0.2, n_directions=3, settle_time=0.1)
POSTURE = (0.23, 0.33)
#: the activation floor every measurement here holds with (also the [hold] default)
FLOOR = Holding(activation_floor=0.02)
#: MoBL-ARMS 4.1 as issue 13 describes it: 50 muscles, 126 path wraps on 87 wrap objects
MOBL_MUSCLES, MOBL_PATH_WRAPS = 50, 126


def _simulated(protocol: PerturbationProtocol) -> float:
    """Seconds simulated per posture: the settle, the null trial and one per direction."""
    return protocol.settle_time + (protocol.n_directions + 1) * protocol.duration


def _timed(plant: OpenSimPlant, protocol: PerturbationProtocol) -> tuple[Measurement, float, float]:
    """One posture measured; its wall and CPU seconds."""
    cfg = MeasureConfig(plant=plant.config, protocol=protocol, hold=FLOOR)
    wall, cpu = time.perf_counter(), time.process_time()
    res = measure(*POSTURE, cfg, engine=plant)
    return res, time.perf_counter() - wall, time.process_time() - cpu


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


def _interleaved(
    plants: dict[str, OpenSimPlant], protocol: PerturbationProtocol
) -> tuple[dict[str, Measurement], dict[str, float], dict[str, float]]:
    """One posture measured on each plant as ``measure`` does (posture, hold, settle, null
    trial and directions, fit, references), the plants taking turns at every simulation so
    that a shared machine's load falls on both alike; their results and their wall and CPU
    seconds spent simulating."""
    wall = dict.fromkeys(plants, 0.0)
    cpu = dict.fromkeys(plants, 0.0)

    def timed(name: str, call, *args):  # type: ignore[no-untyped-def]
        w, c = time.perf_counter(), time.process_time()
        out = call(*args)
        wall[name] += time.perf_counter() - w
        cpu[name] += time.process_time() - c
        return out

    cfgs = {
        n: MeasureConfig(plant=p.config, protocol=protocol, hold=FLOOR) for n, p in plants.items()
    }
    held, settled, plans, signals = {}, {}, {}, {n: [] for n in plants}
    for name, plant in plants.items():
        post = solve_posture(plant, *POSTURE)
        hold = holding_activations(plant, post, floor=FLOOR.activation_floor)
        held[name] = (post, hold, plant.place(post.coordinates, hold.activations))
    for name, plant in plants.items():
        post, hold, state = held[name]
        settled[name] = timed(
            name, settle, plant, state, hold.activations, post.hand[:2], protocol
        )[0]
        plans[name] = plan_trials(plant, settled[name], protocol)
    for k in range(protocol.n_directions + 1):
        for name, plant in plants.items():
            xd = plans[name].xd[k : k + 1]
            signals[name].append(
                timed(name, plant.simulate, settled[name], xd, held[name][1].activations)
            )
    results = {}
    for name, plant in plants.items():
        post, hold, _ = held[name]
        trials = perturbation_result(plans[name], concatenate_trials(signals[name]))
        snapshot = Settled(POSTURE, post, hold, settled[name])
        results[name] = conclude(snapshot, trials, cfgs[name], engine=plant)
    return results, wall, cpu


def compare(protocol: PerturbationProtocol) -> dict[str, float]:
    """Stepped against integrated on one posture; prints and returns the summary numbers."""
    sim = _simulated(protocol)
    print(f"--- stepped vs integrated: 3-D test arm at {POSTURE} m, {sim:.1f} s simulated each")
    plants = {
        "stepped": OpenSimPlant(PLANT, stepping=Stepping.stepped()),
        "integrated": OpenSimPlant(PLANT, stepping=Stepping()),
    }
    fits, wall, cpu = _interleaved(plants, protocol)
    for name, res in fits.items():
        err = res.relative_errors()
        print(
            f"{name:10s}: {wall[name]:7.1f} s wall, {cpu[name]:7.1f} s CPU → "
            f"{wall[name] / sim:.3f} wall-s and {cpu[name] / sim:.3f} CPU-s per simulated "
            f"second; vs reference K {100 * err['K']:.2f} B {100 * err['B']:.2f} "
            f"M {100 * err['M']:.2f} %"
        )
    out = {
        "wall_ratio": wall["stepped"] / wall["integrated"],
        "cpu_ratio": cpu["stepped"] / cpu["integrated"],
        "seconds": cpu["integrated"],
    }
    for n in "KBM":
        a, b = getattr(fits["integrated"], n), getattr(fits["stepped"], n)
        out[n] = _rel(a, b)
        print(f"  {n} stepped {np.round(b, 3).tolist()}  integrated {np.round(a, 3).tolist()}")
    print(
        f"ratio stepped / integrated: {out['wall_ratio']:.1f}× wall, {out['cpu_ratio']:.1f}× CPU; "
        + ", ".join(f"{n} differs {100 * out[n]:.2f} %" for n in "KBM")
    )
    return out


#: the short protocol of issue 22's measurement on MoBL-ARMS
SHORT = PerturbationProtocol(duration=0.8, n_directions=4, settle_time=0.5)


def compare_file(path: str, protocol: PerturbationProtocol) -> dict[str, float]:
    """The braces as springs during the trials (before issue 22) against held (the default),
    on a user's file, interleaved; prints and returns the summary numbers."""
    sim = _simulated(protocol)
    print(f"--- sprung vs held braces: {path} at {POSTURE} m, {sim:.1f} s simulated each")
    config = dataclasses.replace(PLANT, model=path)
    fitted = dataclasses.replace(config, numerics=Numerics(muscle_paths="fitted"))
    plants = {
        "sprung": OpenSimPlant(config, stepping=Stepping(hold_braced=False)),
        "held": OpenSimPlant(config, stepping=Stepping()),
        # held braces and the muscle paths fitted about the posture (fit not timed: ≈ 2 s)
        "fitted": OpenSimPlant(fitted, stepping=Stepping()),
    }
    fits, wall, cpu = _interleaved(plants, protocol)
    for name, res in fits.items():
        err = res.relative_errors()
        print(
            f"{name:7s}: {wall[name]:7.1f} s wall, {cpu[name]:7.1f} s CPU simulating → "
            f"{wall[name] / sim:.2f} wall-s and {cpu[name] / sim:.2f} CPU-s per simulated "
            f"second; vs reference K {100 * err['K']:.2f} B {100 * err['B']:.2f} "
            f"M {100 * err['M']:.2f} %"
        )
    out = {"cpu_ratio": cpu["sprung"] / cpu["held"], "wall_ratio": wall["sprung"] / wall["held"]}
    out["fitted_cpu_ratio"] = cpu["sprung"] / cpu["fitted"]
    out["fitted_wall_ratio"] = wall["sprung"] / wall["fitted"]
    for n in "KBM":
        a, b, f = (getattr(fits[k], n) for k in ("held", "sprung", "fitted"))
        out[n] = _rel(a, b)
        out[f"fitted_{n}"] = _rel(f, a)
        print(
            f"  {n} sprung {np.round(b, 4).tolist()}  held {np.round(a, 4).tolist()}  "
            f"fitted {np.round(f, 4).tolist()}"
        )
    met = out["K"] < 0.01 and max(out["B"], out["M"]) < 0.05
    print(
        f"summary {date.today().isoformat()}: held braces {out['cpu_ratio']:.2f}× (CPU) / "
        f"{out['wall_ratio']:.2f}× (wall) faster; K, B, M differ "
        + " / ".join(f"{100 * out[n]:.2f}" for n in "KBM")
        + f" % (targets K < 1 %, B, M < 5 %: {'met' if met else 'NOT met'}); fitted paths "
        f"{out['fitted_cpu_ratio']:.2f}× (CPU) / {out['fitted_wall_ratio']:.2f}× (wall) faster "
        "than sprung, K, B, M "
        + " / ".join(f"{100 * out[f'fitted_{n}']:.2f}" for n in "KBM")
        + " % from held"
    )
    return out


def integrators(protocol: PerturbationProtocol, quick: bool = False) -> None:
    """CPU cost and the fit of the integrated trials for a few integrators and accuracies
    (``quick``: two of them and a 0.2 s null trial, a smoke run)."""
    print(f"--- integrators (integrated trials, {_simulated(protocol):.1f} s simulated)")
    choices = [
        Stepping(integrator="rkm", accuracy=1e-8),
        Stepping(integrator="rkm", accuracy=1e-7),  # the default (steps ≤ 2.5 ms in all)
        Stepping(integrator="rkm", accuracy=1e-6),
        Stepping(integrator="rkf", accuracy=1e-7),
        Stepping(integrator="rk3", accuracy=1e-7),
        Stepping(integrator="rk3", accuracy=1e-6),
        Stepping(integrator="rk2", accuracy=1e-6),
    ]
    null_seconds = 0.2 if quick else 1.2
    if quick:
        choices = [choices[1], choices[5]]
    first = None
    for st in choices:
        plant = OpenSimPlant(PLANT, stepping=st)
        res, _, cpu = _timed(plant, protocol)
        first = first or res
        diff = ", ".join(f"{n} {100 * _rel(getattr(res, n), getattr(first, n)):.3f}" for n in "KBM")
        state, act, hand = _placed(plant)
        steps = round(null_seconds / plant.timestep)
        null = plant.simulate(state, np.tile(hand, (1, steps, 1)), act)
        print(
            f"{st.integrator:4s} {st.accuracy:7.0e}: {cpu / _simulated(protocol):.3f} CPU-s per "
            f"simulated second; vs the first: {diff} %; hand force of a {null_seconds:g} s "
            f"null trial ≤ {np.abs(null.force).max():.1e} N"
        )


def _replicated(copies: int, wraps: bool = True) -> SmallArm3D:
    """The 3-D test arm with every muscle ``copies`` times (forces divided, paths and wrapping
    surfaces kept), or without its wrapping surfaces."""
    arm = SmallArm3D()
    muscles = tuple(
        dataclasses.replace(m, name=f"{m.name}_{k}", max_force=m.max_force / copies)
        for k in range(copies)
        for m in arm.muscles
    )
    surfaces = tuple(
        dataclasses.replace(w, muscles=tuple(f"{n}_{k}" for k in range(copies) for n in w.muscles))
        for w in arm.wraps
    )
    return dataclasses.replace(arm, muscles=muscles, wraps=surfaces if wraps else ())


def _placed(plant: OpenSimPlant) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The held posture's state, its activations and the hand's position (m)."""
    post = solve_posture(plant, *POSTURE)
    hold = holding_activations(plant, post, floor=FLOOR.activation_floor)
    return plant.place(post.coordinates, hold.activations), hold.activations, post.hand[:2]


def _evaluation_cost(plant: OpenSimPlant, n: int = 100, repeats: int = 5) -> float:
    """CPU seconds of one dynamics evaluation (time → accelerations) of the experiment, the
    best of ``repeats`` batches (the machine is shared)."""
    state, _, _ = _placed(plant)
    exp = plant.experiment
    fill_state(exp.state, state)
    best = np.inf
    for _ in range(repeats):
        t = time.process_time()
        for i in range(n):
            exp.state.setTime(1e-9 * i)
            exp.model.realizeAcceleration(exp.state)
        best = min(best, (time.process_time() - t) / n)
    return best


def _trial_rate(plant: OpenSimPlant, seconds: float = 1.2) -> float:
    """CPU seconds per simulated second of one seed trial from rest: a 2 mm push (minimum-jerk,
    0.1 s) held to 1.2 s."""
    state, act, hand = _placed(plant)
    n = round(seconds / plant.timestep)
    xd = np.tile(hand, (1, n, 1))
    xd[0, :, 0] += 0.002 * minimum_jerk((np.arange(n) + 1) * plant.timestep, 0.1)
    t = time.process_time()
    plant.simulate(state, xd, act)
    return (time.process_time() - t) / seconds


def scaling(quick: bool = False) -> None:
    """Evaluation cost and trial speed as the arm grows to MoBL-ARMS's size (every muscle and
    wrapped path three times: 51 muscles), each variant written to a .osim file and loaded as
    a user's model would be; what that predicts for MoBL-ARMS (50 muscles, 126 wrapped paths).
    ``quick``: 20 evaluations once and 0.2 s trials, a smoke run."""
    print("--- cost of one dynamics evaluation, and of trials, as the arm grows")
    costs, rates = {}, {}
    with tempfile.TemporaryDirectory() as tmp:
        for copies, wraps in ((1, False), (1, True), (3, False), (3, True)):
            arm = _replicated(copies, wraps)
            path = Path(tmp) / f"arm_{copies}_{int(wraps)}.osim"
            build_small_arm_3d(arm).printToXML(str(path))
            config = dataclasses.replace(PLANT, model=str(path))
            plant = OpenSimPlant(config)
            key = (len(arm.muscles), sum(len(w.muscles) for w in arm.wraps))
            costs[key] = (
                _evaluation_cost(plant, n=20, repeats=1) if quick else _evaluation_cost(plant)
            )
            line = f"{key[0]:3d} muscles, {key[1]:2d} wrapped paths: {1e3 * costs[key]:.3f} ms"
            if wraps:
                stepped = OpenSimPlant(config, stepping=Stepping.stepped())
                seconds = 0.2 if quick else 1.2
                rates[key] = (_trial_rate(stepped, seconds), _trial_rate(plant, seconds))
                line += (
                    f"; a {seconds:g} s trial: stepped {rates[key][0]:.2f}, integrated "
                    f"{rates[key][1]:.3f} CPU-s per simulated second "
                    f"({rates[key][0] / rates[key][1]:.1f}×)"
                )
            print(line)
    per_muscle = (costs[(51, 0)] - costs[(17, 0)]) / (51 - 17)
    per_wrap = (costs[(51, 12)] - costs[(51, 0)] + costs[(17, 4)] - costs[(17, 0)]) / 16
    base = costs[(17, 0)] - 17 * per_muscle
    mobl = base + MOBL_MUSCLES * per_muscle + MOBL_PATH_WRAPS * per_wrap
    grow = mobl / costs[(17, 4)]
    print(
        f"fit: {1e3 * base:.3f} ms + {1e6 * per_muscle:.1f} µs per muscle + "
        f"{1e6 * per_wrap:.1f} µs per engaged wrapped path → MoBL-ARMS-sized "
        f"({MOBL_MUSCLES} muscles, {MOBL_PATH_WRAPS} wrapped paths, all engaged): "
        f"{1e3 * mobl:.3f} ms per evaluation, {grow:.1f}× the 3-D test arm's"
    )


def _model_argument() -> str | None:
    """The file given by ``--model PATH`` or ``ARMIMPEDANCE_MOBL``, else None."""
    if "--model" in sys.argv:
        i = sys.argv.index("--model")
        if i + 1 >= len(sys.argv):
            sys.exit("bench_opensim.py: --model needs a path to a .osim file")
        return sys.argv[i + 1]
    return os.environ.get("ARMIMPEDANCE_MOBL") or None


def main() -> None:
    quick = "--quick" in sys.argv
    path = None if quick else _model_argument()
    if path is not None:
        if not Path(path).is_file():
            sys.exit(f"bench_opensim.py: {path} is not a file; give the .osim by --model PATH")
        compare_file(path, SEED if "--seed" in sys.argv else SHORT)
        return
    protocol = SMOKE if quick else SEED
    t0 = time.perf_counter()
    summary = compare(protocol)
    integrators(SMOKE if quick else QUICK, quick=quick)
    scaling(quick)
    met = summary["cpu_ratio"] >= 10 and max(summary[n] for n in "KBM") < 0.005
    print(
        f"summary {date.today().isoformat()}: integrated trials {summary['cpu_ratio']:.1f}× "
        f"(CPU) / {summary['wall_ratio']:.1f}× (wall) faster than stepped "
        f"({summary['seconds']:.1f} CPU-s of simulation per posture); K, B, M differ "
        + " / ".join(f"{100 * summary[n]:.2f}" for n in "KBM")
        + f" %; targets ≥ 10× and < 0.5 %: {'met' if met else 'NOT met'}; "
        f"benchmark wall time {time.perf_counter() - t0:.0f} s"
    )


if __name__ == "__main__":
    main()
