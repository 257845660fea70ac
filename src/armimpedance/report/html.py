"""The run's HTML report: the findings first, then the details, the configuration last.

Order (DESIGN "Results contract"; issue 15): a **summary** that fits the first screen — what
was run in one sentence with the run's own numbers, the headline numbers (median fit errors
against the model's linearisation, VAF, flags), the seed findings as a verdict list, any extra
summary sections (:class:`~.page.Section`, e.g. the comparison with human measurements), and
the two ellipse figures; then the **details** — per-posture tables, errors, the other figures
(diagnostics), the picture of the setup, the findings in full, the method; and the
**configuration and versions** in a collapsed block at the end. One self-contained file
(:mod:`.page`): figures embedded, no network needed, all Dataset text escaped.
"""

from __future__ import annotations

import dataclasses
import json
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import xarray as xr

from armimpedance.human import comparable, comparison_of
from armimpedance.human.figure import FIGURE_NAME as HUMAN_FIGURE
from armimpedance.human.html import human_details_html, human_verdict_html
from armimpedance.report.atomic import write_bytes
from armimpedance.report.figures import CAPTIONS, make_figures, relative_error
from armimpedance.report.findings import Finding, check_findings
from armimpedance.report.page import Section, embedded_figure, esc, num, page, table
from armimpedance.report.plausible import matrices_drawable, with_implausible_flagged
from armimpedance.report.schema import (
    COL,
    CONDITION,
    HAND_FORCE_VARS,
    ROW,
    TIMING_VARS,
    XY,
    vaf_percent,
    validate_dataset,
)
from armimpedance.report.summary import (
    VERDICT_CLASS,
    finding_items,
    floor_phrase,
    headline_table,
    postures_phrase,
    protocol_phrase,
    run_sentence,
    verdict_list,
)

REPORT_NAME = "report.html"
#: Figures (file stems) the summary shows: the first two of these that exist.
SUMMARY_FIGURES = ("ellipses_line_x", "ellipses_line_y", "ellipses_workspace")
#: Figures of the setup section.
SETUP_FIGURES = ("setup",)
_UNITS = {"K": "N/m", "B": "N·s/m", "M": "kg"}
_NAMES = {"K": "Stiffness", "B": "Viscosity", "M": "Inertia"}


def write_report(
    ds: xr.Dataset,
    out_dir: str | os.PathLike[str],
    figures: Sequence[str | os.PathLike[str]] | None = None,
    *,
    summary_sections: Sequence[Section] = (),
) -> Path:
    """Write ``out_dir/report.html`` atomically and return its path.

    Args:
        ds: results Dataset (see :mod:`.schema`).
        out_dir: output directory (created if needed).
        figures: PNG files to embed; ``None`` makes them with
            :func:`~armimpedance.report.figures.make_figures` into ``out_dir/figures/``.
        summary_sections: extra parts of the summary, shown after the verdicts and before
            the ellipse figures (the place for "Compared with human measurements").
    """
    validate_dataset(ds)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = make_figures(ds, out) if figures is None else [Path(f) for f in figures]
    text = render_report(ds, paths, summary_sections=summary_sections)
    return write_bytes(out / REPORT_NAME, text.encode("utf-8"))


def human_sections(ds: xr.Dataset, figures: Sequence[Path]) -> tuple[list[Section], list[Section]]:
    """ "Compared with human measurements" (:mod:`armimpedance.human`): the verdict for the
    summary, and the entries with their figure (when among ``figures``) for the details;
    nothing for a Dataset without K, B and the held arm's points, or no entry covered."""
    if not comparable(ds):
        return [], []
    comparison = comparison_of(ds)  # the one merged into the results when there is one
    if comparison.sizes.get("entry", 0) == 0:
        return [], []
    link = '<small><a href="#human-data">Entries, sources and numbers</a>.</small>'
    verdict = human_verdict_html(comparison) + link
    drawn = [p for p in figures if Path(p).name == HUMAN_FIGURE]
    details = human_details_html(comparison) + _figures([Path(p) for p in drawn])
    return (
        [Section("human-verdict", "Compared with human measurements", verdict, label="Human")],
        [Section("human-data", "Human measurements in detail", details, label="Human data")],
    )


