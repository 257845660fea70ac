"""The seed protocol on the default model: docs/seed-results.md, number for number.

One run of the 18 seed postures (``seed_run``, tests/pipeline/conftest.py) checks the table of
docs/seed-results.md to the digits it prints, read from the document itself, and the claims
written under it: K within 0.5 % of K_ref at every posture, B within 3 % except near full
extension (x07–x09) and M within 5 % except at x09 (5.0 %) and the near-singular
(0.48, 0.33), all 18 postures "ok" and (0.23, 0.43) no longer indefinite (eigenvalues
143.3 and 1172.4 N/m), the handle reaching 1.72–1.88 mm, and the seed findings' verdicts and
medians.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from armimpedance.config import Config
from armimpedance.measurement import max_displacement
from armimpedance.report import findings as fnd
from armimpedance.sweep import outcome_dataset

pytestmark = pytest.mark.slow

DOC = Path(__file__).parents[2] / "docs" / "seed-results.md"
NEAR_SINGULAR = "x10"  # (0.48, 0.33)
INDEFINITE = "y07"  # (0.23, 0.43)


def _table() -> dict[str, list[str]]:
    """docs/seed-results.md's table: posture label → its cells, as printed."""
    rows = {}
    for line in DOC.read_text(encoding="utf-8").splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 7 and re.fullmatch(r"[xy]\d\d", cells[0]):
            rows[cells[0]] = cells
    return rows


def _numbers(cell: str) -> list[str]:
    return re.findall(r"-?\d+\.\d+", cell)


def _assert_printed(value: float, printed: str, what: str) -> None:
    """``value`` rounds to ``printed`` (half a unit of its last digit, plus rounding slack)."""
    digits = len(printed.split(".")[1])
    assert abs(value - float(printed)) <= 0.5 * 10.0**-digits + 1e-12, (what, value, printed)


@pytest.fixture(scope="module")
def by_label(seed_run) -> dict[str, object]:
    return {s.label: m for s, m in zip(seed_run.specs, seed_run.results, strict=True)}


@pytest.fixture(scope="module")
def dataset(seed_run) -> xr.Dataset:
    return outcome_dataset(seed_run, Config())


def test_the_documented_table_is_what_the_run_gives(by_label) -> None:
    table = _table()
    assert sorted(table) == sorted(by_label)  # all 18 postures, each once
    for label, cells in table.items():
        meas = by_label[label]
        np.testing.assert_allclose([float(v) for v in _numbers(cells[1])], meas.target)
        for cell, name in ((cells[2], "K"), (cells[3], "B"), (cells[4], "M")):
            xx, yy = _numbers(cell)
            mat = getattr(meas, name)
            _assert_printed(mat[0, 0], xx, f"{label} {name}_xx")
            _assert_printed(mat[1, 1], yy, f"{label} {name}_yy")
        _assert_printed(meas.fit.vaf, cells[5], f"{label} VAF")
        err = meas.relative_errors()
        for name, printed in zip("KBM", _numbers(cells[6]), strict=True):
            _assert_printed(100 * err[name], printed, f"{label} error {name} (%)")


def test_the_forearm_brace_reference_at_a_posterior_posture(by_label) -> None:
    """With the default 20 N·m/rad forearm brace, K_ref,xx = 292.4 N/m at (0.23, 0.18) (114.2
    on the Hill arm, docs/model.md), and the fit's K / B / M errors 0.02 / 2.5 / 2.7 % there
    (0.01 / 0.6 / 2.2 % at (0.23, 0.33))."""
    y02, x05 = by_label["y02"], by_label["x05"]
    _assert_printed(y02.reference.K[0, 0], "292.4", "K_ref,xx at (0.23, 0.18)")
    for meas, printed in ((y02, ("0.02", "2.5", "2.7")), (x05, ("0.01", "0.6", "2.2"))):
        err = meas.relative_errors()
        for name, text in zip("KBM", printed, strict=True):
            _assert_printed(100 * err[name], text, f"{meas.target} error {name} (%)")


NEAR_EXTENSION = ("x07", "x08", "x09")


