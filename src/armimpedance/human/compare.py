"""The model's joint-space and endpoint impedance next to published human values (issue 11).

:func:`compare` takes a results Dataset (impedance.nc layout) and the human entries and returns
a Dataset with dims ``entry`` and ``condition`` (the results' posture dimension, so that it
merges into the results): per entry and posture the size ratio, orientation difference, shape
ratio and inside-the-spread flag (:mod:`.metrics`), and per entry their summary over the
postures it is compared at.

Which postures an entry is compared at:

* an entry without a located posture (every entry of the package so far): all conditions of
  the run, summarised by the median and range, and the basis says so;
* an entry with a hand position or joint angles: the nearest measured posture when it lies
  within ``tolerance`` (m) of the entry's hand; otherwise it is "not covered" — outside the
  arm's reach, or no posture measured near it — reported and skipped, never an error.

Pass a Dataset of one variant and activity level: the summary over "all postures" pools every
condition it holds.

Verdicts (:func:`summarise`) rest only on entries whose grade may carry one
(:attr:`~.entry.HumanEntry.in_verdicts`): an entry whose only source is a code comment is
compared and shown, but left out, and each :class:`Summary` names the entries and grades every
number rests on.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
import xarray as xr

from armimpedance.human import metrics
from armimpedance.human.data import ENTRIES
from armimpedance.human.entry import HumanEntry
from armimpedance.human.joint_space import PlanarArm, dataset_arm, endpoint_matrices, joint_space
from armimpedance.model.kinematics import reach, two_link_fk
from armimpedance.report.schema import CONDITION

ENTRY = "entry"
COMPONENT = "component"
#: Every component name an entry may give (joint, then endpoint; "rr": along shoulder→hand).
COMPONENTS = ("ss", "se", "es", "ee", "xx", "xy", "yx", "yy", "rr")
COMPARED = "compared"
NOT_COVERED = "not covered"
#: A posture-resolved entry is compared at the nearest measured hand position within this, m.
TOLERANCE_M = 0.03
#: The issue's targets on the held-out set.
SIZE_RATIO_TARGET = (0.67, 1.5)
ORIENTATION_TARGET_DEG = 20.0
INSIDE_TARGET = 0.5

_VARIABLES = {
    "fit": {"K": "K", "B": "B", "M": "M"},
    "reference": {"K": "Kref", "B": "Bref", "M": "Mref"},
}


@dataclass(frozen=True)
class Coverage:
    """Which conditions (indices) an entry is compared at, and why, in words."""

    status: str
    conditions: tuple[int, ...]
    basis: str


def coverage(
    entry: HumanEntry,
    arm: PlanarArm,
    hands: np.ndarray,
    labels: list[str],
    tolerance: float = TOLERANCE_M,
) -> Coverage:
    """The postures of the run (hands (n, 2) m, shoulder at the origin) ``entry`` is compared at."""
    n = len(labels)
    if entry.posture is None or not entry.posture.located:
        why = (
            "the source gives no posture"
            if entry.posture is None
            else ("the posture in the text read cannot be placed in the task frame")
        )
        return Coverage(COMPARED, tuple(range(n)), f"all {n} postures, median and range ({why})")
    l1, l2 = float(np.median(arm.l1)), float(np.median(arm.l2))
    if entry.posture.hand is not None:
        target = np.asarray(entry.posture.hand, float)
    else:
        assert entry.posture.joint_angles is not None
        target = two_link_fk(entry.posture.joint_angles, l1=l1, l2=l2)
    dist, inner, outer = reach(target, (0.0, 0.0), l1, l2)
    at = f"hand ({target[0]:.3f}, {target[1]:.3f}) m"
    if not inner <= dist <= outer:
        return Coverage(
            NOT_COVERED,
            (),
            f"{at} is outside the model arm's reach ({dist:.3f} m from the shoulder; the arm "
            f"reaches {inner:.3f}–{outer:.3f} m)",
        )
    gaps = np.hypot(*(hands - target).T)
    best = int(np.argmin(gaps))
    if gaps[best] > tolerance:
        return Coverage(
            NOT_COVERED,
            (),
            f"{at}: the nearest measured posture, {labels[best]}, is {gaps[best]:.3f} m away "
            f"(tolerance {tolerance:g} m); add the posture to the run",
        )
    return Coverage(
        COMPARED,
        (best,),
        f"at {labels[best]}, the nearest measured posture to {at} ({gaps[best]:.3f} m)",
    )


def _num(x: float) -> str:
    return "–" if not np.isfinite(x) else f"{x:.3g}"


def _human_text(e: HumanEntry) -> str:
    if e.matrix is not None:
        (a, b), (c, d) = e.matrix
        return f"[[{a:g}, {b:g}], [{c:g}, {d:g}]]"
    parts = []
    for c in e.components:
        text = f"{c.component} {c.value:g}"
        if c.has_spread:
            text += f" ({c.low:g}–{c.high:g}, {c.spread})"
        parts.append(text)
    n = f"; n = {e.n_subjects}" if e.n_subjects else ""
    return "; ".join(parts) + n


def _model_text(values: dict[str, np.ndarray], n: int) -> str:
    parts = []
    for name, v in values.items():
        v = v[np.isfinite(v)]
        if v.size == 0:
            parts.append(f"{name} –")
        elif v.size == 1:
            parts.append(f"{name} {_num(float(v[0]))}")
        else:
            parts.append(f"{name} {_num(float(np.median(v)))} ({_num(v.min())}–{_num(v.max())})")
    where = "" if n == 1 else f" over {n} postures: median (range)"
    return "; ".join(parts) + where


def _stats(values: np.ndarray) -> tuple[float, float, float]:
    v = values[np.isfinite(values)]
    if v.size == 0:
        return (float("nan"),) * 3
    return float(np.median(v)), float(v.min()), float(v.max())


def comparable(ds: xr.Dataset) -> bool:
    """Whether ``ds`` has what :func:`compare` needs: K, B and the held arm's points."""
    return {"K", "B", "hand_x", "hand_y", "elbow_x", "elbow_y"} <= set(ds.data_vars)


