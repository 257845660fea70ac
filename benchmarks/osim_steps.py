"""Why the integrated OpenSim trials crawl on a file: the integrator's step counts, step sizes
and rejected steps on a short stretch, with one candidate stiff mode toggled at a time.

    python benchmarks/osim_steps.py --model PATH.osim [--seconds 0.05] [--only NAME,…]
    (or ARMIMPEDANCE_MOBL=PATH.osim; ``--model small_arm_3d``: the 3-D test arm, a smoke run)

For each variant: the arm built from the file (the variant's change applied to the loaded
model or to the config), posed at (0.23, 0.33) m and held at activation floor 0.02, placed at
rest, then one trial of ``--seconds`` s: a 2 mm push along x on the protocol's minimum-jerk
rise. The counters are SimTK's (``SimTK::Integrator`` behind ``Manager.getIntegrator()``, read
through ctypes: the Python bindings do not wrap it); the step sizes from the Manager's stored
states. One simulation at a time (a shared machine).
"""

from __future__ import annotations

import argparse
import ctypes
import dataclasses
import os
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

import opensim as osim
from armimpedance.hold import holding_activations
from armimpedance.model.opensim import plant as plant_module
from armimpedance.model.opensim.plant import OpenSimPlant
from armimpedance.model.opensim.trial import Stepping
from armimpedance.model.params import Arm, Bracing, PlantConfig
from armimpedance.perturb import minimum_jerk
from armimpedance.posture import solve_posture

POSTURE = (0.23, 0.33)
FLOOR = 0.02
_LIB = ctypes.CDLL(str(Path(osim.__file__).parent / "libSimTKmath.so"))
_COUNTERS = (
    "getNumStepsAttempted",
    "getNumStepsTaken",
    "getNumErrorTestFailures",
    "getNumRealizations",
)


def _counter(name: str, ptr: int, restype: type = ctypes.c_int) -> float:
    fn = getattr(_LIB, f"_ZNK5SimTK10Integrator{len(name)}{name}Ev")
    fn.argtypes, fn.restype = [ctypes.c_void_p], restype
    return fn(ptr)


class _Recorder(osim.Manager):
    """A Manager that remembers its last instance (the trial creates its own)."""

    last: _Recorder | None = None

    def __init__(self, *args: object) -> None:
        super().__init__(*args)
        _Recorder.last = self


Modifier = Callable[[osim.Model], None]


def _scale_body(names: tuple[str, ...], factor: float) -> Modifier:
    def apply(model: osim.Model) -> None:
        bs = model.updBodySet()
        for n in names:
            b = bs.get(n)
            m = b.getInertia().getMoments()
            b.setInertia(osim.Inertia(*(factor * m.get(i) for i in range(3))))

    return apply


def _no_wrapping(model: osim.Model) -> None:
    ms = model.updMuscles()
    for i in range(ms.getSize()):
        path = osim.GeometryPath.safeDownCast(ms.get(i).updPath())
        path.updWrapSet().clearAndDestroy()


#: the formulation before issue 22: the braces as springs during the trials
OLD = Stepping(hold_braced=False)


def _old(**kw: object) -> Stepping:
    return dataclasses.replace(OLD, **kw)


VARIANTS: dict[str, tuple[Modifier | None, dict[str, object], Stepping]] = {
    "sprung braces (before)": (None, {}, OLD),
    "no brace damping": (None, {"bracing": Bracing(wrist_damping=0.0, prosup_damping=0.0)}, OLD),
    "no wrist brace damping": (None, {"bracing": Bracing(wrist_damping=0.0)}, OLD),
    "hand inertia x10": (_scale_body(("hand",), 10.0), {}, OLD),
    "proximal_row inertia x100": (_scale_body(("proximal_row",), 100.0), {}, OLD),
    "no wrapping": (_no_wrapping, {}, OLD),
    "phantom inertia 1e-3": (None, {"arm": Arm(phantom_inertia=1e-3)}, OLD),
    "handle mass 1 kg": (None, {"handle_mass": 1.0}, OLD),
    "handle mass 2 kg": (None, {"handle_mass": 2.0}, OLD),
    "PD damping Bm / 2": (None, {"pd_damping": 0.5}, OLD),
    "uncapped step": (None, {}, _old(max_step=None)),
    "rkm 1e-6": (None, {}, _old(accuracy=1e-6)),
    "rkm 1e-5": (None, {}, _old(accuracy=1e-5)),
    "rkm 1e-5 uncapped": (None, {}, _old(accuracy=1e-5, max_step=None)),
    "rkf 1e-6": (None, {}, _old(integrator="rkf", accuracy=1e-6)),
    "rk3 1e-6": (None, {}, _old(integrator="rk3", accuracy=1e-6)),
    "rk2 1e-5": (None, {}, _old(integrator="rk2", accuracy=1e-5)),
    "cpodes 1e-7": (None, {}, _old(integrator="cpodes", max_step=None)),
    "wrist held": (None, {"lock": ("deviation", "flexion")}, OLD),
    "braces held (default)": (None, {}, Stepping()),
    "braces held uncapped": (None, {}, Stepping(max_step=None)),
    "braces held rk3": (None, {}, Stepping(integrator="rk3", max_step=None)),
    "braces held rkm 1e-6": (None, {}, Stepping(accuracy=1e-6)),
}