def render_report(
    ds: xr.Dataset,
    figures: Sequence[Path],
    *,
    summary_sections: Sequence[Section] = (),
    detail_sections: Sequence[Section] = (),
) -> str:
    """The report's HTML text for ``ds`` with the PNG ``figures`` embedded (see the module).

    Numbers that cannot be physical are flagged in the quality column whatever it said
    (:func:`~armimpedance.report.plausible.with_implausible_flagged`), and a matrix with no
    finite ellipse is shown as not a number (:func:`~.plausible.matrices_drawable`)."""
    ds = matrices_drawable(with_implausible_flagged(ds))
    title = f"Endpoint impedance — {ds.attrs.get('model', '')} ({ds.attrs.get('engine', '')})"
    human_verdict, human_details = human_sections(ds, figures)
    summary_sections = [*human_verdict, *summary_sections]
    detail_sections = [*human_details, *detail_sections]
    findings = check_findings(ds)
    by_stem = {Path(p).stem: Path(p) for p in figures}
    lead_figs = [by_stem[s] for s in SUMMARY_FIGURES if s in by_stem][:2]
    setup = [by_stem[s] for s in SETUP_FIGURES if s in by_stem]
    rest = [
        Path(p)
        for p in figures
        if Path(p) not in lead_figs and Path(p) not in setup and Path(p).name != HUMAN_FIGURE
    ]
    failed = _failed(ds)
    skipped = [Section("failed", "Skipped postures", _failed_table(failed))] if failed else []
    sections = [
        Section("summary", "Summary", _summary(ds, findings, len(failed))),
        # --- extra summary sections (e.g. "Compared with human measurements") go here ---
        *(dataclasses.replace(s, level=3) for s in summary_sections),
        Section(
            "ellipses",
            "Ellipses on the seed's lines",
            _figures(lead_figs, narrow_after_first=True),
            3,
            label="Ellipses",
        ),
        # --- details ---
        *skipped,
        Section("postures", "Postures and fit quality", _posture_table(ds), label="Postures"),
        Section("matrices", "K, B, M per posture", "".join(_matrix_table(ds, m) for m in "KBM")),
        Section("errors", "Errors vs references", _error_table(ds)),
        *detail_sections,
        Section(
            "figures", "Diagnostic figures", _figures(rest) or "<p>none</p>", label="Diagnostics"
        ),
        Section("setup", "The setup", _figures(setup) or "<p>not drawn</p>"),
        Section("findings", "Findings in detail", _findings(findings)),
        Section("method", "Method", _method(ds)),
        Section(
            "configuration",
            "Configuration and versions",
            configuration_block(ds),
            collapsed=True,
            label="Configuration",
        ),
    ]
    lead = (
        f"{ds.sizes[CONDITION]} conditions · created {esc(ds.attrs.get('created', ''))} · "
        '<a href="#configuration">configuration and versions</a> at the end'
    )
    return page(title, lead, sections)


def _summary(ds: xr.Dataset, findings: Sequence[Finding], failed: int) -> str:
    held = f"{postures_phrase(ds)}, {floor_phrase(ds)}"
    return (
        f'<p class="what">{esc(run_sentence(ds, held))}</p>'
        '<div class="summary-grid"><div><h3>Headline numbers</h3>'
        f"{headline_table(ds, failed)}<small>Fit error: relative Frobenius error "
        "‖A − A<sub>ref</sub>‖ / ‖A<sub>ref</sub>‖, median over the postures "
        '(<a href="#errors">per posture</a>).</small></div>'
        f"<div><h3>Seed findings</h3>{verdict_list(finding_items(findings))}"
        '<small><a href="#findings">Claims, criteria and numbers per posture</a>.</small>'
        "</div></div>"
    )


def _figures(paths: Sequence[Path], narrow_after_first: bool = False) -> str:
    """The figures with their captions; ``narrow_after_first``: all but the first at 72 %
    width (the y-line ellipses are taller than the x-line ones)."""
    return "".join(
        embedded_figure(p, CAPTIONS.get(p.stem, p.stem), "half" if narrow_after_first and i else "")
        for i, p in enumerate(paths)
    )


def _failed(ds: xr.Dataset) -> dict[str, str]:
    """Postures the run skipped, from ``attrs["failed"]`` ("label: why; label: why")."""
    text = ds.attrs.get("failed", "")
    if not isinstance(text, str) or not text.strip():
        return {}
    out = {}
    for item in text.split("; "):
        label, _, why = item.partition(": ")
        out[label] = why
    return out


def _failed_table(failed: dict[str, str]) -> str:
    return table(["posture", "why"], [[esc(k), esc(v)] for k, v in failed.items()], left=2)


