"""The report's "Compared with human measurements" section, as escaped HTML."""

from __future__ import annotations

import html
from collections.abc import Sequence

import numpy as np
import xarray as xr

from armimpedance.human.compare import (
    COMPARED,
    ENTRY,
    INSIDE_TARGET,
    ORIENTATION_TARGET_DEG,
    SIZE_RATIO_TARGET,
)
from armimpedance.human.summary import Summary, basis_text, summarise

TITLE = "Compared with human measurements"
_QUANTITY = {
    "joint_stiffness": "joint K",
    "joint_viscosity": "joint B",
    "endpoint_stiffness": "endpoint K",
    "endpoint_viscosity": "endpoint B",
    "endpoint_inertia": "endpoint M",
}


def _e(text: object) -> str:
    return html.escape(str(text), quote=True)


def _num(x: float, digits: int = 3) -> str:
    return "–" if not np.isfinite(x) else f"{x:.{digits}g}"


def _range(c: xr.Dataset, var: str, i: int, digits: int = 3) -> str:
    med, lo, hi = (float(c[f"{var}_{k}"].values[i]) for k in ("median", "min", "max"))
    if not np.isfinite(med):
        return "–"
    if int(c["human_n_postures"].values[i]) <= 1 or lo == hi:
        return _num(med, digits)
    return f"{_num(med, digits)} <small>({_num(lo, digits)}–{_num(hi, digits)})</small>"


def _inside(c: xr.Dataset, i: int) -> str:
    at, frac = (
        float(c["human_inside_at_median"].values[i]),
        float(c["human_inside_fraction"].values[i]),
    )
    if not np.isfinite(at):
        return "no spread" if str(c["human_status"].values[i]) == COMPARED else "–"
    word = "yes" if at else "no"
    return f"{word} <small>({100 * frac:.0f} % of postures)</small>"


def _table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    head = "".join(f'<th class="l">{h}</th>' for h in header)
    body = "".join(
        "<tr>" + "".join(f'<td class="l">{cell}</td>' for cell in r) + "</tr>" for r in rows
    )
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _rows(c: xr.Dataset) -> list[list[str]]:
    rows = []
    for i, key in enumerate(c[ENTRY].values):
        v = {
            name: str(c[name].values[i])
            for name in c.data_vars
            if c[name].dims == (ENTRY,) and c[name].dtype.kind in "UO"
        }
        source = (
            f"{_e(v['human_citation'])}<br><small>{_e(v['human_table'])}. Read in: "
            f"{_e(v['human_where_read'])}</small>"
        )
        shown_only = "" if int(c["human_in_verdicts"].values[i]) else " · not in verdicts"
        rows.append(
            [
                f"<b>{_e(key)}</b><br><small>{_e(v['human_split'])} · grade "
                f"{_e(v['human_grade'])}{shown_only}</small>",
                f"{_e(_QUANTITY.get(v['human_quantity'], v['human_quantity']))} "
                f"<small>({_e(v['human_units'])})</small>",
                f"{_e(v['human_value_text'])}<br><small>{_e(v['human_condition'])}</small>",
                (
                    f"{_e(v['human_model_value'])}<br><small>{_e(v['human_basis'])}</small>"
                    if v["human_status"] == COMPARED
                    else f"<b>{_e(v['human_status'])}</b><br><small>{_e(v['human_basis'])}</small>"
                ),
                _range(c, "human_size_ratio", i),
                _range(c, "human_orientation_deg", i, 2),
                _range(c, "human_shape_ratio", i),
                _inside(c, i),
                source,
            ]
        )
    return rows