def run(model_path: str, name: str, seconds: float) -> dict[str, float]:
    modifier, changes, stepping = VARIANTS[name]
    original = plant_module._arm_model

    def arm_model(model: str, muscle: str) -> tuple[osim.Model, str]:
        m, source = original(model, muscle)
        if modifier is not None:
            modifier(m)
        return m, source

    config = PlantConfig(engine="opensim", model=model_path)
    if "arm" in changes:
        config = dataclasses.replace(config, arm=changes["arm"])
    if "bracing" in changes:
        config = dataclasses.replace(config, bracing=changes["bracing"])
    if "handle_mass" in changes:
        man = dataclasses.replace(config.manipulandum, handle_mass=changes["handle_mass"])
        config = dataclasses.replace(config, manipulandum=man)
    if "pd_damping" in changes:
        gains = config.controller
        gains = dataclasses.replace(gains, damping=gains.damping * changes["pd_damping"])
        config = dataclasses.replace(config, controller=gains)
    plant_module._arm_model = arm_model
    try:
        plant = OpenSimPlant(config, stepping=stepping)
    finally:
        plant_module._arm_model = original
    post = solve_posture(plant, *POSTURE)
    hold = holding_activations(plant, post, floor=FLOOR)
    state = plant.place(post.coordinates, hold.activations)
    exp = plant.experiment
    for cname in changes.get("lock", ()):
        exp.model.updCoordinateSet().get(cname).setLocked(exp.state, True)
    state = plant.place(post.coordinates, hold.activations)
    n = round(seconds / plant.timestep)
    xd = np.tile(post.hand[:2], (1, n, 1))
    xd[0, :, 0] += 0.002 * minimum_jerk((np.arange(n) + 1) * plant.timestep, 0.1)
    osim_manager = osim.Manager
    osim.Manager = _Recorder
    try:
        wall, cpu = time.perf_counter(), time.process_time()
        sig = plant.simulate(state, xd, hold.activations)
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    finally:
        osim.Manager = osim_manager
    mgr = _Recorder.last
    assert mgr is not None
    ptr = int(mgr.getIntegrator())
    out = {c: float(_counter(c, ptr)) for c in _COUNTERS}
    t = np.unique(np.array(mgr.getStatesTable().getIndependentColumn()))
    h = np.diff(t)
    bins = np.minimum((t[:-1] / 0.05).astype(int), int(seconds / 0.05) - 1)
    out["h_by_50ms"] = " ".join(f"{1e3 * np.median(h[bins == b]):.2f}" for b in np.unique(bins))
    out.update(
        wall=wall,
        cpu=cpu,
        h_median=float(np.median(h)),
        h_min=float(h.min()),
        h_max=float(h.max()),
        x_end=float(sig.position[0, -1, 0] - post.hand[0]),
        f_end=float(sig.force[0, -1, 0]),
    )
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", default=os.environ.get("ARMIMPEDANCE_MOBL"))
    ap.add_argument("--seconds", type=float, default=0.05)
    ap.add_argument("--only", default=",".join(VARIANTS))
    args = ap.parse_args()
    if not args.model:
        ap.error("give the .osim by --model or ARMIMPEDANCE_MOBL")
    print(
        f"| variant | CPU s ({args.seconds:g} s simulated) | attempted / taken / "
        "error-test failures | realisations | step median / min / max (ms) |"
    )
    for name in args.only.split(","):
        r = run(args.model, name, args.seconds)
        print(
            f"| {name} | {r['cpu']:.1f} | {r['getNumStepsAttempted']:.0f} / "
            f"{r['getNumStepsTaken']:.0f} / {r['getNumErrorTestFailures']:.0f} | "
            f"{r['getNumRealizations']:.0f} | {1e3 * r['h_median']:.3f} / "
            f"{1e3 * r['h_min']:.4f} / {1e3 * r['h_max']:.3f} | "
            f"x {1e3 * r['x_end']:.4f} mm, F {r['f_end']:.3f} N; median step per 50 ms "
            f"{r['h_by_50ms']}",
            flush=True,
        )


if __name__ == "__main__":
    main()
