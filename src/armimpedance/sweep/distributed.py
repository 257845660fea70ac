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

import contextlib
import hashlib
import json
import os
import time
from collections.abc import Callable
from typing import Any

import xarray as xr

from armimpedance import errors as error_types
from armimpedance.config import Config, config_to_toml
from armimpedance.config_cluster import ClusterSection
from armimpedance.errors import ComputationError, ConfigError, StoreError
from armimpedance.report.writable import check_output_dir
from armimpedance.sweep.applied import check_engine
from armimpedance.sweep.batched import Outcomes
from armimpedance.sweep.cluster import batch_cluster, local_cluster
from armimpedance.sweep.combine import combine, failures_attr, to_axes
from armimpedance.sweep.conditions import Condition, sweep_conditions
from armimpedance.sweep.dataset import package_versions
from armimpedance.sweep.delivery import Sink, choose_mode
from armimpedance.sweep.location import condition_files
from armimpedance.sweep.network import parse_scheduler_address
from armimpedance.sweep.reach import CANCELLED, WorkerWatch, close_client, connect_client
from armimpedance.sweep.runner import default_workers
from armimpedance.sweep.store import CONDITIONS_DIR, CONFIG, MANIFEST, SweepStore, sweep_id
from armimpedance.sweep.submission import Task, gathered, submit_conditions
from armimpedance.sweep.task import ConditionOutcome, run_condition

#: Files written beside the store when a sweep ends (:mod:`armimpedance.sweep.outputs`).
FLAT_NETCDF = "sweep.nc"
FLAT_CSV = "sweep.csv"

#: Files and directories a sweep writes in its directory (checked before any work).
OUTPUT_FILES = (MANIFEST, CONFIG, FLAT_NETCDF, FLAT_CSV, "report.html")
OUTPUT_DIRS = (CONDITIONS_DIR, "figures")