def compare(
    ds: xr.Dataset,
    data: Iterable[HumanEntry] = ENTRIES,
    *,
    source: str = "fit",
    tolerance: float = TOLERANCE_M,
) -> xr.Dataset:
    """Compare a run with human entries (module docstring).

    Args:
        ds: results Dataset with ``K``, ``B`` (and ``M``, or the ``*ref`` references) on
            (condition, row, col) and ``hand_x``, ``hand_y``, ``elbow_x``, ``elbow_y``.
        data: the human entries (default: the package's).
        source: ``"fit"`` (the identified K, B, M) or ``"reference"`` (the linearisation).
        tolerance: for posture-resolved entries, m.

    Returns:
        Dataset over (entry, condition): ``human_size_ratio``, ``human_orientation_deg``,
        ``human_shape_ratio``, ``human_inside`` (1/0, NaN where undefined or not compared);
        over entry: their summaries (``*_median``, ``*_min``, ``*_max``,
        ``human_inside_fraction``, ``human_inside_at_median``), ``human_status``,
        ``human_basis``, the entry's metadata and the two values as text; and the model's
        joint-space matrices ``K_joint``, ``B_joint`` (condition, joint_row, joint_col);
        the values themselves: ``human_value``, ``human_low``, ``human_high`` (entry,
        component), ``human_matrix`` (entry, matrix_row, matrix_col; NaN without one) and
        ``human_model_component`` (entry, component, condition).
    """
    if source not in _VARIABLES:
        raise ValueError(f"source {source!r}: expected 'fit' or 'reference'")
    data = tuple(data)
    if not data:
        raise ValueError("no human entries to compare with")
    names = _VARIABLES[source]
    arm = dataset_arm(ds)
    hands = np.column_stack([ds["hand_x"].values, ds["hand_y"].values])
    labels = [str(c) for c in ds[CONDITION].values]
    joint = joint_space(ds, {k: names[k] for k in ("K", "B")})
    model = {
        ("joint", "K"): joint["K_joint"].values,
        ("joint", "B"): joint["B_joint"].values,
    }
    for kind in ("K", "B", "M"):
        if names[kind] in ds:
            model[("endpoint", kind)] = endpoint_matrices(ds, names[kind])
    n, m = len(data), len(labels)
    grid = {k: np.full((n, m), np.nan) for k in ("size", "orient", "shape", "inside")}
    model_comp = np.full((n, len(COMPONENTS), m), np.nan)
    human = {k: np.full((n, len(COMPONENTS)), np.nan) for k in ("value", "low", "high")}
    per_entry: dict[str, list] = {
        k: [] for k in ("status", "basis", "model_value", "inside_at_median", "n_postures")
    }
    for i, e in enumerate(data):
        cov = coverage(e, arm, hands, labels, tolerance)
        mats = model.get((e.space, e.kind))
        if mats is None and cov.status == COMPARED:
            cov = Coverage(NOT_COVERED, (), f"the results hold no endpoint {e.kind}")
        comps: dict[str, np.ndarray] = {c.component: np.full(m, np.nan) for c in e.components}
        for j in cov.conditions:
            assert mats is not None
            a, hand = mats[j], hands[j]
            if not np.isfinite(a).all():
                continue
            grid["size"][i, j] = metrics.size_ratio(a, e, hand)
            grid["orient"][i, j] = metrics.orientation_difference_deg(a, e)
            grid["shape"][i, j] = metrics.shape_ratio(a, e)
            ins = metrics.inside(a, e, hand)
            grid["inside"][i, j] = np.nan if ins is None else float(ins)
            for name, v in metrics.model_components(a, e, hand).items():
                comps[name][j] = v
        for c in e.components:
            k = COMPONENTS.index(c.component)
            model_comp[i, k] = comps[c.component]
            human["value"][i, k] = c.value
            if c.has_spread:
                human["low"][i, k], human["high"][i, k] = c.low, c.high
        medians = {k: _stats(v)[0] for k, v in comps.items()}
        checks = [c.contains(medians[c.component]) for c in e.components if c.has_spread]
        at_median = (
            float("nan")
            if not checks or cov.status != COMPARED
            else float(all(bool(x) for x in checks))
        )
        per_entry["status"].append(cov.status)
        per_entry["basis"].append(cov.basis)
        per_entry["model_value"].append(
            _model_text(comps, len(cov.conditions)) if cov.status == COMPARED else "–"
        )
        per_entry["inside_at_median"].append(at_median)
        per_entry["n_postures"].append(len(cov.conditions))
    out = xr.Dataset(
        coords={
            ENTRY: [e.key for e in data],
            COMPONENT: list(COMPONENTS),
            CONDITION: ds[CONDITION].values,
        }
    )
    dims2 = (ENTRY, CONDITION)
    out["human_model_component"] = xr.DataArray(
        model_comp,
        dims=(ENTRY, COMPONENT, CONDITION),
        attrs={"long_name": "the model's value of each component an entry gives (its units)"},
    )
    out["human_matrix"] = xr.DataArray(
        np.array([np.full((2, 2), np.nan) if e.matrix is None else e.matrix for e in data]),
        dims=(ENTRY, "matrix_row", "matrix_col"),
        attrs={"long_name": "the full human matrix, when the source gives one (entry's units)"},
    )
    for k in ("value", "low", "high"):
        out[f"human_{k}"] = xr.DataArray(
            human[k],
            dims=(ENTRY, COMPONENT),
            attrs={"long_name": f"human {k} of each component (the entry's units)"},
        )
    for name, key, unit, long in (
        ("human_size_ratio", "size", "1", "model/human size (geometric mean; √det for matrices)"),
        ("human_orientation_deg", "orient", "degree", "model vs human major-axis angle"),
        ("human_shape_ratio", "shape", "1", "model/human eccentricity"),
        ("human_inside", "inside", "1", "model inside the human spread (1 yes, 0 no)"),
    ):
        out[name] = xr.DataArray(grid[key], dims=dims2, attrs={"units": unit, "long_name": long})
        if key == "inside":
            continue
        stats = np.array([_stats(row) for row in grid[key]])
        for k, col in (("median", 0), ("min", 1), ("max", 2)):
            out[f"{name}_{k}"] = xr.DataArray(stats[:, col], dims=(ENTRY,), attrs={"units": unit})
    with np.errstate(invalid="ignore"):
        frac = np.array(
            [np.nanmean(row) if np.isfinite(row).any() else np.nan for row in grid["inside"]]
        )
    out["human_inside_fraction"] = xr.DataArray(
        frac, dims=(ENTRY,), attrs={"units": "1", "long_name": "fraction of postures inside"}
    )
    out["human_inside_at_median"] = xr.DataArray(
        np.array(per_entry["inside_at_median"], float),
        dims=(ENTRY,),
        attrs={"units": "1", "long_name": "model's median over the postures inside the spread"},
    )
    out["human_n_postures"] = xr.DataArray(np.array(per_entry["n_postures"]), dims=(ENTRY,))
    out["human_in_verdicts"] = xr.DataArray(
        np.array([int(e.in_verdicts) for e in data]),
        dims=(ENTRY,),
        attrs={"long_name": "1: the entry may carry a verdict; 0: shown only (a code comment)"},
    )
    text = {
        "human_status": per_entry["status"],
        "human_basis": per_entry["basis"],
        "human_model_value": per_entry["model_value"],
        "human_value_text": [_human_text(e) for e in data],
        "human_quantity": [e.quantity for e in data],
        "human_units": [e.units for e in data],
        "human_split": [e.split for e in data],
        "human_grade": [e.source.grade for e in data],
        "human_citation": [e.source.citation for e in data],
        "human_table": [e.source.table for e in data],
        "human_where_read": [e.source.where_read for e in data],
        "human_condition": [e.condition for e in data],
    }
    for name, values in text.items():
        out[name] = xr.DataArray(np.array(values, dtype=object).astype(str), dims=(ENTRY,))
    out = out.merge(joint)
    out.attrs["human_comparison"] = (
        f"model {source} matrices; joint space by the planar two-link Jacobian of each held "
        "posture (armimpedance.human.joint_space); metrics of armimpedance.human.metrics"
    )
    return out


