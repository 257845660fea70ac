"""The resumable sweep store: one NetCDF file per finished condition, a manifest and a journal.

``DIR/manifest.json`` (sweep id, configuration, every condition and its status),
``DIR/journal.jsonl`` (what ended since the manifest was written: :mod:`.journal`),
``DIR/config.toml`` (for people), ``DIR/.lock`` (held by the one process computing into DIR),
and the condition files, ``conditions/<label>.nc`` in ``DIR`` or at ``[sweep] store_url``
(:mod:`.location`), written by the workers or by this client (:mod:`.delivery`).

A condition file lands atomically *before* the journal says "done" with its size and SHA-256,
so a run killed at any instant leaves a consistent store: at worst a finished file the store
does not know yet, which the rerun recomputes to the same bits. The manifest is rewritten when
the journal holds 1/32 of the conditions and when a run ends (writes linear in the sweep's size:
``benchmarks/bench_store.py``). Nothing in the directory is trusted on reading
(docs/reliability.md, classes 4 and 4d): the manifest's shape, names confined to
``conditions/``, every file's size and SHA-256 checked on resuming and on combining. Stale
temporary files of a killed run are removed by the next lock holder. Nothing is pickled.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
from collections.abc import Iterator
from datetime import UTC, datetime
from pathlib import Path
from typing import Any, NoReturn

import xarray as xr

from armimpedance.config import Config, config_to_toml
from armimpedance.errors import ConfigError, StoreError
from armimpedance.report.atomic import remove_stale, write_bytes
from armimpedance.sweep.condition_file import (
    CONDITION_ENGINE,
    MAX_CONDITION_BYTES,
    checked_bytes,
    condition_bytes,
    parse_condition,
)
from armimpedance.sweep.conditions import Condition
from armimpedance.sweep.journal import Journal
from armimpedance.sweep.location import ConditionFiles
from armimpedance.sweep.lock import LOCK, DirectoryLock
from armimpedance.sweep.manifest import (
    CONDITIONS_DIR,
    CONFIG,
    FINAL,
    FORMAT,
    JOURNAL,
    MANIFEST,
    MAX_MANIFEST_BYTES,
    STATUSES,
    identity_id,
    manifest_text,
    read_json_bytes,
    sweep_id,
    sweep_identity,
    validated_manifest,
)
from armimpedance.sweep.manifest import differences as _differences
from armimpedance.sweep.manifest import relative as _relative
from armimpedance.sweep.verify import Seen, verify_file

__all__ = [
    "COMPACT_FRACTION",
    "CONDITIONS_DIR",
    "CONDITION_ENGINE",
    "CONFIG",
    "FINAL",
    "FORMAT",
    "JOURNAL",
    "LOCK",
    "MANIFEST",
    "MAX_CONDITION_BYTES",
    "MAX_MANIFEST_BYTES",
    "STATUSES",
    "DirectoryLock",
    "SweepStore",
    "sweep_id",
    "sweep_identity",
]

#: The manifest is rewritten when the journal holds this fraction of the conditions.
COMPACT_FRACTION = 1 / 32


def _read_json_bytes(path: Path) -> bytes:
    # The limit is this module's (tests lower it here).
    return read_json_bytes(path, MAX_MANIFEST_BYTES)


def _validated_manifest(path: Path) -> dict[str, Any]:
    return validated_manifest(path, MAX_MANIFEST_BYTES)


# ---------------------------------------------------------------------- the store
class SweepStore:
    """A sweep directory opened for one configuration (see the module docstring).

    :meth:`open` reads an existing directory (refusing one made with another configuration,
    with the keys that differ, or one whose files are not what they should be) and writes
    nothing; :meth:`create` makes a new one. Every change is made under :meth:`lock`.
    """

    def __init__(
        self,
        root: Path,
        manifest: dict[str, Any],
        *,
        exists: bool,
        files: ConditionFiles | None = None,
    ) -> None:
        self.root = root
        self.manifest = manifest
        self.exists = exists
        #: Where the condition files are (default: ``root``; ``[sweep] store_url``).
        self.files = files or ConditionFiles(path=str(root))
        #: Conditions whose stored file was found truncated, changed or missing: the reason.
        self.problems: dict[str, str] = {}
        self._seen: dict[str, Seen] = {}
        self._lines: dict[str, tuple[dict[str, Any], str]] = {}  # the manifest's, encoded
        self.journal = Journal(root / JOURNAL)
        self._lock: DirectoryLock | None = None
        self._synced = False  # re-read from disk since the lock was taken
        #: Stale temporary files removed when the lock was taken.
        self.stale_removed = 0

    # ------------------------------------------------------------------ opening
    @classmethod
    def open(
        cls,
        root: str | os.PathLike[str],
        cfg: Config,
        conditions: list[Condition],
        files: ConditionFiles | None = None,
        *,
        identity: dict[str, Any] | None = None,
    ) -> SweepStore:
        """The store at ``root`` for ``cfg`` and its ``conditions`` (nothing is written);
        ``files``: where its condition files are (default ``root``).

        ``identity``: what the numbers depend on (default :func:`sweep_identity` of ``cfg``;
        a run's: :mod:`armimpedance.sweep.run_store`). Raises :class:`ConfigError` if ``root``
        holds another sweep, or files but no manifest, and :class:`StoreError` if its manifest
        or journal is not what the package writes.
        """
        path = Path(root)
        ident = sweep_identity(cfg) if identity is None else identity
        sid = identity_id(ident)  # == sweep_id(cfg) by default
        mpath = path / MANIFEST
        if mpath.exists() or mpath.is_symlink():
            manifest = _validated_manifest(mpath)
            if manifest["sweep_id"] != sid:
                keys = _differences(manifest.get("config", {}), ident)
                raise ConfigError(
                    f"{path} holds sweep {manifest['sweep_id'][:32]} made with another "
                    f"configuration (differs in: {', '.join(keys[:8]) or 'unknown keys'}); "
                    "use another --out directory (results are never mixed)"
                )
            store = cls(path, manifest, exists=True, files=files)
            store._check_layout()
            store._replay()
            store._add_missing(conditions)
            return store
        if path.exists() and any(path.iterdir()):
            raise ConfigError(
                f"{path} exists and is not a sweep directory (no {MANIFEST}); choose an empty "
                "or new --out directory"
            )
        manifest = {
            "format": FORMAT,
            "sweep_id": sid,
            "created": datetime.now(UTC).isoformat(timespec="seconds"),
            "config": ident,
            "order": [],
            "conditions": {},
        }
        store = cls(path, manifest, exists=False, files=files)
        store._add_missing(conditions)
        return store

    def create(self, cfg: Config) -> None:
        """Make the directory, take its lock, and write its ``config.toml`` and manifest
        (unless another run made them meanwhile: :meth:`lock` then reads theirs)."""
        if self.exists:
            return
        (self.root / CONDITIONS_DIR).mkdir(parents=True, exist_ok=True)
        self.files.make_dirs(CONDITIONS_DIR)
        self._lock = DirectoryLock(self.root).acquire()
        if not (self.root / MANIFEST).exists():
            write_bytes(self.root / CONFIG, config_to_toml(cfg).encode("utf-8"))
            self._write_manifest()
        self.exists = True

    def _check_layout(self) -> None:
        cdir = self.root / CONDITIONS_DIR
        if cdir.is_symlink() or (cdir.exists() and not cdir.is_dir()):
            raise StoreError(
                f"{cdir} is not a directory of the sweep (a link or a file); the sweep "
                "directory was altered: restore it or use a new --out directory"
            )

    def _add_missing(self, conditions: list[Condition]) -> None:
        known = self.manifest["conditions"]
        for c in conditions:
            if c.label not in known:
                known[c.label] = {**c.to_json(), "status": "pending", "error": ""}
                self.manifest["order"].append(c.label)

    # ------------------------------------------------------------------ the lock
    def lock(self) -> DirectoryLock:
        """Take the directory's lock, re-read what another run may have written meanwhile and
        remove the temporary files a killed run left; returns the held lock."""
        if self._lock is not None and self._lock.held and self._synced:
            return self._lock
        if self._lock is None or not self._lock.held:
            self._lock = DirectoryLock(self.root).acquire()
        self._synced = True
        fresh = _validated_manifest(self.root / MANIFEST)
        if fresh["sweep_id"] != self.manifest["sweep_id"]:  # pragma: no cover - replaced
            self._lock.release()
            raise StoreError(f"{self.root} now holds another sweep; use another --out directory")
        wanted = [self.manifest["conditions"][k] for k in self.manifest["order"]]
        self.manifest = fresh
        self._replay()
        for entry in wanted:  # conditions this plan has that the file did not list yet
            if entry["label"] not in self.manifest["conditions"]:
                self.manifest["conditions"][entry["label"]] = entry
                self.manifest["order"].append(entry["label"])
        self.stale_removed = self._remove_stale()
        return self._lock

    def unlock(self) -> None:
        """Fold the journal into the manifest and give the lock up."""
        if self._lock is not None and self._lock.held:
            try:
                self.flush()
            finally:
                self._lock.release()
                self._synced = False

    def _remove_stale(self) -> int:
        """Remove the hidden temporary files of killed runs (only the lock's holder may)."""
        return remove_stale((self.root, self.root / CONDITIONS_DIR, self.root / "figures"))

    # ------------------------------------------------------------------ state
    def status(self, label: str) -> str:
        """The manifest status of condition ``label``."""
        return str(self.manifest["conditions"][label]["status"])

    def todo(self, conditions: list[Condition]) -> list[Condition]:
        """The conditions still to run: pending, failed, or "done" with a file that is missing,
        truncated or changed (:attr:`problems` says which and why)."""
        out = []
        for c in conditions:
            entry = self.manifest["conditions"][c.label]
            if entry["status"] == "done":
                problem = self.verify(c.label)
                if problem:
                    self.problems[c.label] = problem
                    entry.update(status="pending", error=f"recomputed: {problem}")
            if entry["status"] not in FINAL:
                out.append(c)
        return out

    def verify(self, label: str) -> str:
        """ "" if the finished file of ``label`` is the one recorded, else what is wrong."""
        entry = self.manifest["conditions"][label]
        return verify_file(self.files, _relative(label), entry, self._seen, label)

    def counts(self) -> dict[str, int]:
        """Number of conditions per status."""
        out: dict[str, int] = {}
        for entry in self.manifest["conditions"].values():
            out[entry["status"]] = out.get(entry["status"], 0) + 1
        return out

    def errors(self) -> dict[str, str]:
        """Label → message of every skipped or failed condition."""
        return {
            k: f"{v['status']}: {v['error']}"
            for k, v in self.manifest["conditions"].items()
            if v["status"] in ("skipped", "failed")
        }

    # ------------------------------------------------------------------ writing
    def write_done(
        self, label: str, ds: xr.Dataset, seconds: float, cpu_seconds: float = 0.0
    ) -> None:
        """Store a finished condition's Dataset, then record it done with its size and SHA-256.

        ``seconds`` and ``cpu_seconds``: the worker's wall and CPU time for it, s.
        """
        self.write_file(label, condition_bytes(ds), seconds, cpu_seconds)

    def write_file(self, label: str, data: bytes, seconds: float, cpu_seconds: float = 0.0) -> None:
        """Store a finished condition's file (its NetCDF bytes, made by a worker in the
        client-writes mode) atomically, then record it done with its size and SHA-256."""
        self.files.write(_relative(label), data)
        self.record_file(label, hashlib.sha256(data).hexdigest(), len(data), seconds, cpu_seconds)

    def record_file(
        self, label: str, digest: str, size: int, seconds: float, cpu_seconds: float = 0.0
    ) -> None:
        """Record done a condition whose file a worker wrote (the workers-write mode): its
        SHA-256 and size, checked whenever the file is read."""
        self._set(
            label,
            status="done",
            file=_relative(label),
            error="",
            seconds=seconds,
            cpu_seconds=cpu_seconds,
            bytes=size,
            sha256=digest,
        )

    def write_outcome(self, label: str, status: str, error: str, seconds: float = 0.0) -> None:
        """Record a skipped or failed condition with its error message."""
        self._set(label, status=status, error=error, seconds=seconds)

    def _set(self, label: str, **fields: Any) -> None:
        self.manifest["conditions"][label].update(fields)
        self._seen.pop(label, None)
        if not self.exists:
            return
        self.journal.append({"label": label, **fields})
        if not self.journal.batching:
            self._compact()

    @contextlib.contextmanager
    def batch(self) -> Iterator[None]:
        """``with store.batch():`` record the conditions inside with one journal fsync."""
        with self.journal.batch():
            yield
        self._compact()

    def _compact(self) -> None:
        if self.journal.count >= max(1, int(len(self.manifest["order"]) * COMPACT_FRACTION)):
            self.flush()

    def flush(self) -> None:
        """Write the manifest with everything recorded, then empty the journal."""
        if not self.exists:
            return
        self._write_manifest()
        self.journal.clear()

    def _write_manifest(self) -> None:
        text = manifest_text(self.manifest, self._lines)
        write_bytes(self.root / MANIFEST, text.encode("utf-8"))

    def _replay(self) -> None:
        """Apply the journal's records to the manifest (a torn or foreign line is skipped, its
        condition then runs again)."""
        self.journal.replay(self.manifest["conditions"], _read_json_bytes)

    # ------------------------------------------------------------------ reading
    def load(self, label: str, data: bytes | None = None) -> xr.Dataset:
        """The stored Dataset of a finished condition, fully in memory, parsed from ``data``
        (bytes of :meth:`load_bytes`) or from the file read and checked here. Raises
        :class:`StoreError` if they are not the ones recorded or do not parse (the condition
        is then marked for recomputation, :attr:`problems`)."""
        ds, problem = parse_condition(self.load_bytes(label) if data is None else data)
        if ds is None:
            self._reject(label, problem)
        return ds

    def load_bytes(self, label: str) -> bytes:
        """The bytes of a finished condition's file, checked (size, SHA-256, NetCDF-3), else
        :class:`StoreError` as :meth:`load`."""
        data, problem = checked_bytes(
            self.files, _relative(label), self.manifest["conditions"][label]
        )
        if data is None:
            self._reject(label, problem)
        return data

    def _reject(self, label: str, problem: str) -> NoReturn:
        self.problems[label] = problem
        fields = {"status": "failed", "error": f"{problem}; rerun to recompute it"}
        if self._lock is not None and self._lock.held:
            self._set(label, **fields)
        else:  # a reader without the lock changes nothing on disk
            self.manifest["conditions"][label].update(fields)
        raise StoreError(f"condition {label}: {problem}")

    def done_labels(self) -> list[str]:
        """Finished conditions in sweep order."""
        return [k for k in self.manifest["order"] if self.status(k) == "done"]

    @contextlib.contextmanager
    def locked(self) -> Iterator[SweepStore]:
        """``with store.locked():`` — :meth:`lock` … :meth:`unlock`."""
        self.lock()
        try:
            yield self
        finally:
            self.unlock()
