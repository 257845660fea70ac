"""docs/validation.md's item-2 rows, and MyoArm's calibrated defaults, from the study itself.

Runs ``benchmarks/bench_calibration.py``'s evaluation (the model's linearisation at the 18 seed
postures, no trial simulated) for the rows the documents quote, and checks them to the digits
printed there (measured 2026-12-19 by `python benchmarks/bench_calibration.py`). The defaults in
``model/calibration.py`` are checked to be the study's choice against their neighbours on the
grid, so that a change of the model that moves the optimum fails here.
"""

from __future__ import annotations

from dataclasses import replace

import pytest

from armimpedance.model.calibration import MYOARM
from armimpedance.model.registry import build_engine
from armimpedance.posture import solve_posture
from armimpedance.sweep import seed_postures

from .studies import load_study, rounds_to

pytestmark = pytest.mark.slow

FM = "franklin_milner_2003_joint_K"


@pytest.fixture(scope="module")
def study():  # type: ignore[no-untyped-def]
    module = load_study("bench_calibration.py")
    base = module.Candidate("hill", 23.4, 0.02, 0.0)
    engine = build_engine(module.measure_config(base).plant)
    arm = module.measure_config(base).plant.arm
    specs = seed_postures()
    holds = module.Holds(engine, {s.label: solve_posture(engine, s.x, s.y, arm=arm) for s in specs})
    return module, engine, specs, holds


def _chosen(module):  # type: ignore[no-untyped-def]
    return module.Candidate(
        MYOARM.muscle_stiffness, MYOARM.gamma, MYOARM.activation_floor, 0.0, 1.0
    )


@pytest.mark.parametrize(
    ("candidate", "k_error", "fm", "angle", "unstable"),
    [
        (("hill", 23.4, 0.02, 0.0), "0.792", ("2.49", "0.78", "3.37"), "41.7", 1),  # before
        (("srs_series", 21.0, 0.0, 0.0), "1.048", ("4.70", "3.65", "1.35"), "24.6", 0),  # choice
        (("srs_series", 23.4, 0.02, 0.0), "1.259", ("6.26", "4.87", "1.43"), "25.0", 0),
    ],
)
def test_the_documented_rows(study, candidate, k_error, fm, angle, unstable) -> None:  # type: ignore[no-untyped-def]
    module, engine, specs, holds = study
    o = module.evaluate(engine, specs, holds, module.Candidate(*candidate))
    assert rounds_to(o.k_error, k_error), o.k_error
    for value, printed in zip(o.diagonals[FM], fm, strict=True):
        assert rounds_to(value, printed), (o.diagonals[FM], fm)
    assert rounds_to(o.angle_deg, angle), o.angle_deg
    assert o.unstable == unstable


def test_hill_fails_the_physiology_and_srs_series_passes_it(study) -> None:  # type: ignore[no-untyped-def]
    """Co-contraction 0 → 0.1: the Hill arm's stiffness falls somewhere and a posture is
    unstable; with short-range stiffness both eigenvalues rise everywhere and none is."""
    module, engine, specs, holds = study
    rows = [
        module.evaluate(engine, specs, holds, module.Candidate(m, g, f, co))
        for m, g, f in (("hill", 23.4, 0.02), ("srs_series", 21.0, 0.0))
        for co in (0.0, 0.1)
    ]
    rises = module.rises_with_activation(rows)
    assert rises == {("hill", 23.4, 0.02): False, ("srs_series", 21.0, 0.0): True}
    best, meets_seed, _ = module.choose(rows)
    assert best is not None and best.candidate == module.Candidate("srs_series", 21.0, 0.0, 0.0)
    assert not meets_seed  # 24.6° > 20°: documented as not met


def test_myoarms_stiffness_default_is_the_study_choice_among_its_neighbours(study) -> None:  # type: ignore[no-untyped-def]
    """The admissible neighbours on the grid (γ up, floor up, co-contraction up) have a
    larger K error than model/calibration.py's values."""
    module, engine, specs, holds = study
    chosen = _chosen(module)
    neighbours = [
        replace(chosen, gamma=23.4),
        replace(chosen, floor=0.0025),
        replace(chosen, co_contraction=0.05),
    ]
    err = {c: module.evaluate(engine, specs, holds, c).k_error for c in [chosen, *neighbours]}
    assert all(err[chosen] < err[n] for n in neighbours), err


def test_myoarms_joint_damping_is_the_viscosity_choice(study) -> None:  # type: ignore[no-untyped-def]
    """docs/validation.md: at 0.15 the B error is 0.241 (Tsuji 0.86 / 1.13, Gomi & Osu 0.97 /
    0.64), smaller than at 0.1 and 0.2."""
    module, _, specs, holds = study
    errors = {}
    for d in (MYOARM.joint_damping - 0.05, MYOARM.joint_damping, MYOARM.joint_damping + 0.05):
        c = replace(_chosen(module), joint_damping=round(d, 2))
        plant = build_engine(module.measure_config(c).plant)
        errors[round(d, 2)] = module.evaluate(plant, specs, holds, c)
    mid = errors[MYOARM.joint_damping]
    assert all(mid.b_error < o.b_error for d, o in errors.items() if d != MYOARM.joint_damping)
    assert rounds_to(mid.b_error, "0.241")
    tsuji, gomi = mid.diagonals["tsuji_1995_joint_B"], mid.diagonals["gomi_osu_1998_joint_B"]
    for value, printed in zip(
        [*tsuji[:2], *gomi[:2]], ("0.86", "1.13", "0.97", "0.64"), strict=True
    ):
        assert rounds_to(value, printed), (tsuji, gomi)
