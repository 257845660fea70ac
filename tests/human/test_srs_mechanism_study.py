"""docs/validation.md's "Why short-range stiffness makes the relaxed arm too stiff", from the
study: ``benchmarks/bench_srs_mechanism.py``'s cases at shoulder 45°, elbow 90° (the model's
linearisation, no trial simulated), to the digits printed there (measured 2026-12-19 by
``python benchmarks/bench_srs_mechanism.py``). Case (a) needs the MoBL-ARMS file,
which is not shipped: it is the benchmark's (``--model FILE``), not a test CI would always skip.
"""

from __future__ import annotations

import numpy as np
import pytest

from armimpedance.config import load_config
from armimpedance.hold import holding_activations
from armimpedance.model.registry import build_engine

from .studies import load_study, rounds_to

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def bench():  # type: ignore[no-untyped-def]
    module = load_study("bench_srs_mechanism.py")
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
        assert rounds_to(r[0, 0] / ss, r_ss) and rounds_to(r[1, 1] / ee, r_ee), (name, r)
    base = cases[module.CASES[1]]
    names = engine.muscle_names
    for muscle, i, printed in (("DELT1", 0, "43.15"), ("BRD", 1, "26.61"), ("BRA", 1, "21.48")):
        assert rounds_to(base.spring_share[names.index(muscle), i, i], printed), muscle
    tri = names.index("TRIlong")
    tau = -base.passive_force[tri] * base.planar_arms[tri]
    assert rounds_to(tau[0], "-9.48") and rounds_to(tau[1], "-5.45")


def test_without_passive_forces_the_relaxed_hold_is_zero(bench) -> None:  # type: ignore[no-untyped-def]
    """(b): every activation of the floor-0 hold balances passive force, so none is left."""
    module, engine, posture, cases = bench
    with module.edited(engine, None, passive=0.0):
        a = holding_activations(engine, posture, floor=0.0).activations
    assert np.all(a == 0.0)
    assert np.all(cases[module.CASES[3]].spring_share == 0.0)
    assert holding_activations(engine, posture, floor=0.0).activations.max() > 0.05
