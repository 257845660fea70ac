"""Running a sweep on dask.distributed, into a resumable store.

Default executor: a ``LocalCluster`` with one worker process per core (one thread each: MuJoCo
and the fit hold the GIL-free parts themselves, and one plant per process is the unit that
scales); ``scheduler="tcp://host:port"`` submits the same tasks to a running cluster
(``dask scheduler`` / ``dask worker ADDRESS --nthreads 1``, armimpedance installed on every
worker). Per condition, one settle task, one task per trial from its snapshot and one finish
task (``sweep.task_unit = "trial"``, default), or one task
(:func:`~armimpedance.sweep.task.run_condition`, ``"condition"``). A task that raises is
retried ``sweep.retries`` times, and a worker that dies takes its task with it at most
``sweep.retries`` + 1 times on a local cluster (dask's ``allowed-failures``); after that the
condition is recorded as failed with its error and the sweep goes on.

Network (:mod:`.network`, :mod:`.reach`): the local cluster listens on 127.0.0.1 only; a
scheduler (trusted: dask pickles) is reached within a bound, and has a worker within another,
*before* a new sweep directory is made. One process computes into a directory (its lock).
"""

from __future__ import annotations

import json
import logging
import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import xarray as xr

from armimpedance import errors as error_types
from armimpedance.config import Config, as_config, config_to_toml
from armimpedance.errors import ComputationError, ConfigError, StoreError
from armimpedance.report.atomic import write_all
from armimpedance.report.store import netcdf_bytes
from armimpedance.report.table import csv_bytes, flat_columns
from armimpedance.report.writable import check_output_dir
from armimpedance.sweep.applied import check_engine
from armimpedance.sweep.combine import combine, failures_attr, to_axes
from armimpedance.sweep.conditions import Condition, sweep_conditions
from armimpedance.sweep.dataset import package_versions
from armimpedance.sweep.network import (
    local_cluster_kwargs,
    parse_scheduler_address,
)
from armimpedance.sweep.reach import CANCELLED, WorkerWatch, close_client, connect_client
from armimpedance.sweep.runner import default_workers
from armimpedance.sweep.store import CONDITIONS_DIR, CONFIG, MANIFEST, SweepStore, sweep_id
from armimpedance.sweep.task import (
    ConditionOutcome,
    condition_trial,
    finish_condition,
    run_condition,
    settle_condition,
)

#: Files written beside the store when a sweep ends.
FLAT_NETCDF = "sweep.nc"
FLAT_CSV = "sweep.csv"

#: Files and directories a sweep writes in its directory (checked before any work).
OUTPUT_FILES = (MANIFEST, CONFIG, FLAT_NETCDF, FLAT_CSV, "report.html")
OUTPUT_DIRS = (CONDITIONS_DIR, "figures")

Progress = Callable[[str, str], None]
Task = Callable[[Condition, Config], ConditionOutcome]


def _input_error(message: str) -> bool:
    """Whether a condition's "skipped: Type: …" message names an error of its input (the
    package's errors with exit status 2), not a computation."""
    status, _, rest = message.partition(": ")
    kind = getattr(error_types, rest.partition(":")[0], None)
    return status == "skipped" and isinstance(kind, type) and kind.exit_code == 2


def check_scheduler_address(address: str) -> None:
    """Raise :class:`ConfigError` unless ``address`` is ``[tcp|tls://]host:port`` (an IPv6
    host in brackets, the port in 1–65535): :func:`~.network.parse_scheduler_address`."""
    parse_scheduler_address(address)


