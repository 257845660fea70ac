"""docs/validation.md's "A held hand force" row, from the study itself.

Runs ``benchmarks/bench_hand_force.py``'s analysis at x05 with 8 directions (the model's
linearisation, no trial simulated) and checks the per-posture slopes the section quotes to the
digits printed there (measured 2026-12-19 by ``python benchmarks/bench_hand_force.py``).
"""

from __future__ import annotations

import numpy as np
import pytest

from .studies import load_study, rounds_to

pytestmark = pytest.mark.slow

#: docs/validation.md, per-posture table, x05: dR_ss/dτ_s, dR_ss/dτ_e, dR_ee/dτ_s, dR_ee/dτ_e
PRINTED = {
    "hill": ("-0.30", "0.00", "0.03", "-0.22"),
    "srs_series": ("3.55", "0.19", "-0.18", "1.99"),
    "default": ("3.27", "0.05", "0.08", "0.48"),  # issue 20 item 2's calibration
}


@pytest.fixture(scope="module")
def bench():  # type: ignore[no-untyped-def]
    module = load_study("bench_hand_force.py")
    return module


@pytest.mark.parametrize("model", sorted(PRINTED))
def test_the_documented_x05_slopes(bench, model: str) -> None:
    pts = bench.points(model, ("x05",), bench.N_DIRECTIONS)
    assert len(pts) == 1 + len(bench.MAGNITUDES) * bench.N_DIRECTIONS  # every force held
    slopes, _ = bench.regress(pts, "r_musc")
    got = [slopes[i, j] for _, i, j in bench.SLOPES]
    assert all(rounds_to(v, p) for v, p in zip(got, PRINTED[model], strict=True)), got
    # the geometric term is odd in F: over ±F it cancels in the |τ| regression to first order
    # (the reduction over the free motions is not linear in it: measured ≤ 4e-4)
    hand, _ = bench.regress(pts, "r_hand")
    np.testing.assert_allclose(hand, slopes, atol=1e-3)
    # and the causes (muscles summed, then braces and supports) add up to the slopes
    causes = sum(bench.regress(pts, c)[0] for c in bench.CAUSES)
    np.testing.assert_allclose(causes, slopes, atol=1e-6)