#: What :func:`compare` adds besides its ``human_*`` variables: :func:`.joint_space`'s.
_JOINT_VARIABLES = ("K_joint", "B_joint", "q_shoulder", "q_elbow", "l_upper", "l_fore")


def comparison_of(ds: xr.Dataset) -> xr.Dataset:
    """The human comparison of ``ds`` (fitted matrices, the package's entries), computed once.

    ``armimpedance run`` merges :func:`compare` into impedance.nc: the variables merged there
    are returned as they are; a Dataset without them (e.g. an impedance.nc written before the
    merge, or before issue 20's rule on code comments, ``human_in_verdicts``) is compared now.
    """
    if "human_in_verdicts" not in ds.data_vars:  # none, or merged before issue 20's rule
        return compare(ds)
    names = [v for v in ds.data_vars if str(v).startswith("human_") or v in _JOINT_VARIABLES]
    return ds[names]


def with_comparison(ds: xr.Dataset, data: Iterable[HumanEntry] = ENTRIES) -> xr.Dataset:
    """``ds`` with its human comparison (against ``data``, default the package's entries)
    merged in, computed only if absent (nothing for a Dataset :func:`comparable` rejects):
    what the run writes, the report and figures read."""
    if not comparable(ds) or "human_status" in ds.data_vars:
        return ds
    return ds.merge(compare(ds, data), compat="no_conflicts")  # today's default, said explicitly


def without_comparison(ds: xr.Dataset) -> xr.Dataset:
    """``ds`` without a human comparison merged into it (to compare it again, e.g. with a
    lab's own entries): the variables :func:`compare` adds and its dimensions' coordinates."""
    names = [v for v in ds.data_vars if str(v).startswith("human_") or v in _JOINT_VARIABLES]
    out = ds.drop_vars(names)
    dims = {ENTRY, COMPONENT, "matrix_row", "matrix_col", "joint_row", "joint_col"}
    out = out.drop_vars([c for c in out.coords if c in dims or set(out[c].dims) & dims])
    out.attrs.pop("human_comparison", None)
    return out