class Sweep:
    """A planned sweep: its conditions, its store (if any) and what is left to run.

    Planning refuses, before anything is written or run, a variant naming muscles the engine
    lacks and options the engine cannot honour (:func:`~armimpedance.sweep.applied.check_engine`),
    an ``out`` that cannot be written, and a store that is not what it should be. Planning
    writes nothing. ``with Sweep(...) as plan:`` holds the directory's lock from there to the
    end of the block (the command line writes ``sweep.nc`` and the report inside it); without
    it, :meth:`run` holds the lock while it runs. A second process refuses a locked directory.
    """

    def __init__(self, config: Config, out: str | os.PathLike[str] | None = None) -> None:
        self.config = config
        if out is not None:
            check_output_dir(out, files=OUTPUT_FILES, dirs=OUTPUT_DIRS)
        self.conditions: list[Condition] = sweep_conditions(config)
        check_engine(config, self.conditions)
        self.id = sweep_id(config)
        self.store: SweepStore | None = None
        if out is not None:
            self.store = SweepStore.open(out, config, self.conditions)
        self.todo = self.store.todo(self.conditions) if self.store else list(self.conditions)
        self._memory: dict[str, xr.Dataset] = {}
        self._errors: dict[str, str] = {}
        self._held = False
        self._client: Any = None
        self._cluster: Any = None
        self._watch: WorkerWatch | None = None
        #: What the store found and repaired, one sentence each (for the user).
        self.notes: list[str] = []

    # ------------------------------------------------------------------ the lock
    def __enter__(self) -> Sweep:
        self._held = True
        if self.store is not None and self.store.exists:
            self._lock()
        return self

    def __exit__(self, *exc: object) -> None:
        self._held = False
        try:
            self.disconnect()
        finally:
            self._unlock()

    def _lock(self) -> None:
        """Take the store's lock; then re-read it and re-check its files (another run may have
        written meanwhile) and say what was repaired."""
        assert self.store is not None
        self.store.lock()
        self.todo = self.store.todo(self.conditions)
        if self.store.stale_removed:
            self.notes.append(
                f"removed {self.store.stale_removed} temporary files left by a killed run"
            )
            self.store.stale_removed = 0
        for label, problem in self.store.problems.items():
            self.notes.append(f"{label}: {problem}; it is recomputed")
        self.store.problems.clear()

    def _unlock(self) -> None:
        if self.store is not None:
            self.store.unlock()

    # ------------------------------------------------------------------ execution
    def run(
        self,
        *,
        scheduler: str | None = None,
        workers: int = 0,
        progress: Progress | None = None,
        task: Task = run_condition,
        security: Any = None,
    ) -> xr.Dataset:
        """Run what is left, then return the finished conditions on the condition axes.

        ``workers`` ≤ 0: one local worker process per core; ignored with ``scheduler``.
        ``security``: a ``distributed.security.Security`` for a ``tls://`` scheduler
        (:func:`~armimpedance.sweep.network.tls_security`). Uses the connection of
        :meth:`connect` if there is one, else makes (and closes) its own.
        ``progress(label, status)`` is called as each condition ends. ``task`` is what a
        worker runs per condition (default :func:`run_condition`; another must be picklable
        by dask and return a :class:`ConditionOutcome`).
        """
        own = self._client is None
        try:
            if self.store is not None and self.store.exists:
                self._lock()
            if self.todo:
                if own:
                    self.connect(scheduler=scheduler, workers=workers, security=security)
                self._execute(progress, task)
            return self.result()
        finally:
            if own:
                self.disconnect()
            if not self._held:
                self._unlock()

    def connect(
        self,
        *,
        scheduler: str | None = None,
        workers: int = 0,
        security: Any = None,
        tell: Callable[[str], None] | None = None,
    ) -> None:
        """Reach the scheduler at ``scheduler`` (or start the local cluster) for :meth:`run`.

        :class:`ConfigError` in one line if the scheduler is not reached, handshake included,
        within ``[sweep] connect_timeout`` (:mod:`.reach`; nothing written). :meth:`run` waits
        ``[sweep] worker_wait`` for a worker, at the start or after all left (``tell``: how).
        """
        import dask  # here, not at import: `import armimpedance` stays light
        from dask.distributed import Client, LocalCluster

        if self._client is not None:
            return
        retries = self.config.sweep.retries
        if scheduler:
            address = parse_scheduler_address(scheduler)
            self._client = connect_client(address, self.config.sweep.connect_timeout, security)
            kept = f"in {self.store.root}; rerun to resume" if self.store else "in Sweep.result()"
            self._watch = WorkerWatch(
                self._client, str(address), self.config.sweep.worker_wait, tell, kept
            )
            return
        n = max(1, min(workers if workers > 0 else default_workers(), len(self.todo)))
        # A worker that dies mid-task counts against the task: twice (retries = 1) and the
        # scheduler gives up on it (KilledWorker), which is recorded below. Saturation 1.0
        # gives each one-thread worker one task at a time: with dask's default (1.1) a
        # second task waits on the worker, and a crash counted against it as well.
        settings = {
            "distributed.scheduler.allowed-failures": retries,
            "distributed.scheduler.worker-saturation": 1.0,
        }
        with dask.config.set(settings):
            self._cluster = LocalCluster(
                n_workers=n,
                threads_per_worker=1,
                processes=True,
                # dask's "Compute Failed … Traceback" of a task that raised: the error is
                # recorded per condition instead.
                silence_logs=logging.CRITICAL,
                **local_cluster_kwargs(),
            )
        self._client = Client(self._cluster, set_as_default=False)

    def wait_for_workers(self) -> None:
        """Return once the scheduler of :meth:`connect` has a worker: at most ``[sweep]
        worker_wait``, then :class:`ComputationError` (a local cluster: at once)."""
        if self._watch is not None:
            self._watch.wait_first()

    def disconnect(self) -> None:
        """Close the connection of :meth:`connect` (and the local cluster)."""
        client, cluster, self._client, self._cluster = self._client, self._cluster, None, None
        self._watch = None
        if client is not None:
            close_client(client)
        if cluster is not None:
            cluster.close()

    def _execute(self, progress: Progress | None, task: Task) -> None:
        from dask.distributed import as_completed

        client, watch = self._client, self._watch
        assert client is not None
        self.wait_for_workers()  # before a new store is made: no workers, nothing written
        if self.store is not None and not self.store.exists:
            self.store.create(self.config)  # only now that the scheduler is reached
            self._lock()
        futures = {self._submit(client, c, task): c for c in self.todo}
        done = as_completed(futures, loop=client.loop)
        while not done.is_empty():
            if watch is not None and not done.has_ready():
                watch.idle()  # bounded when every worker has left
                time.sleep(0.1)
                continue
            fut = next(done)
            cond = futures[fut]
            status = self._collect(fut, cond)
            fut.release()
            if progress:
                progress(cond.label, status)

    def _collect(self, fut: Any, cond: Condition) -> str:
        """Record one finished future; whatever goes wrong is that condition's failure."""
        try:
            if fut.status == "finished":
                return self._record(fut.result())
            exc = fut.exception()  # None if dask cancelled it (a lost scheduler connection)
            message = f"{type(exc).__name__}: {exc}" if exc is not None else CANCELLED
        except Exception as exc:  # a result that cannot be received or stored
            message = f"{type(exc).__name__}: {exc}"
        self._fail(cond.label, message)
        return "failed"

    def _submit(self, client: Any, cond: Condition, task: Task) -> Any:
        """Submit one condition; return the future of its ConditionOutcome."""
        cfg, key, retries = self.config, f"{self.id}-{cond.label}", self.config.sweep.retries
        if cfg.sweep.task_unit == "condition" or task is not run_condition:
            return client.submit(task, cond, cfg, key=key, retries=retries)
        # settle → one task per trial → finish. Later stages rank higher, so that started
        # conditions finish (and are stored) before new ones settle.
        settled = client.submit(settle_condition, cond, cfg, key=f"{key}-settle", retries=retries)
        trials = [
            client.submit(
                condition_trial, settled, cfg, i, key=f"{key}-t{i}", retries=retries, priority=1
            )
            for i in range(cfg.protocol.n_directions + 1)
        ]
        return client.submit(
            finish_condition, settled, cfg, *trials, key=key, retries=retries, priority=2
        )

    def _record(self, outcome: ConditionOutcome) -> str:
        if outcome.status == "done" and outcome.dataset is not None:
            if self.store:
                self.store.write_done(
                    outcome.label, outcome.dataset, outcome.seconds, outcome.cpu_seconds
                )
            else:
                self._memory[outcome.label] = outcome.dataset
        elif self.store:
            self.store.write_outcome(outcome.label, outcome.status, outcome.error, outcome.seconds)
        else:
            self._errors[outcome.label] = f"{outcome.status}: {outcome.error}"
        return outcome.status

    def _fail(self, label: str, message: str) -> None:
        if self.store:
            self.store.write_outcome(label, "failed", message)
        else:
            self._errors[label] = f"failed: {message}"

    # ------------------------------------------------------------------ results
    def errors(self) -> dict[str, str]:
        """Label → "skipped: …" / "failed: …" for every condition without results."""
        return self.store.errors() if self.store else dict(self._errors)

    def flat(self) -> xr.Dataset:
        """The finished conditions along one ``condition`` dim, in sweep order.

        Each stored file is checked again (size, SHA-256) as it is read: one that changed is
        left out, marked failed for the next run to recompute, and named in :attr:`notes`.
        """
        if self.store:
            parts = []
            for label in self.store.done_labels():
                try:
                    parts.append(self.store.load(label))
                except StoreError:
                    self.notes.append(
                        f"{label}: {self.store.problems[label]}; left out, rerun to recompute it"
                    )
        else:
            parts = [self._memory[c.label] for c in self.conditions if c.label in self._memory]
        if not parts:
            errors = self.errors()
            # every condition refused for its input (out of reach, …): exit 2; else 1, as `run`
            # (a diverged simulation or an untrustworthy fit is a computation, even skipped)
            input_only = errors and all(_input_error(v) for v in errors.values())
            raise (ConfigError if input_only else ComputationError)(
                "no condition of the sweep could be measured: "
                + "; ".join(f"{k}: {v}" for k, v in list(errors.items())[:3])
            )
        attrs = {
            "config": config_to_toml(self.config),
            "sweep_id": self.id,
            "versions": json.dumps(package_versions(), sort_keys=True),
            "engine": str(parts[0].attrs.get("engine", "")),
            "model": self.config.engine.model,
            "failed": failures_attr(self.errors()),
        }
        return combine(parts, attrs=attrs)

    def result(self) -> xr.Dataset:
        """The finished conditions on the axes (posture, co_contraction, variant, row, col)."""
        return to_axes(self.flat(), self.conditions)