def test_k_within_half_a_percent_at_every_seed_posture(by_label) -> None:
    """ "the estimator recovers the model's stiffness to < 0.5 % at every posture"; measured
    2026-12-19: worst 0.2 % at (0.48, 0.33), ≤ 0.05 % at every other."""
    err = {label: m.relative_errors() for label, m in by_label.items()}
    assert max(e["K"] for e in err.values()) < 0.005
    assert max(e["K"] for k, e in err.items() if k != NEAR_SINGULAR) < 0.0005
    # "viscosity within 3 % except near full extension (x07–x09: 3.5, 7.5, 5.4 %), and inertia
    # within 5 % except at the two postures nearest full extension (x09 5.0 %; x10 28.7 %)"
    others = [e for k, e in err.items() if k != NEAR_SINGULAR and k not in NEAR_EXTENSION]
    assert max(e["B"] for e in others) < 0.03
    assert all(0.03 < err[k]["B"] < 0.08 for k in NEAR_EXTENSION)
    assert max(e["M"] for k, e in err.items() if k not in (NEAR_SINGULAR, "x09")) < 0.05
    _assert_printed(100 * err["x09"]["M"], "5.0", "M error at (0.43, 0.33) (%)")
    _assert_printed(100 * err[NEAR_SINGULAR]["M"], "28.7", "M error at (0.48, 0.33) (%)")


def test_quality_column_flags_no_posture(dataset, by_label) -> None:
    """All 18 "ok"; y07's K_ref, indefinite on the Hill arm, is positive definite."""
    quality = dict(zip(dataset["condition"].values, dataset["quality"].values, strict=True))
    assert [k for k, q in quality.items() if q != "ok"] == []
    k = by_label[INDEFINITE].reference.K
    np.testing.assert_allclose(np.linalg.eigvalsh((k + k.T) / 2), [143.3, 1172.4], atol=0.05)
    # "the handle reaches 1.72–1.88 mm of the 2 mm command"
    reached = np.array([max_displacement(m) for m in by_label.values()])
    assert reached.min() >= 1.715e-3 and reached.max() < 1.885e-3


def test_seed_findings_verdicts_and_medians(dataset) -> None:
    """Inertia along the forearm (median 2.5°) and K, B eccentricity rising along both lines
    and towards the shoulder (median over all postures 10.7°): consistent; the inertia 1.14×
    the cylinder arm's: not consistent."""
    results = {f.key: f for f in fnd.check_findings(dataset)}
    for key in (
        "M_along_forearm",
        "K_shape_vs_x",
        "K_shape_vs_y",
        "B_shape_vs_x",
        "B_shape_vs_y",
        "K_towards_shoulder",
    ):
        assert results[key].verdict == fnd.CONSISTENT, key
    assert results["M_vs_cylinder"].verdict == fnd.NOT_CONSISTENT
    forearm = np.median(list(results["M_along_forearm"].per_condition.values()))
    shoulder = np.median(list(results["K_towards_shoulder"].per_condition.values()))
    _assert_printed(forearm, "2.5", "median M angle to the forearm (°)")
    _assert_printed(shoulder, "10.7", "median K angle to the shoulder (°)")


def test_the_documented_human_comparison_of_the_default(dataset) -> None:
    """README "What to expect" and docs/validation.md (default, fitted matrices): joint K 4.04×
    Franklin & Milner, held-out median joint-K size ratio 2.30, joint B 0.96× (Tsuji) and
    0.77× (Gomi & Osu), all three held-out entries with a spread inside it; mean K major-axis
    angle to the shoulder at the medial/posterior postures 24.6°; no indefinite K_ref. Printed
    digits, measured 2026-12-19 by `benchmarks/bench_validation.py` on a run of the default
    (issue 20's calibration; the Hill arm before: 1.37, 0.73, 3.85, 3.08, 0 of 3, 41.6°, 1)."""
    from armimpedance.human import compare, summarise

    c = compare(dataset)
    size = dict(zip(c["entry"].values, c["human_size_ratio_median"].values, strict=True))
    _assert_printed(size["franklin_milner_2003_joint_K"], "4.04", "Franklin & Milner size")
    _assert_printed(size["tsuji_1995_joint_B"], "0.96", "Tsuji B size")
    _assert_printed(size["gomi_osu_1998_joint_B"], "0.77", "Gomi & Osu B size")
    held = summarise(c, "held_out")
    _assert_printed(held.size_ratio_joint_K, "2.30", "held-out joint-K size ratio")
    assert held.size_basis == (("shadmehr_mussa_ivaldi_1994_joint_K", "M"),)
    assert held.left_out == (("gomi_osu_1998_elbow_K", "C"),)
    assert held.inside_fraction == 1.0 and held.n_with_spread == 3
    k = dataset["K"].transpose("condition", "row", "col").values
    hand = np.column_stack([dataset["hand_x"].values, dataset["hand_y"].values])
    angle = np.nanmean(fnd.angle_to_shoulder_deg(k, hand)[fnd.medial_or_posterior(dataset)])
    _assert_printed(angle, "24.6", "mean K angle to the shoulder, medial/posterior (°)")
    kref = dataset["Kref"].transpose("condition", "row", "col").values
    assert fnd.not_positive_definite(kref).sum() == 0