def _verdict(c: xr.Dataset, held: Summary, cal: Summary) -> str:
    lo, hi = SIZE_RATIO_TARGET

    def met(ok: bool | None) -> str:
        return "not assessable" if ok is None else ("met" if ok else "not met")

    size_ok = (
        None
        if not np.isfinite(held.size_ratio_joint_K)
        else bool(lo <= held.size_ratio_joint_K <= hi)
    )
    orient_ok = (
        None
        if not np.isfinite(held.orientation_endpoint_K_deg)
        else bool(held.orientation_endpoint_K_deg < ORIENTATION_TARGET_DEG)
    )
    inside_ok = (
        None
        if not np.isfinite(held.inside_fraction)
        else bool(held.inside_fraction >= INSIDE_TARGET)
    )
    compared = c["human_status"].values.astype(str) == COMPARED
    pooled = int((compared & (c["human_n_postures"].values > 1)).sum())
    at_one = int((compared & (c["human_n_postures"].values == 1)).sum())
    skipped = held.not_covered + cal.not_covered
    left_out = held.left_out + cal.left_out
    return (
        f"Held-out set: median size ratio of the joint-space stiffness "
        f"{_num(held.size_ratio_joint_K)} over {held.n_joint_K} entries "
        f"(target {lo:g}–{hi:g}: {met(size_ok)}; rests on {basis_text(held.size_basis)}); "
        f"orientation of the endpoint stiffness: {met(orient_ok)} "
        f"({held.n_endpoint_K_orientation} human endpoint stiffness matrices with an "
        f"orientation: {basis_text(held.orientation_endpoint_basis)}; in joint space the median "
        f"difference is {_num(held.orientation_joint_deg)}° over {held.n_joint_orientation} full "
        f"matrices: {basis_text(held.orientation_joint_basis)}); the model is inside the human "
        f"spread for {_num(100 * held.inside_fraction)} % of the {held.n_with_spread} entries "
        f"with a spread (target ≥ {100 * INSIDE_TARGET:g} %: {met(inside_ok)}; rests on "
        f"{basis_text(held.inside_basis)}). Calibration set: joint-stiffness size ratio "
        f"{_num(cal.size_ratio_joint_K)} (rests on {basis_text(cal.size_basis)}); inside the "
        f"spread for {_num(100 * cal.inside_fraction)} % of {cal.n_with_spread} entries "
        f"(rests on {basis_text(cal.inside_basis)}). "
        f"{pooled} entries give no posture that can be placed in the task frame and are "
        f"compared with the model over all postures; {at_one} at a measured posture. Grades "
        "S1, N, S2 and M are secondary readings or model parameters, not the papers' tables."
        + (
            f" Shown but left out of every verdict (a code comment is their only source): "
            f"{basis_text(left_out)}."
            if left_out
            else ""
        )
        + (f" Not covered (skipped): {', '.join(skipped)}." if skipped else "")
    )


METHOD = (
    "Human values (the package's published ones, armimpedance.human.data, or a lab's own "
    "file: [human] data, compare --human) next to the model's. Joint space: "
    "K_q = JᵀKJ and B_q = JᵀBJ with J the planar two-link Jacobian of each held posture "
    "(upper arm shoulder→elbow, forearm elbow→hand, projected on the shoulder-level plane; "
    "the arm's 7 degrees of freedom and the braced wrist reduced to that plane). Size ratio: "
    "model/human, √det ratio for full matrices, else the geometric mean of the component "
    "ratios; orientation: angle between major axes (full matrices only); shape ratio: "
    "model/human eccentricity (eigenvalue ratio, or elbow/shoulder diagonal ratio); inside: "
    "the model's median over the postures within the human spread. Grades: P paper read, "
    "S1 a named public note that read the paper's table, N the same from a note that cannot be "
    "named, S2 public code citing it, M a model's parameter, C a code comment only (shown, "
    "never in a verdict), L a lab's own measurement supplied by the user. Each verdict names "
    "the entries and grades it rests on."
)
HEADER = (
    "entry",
    "quantity",
    "human",
    "model",
    "size ratio",
    "orientation (°)",
    "shape ratio",
    "inside spread",
    "source",
)


def human_verdict_html(comparison: xr.Dataset) -> str:
    """The one-paragraph verdict of a :func:`~.compare.compare` result (for a summary)."""
    c = comparison
    verdict = _verdict(c, summarise(c, "held_out"), summarise(c, "calibration"))
    return f"<p><b>Verdict.</b> {_e(verdict)}</p>"


def human_details_html(comparison: xr.Dataset) -> str:
    """The method and the per-entry table of a :func:`~.compare.compare` result."""
    return f"<p>{_e(METHOD)}</p>" + _table([_e(h) for h in HEADER], _rows(comparison))


def human_section_html(comparison: xr.Dataset) -> str:
    """The whole section (heading, method, table, verdict) for a :func:`~.compare.compare`
    result."""
    return f"<h2>{_e(TITLE)}</h2>" + human_details_html(comparison) + human_verdict_html(comparison)
