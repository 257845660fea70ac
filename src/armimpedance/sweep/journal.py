"""The sweep journal: one JSON line per condition that ended since the manifest was written.

Lines are appended and fsync'd; within :meth:`Journal.batch` (the conditions the client
receives together) they are appended with one write and one fsync at the end of the batch, so
the cost of recording stays far below a millisecond per condition when thousands finish per
second. A line is written only after the condition's file is durable (the worker or the
client wrote it atomically first), so a kill between the two loses at most the line: the
condition is then recomputed to the same bits. Replaying skips a torn or foreign line.
"""

from __future__ import annotations

import contextlib
import json
import os
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from armimpedance.sweep.manifest import _Record, relative


class Journal:
    """The journal file at ``path``; :attr:`count` lines written or replayed since the
    manifest last folded them in."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.count = 0
        self._pending: list[str] | None = None

    @property
    def batching(self) -> bool:
        """Whether lines are being held for the end of a :meth:`batch`."""
        return self._pending is not None

    def append(self, record: dict[str, Any]) -> None:
        """Record one condition's new fields (now, or at the end of the current batch)."""
        line = json.dumps(record, separators=(",", ":"))
        if self._pending is not None:
            self._pending.append(line)
        else:
            self._write([line])

    @contextlib.contextmanager
    def batch(self) -> Iterator[None]:
        """Hold the lines appended inside, then write them with one fsync (also when the
        block raises: what was recorded stays recorded)."""
        self._pending = []
        try:
            yield
        finally:
            lines, self._pending = self._pending, None
            if lines:
                self._write(lines)

    def _write(self, lines: list[str]) -> None:
        with open(self.path, "a", encoding="utf-8") as f:
            f.write("".join(line + "\n" for line in lines))
            f.flush()
            os.fsync(f.fileno())
        self.count += len(lines)

    def clear(self) -> None:
        """Remove the journal (its lines are in the manifest now)."""
        with contextlib.suppress(FileNotFoundError):
            self.path.unlink()
        self.count = 0

    def replay(self, known: dict[str, dict[str, Any]], read: Callable[[Path], bytes]) -> None:
        """Apply the journal's records to the manifest's ``known`` conditions (``read``: the
        bounded reader of the store's JSON files)."""
        self.count = 0
        if not (self.path.exists() or self.path.is_symlink()):
            return
        for line in read(self.path).decode("utf-8", "replace").splitlines():
            try:
                record = _Record.model_validate(json.loads(line)).model_dump(exclude_unset=True)
            except (ValueError, RecursionError):
                continue  # the last line of a killed run, or not ours
            label = record["label"]
            if label in known and record.get("file") in (None, relative(label)):
                known[label].update(record)
                self.count += 1