def configuration_block(ds: xr.Dataset) -> str:
    """Engine, model, creation time, package versions and the config (TOML) as stored."""
    keys = ("engine", "model", "model_sha256", "created")
    rows = [
        [esc(k), esc(ds.attrs.get(k, ""))] for k in keys if k != "model_sha256" or k in ds.attrs
    ]
    try:
        versions = json.loads(ds.attrs["versions"])
        rows += [[esc(f"version: {k}"), esc(v)] for k, v in dict(versions).items()]
    except (KeyError, ValueError, TypeError):  # missing, or not a JSON object: shown as is
        rows.append(["versions", esc(ds.attrs.get("versions", ""))])
    return (
        table(["item", "value"], rows, left=2)
        + f"<h3>Configuration (TOML, as run)</h3><pre>{esc(ds.attrs.get('config', ''))}</pre>"
    )


def _method(ds: xr.Dataset) -> str:
    directions = ", ".join(f"{d:g}°" for d in ds["direction"].values)
    text = (
        f"Each held posture was {protocol_phrase(ds)} (directions {directions}). The "
        "restoring force dF is the hand's force on the handle; dX, dẊ the handle's motion. "
        "K, B and M were fitted by linear regression of M dẌ + B dẊ + K dX = −dF over all "
        "directions; ellipses show the symmetric part of each matrix (restoring force per unit "
        "displacement, velocity or acceleration). References: Kref, Bref, Mref are the model's "
        "own linearisation at the posture; Mcyl is the endpoint inertia of a two-link arm of "
        "uniform cylinders with the model's segment masses and lengths. Task frame: origin at "
        "the right shoulder, x lateral, y anterior."
    )
    return f"<p>{esc(text)}</p>"


def _posture_table(ds: xr.Dataset) -> str:
    # results written before the per-posture times (or by other producers) have none
    timed = all(_numeric(ds, v) for v in TIMING_VARS)
    # a held hand force: the force and the joint torques it requires (zero force: no columns)
    forced = all(_numeric(ds, v) for v in HAND_FORCE_VARS) and bool(
        np.any(ds["hand_force_x"].values != 0) or np.any(ds["hand_force_y"].values != 0)
    )
    header = [
        "condition",
        "line",
        "target x (m)",
        "target y (m)",
        "hand x (m)",
        "hand y (m)",
        "elbow x (m)",
        "elbow y (m)",
        "VAF (%)",
        "VAF x (%)",
        "VAF y (%)",
        "cond. no.",
        *(["F x (N)", "F y (N)", "τ shoulder (N·m)", "τ elbow (N·m)"] if forced else []),
        *(["wall time (s)", "CPU time (s)"] if timed else []),
        "quality",
    ]
    vaf = [vaf_percent(ds, v) for v in ("vaf", "vaf_x", "vaf_y")]
    rows = []
    for i, c in enumerate(ds[CONDITION].values):
        pos = [ds[v].values[i] for v in ("x", "y", "hand_x", "hand_y", "elbow_x", "elbow_y")]
        rows.append(
            [
                esc(c),
                esc(ds["line"].values[i]),
                *(num(p) for p in pos),
                *(num(v[i], 4) for v in vaf),
                num(ds["condition_number"].values[i], 3),
                *([num(ds[v].values[i]) for v in HAND_FORCE_VARS] if forced else []),
                *([_seconds(ds[v].values[i]) for v in TIMING_VARS] if timed else []),
                esc(ds["quality"].values[i]) if "quality" in ds else "",
            ]
        )
    notes = _quality_note(ds) + (_FORCE_NOTE if forced else "") + (_TIME_NOTE if timed else "")
    return table(header, rows, left=2) + notes


#: What the hand-force columns are (results holding a force).
_FORCE_NOTE = (
    "<p>F: the hand force held on the handle while perturbed ([hold] hand_force; the hand's "
    "force on the handle). τ: the joint torques it requires, Jᵀ·F with J the planar two-link "
    "Jacobian of the settled posture (positive counter-clockwise seen from above).</p>"
)


#: What the time columns measure (results that have them).
_TIME_NOTE = (
    "<p>Times: wall and CPU seconds of each posture's measurement (posture, hold, settle, "
    "trials, fit, references) in the worker process that measured it, the engine's build left "
    "out; wall above CPU means the worker waited for a core.</p>"
)


def _numeric(ds: xr.Dataset, name: str) -> bool:
    """``ds`` has ``name`` as one number per condition (a results file may come from anyone)."""
    return name in ds and ds[name].dims == (CONDITION,) and ds[name].dtype.kind in "fiu"


