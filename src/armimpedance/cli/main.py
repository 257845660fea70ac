"""``armimpedance run | measure | config | report | sweep``: typer + rich.

Every command ends normally or with one line naming the problem, with exit status 2 for bad
input and 1 for a failed computation (:mod:`armimpedance.cli.exits`); no traceback reaches the
user. Inputs and outputs are checked before any work starts: the configuration, the postures,
the engine and model (without building it: :func:`~armimpedance.model.registry.check_plant`),
and that every output can be written.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import numpy as np
import typer
from rich.markup import escape
from rich.table import Table

from armimpedance.cli.common import (  # noqa: F401 - re-exported
    MAX_WORKERS,
    BodyMapOption,
    EngineOption,
    ModelOption,
    _check_workers,
    _load,
    _progress,
    out,
    posture_time,
)
from armimpedance.cli.compare import register as register_compare
from armimpedance.cli.exits import (
    ArmImpedanceGroup,
    console,
    interrupted_line,
    warn,
)
from armimpedance.cli.export import register as register_export
from armimpedance.cli.human import register as register_human
from armimpedance.cli.run import register as register_run
from armimpedance.cli.sweep import register as register_sweep
from armimpedance.cli.view import register as register_view
from armimpedance.errors import ConfigError

app = typer.Typer(
    cls=ArmImpedanceGroup,
    add_completion=False,
    no_args_is_help=True,
    rich_markup_mode=None,  # help and errors are plain text: "[engine] name" keeps its brackets
    help="Endpoint stiffness, viscosity and inertia of a musculoskeletal arm model.",
)
register_compare(app)
register_human(app)
register_export(app)
register_view(app)


def _fmt(mat: np.ndarray) -> str:
    return "[" + "; ".join(" ".join(f"{v:9.4g}" for v in row) for row in mat) + "]"


@app.command()
def config() -> None:
    """Print the full default configuration as TOML, with units."""
    from armimpedance.config import config_to_toml

    out.print(config_to_toml(), markup=False, highlight=False, soft_wrap=True)  # never wrapped


@app.command()
def measure(
    x: Annotated[float, typer.Argument(help="hand target x, m (to the subject's right)")],
    y: Annotated[float, typer.Argument(help="hand target y, m (anterior)")],
    config_file: Annotated[Path | None, typer.Option("--config", help="TOML config")] = None,
    engine: EngineOption = None,
    model: ModelOption = None,
    body_map: BodyMapOption = None,
) -> None:
    """Measure one posture and print K, B, M, VAF and the references."""
    from armimpedance.measurement import measure as measure_posture
    from armimpedance.sweep.postures import check_target

    check_target(x, y, "measure X Y")
    cfg = _load(config_file, engine, model, body_map).measure_config()
    with console.status(f"measuring ({x}, {y}) m …"):
        res = measure_posture(x, y, cfg)
    table = Table(title=f"hand at ({x:.3f}, {y:.3f}) m", show_lines=True)
    for col in ("", "fitted", "reference", "rel. error"):
        table.add_column(col)
    err = res.relative_errors()
    for name, est, ref, unit in (
        ("K", res.K, res.reference.K, "N/m"),
        ("B", res.B, res.reference.B, "N·s/m"),
        ("M", res.M, res.reference.M, "kg"),
    ):
        table.add_row(f"{name} ({unit})", _fmt(est), _fmt(ref), f"{100 * err[name]:.2f} %")
    table.add_row("M_cyl (kg)", "", _fmt(res.M_cyl), "")
    out.print(table)
    out.print(
        f"VAF {res.fit.vaf:.5f}  (x {res.fit.vaf_axes[0]:.5f}, y {res.fit.vaf_axes[1]:.5f});  "
        f"elbow at ({res.posture.elbow[0]:.3f}, {res.posture.elbow[1]:.3f}) m;  "
        f"time {sum(res.timings.values()):.2f} s"
    )
    ms = res.muscle_stiffness
    springs = f"; Σk {res.springs.total:.4g} N/m" if res.springs is not None else ""
    out.print(
        f"muscle stiffness {ms.model} (γ {ms.gamma:g}, ε0 {ms.tendon_strain:g}){springs}",
        markup=False,
        highlight=False,
    )


register_run(app)


@app.command()
def report(
    results_dir: Annotated[
        Path, typer.Argument(help="directory written by `armimpedance run` or `sweep`")
    ],
) -> None:
    """Regenerate figures and report.html from stored results (of a run or a sweep).

    The results may come from anyone: they are checked before they are read (no data stored
    outside the file, names that are names; docs/reliability.md).
    """
    from armimpedance.human import with_comparison
    from armimpedance.report import make_figures, read_results, write_report
    from armimpedance.report.checksums import unverified_warning
    from armimpedance.report.writable import check_output_dir

    if not results_dir.is_dir():
        raise ConfigError(
            f"{results_dir} is not a directory; give the directory `armimpedance run` or "
            "`sweep` wrote"
        )
    check_output_dir(results_dir, files=("report.html",), dirs=("figures",), option="report")
    if (results_dir / "manifest.json").is_file() and (results_dir / "sweep.nc").is_file():
        from armimpedance.report.maps import write_sweep_report
        from armimpedance.report.store import read_sweep

        flat = read_sweep(results_dir / "sweep.nc")
        out.print(f"wrote {escape(str(write_sweep_report(flat, results_dir)))}", highlight=False)
        return
    if not (results_dir / "impedance.nc").is_file():
        raise ConfigError(
            f"{results_dir} holds no impedance.nc (nor a finished sweep's sweep.nc); run "
            "`armimpedance run` or `armimpedance sweep` first"
        )
    ds = with_comparison(read_results(results_dir))  # an old impedance.nc: compared once here
    if (unverified := unverified_warning(results_dir)) is not None:
        warn(unverified)
    figs = make_figures(ds, results_dir)
    path = write_report(ds, results_dir, figures=figs)
    out.print(f"wrote {len(figs)} figures and {escape(str(path))}", highlight=False)


register_sweep(app)


def main() -> None:
    """Console entry point: the app, whose group maps every ending to one line and a status
    (:mod:`armimpedance.cli.exits`); a Ctrl-C while typer builds the commands, before the
    group runs, gets the same line."""
    try:
        app()
    except KeyboardInterrupt:
        console.print(interrupted_line(), style="red", markup=False, highlight=False)
        raise SystemExit(130) from None
