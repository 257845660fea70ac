"""The ``sweep`` command: postures × co-contraction × muscle variants on dask, resumable."""

from __future__ import annotations

import shlex
import time
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.markup import escape

from armimpedance.cli.common import (
    BodyMapOption,
    EngineOption,
    ModelOption,
    _check_workers,
    _load,
    _progress,
)
from armimpedance.cli.exits import console, keep, warn
from armimpedance.errors import ConfigError

if TYPE_CHECKING:
    from armimpedance.sweep.distributed import Sweep


def sweep(
    config_file: Annotated[Path, typer.Argument(help="TOML config (its sweep section)")],
    out_dir: Annotated[Path, typer.Option("--out", help="sweep directory (resumable store)")],
    scheduler: Annotated[
        str | None,
        typer.Option(
            help="dask scheduler address, e.g. tcp://host:8786 or tls://host:8786; its "
            "cluster is trusted with this process (dask messages are pickled)"
        ),
    ] = None,
    tls_ca: Annotated[
        Path | None, typer.Option("--tls-ca", help="tls:// scheduler: CA certificate (PEM)")
    ] = None,
    tls_cert: Annotated[
        Path | None,
        typer.Option("--tls-cert", help="tls:// scheduler: client certificate (PEM)"),
    ] = None,
    tls_key: Annotated[
        Path | None, typer.Option("--tls-key", help="tls:// scheduler: client key (PEM)")
    ] = None,
    workers: Annotated[
        int | None,
        typer.Option(help="local worker processes; 0 = one per core (not with --scheduler)"),
    ] = None,
    cluster: Annotated[
        str | None,
        typer.Option(
            help="start the workers as batch jobs: slurm or pbs (dask-jobqueue; the other "
            "settings in [cluster])"
        ),
    ] = None,
    jobs: Annotated[
        int | None, typer.Option(help="batch jobs to start with --cluster (default [cluster] jobs)")
    ] = None,
    engine: EngineOption = None,
    model: ModelOption = None,
    body_map: BodyMapOption = None,
) -> None:
    """Sweep postures × co-contraction × muscle variants on dask; resumable; maps in report.html.

    Conditions that cannot be measured are recorded with their reason and the sweep goes on;
    exit 0 if any was measured. The directory is locked while the sweep runs.
    """
    from armimpedance.report.maps import write_sweep_report
    from armimpedance.report.store import read_sweep
    from armimpedance.report.writable import check_output_dir
    from armimpedance.sweep.cluster import BATCH
    from armimpedance.sweep.distributed import Sweep
    from armimpedance.sweep.network import check_connection, tls_files, tls_security
    from armimpedance.sweep.outputs import write_streamed

    if workers is not None and (scheduler is not None or cluster is not None):
        raise ConfigError(
            "--workers is for a local cluster; with --scheduler or --cluster the cluster's own "
            "workers compute: drop one of the two"
        )
    if scheduler is not None and cluster is not None:
        raise ConfigError("--scheduler and --cluster both name the workers: drop one of the two")
    if cluster is not None and cluster not in BATCH:
        raise ConfigError(
            f"--cluster {cluster[:40]!r} is not one of {', '.join(BATCH)} (any other dask "
            "cluster: --scheduler ADDRESS)"
        )
    if jobs is not None and not 1 <= jobs <= 10_000:
        raise ConfigError(f"--jobs {jobs} is not in 1–10000")
    workers = workers or 0
    _check_workers(workers)
    check_output_dir(out_dir, dirs=("figures",))  # a linked figures/ refused before any work
    tls = tls_files(tls_ca, tls_cert, tls_key)
    if scheduler is not None:
        check_connection(scheduler, tls)  # before anything is written
    elif tls is not None:
        raise ConfigError("--tls-ca/--tls-cert/--tls-key need --scheduler tls://HOST:PORT")
    again = ["armimpedance", "sweep", str(config_file), "--out", str(out_dir)]
    for option, value in (("--engine", engine), ("--model", model), ("--body-map", body_map)):
        if value is not None:
            again += [option, value]
    again += ["--workers", str(workers)] if workers else []
    cfg = _load(config_file, engine, model, body_map)
    batch = cfg.cluster
    if batch.kind != "none" and (workers or scheduler is not None):
        raise ConfigError(
            f"[cluster] kind = {batch.kind!r} starts the workers as batch jobs: drop --workers "
            'and --scheduler, or set kind = "none"'
        )
    if cluster is not None or jobs is not None:
        if cluster is None and batch.kind == "none":
            raise ConfigError("--jobs needs --cluster slurm|pbs (or [cluster] kind)")
        batch = batch.model_copy(update={"kind": cluster or batch.kind, "jobs": jobs or batch.jobs})
    with Sweep(cfg, out_dir) as plan:
        total, todo = len(plan.conditions), len(plan.todo)
        _keep_conditions(plan, out_dir, shlex.join(again))
        for note in plan.notes:
            warn(note)
        shown = len(plan.notes)
        if todo:  # reach the scheduler (or start the cluster) before any output
            plan.connect(
                scheduler=scheduler,
                workers=workers,
                security=tls_security(tls),
                cluster=batch,
                tell=lambda line: console.print(line, markup=False, highlight=False),
            )
            plan.wait_for_workers()  # before the progress bar
        where = f" on {escape(scheduler)}" if scheduler else ""
        if batch.kind != "none" and scheduler is None:
            where = f" on {batch.jobs} {batch.kind} jobs of {batch.cores} cores"
        console.print(
            f"sweep {plan.id}: {total} conditions, {total - todo} already in "
            f"{escape(str(out_dir))}, {todo} to run{where}",
            highlight=False,
        )
        t0 = time.perf_counter()
        if todo:
            with _progress() as bar:
                task = bar.add_task("conditions", total=todo, last="")

                def tick(label: str, status: str) -> None:
                    _keep_conditions(plan, out_dir, shlex.join(again))  # recorded by now
                    bar.update(task, advance=1, last=f"{label} {status}")

                plan.run(progress=tick, combine=False)
        if plan.store_writes:
            console.print(f"condition files written by the {plan.store_writes}", highlight=False)
        for label, msg in plan.errors().items():
            warn(f"{label}: {msg}")
        paths = write_streamed(plan)
        for note in plan.notes[shown:]:
            warn(note)
        flat = read_sweep(paths["netcdf"])
        write_sweep_report(flat, out_dir)
    console.print(
        f"{flat.sizes['condition']} of {total} conditions measured "
        f"({time.perf_counter() - t0:.1f} s) → {escape(str(out_dir))}/ (manifest.json, "
        "conditions/, sweep.nc, sweep.csv, figures/, report.html)",
        highlight=False,
    )


def _keep_conditions(plan: Sweep, out_dir: Path, resume: str) -> None:
    """Say, in the closing line of an interrupt or an error, how many conditions the store
    holds and the command that resumes."""
    if plan.store is None:
        return
    counts = plan.store.counts()
    done, rest = counts.get("done", 0), counts.get("pending", 0) + counts.get("failed", 0)
    if not done:
        return
    how = f"measuring only the other {rest}" if rest else "combining them without measuring again"
    where = f"{done} of {len(plan.conditions)} conditions in {out_dir}/conditions"
    keep(f"{where}; `{resume}` resumes, {how}", key="conditions")


def register(app: typer.Typer) -> None:
    """Add the ``sweep`` command to ``app``."""
    app.command()(sweep)
