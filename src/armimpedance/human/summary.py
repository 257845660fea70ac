"""The comparison summarised into the issue's targets, per split (issue 11; verdicts issue 20).

:func:`summarise` reads a Dataset of :func:`armimpedance.human.compare.compare` and returns a
:class:`Summary`: medians over the entries of one split, each number with the entries (key,
grade) it rests on. Entries whose only source is a code comment are listed, not counted.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import xarray as xr

from armimpedance.human.compare import COMPARED, ENTRY

#: (entry key, grade) pairs: what a number of a :class:`Summary` rests on.
Basis = tuple[tuple[str, str], ...]


@dataclass(frozen=True)
class Summary:
    """The issue's targets measured on one split (NaN where no entry defines the number).

    Each ``*_basis`` names the entries (key, grade) the number beside it rests on;
    ``left_out`` the compared entries of the split shown but kept out of every verdict.
    """

    split: str
    size_ratio_joint_K: float
    n_joint_K: int
    orientation_endpoint_K_deg: float
    n_endpoint_K_orientation: int
    orientation_joint_deg: float
    n_joint_orientation: int
    inside_fraction: float
    n_with_spread: int
    not_covered: tuple[str, ...]
    size_basis: Basis = ()
    orientation_endpoint_basis: Basis = ()
    orientation_joint_basis: Basis = ()
    inside_basis: Basis = ()
    left_out: Basis = ()


def basis_text(basis: Basis) -> str:
    """``key (grade), …`` of a basis, or ``"no entry"``."""
    return ", ".join(f"{key} ({grade})" for key, grade in basis) or "no entry"


def summarise(comparison: xr.Dataset, split: str = "held_out") -> Summary:
    """Targets over the entries of ``split``: medians of their per-entry medians.

    The size ratio is that of the joint-space stiffness entries; orientation differences are
    those of entries with a full matrix (endpoint stiffness for the issue's target, joint space
    reported beside it); "inside" counts an entry when the model's median over its postures
    lies inside the spread, over the entries that have a spread. Only entries that may carry a
    verdict count (``human_in_verdicts``); the others of the split are listed in ``left_out``.
    """
    c = comparison
    shown = (c["human_split"] == split) & (c["human_status"] == COMPARED)
    in_verdicts = c["human_in_verdicts"] == 1
    on = shown & in_verdicts
    keys = c[ENTRY].values.astype(str)
    grades = c["human_grade"].values.astype(str)

    def pick(mask: xr.DataArray, var: str) -> tuple[np.ndarray, Basis]:
        v = c[var].values.astype(float)
        take = (mask & on).values & np.isfinite(v)
        return v[take], tuple(zip(keys[take], grades[take], strict=True))

    def med(v: np.ndarray) -> float:
        return float(np.median(v)) if v.size else float("nan")

    size, size_on = pick(c["human_quantity"] == "joint_stiffness", "human_size_ratio_median")
    orient_ep, orient_ep_on = pick(
        c["human_quantity"] == "endpoint_stiffness", "human_orientation_deg_median"
    )
    orient_j, orient_j_on = pick(
        c["human_quantity"].str.startswith("joint"), "human_orientation_deg_median"
    )
    inside, inside_on = pick(c["human_quantity"] != "", "human_inside_at_median")
    out = (shown & ~in_verdicts).values
    skipped = c[ENTRY].where(
        (c["human_split"] == split) & (c["human_status"] != COMPARED), drop=True
    )
    return Summary(
        split=split,
        size_ratio_joint_K=med(size),
        n_joint_K=int(size.size),
        orientation_endpoint_K_deg=med(orient_ep),
        n_endpoint_K_orientation=int(orient_ep.size),
        orientation_joint_deg=med(orient_j),
        n_joint_orientation=int(orient_j.size),
        inside_fraction=float(inside.mean()) if inside.size else float("nan"),
        n_with_spread=int(inside.size),
        not_covered=tuple(str(k) for k in skipped.values),
        size_basis=size_on,
        orientation_endpoint_basis=orient_ep_on,
        orientation_joint_basis=orient_j_on,
        inside_basis=inside_on,
        left_out=tuple(zip(keys[out], grades[out], strict=True)),
    )