Progress = Callable[[str, str], None]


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
        files = condition_files(config.sweep.store_url, out, self.id)  # a driver is installed
        self.store: SweepStore | None = None
        if out is not None:
            self.store = SweepStore.open(out, config, self.conditions, files)
        #: Who wrote the condition files of the last run: "workers" or "client" ("" before).
        self.store_writes = ""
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
        combine: bool = True,
    ) -> xr.Dataset | None:
        """Run what is left, then return the finished conditions on the condition axes (with
        ``combine``; without, nothing is read back: the command line streams them instead,
        :func:`~armimpedance.sweep.outputs.write_streamed`).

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
            return self.result() if combine else None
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
        cluster: ClusterSection | None = None,
        tell: Callable[[str], None] | None = None,
    ) -> None:
        """Reach the scheduler at ``scheduler``, start the batch jobs of ``cluster`` (default
        the config's ``[cluster]``; kind "none": none), or start the local cluster.

        :class:`ConfigError` in one line if the scheduler is not reached, handshake included,
        within ``[sweep] connect_timeout`` (:mod:`.reach`), or the batch system cannot be used;
        nothing has been written then. :meth:`run` waits ``[sweep] worker_wait`` for a worker,
        at the start or after all left (``tell``: how).
        """
        from dask.distributed import Client

        if self._client is not None:
            return
        retries = self.config.sweep.retries
        batch = cluster if cluster is not None else self.config.cluster
        if scheduler:
            address = parse_scheduler_address(scheduler)
            self._client = connect_client(address, self.config.sweep.connect_timeout, security)
            kept = f"in {self.store.root}; rerun to resume" if self.store else "in Sweep.result()"
            self._watch = WorkerWatch(
                self._client, str(address), self.config.sweep.worker_wait, tell, kept
            )
            return
        if batch.kind != "none":
            self._cluster = batch_cluster(batch, retries)
        else:
            n = max(1, min(workers if workers > 0 else default_workers(), len(self.todo)))
            self._cluster = local_cluster(n, retries)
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
        sink = None
        if self.store is not None:
            if not self.store.exists:
                self.store.create(self.config)  # only now that the scheduler is reached
                self._lock()
            writes, note = choose_mode(client, self.store.files, self.config.sweep.store_writes)
            self.store_writes = "workers" if writes else "client"
            if note:
                self.notes.append(note)
            sink = Sink(self.store.files, writes)
        futures = submit_conditions(client, self.id, self.todo, self.config, task, sink)
        done = as_completed(futures, loop=client.loop)
        # What finished together is fetched with one gather (straight from the workers on a
        # cluster of this process's own) and journalled with one fsync.
        while not done.is_empty():
            if watch is not None and not done.has_ready():
                watch.idle()  # bounded when every worker has left
                time.sleep(0.1)
                continue
            batch = done.next_batch(block=watch is None)
            ended = []
            results = gathered(client, batch, direct=self._cluster is not None)
            with self.store.batch() if self.store else contextlib.nullcontext():
                for fut in batch:
                    conds = futures.pop(fut)
                    ended += self._collect(fut, results.get(fut.key), conds)
                    fut.release()
            if progress:
                for label, status in ended:
                    progress(label, status)

    def _collect(self, fut: Any, result: Any, conds: list[Condition]) -> list[tuple[str, str]]:
        """Record one finished future, the task of ``conds``, and its ``result`` (None: fetched
        here): label → status of each; whatever goes wrong is those conditions' failure."""
        try:
            if fut.status == "finished":
                got = fut.result() if result is None else result
                outcomes = got.items if isinstance(got, Outcomes) else [got]
                labels = [c.label for c in conds]
                if [getattr(o, "label", None) for o in outcomes] == labels:
                    return [(o.label, self._record_one(o)) for o in outcomes]
                message = "StoreError: the worker sent results of other conditions than its task's"
            else:
                exc = fut.exception()  # None if dask cancelled it (a lost scheduler connection)
                message = f"{type(exc).__name__}: {exc}" if exc is not None else CANCELLED
        except Exception as exc:  # a result that cannot be received
            message = f"{type(exc).__name__}: {exc}"
        for c in conds:
            self._fail(c.label, message)
        return [(c.label, "failed") for c in conds]

    def _record_one(self, outcome: ConditionOutcome) -> str:
        """Record ``outcome``; one that cannot be stored is that condition's failure."""
        try:
            return self._record(outcome)
        except Exception as exc:
            self._fail(outcome.label, f"{type(exc).__name__}: {exc}")
            return "failed"

    def _record(self, outcome: ConditionOutcome) -> str:
        label, store = outcome.label, self.store
        if outcome.status != "done":
            if store:
                store.write_outcome(label, outcome.status, outcome.error, outcome.seconds)
            else:
                self._errors[label] = f"{outcome.status}: {outcome.error}"
            return outcome.status
        times = (outcome.seconds, outcome.cpu_seconds)
        if store is None and outcome.dataset is not None:
            self._memory[label] = outcome.dataset
        elif store is not None and outcome.written:  # the worker wrote the file
            store.record_file(label, outcome.sha256, outcome.size, *times)
        elif store is not None and outcome.payload is not None:
            if outcome.sha256 and hashlib.sha256(outcome.payload).hexdigest() != outcome.sha256:
                raise StoreError(f"condition {label}: its bytes changed on their way here")
            store.write_file(label, outcome.payload, *times)
        elif store is not None and outcome.dataset is not None:
            store.write_done(label, outcome.dataset, *times)
        else:
            raise StoreError(f"condition {label}: the worker sent neither a file nor its record")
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
            self.nothing_measured()
        return combine(parts, attrs=self.flat_attrs(str(parts[0].attrs.get("engine", ""))))

    def nothing_measured(self) -> None:
        """Raise the error of a sweep that measured no condition: :class:`ConfigError` (exit
        2) if every condition was refused for its input, else :class:`ComputationError`."""
        errors = self.errors()
        # every condition refused for its input (out of reach, …): exit 2; else 1, as `run`
        # (a diverged simulation or an untrustworthy fit is a computation, even skipped)
        input_only = errors and all(_input_error(v) for v in errors.values())
        raise (ConfigError if input_only else ComputationError)(
            "no condition of the sweep could be measured: "
            + "; ".join(f"{k}: {v}" for k, v in list(errors.items())[:3])
        )

    def flat_attrs(self, engine: str) -> dict[str, str]:
        """The attributes of the combined Dataset (``engine``: the measuring engine's name)."""
        return {
            "config": config_to_toml(self.config),
            "sweep_id": self.id,
            "versions": json.dumps(package_versions(), sort_keys=True),
            "engine": engine,
            "model": self.config.engine.model,
            "failed": failures_attr(self.errors()),
        }

    def result(self) -> xr.Dataset:
        """The finished conditions on the axes (posture, co_contraction, variant, row, col)."""
        return to_axes(self.flat(), self.conditions)
