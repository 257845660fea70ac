"""A report's first screen: what was run, in one sentence with the run's own numbers, the
headline numbers and the seed findings as a verdict list.

The numbers come from the Dataset: the protocol from its stored config (``attrs["config"]``),
falling back to what the data show (directions, trial length, sampling rate) where a key is
absent; postures, errors and VAF from its variables. Text is returned plain
(:func:`run_sentence`) or as escaped HTML (the rest).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import xarray as xr

from armimpedance.errors import ConfigError
from armimpedance.report.figures import relative_error
from armimpedance.report.findings import CONSISTENT, NOT_CONSISTENT, Finding
from armimpedance.report.page import esc, num, table
from armimpedance.report.schema import (
    COL,
    CONDITION,
    DIRECTION,
    ROW,
    TIME,
    stored_config,
    vaf_percent,
)

#: CSS class of each verdict's badge (anything else is grey).
VERDICT_CLASS = {CONSISTENT: "consistent", NOT_CONSISTENT: "not-consistent", "mixed": "mixed"}
_MARK = {CONSISTENT: "✓ ", NOT_CONSISTENT: "✗ "}


def config_of(ds: xr.Dataset) -> dict[str, Any]:
    """The stored config, or ``{}`` when it is not valid TOML (the report still renders)."""
    try:
        return stored_config(ds)
    except ConfigError:
        return {}


def _value(cfg: dict[str, Any], section: str, key: str) -> float | None:
    value = cfg.get(section, {}).get(key) if isinstance(cfg.get(section), dict) else None
    ok = isinstance(value, int | float) and not isinstance(value, bool) and np.isfinite(value)
    return float(value) if ok else None


def postures_phrase(ds: xr.Dataset) -> str:
    """ "18 postures (10 from x = 0.03 to 0.48 m at y = 0.33 m; 8 from y = … at x = …)".

    A posture is a ``posture`` label where the Dataset has them (a sweep measures each at
    several levels and variants), else a condition.
    """
    labels = ds["posture" if "posture" in ds else CONDITION].values.astype(str)
    targets: dict[str, tuple[float, float, str]] = {}
    for label, x, y, line in zip(
        labels, ds["x"].values.astype(float), ds["y"].values.astype(float),
        ds["line"].values.astype(str), strict=True,
    ):  # fmt: skip
        targets.setdefault(label, (x, y, line))
    parts = []
    for line, fixed in (("x", "y"), ("y", "x")):
        pts = np.array([(x, y) for x, y, v in targets.values() if v == line])
        if len(pts):
            i, j = (0, 1) if line == "x" else (1, 0)
            parts.append(
                f"{len(pts)} from {line} = {pts[:, i].min():.2f} to {pts[:, i].max():.2f} m "
                f"at {fixed} = {float(np.median(pts[:, j])):.2f} m"
            )
    others = sum(v not in ("x", "y") for _, _, v in targets.values())
    n = len(targets)
    counted = f"{n} posture{'s' if n != 1 else ''}"
    if not parts:
        return f"{counted} across the workspace"
    if others:
        parts.append(f"{others} elsewhere")
    return f"{counted} ({'; '.join(parts)})"


def protocol_phrase(ds: xr.Dataset, settle_time: float | None = None) -> str:
    """The perturbation protocol with the run's numbers (config first, then the data)."""
    cfg = config_of(ds)
    n = int(_value(cfg, "protocol", "n_directions") or ds.sizes.get(DIRECTION, 0))
    amplitude = _value(cfg, "protocol", "amplitude")
    rise = _value(cfg, "protocol", "rise_time")
    settle = settle_time if settle_time is not None else _value(cfg, "protocol", "settle_time")
    # A sweep may store no signals (no time axis): then the config's step gives the rate.
    t = ds[TIME].values.astype(float) if TIME in ds.coords else np.empty(0)
    duration = _value(cfg, "protocol", "duration") or (float(t[-1]) if t.size else None)
    step = float(np.median(np.diff(t))) if t.size > 1 else _value(cfg, "numerics", "timestep")
    km, bm = _value(cfg, "controller", "stiffness"), _value(cfg, "controller", "damping")
    text = f"settled for {settle:g} s, then " if settle is not None else ""
    size = f"{1000 * amplitude:g} mm " if amplitude is not None else ""
    text += f"the handle's set point was moved {size}in each of {n} directions"
    details = [f"{360 / n:g}° apart"] if n else []
    if rise is not None:
        details.append(f"{rise:g} s minimum-jerk rise")
    text += f" ({', '.join(details)})" if details else ""
    if km is not None and bm is not None:
        text += f" by the manipulandum's PD control (Km = {km:.0f} N/m, Bm = {bm:.0f} N·s/m)"
    window = f"{duration:g} s of " if duration is not None else ""
    rate = f" ({num(1 / step, 4)} Hz)" if step else ""
    text += (
        f", and K, B and M were fitted to {window}handle motion and restoring force per "
        f"direction{rate}"
    )
    return text


def run_sentence(ds: xr.Dataset, held: str, settle_time: float | None = None) -> str:
    """What was run, one sentence: model and engine, ``held`` (the postures and how they were
    held, e.g. from :func:`postures_phrase`), then the protocol."""
    what = f"Model {ds.attrs.get('model', '?')} on {ds.attrs.get('engine', '?')}"
    if config_of(ds).get("numerics", {}).get("muscle_paths") == "fitted":
        what += " (its muscle paths fitted about each posture)"
    return f"{what}: {held}; each was {protocol_phrase(ds, settle_time)}."


