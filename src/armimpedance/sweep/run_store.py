"""A run's postures kept as each one finishes: the sweep's store, in ``DIR/postures/``.

``armimpedance run --out DIR`` records every measured posture in ``DIR/postures`` before its
progress line is printed, with the sweep store's machinery (:class:`~.store.SweepStore`:
``manifest.json``, ``journal.jsonl``, ``config.toml``, ``conditions/<label>.nc`` written
atomically with its size and SHA-256, checked again when read). An interrupted, crashed or
full-disk run therefore keeps what it finished, and the same command resumes it, measuring
only the postures not stored. The results (``impedance.nc``) are always combined from the
stored files, so they are the same bytes whether the run was resumed or not; once they are
written the store is removed (``impedance.nc`` holds everything it held).

A store is resumed only by a run whose numbers it can hold: the same configuration (less
``[run]``, ``[human]``, ``[sweep]``, which change no measured number), the same postures
(label, target, line) and the same package versions (:func:`run_identity`). Any other is
refused in one line naming what differs; ``--overwrite`` discards it and starts again.
"""

from __future__ import annotations

import contextlib
import shutil
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import xarray as xr

from armimpedance.config import Config, config_to_toml
from armimpedance.errors import ConfigError, StoreError
from armimpedance.sweep.combine import combine
from armimpedance.sweep.conditions import Condition
from armimpedance.sweep.dataset import measurements_to_dataset, package_versions
from armimpedance.sweep.manifest import MANIFEST, differences, identity_id, validated_manifest
from armimpedance.sweep.postures import PostureSpec
from armimpedance.sweep.runner import Measured, failed_attr
from armimpedance.sweep.store import SweepStore

#: The store's directory inside the run's output directory.
POSTURES_DIR = "postures"
#: Sections of the configuration that change no number of a run.
_NOT_NUMBERS = {"run": True, "human": True, "sweep": True, "postures": True}


def run_identity(cfg: Config, specs: Sequence[PostureSpec]) -> dict[str, Any]:
    """What a run's numbers depend on, as JSON-ready data: ``cfg`` without the sections that
    change none, the postures as measured (label, x, y in m, line), the package versions."""
    ident = cfg.model_dump(mode="json", exclude=_NOT_NUMBERS)
    ident["postures"] = [[s.label, s.x, s.y, s.line] for s in specs]
    ident["versions"] = package_versions()
    return ident


class PostureStore:
    """The postures of one run kept in ``out/postures`` (module docstring).

    :meth:`open` reads (or plans) the store and writes nothing; :meth:`begin` makes it and
    holds its lock; :meth:`put` keeps one measured posture; :meth:`dataset` combines the
    stored ones into the results; :meth:`remove` deletes the store once they are written.
    """

    def __init__(self, root: Path, cfg: Config, specs: Sequence[PostureSpec]) -> None:
        self.root = root
        self.cfg = cfg
        self.specs = list(specs)
        self._conditions = [
            Condition(
                label=s.label,
                posture=s.label,
                x=s.x,
                y=s.y,
                level=cfg.hold.activation_floor,
                variant="run",
                line=s.line,
            )
            for s in self.specs
        ]
        self._identity = run_identity(cfg, self.specs)
        self._toml = config_to_toml(cfg)
        self.store = SweepStore.open(root, cfg, self._conditions, identity=self._identity)
        #: Postures whose stored file was not the one written, and why (measured again).
        self.problems: dict[str, str] = {}

    @classmethod
    def open(
        cls, out_dir: Path, cfg: Config, specs: Sequence[PostureSpec], *, overwrite: bool
    ) -> PostureStore:
        """The store of ``out_dir`` for a run of ``cfg`` over ``specs``.

        One left by another run (another configuration, other postures, other versions, or
        not a store) is refused with :class:`ConfigError` naming what differs, or with
        ``overwrite`` removed.
        """
        root = out_dir / POSTURES_DIR
        problem = _foreign(root, run_identity(cfg, specs))
        if problem and not overwrite:
            raise ConfigError(
                f"{root} holds postures of another run ({problem}); pass --overwrite to "
                "measure them again, or use another --out directory (results are never mixed)"
            )
        if problem:
            discard(root)
        return cls(root, cfg, specs)

    def begin(self) -> list[PostureSpec]:
        """Make the store (or take the lock of the one there, removing a killed run's
        temporary files) and return the postures still to measure, in order."""
        self.store.create(self.cfg)
        self.store.lock()
        todo = {c.label for c in self.store.todo(self._conditions)}
        self.problems = dict(self.store.problems)
        return [s for s in self.specs if s.label in todo]

    @property
    def stored(self) -> int:
        """How many of the run's postures are stored."""
        return sum(self.store.status(s.label) == "done" for s in self.specs)

    def put(self, spec: PostureSpec, measured: Measured) -> None:
        """Keep one measured posture (its one-condition results Dataset, with its wall and
        CPU seconds), written atomically before the store records it."""
        ds = measurements_to_dataset(
            [spec],
            [measured.measurement],
            config_toml=self._toml,
            engine=measured.engine or self.cfg.engine.name,
            model=self.cfg.engine.model,
            extra={"wall_seconds": [measured.seconds], "cpu_seconds": [measured.cpu_seconds]},
        )
        self.store.write_done(spec.label, ds, measured.seconds, measured.cpu_seconds)

    def dataset(self, failed: dict[str, str]) -> xr.Dataset | None:
        """The run's results Dataset (``impedance.nc`` layout) from the stored postures, in
        the run's order, or None if none is stored. ``failed``: label → why, for the postures
        that could not be measured (``attrs["failed"]``). ``created`` is when the store was
        made (the run's start), so a resumed run's results are those of an uninterrupted one.
        """
        labels = [s.label for s in self.specs if self.store.status(s.label) == "done"]
        if not labels:
            return None
        parts = [self.store.load(label) for label in labels]
        attrs = {
            **parts[0].attrs,
            "config": self._toml,
            "created": str(self.store.manifest["created"]),
        }
        ds = combine(parts, attrs=attrs)
        if failed:
            ds.attrs["failed"] = failed_attr(failed)
        return ds

    def close(self) -> None:
        """Record everything in the manifest and give the store's lock up."""
        self.store.unlock()

    def remove(self) -> None:
        """Give the lock up and delete the store (its manifest first: a store half removed is
        no longer one)."""
        self.close()
        discard(self.root)


def _foreign(root: Path, identity: dict[str, Any]) -> str:
    """Empty if ``root`` is absent or a store of a run with ``identity``, else what it is."""
    if not root.exists() and not root.is_symlink():
        return ""
    if root.is_symlink() or not root.is_dir():
        return "it is a link or a file, not a directory"
    manifest = root / MANIFEST
    if not manifest.exists() and not manifest.is_symlink():
        return f"no {MANIFEST}" if any(root.iterdir()) else ""
    try:
        data = validated_manifest(manifest)
    except StoreError as exc:
        return f"its {MANIFEST} cannot be used: {exc}"
    if data["sweep_id"] == identity_id(identity):
        return ""
    keys = differences(data.get("config", {}), identity)
    return f"measured with another configuration; differs in: {', '.join(keys[:8]) or 'unknown'}"


def discard(root: Path) -> None:
    """Remove the store at ``root``: its manifest first, then the rest (a link is removed,
    never followed)."""
    if root.is_symlink() or (root.exists() and not root.is_dir()):
        root.unlink()
        return
    if not root.exists():
        return
    with contextlib.suppress(FileNotFoundError):
        (root / MANIFEST).unlink()
    shutil.rmtree(root, ignore_errors=False)
