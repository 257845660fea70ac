"""docs/validation.md's "Why short-range stiffness makes the relaxed arm too stiff", from the
study: ``benchmarks/bench_srs_mechanism.py``'s cases at shoulder 45°, elbow 90° (the model's
linearisation, no trial simulated), to the digits printed there (measured 2026-12-19 by
``python benchmarks/bench_srs_mechanism.py``). Case (a) needs the MoBL-ARMS file,
which is not shipped: it is the benchmark's (``--model FILE``), not a test CI would always skip.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

from armimpedance.config import load_config
from armimpedance.hold import holding_activations
from armimpedance.model.registry import build_engine

pytestmark = pytest.mark.slow

STUDY = Path(__file__).parents[2] / "benchmarks" / "bench_srs_mechanism.py"


def _printed(value: float, printed: str) -> bool:
    digits = len(printed.split(".")[1])
    return abs(value - float(printed)) <= 0.5 * 10.0**-digits + 1e-12


@pytest.fixture(scope="module")
def bench():  # type: ignore[no-untyped-def]
    spec = importlib.util.spec_from_file_location("bench_srs_mechanism", STUDY)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclasses look their module up there
    spec.loader.exec_module(module)
    engine = build_engine(load_config(overrides=module.CALIBRATION).measure_config().plant)
    posture = module.at_angles(engine, module.SHOULDER_45_ELBOW_90)
    ratio = module.l0_ratios(engine, None)[0]
    return module, engine, posture, module.cases(engine, posture, ratio)


def test_the_documented_cases_at_s45e90(bench) -> None:  # type: ignore[no-untyped-def]
    module, engine, _, cases = bench
    ss, ee = module.human_intercepts()
    for name, (r_ss, r_ee) in {
        module.CASES[0]: ("2.07", "0.46"),
        module.CASES[1]: ("12.37", "5.87"),
        module.CASES[3]: ("2.07", "0.46"),
        module.CASES[4]: ("6.41", "3.14"),
        module.CASES[5]: ("3.27", "1.63"),
    }.items():
        r = cases[name].r
        assert _printed(r[0, 0] / ss, r_ss) and _printed(r[1, 1] / ee, r_ee), (name, r)
    base = cases[module.CASES[1]]
    names = engine.muscle_names
    for muscle, i, printed in (("DELT1", 0, "43.15"), ("BRD", 1, "26.61"), ("BRA", 1, "21.48")):
        assert _printed(base.spring_share[names.index(muscle), i, i], printed), muscle
    tri = names.index("TRIlong")
    tau = -base.passive_force[tri] * base.planar_arms[tri]
    assert _printed(tau[0], "-9.48") and _printed(tau[1], "-5.45")


def test_without_passive_forces_the_relaxed_hold_is_zero(bench) -> None:  # type: ignore[no-untyped-def]
    """(b): every activation of the floor-0 hold balances passive force, so none is left."""
    module, engine, posture, cases = bench
    with module.edited(engine, None, passive=0.0):
        a = holding_activations(engine, posture, floor=0.0).activations
    assert np.all(a == 0.0)
    assert np.all(cases[module.CASES[3]].spring_share == 0.0)
    assert holding_activations(engine, posture, floor=0.0).activations.max() > 0.05
