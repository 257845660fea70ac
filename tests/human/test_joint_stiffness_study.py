"""docs/validation.md's "Why the elbow is weak" numbers, from the study itself.

Runs ``benchmarks/bench_joint_stiffness.py``'s analysis at shoulder 45°, elbow 90° (the model's
linearisation, no trial simulated) and checks the numbers the section quotes to the digits
printed there (measured 2026-12-19 by ``python benchmarks/bench_joint_stiffness.py``).
"""

from __future__ import annotations

import numpy as np
import pytest

from armimpedance.model.registry import build_engine

from .studies import load_study, rounds_to

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def bench():  # type: ignore[no-untyped-def]
    module = load_study("bench_joint_stiffness.py")
    engine = build_engine()
    module.NAMES, module.COORDS = engine.muscle_names, engine.coordinate_names
    posture = module.at_angles(engine, module.SHOULDER_45_ELBOW_90)
    return module, engine, posture


def _entry(study, cause: str, i: int, j: int) -> float:  # type: ignore[no-untyped-def]
    return float(study.shares[cause][:, i, j].sum())


def test_the_documented_elbow_breakdown(bench) -> None:  # type: ignore[no-untyped-def]
    module, engine, posture = bench
    s = module.study(engine, "s45e90", posture, "hill")
    np.testing.assert_allclose(s.q_deg, [45.0, 90.0], atol=0.06)
    for (i, j), printed in {(0, 0): "13.95", (1, 1): "4.70", (0, 1): "5.33"}.items():
        assert rounds_to(s.r_total[i, j], printed), (i, j, s.r_total[i, j])
    # R_ee = active + passive + moment-arm change + braces and supports
    for cause, printed in {"active": "4.05", "passive": "6.97", "geometry": "-7.31"}.items():
        assert rounds_to(_entry(s, cause, 1, 1), printed), (cause, _entry(s, cause, 1, 1))
    assert rounds_to(s.non_muscle[1, 1], "0.98")
    assert rounds_to(_entry(s, "passive", 0, 0), "11.32")
    tri = engine.muscle_names.index("TRIlong")
    assert rounds_to(s.parts.passive_force[tri], "361.4")
    assert rounds_to(s.shares["geometry"][tri, 1, 1], "-4.08")
    assert rounds_to(s.shares["passive"][tri, 0, 0], "9.19")


def test_co_contraction_lowers_the_elbow_through_the_moment_arms(bench) -> None:  # type: ignore[no-untyped-def]
    module, engine, posture = bench
    s = module.study(engine, "s45e90", posture, "hill", 0.1)
    assert rounds_to(s.r_total[1, 1], "3.63")
    assert rounds_to(_entry(s, "active", 1, 1), "6.50")
    assert rounds_to(_entry(s, "geometry", 1, 1), "-11.20")


def test_the_floor_barely_moves_the_joint_stiffness(bench) -> None:  # type: ignore[no-untyped-def]
    module, engine, posture = bench
    hill = module.study(engine, "s45e90", posture, "hill", floor=0.0)
    assert rounds_to(hill.r_total[0, 0], "13.58")
    assert rounds_to(_entry(hill, "active", 0, 0), "2.04")
    assert rounds_to(_entry(hill, "geometry", 0, 0), "0.44")
    srs = module.study(engine, "s45e90", posture, "srs_series", floor=0.0)
    assert rounds_to(srs.r_total[0, 0], "87.99")
    assert rounds_to(_entry(srs, "spring", 0, 0), "74.33")


def test_the_documented_triceps_moment_arms(bench) -> None:  # type: ignore[no-untyped-def]
    module, engine, posture = bench
    geo = module.myoarm_geometry(engine, posture.coordinates)
    tri = engine.muscle_names.index("TRIlong")
    assert rounds_to(1e3 * geo["elbow_flexion_r"][tri], "-16.7")
    assert rounds_to(1e3 * geo["elbow_slope"][tri], "10.8")
    # MoBL-ARMS's side (−19.6, −0.1 mm, 320.9 N) needs the non-shipped file:
    # `python benchmarks/bench_joint_stiffness.py --model FILE` prints it.
