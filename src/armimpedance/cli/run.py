"""The ``run`` command: the seed protocol (or given postures) → results, figures, report.

Each posture is kept as it finishes (:mod:`armimpedance.sweep.run_store`, ``--out/postures``),
so an interrupted, crashed or full-disk run keeps what it finished and the same command
resumes it, measuring only the postures missing.
"""

from __future__ import annotations

import contextlib
import shlex
import time
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import numpy as np
import typer
from rich.markup import escape
from rich.table import Table

from armimpedance.cli.common import (
    BodyMapOption,
    EngineOption,
    ModelOption,
    _check_workers,
    _load,
    _progress,
    out,
    posture_time,
)
from armimpedance.cli.exits import console, forget, keep, warn
from armimpedance.cli.export import EXPORTS_DIR, write_exports
from armimpedance.errors import ComputationError, ConfigError

if TYPE_CHECKING:
    from collections.abc import Sequence

    from armimpedance.cli.profile import RunProfile
    from armimpedance.config import Config
    from armimpedance.human.entry import HumanEntry
    from armimpedance.measurement import MeasureConfig
    from armimpedance.sweep.postures import PostureSpec
    from armimpedance.sweep.run_store import PostureStore
    from armimpedance.sweep.runner import RunOutcome

RESULT_FILES = ("impedance.csv", "impedance.nc", "impedance.sha256", "report.html")
#: The key of the stored postures in :func:`~armimpedance.cli.exits.keep`.
_KEPT = "postures"


def run(
    config_file: Annotated[Path | None, typer.Option("--config", help="TOML config")] = None,
    out_dir: Annotated[Path | None, typer.Option("--out", help="output directory")] = None,
    postures: Annotated[
        str | None, typer.Option(help='"seed" or "x,y;x,y;…" in m (overrides the config)')
    ] = None,
    workers: Annotated[int | None, typer.Option(help="worker processes; 0 = one per core")] = None,
    overwrite: Annotated[
        bool,
        typer.Option(help="replace results already in --out (and postures of another run)"),
    ] = False,
    engine: EngineOption = None,
    model: ModelOption = None,
    body_map: BodyMapOption = None,
    profile: Annotated[
        bool, typer.Option("--profile", help="print where the run's time went, by stage")
    ] = False,
) -> None:
    """Run the seed protocol (or the given postures) and write results, figures and report.

    A posture that cannot be measured is reported and skipped; the run exits 0 if any posture
    was measured, else 2 (every target out of reach or not holdable) or 1 (a computation
    failed), writing nothing. Each measured posture is kept in --out/postures as it finishes:
    after an interrupt, a crash or a full disk the same command resumes, measuring only the
    postures missing.
    """
    from armimpedance.cli.profile import RunProfile
    from armimpedance.human.lab_data import entries_or_default
    from armimpedance.report.atomic import remove_stale
    from armimpedance.report.writable import check_output_dir
    from armimpedance.sweep import parse_postures
    from armimpedance.sweep.lock import locked_directory
    from armimpedance.sweep.postures import PostureSpec
    from armimpedance.sweep.run_store import POSTURES_DIR, PostureStore

    prof = RunProfile()
    cfg = _load(config_file, engine, model, body_map)
    human = entries_or_default(cfg.human.data, warn)  # a malformed row: refused before work
    target = Path(out_dir or cfg.run.out)
    if postures is not None:
        specs = parse_postures(postures)
    elif cfg.postures.preset == "custom":
        if not cfg.postures.points:
            raise ConfigError("postures.points is empty while postures.preset = 'custom'")
        specs = [PostureSpec(f"p{i + 1:02d}", x, y) for i, (x, y) in enumerate(cfg.postures.points)]
    else:
        specs = parse_postures("seed")
    n_workers = cfg.run.workers if workers is None else workers
    _check_workers(n_workers)
    check_output_dir(target, files=RESULT_FILES, dirs=("figures", EXPORTS_DIR, POSTURES_DIR))
    _refuse_existing(target, overwrite)
    given = _given(config_file, target, postures, engine, model, body_map)
    given += ["--workers", str(workers)] if workers is not None else []
    resume = shlex.join(["armimpedance", "run", *given, *(["--overwrite"] if overwrite else [])])
    # One process at a time computes into --out (the sweep's lock); checked again under it.
    with locked_directory(target, "run"):
        _refuse_existing(target, overwrite)
        stale = remove_stale((target, target / "figures", target / EXPORTS_DIR))
        if stale:
            warn(f"removed {stale} temporary files left by a killed run in {target}")
        store = PostureStore.open(target, cfg, specs, overwrite=overwrite)
        try:
            _run_locked(cfg, target, specs, store, resume, n_workers, overwrite, profile, prof,
                        human)  # fmt: skip
        except BaseException:
            with contextlib.suppress(OSError):  # a full disk: the first error is the one said
                _close(store)
            raise
        _close(store)