def write_sweep_outputs(flat: xr.Dataset, out: str | os.PathLike[str]) -> dict[str, Path]:
    """Write the derived ``sweep.nc`` and ``sweep.csv`` beside the store, made in memory and
    renamed into place together (:func:`~armimpedance.report.atomic.write_all`): a full disk
    is one ``OSError`` naming the file, the previous ones and the store left as they were."""
    root = Path(out)
    paths = {"netcdf": root / FLAT_NETCDF, "csv": root / FLAT_CSV}
    write_all({paths["netcdf"]: netcdf_bytes(flat), paths["csv"]: csv_bytes(flat_columns(flat))})
    return paths


def sweep(
    config: Config | str | os.PathLike[str] | None = None,
    *,
    out: str | os.PathLike[str] | None = None,
    scheduler: str | None = None,
    workers: int = 0,
    report: bool = True,
    security: Any = None,
) -> xr.Dataset:
    """Run a sweep and return it as an ``xarray.Dataset`` on the condition axes.

    Args:
        config: a :class:`~armimpedance.config.Config`, a TOML file, or None for defaults.
        out: sweep directory; given, finished conditions are stored there as they end, a rerun
            skips them, and ``sweep.nc``, ``sweep.csv`` and ``report.html`` are written at the
            end (with ``report``). None keeps everything in memory.
        scheduler: address of a running dask scheduler; None starts a local cluster
            (loopback only, no dashboard).
        workers: local worker processes, 0 = one per core.
        security: ``distributed.security.Security`` for a ``tls://`` scheduler.

    Returns:
        dims (``posture``, ``co_contraction``, ``variant``, ``row``, ``col``): fitted K, B, M,
        references, CIs, fit quality; NaN for skipped or failed conditions (listed in
        ``attrs["failed"]``).
    """
    with Sweep(as_config(config), out) as plan:
        plan.run(scheduler=scheduler, workers=workers, security=security)
        flat = plan.flat()
        if out is not None:
            write_sweep_outputs(flat, out)
            if report:
                from armimpedance.report.maps import write_sweep_report

                write_sweep_report(flat, out)
    return to_axes(flat, plan.conditions)