def floor_phrase(ds: xr.Dataset) -> str:
    """How the postures were held: "every arm muscle at least 2 % active"."""
    floors = set()
    if "activation_floor" in ds:
        floors = {round(float(v), 6) for v in ds["activation_floor"].values}
    elif (value := _value(config_of(ds), "hold", "activation_floor")) is not None:
        floors = {value}
    if not floors:
        return "held by static optimisation of the muscle activations"
    if floors == {0.0}:
        return "held by the muscles with the least activation that balances the arm" + (
            _held_options(ds)
        )
    shown = ", ".join(f"{100 * f:g} %" for f in sorted(floors))
    return f"held by the muscles, every arm muscle at least {shown} active" + _held_options(ds)


def _held_options(ds: xr.Dataset) -> str:
    """What the run added to the Hill-muscle hold, in words ("" for the defaults): background
    co-contraction, short-range stiffness springs, a scaled joint damping."""
    cfg = config_of(ds)
    parts = []
    co = _value(cfg, "hold", "co_contraction")
    if co and "co_contraction" not in ds:
        parts.append(f"with {100 * co:g} % co-contraction added")
    model = str(ds.attrs.get("muscle_stiffness", "hill"))
    gamma = ds.attrs.get("muscle_stiffness_gamma")
    if model == "srs_series":
        strain = ds.attrs.get("muscle_stiffness_tendon_strain")
        parts.append(
            f"with short-range stiffness γ·F_active/L0 (γ = {gamma:g}) in series with each "
            f"tendon (strain {strain:g} at F0)"
        )
    elif model == "srs_parallel":
        parts.append(f"with short-range stiffness γ·F/L0 (γ = {gamma:g}), no tendon")
    damping = _value(cfg, "arm", "joint_damping")
    if damping is not None and damping != 1.0:
        parts.append(f"the arm joints' own damping × {damping:g}")
    return "".join(f", {p}" for p in parts)


def _matrices(ds: xr.Dataset, name: str) -> np.ndarray:
    return ds[name].transpose(CONDITION, ROW, COL).values


def median_errors(ds: xr.Dataset) -> dict[str, float]:
    """Median relative Frobenius error (fraction) of K, B, M vs Kref, Bref, Mref and M vs Mcyl."""
    pairs = {"K": "Kref", "B": "Bref", "M": "Mref", "M vs Mcyl": "Mcyl"}
    out = {}
    for label, ref in pairs.items():
        err = relative_error(_matrices(ds, label[0]), _matrices(ds, ref))
        err = err[np.isfinite(err)]
        out[label] = float(np.median(err)) if err.size else float("nan")
    return out


def headline_table(ds: xr.Dataset, failed: int = 0, table_id: str = "postures") -> str:
    """The headline numbers: median fit errors, VAF and the quality flags, as an HTML table.

    ``failed``: how many conditions were skipped; ``table_id``: the anchor of the per-condition
    table the flag count links to.
    """
    err = median_errors(ds)
    vaf = vaf_percent(ds)
    vaf = vaf[np.isfinite(vaf)]
    n = ds.sizes[CONDITION]
    what = {"K": "stiffness K vs Kref", "B": "viscosity B vs Bref", "M": "inertia M vs Mref"}
    rows = [[f"fit error, {what[k]}", f"<b>{num(100 * err[k], 2)} %</b>"] for k in "KBM"]
    rows.append(["inertia M vs two-link cylinder arm", f"{num(100 * err['M vs Mcyl'], 2)} %"])
    if vaf.size:
        median, lowest = _percent(float(np.median(vaf))), _percent(float(vaf.min()))
        rows.append(["VAF, median (lowest)", f"<b>{median}</b> ({lowest})"])
    if "quality" in ds:
        flagged = int((ds["quality"].values.astype(str) != "ok").sum())
        rows.append(
            [
                "conditions flagged",
                f'<a href="#{table_id}">{flagged} of {n}</a>' if flagged else f"none of {n}",
            ]
        )
    if failed:
        rows.append(["skipped or failed", f'<a href="#failed">{failed}</a>'])
    return table([], rows, left=2, cls="headline")


def _percent(value: float) -> str:
    """A VAF in percent with two significant digits of its shortfall from 100 %."""
    if not np.isfinite(value):
        return "–"
    gap = 100.0 - value
    digits = 1 if gap >= 1 or gap <= 0 else min(6, int(np.ceil(-np.log10(gap))) + 1)
    return f"{value:.{digits}f} %"


def verdict_list(items: Sequence[tuple[str, str, str, str]]) -> str:
    """The verdicts as a table, one line each: (verdict, claim, measured, criterion).

    The verdict comes first as a coloured badge; the criterion is the row's tooltip.
    """
    rows = []
    for verdict, title, note, criterion in items:
        css = VERDICT_CLASS.get(verdict, "na")
        rows.append(
            f'<tr title="{esc(criterion)}"><td><span class="verdict {css}">'
            f"{_MARK.get(verdict, '')}{esc(verdict)}</span></td><td>{esc(title)}</td>"
            f"<td><small>{esc(note)}</small></td></tr>"
        )
    return f'<table class="verdicts"><tbody>{"".join(rows)}</tbody></table>'


def finding_items(findings: Sequence[Finding]) -> list[tuple[str, str, str, str]]:
    """The items of :func:`verdict_list` for one run's findings."""
    return [(f.verdict, f.title or f.claim, f.headline, f.criterion) for f in findings]