def _close(store: PostureStore) -> None:
    """Record the store and give its lock up; a store that holds no posture is removed."""
    if store.root.exists() and store.stored == 0:
        store.remove()
    store.close()


def _given(
    config_file: Path | None,
    target: Path,
    postures: str | None,
    engine: str | None,
    model: str | None,
    body_map: str | None,
) -> list[str]:
    """The options of this run that decide its results (for the command that resumes it)."""
    args = ["--config", str(config_file)] if config_file is not None else []
    args += ["--out", str(target)]
    for option, value in (
        ("--postures", postures),
        ("--engine", engine),
        ("--model", model),
        ("--body-map", body_map),
    ):
        if value is not None:
            args += [option, value]
    return args


def _refuse_existing(target: Path, overwrite: bool) -> None:
    from armimpedance.sweep.distributed import FLAT_CSV, FLAT_NETCDF
    from armimpedance.sweep.manifest import CONDITIONS_DIR, MANIFEST

    # what marks a sweep's directory: a run never writes into one, --overwrite or not
    marks = (MANIFEST, CONDITIONS_DIR, FLAT_NETCDF, FLAT_CSV)
    sweep = [f for f in marks if (target / f).exists() or (target / f).is_symlink()]
    if sweep:
        raise ConfigError(
            f"{target} holds a sweep ({', '.join(sweep)}), which a run must not mix with; "
            "choose another --out (--overwrite replaces a run's results only)"
        )
    existing = [f for f in RESULT_FILES if (target / f).exists()]
    if existing and not overwrite:
        raise ConfigError(
            f"{target} already holds results ({', '.join(existing)}); pass --overwrite or "
            "choose another --out"
        )


def _keep_postures(store: PostureStore, resume: str) -> None:
    """Say, in the closing line of an interrupt or an error, how many postures are kept and
    the command that resumes (true only while the store is there: its manifest)."""
    from armimpedance.sweep.manifest import MANIFEST

    n, total = store.stored, len(store.specs)
    if not n:
        return
    how = (
        f"measuring only the other {total - n}"
        if n < total
        else "writing the results without measuring again"
    )
    where = f"{n} of {total} postures in {store.root}"
    keep(f"{where}; `{resume}` resumes, {how}", store.root / MANIFEST, key=_KEPT)