def _seconds(value: float) -> str:
    """A time in s to 0.1 s; "–" if not finite."""
    return f"{float(value):.1f}" if np.isfinite(value) else "–"


def _quality_note(ds: xr.Dataset) -> str:
    """One line on the quality column: how many conditions to read with care, and why."""
    if "quality" not in ds:
        return ""
    flagged = int((ds["quality"].values.astype(str) != "ok").sum())
    return (
        f"<p>Quality: {flagged} of {ds.sizes[CONDITION]} conditions flagged. A flag names what "
        "to read with care: VAF below 0.99; a handle that moved more than 1.25 × the command "
        "(the arm gave way: the response is not the small linear one the fit assumes); a "
        "saturated holding activation; a reference stiffness that is not positive definite "
        "(the held arm is statically unstable in some direction).</p>"
    )


def _m(ds: xr.Dataset, name: str) -> np.ndarray:
    return ds[name].transpose(CONDITION, ROW, COL).values


def _matrix_table(ds: xr.Dataset, m: str) -> str:
    fit, lo, hi, ref = (_m(ds, n) for n in (m, f"{m}_lo", f"{m}_hi", f"{m}ref"))
    cyl = _m(ds, "Mcyl") if m == "M" else None
    header = ["condition", *(f"{m}<sub>{r}{c}</sub>" for r in XY for c in XY), "ref in CI"]
    rows = []
    for i, cond in enumerate(ds[CONDITION].values):
        cells = []
        for r in range(2):
            for c in range(2):
                cell = (
                    f"{num(fit[i, r, c])} <small>[{num(lo[i, r, c])}, "
                    f"{num(hi[i, r, c])}]</small><br><small>ref {num(ref[i, r, c])}"
                )
                if cyl is not None:
                    cell += f" · cyl {num(cyl[i, r, c])}"
                cells.append(cell + "</small>")
        inside = int(((lo[i] <= ref[i]) & (ref[i] <= hi[i])).sum())
        rows.append([esc(cond), *cells, f"{inside}/4"])
    return f"<h3>{_NAMES[m]} {m} ({esc(_UNITS[m])}): fit [95 % CI], reference</h3>" + table(
        header, rows
    )


def _error_table(ds: xr.Dataset) -> str:
    errs = {
        "K vs Kref": relative_error(_m(ds, "K"), _m(ds, "Kref")),
        "B vs Bref": relative_error(_m(ds, "B"), _m(ds, "Bref")),
        "M vs Mref": relative_error(_m(ds, "M"), _m(ds, "Mref")),
        "M vs Mcyl": relative_error(_m(ds, "M"), _m(ds, "Mcyl")),
        "Mref vs Mcyl": relative_error(_m(ds, "Mref"), _m(ds, "Mcyl")),
    }
    rows = [
        [esc(c), *(num(100 * e[i], 3) for e in errs.values())]
        for i, c in enumerate(ds[CONDITION].values)
    ]
    rows.append(["<b>median</b>", *(f"<b>{num(100 * _median(e), 3)}</b>" for e in errs.values())])
    header = ["condition", *(f"{esc(k)} (%)" for k in errs)]
    return (
        "<p>Relative Frobenius error ‖A − A<sub>ref</sub>‖ / ‖A<sub>ref</sub>‖, percent.</p>"
        + table(header, rows)
    )


def _findings(findings: Sequence[Finding]) -> str:
    parts = [
        "<p>Each claim of the seed paper, the criterion applied and the numbers measured from "
        "these results; the verdict follows from the criterion.</p>"
    ]
    for f in findings:
        details = table(
            ["condition", esc(f.per_condition_label)],
            [[esc(c), num(v)] for c, v in f.per_condition.items()],
        )
        parts.append(
            f'<h3>{esc(f.claim)}</h3><p><span class="verdict {VERDICT_CLASS.get(f.verdict, "na")}">'
            f"{esc(f.verdict)}</span></p><p><b>Criterion:</b> {esc(f.criterion)}<br>"
            f"<b>Measured:</b> {esc(f.measured)}</p>"
            f"<details><summary>per condition ({esc(f.key)})</summary>{details}</details>"
        )
    return "\n".join(parts)


def _median(values: np.ndarray) -> float:
    finite = values[np.isfinite(values)]
    return float(np.median(finite)) if finite.size else float("nan")