def _run_locked(
    cfg: Config,
    target: Path,
    specs: list[PostureSpec],
    store: PostureStore,
    resume: str,
    n_workers: int,
    overwrite: bool,
    profile: bool,
    prof: RunProfile,
    human: Sequence[HumanEntry],
) -> None:
    """The run itself, with ``target`` locked: measure (keeping each posture in ``store``),
    write, draw, report, export; ``human``: the entries to compare with (the package's own
    unless ``[human] data``); ``resume``: the command that resumes this run."""
    from armimpedance.cli.human import warn_not_covered
    from armimpedance.human import with_comparison
    from armimpedance.report import make_figures, write_report, write_results
    from armimpedance.sweep.runner import RunOutcome, default_workers

    mcfg = cfg.measure_config()  # the engine and model were checked by _load, unbuilt
    t0 = time.perf_counter()
    todo = store.begin()
    for label, problem in store.problems.items():
        warn(f"{label}: {problem}; it is measured again")
    _keep_postures(store, resume)
    before = len(specs) - len(todo)
    if before:
        rest = f"measuring the other {len(todo)}" if todo else "writing the results from them"
        console.print(
            f"{before} of {len(specs)} postures already measured in "
            f"{escape(str(store.root))}; {rest}",
            highlight=False,
        )
    outcome = RunOutcome() if not todo else _measure(todo, store, resume, n_workers, mcfg, prof)
    prof.workers = outcome.stages
    if outcome.unbuilt:  # what only building finds (the model itself is not usable)
        error = ConfigError if outcome.exit_code == 2 else ComputationError
        raise error(f"the {cfg.engine.name} engine cannot be built: {outcome.unbuilt}")
    for label, msg in outcome.failed.items():
        warn(f"skipped {label}: {msg}")
    with prof.stage("results: dataset, human comparison, files"):
        ds = store.dataset(outcome.failed)  # engine: the worker's describe()["engine"]
        if ds is None:
            what = (
                "every target is out of reach or cannot be held"
                if outcome.exit_code == 2
                else "the measurements failed"
            )
            error = ConfigError if outcome.exit_code == 2 else ComputationError
            raise error(f"no posture could be measured ({what}); nothing was written")
        ds = with_comparison(ds, human)  # "Compared with human measurements", computed once
        if cfg.human.data:
            warn_not_covered(ds)
        written = [target / f for f in ("impedance.nc", "impedance.csv", "impedance.sha256")]
        keep(f"{target}/impedance.nc, impedance.csv", *written, supersedes=_KEPT)
        write_results(ds, target, overwrite=overwrite)
        forget(_KEPT)
        store.remove()  # impedance.nc holds everything the store held
    try:
        with prof.stage("figures"):
            figs = make_figures(ds, target, workers=n_workers or default_workers())
        with prof.stage("report"):
            write_report(ds, target, figures=figs)
    except Exception as exc:
        raise ComputationError(
            f"the results are written ({target}/impedance.csv, impedance.nc) but the figures or "
            f"report failed: {type(exc).__name__}: {exc}; `armimpedance report {target}` retries"
        ) from exc
    with prof.stage("exports"):
        write_exports(ds, target, cfg.run.exports, overwrite=overwrite)
    _summary(ds)
    skipped = f", {len(outcome.failed)} skipped (above)" if outcome.failed else ""
    resumed = f" ({before} measured before, resumed)" if before else ""
    console.print(
        f"{ds.sizes['condition']} postures{resumed} in {time.perf_counter() - t0:.1f} s{skipped}"
        f" → {escape(str(target))}/ (impedance.csv, impedance.nc, figures/, report.html)",
        highlight=False,
    )
    if profile:
        prof.print()


def _measure(
    todo: list[PostureSpec],
    store: PostureStore,
    resume: str,
    n_workers: int,
    mcfg: MeasureConfig,
    prof: RunProfile,
) -> RunOutcome:
    """Measure ``todo`` with a progress bar, keeping each posture in ``store`` as it ends."""
    from armimpedance.sweep import run_postures
    from armimpedance.sweep.runner import Measured

    with _progress() as bar:
        task = bar.add_task("postures", total=len(todo), last="")

        def tick(spec: PostureSpec, res: Measured | str) -> None:
            where = f"{spec.label} ({spec.x:.2f}, {spec.y:.2f})"
            if isinstance(res, str):
                bar.update(task, advance=1, last=f"{where} failed")
                return
            store.put(spec, res)  # kept before it is said measured
            _keep_postures(store, resume)
            took = posture_time(res.seconds, res.cpu_seconds)
            bar.update(task, advance=1, last=f"{where} {took}")
            bar.console.print(f"{where} m measured in {took}", markup=False, highlight=False)

        with prof.stage("measuring postures"):
            return run_postures(todo, mcfg, workers=n_workers, progress=tick)


def _summary(ds) -> None:  # type: ignore[no-untyped-def]
    table = Table(title="endpoint impedance (fitted; relative error vs model reference)")
    for col in (
        "posture",
        "x, y (m)",
        "K_xx K_yy (N/m)",
        "B_xx B_yy (N·s/m)",
        "M_xx M_yy (kg)",
        "VAF",
        "err K/B/M (%)",
    ):
        table.add_column(col)
    for c in ds.condition.values:
        s = ds.sel(condition=c)

        def rel(a: str, b: str) -> float:
            return float(100 * np.linalg.norm(s[a] - s[b]) / np.linalg.norm(s[b]))  # noqa: B023

        table.add_row(
            str(c),
            f"{float(s.x):.2f}, {float(s.y):.2f}",
            f"{float(s.K[0, 0]):.1f} {float(s.K[1, 1]):.1f}",
            f"{float(s.B[0, 0]):.2f} {float(s.B[1, 1]):.2f}",
            f"{float(s.M[0, 0]):.3f} {float(s.M[1, 1]):.3f}",
            f"{float(s.vaf):.4f}",
            f"{rel('K', 'Kref'):.1f}/{rel('B', 'Bref'):.1f}/{rel('M', 'Mref'):.1f}",
        )
    out.print(table)


def register(app: typer.Typer) -> None:
    """Add the ``run`` command to ``app``."""
    app.command()(run)
