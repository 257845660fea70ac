"""Atomic file writes: write a temporary file beside the target, fsync it, then rename.

A reader, or a run killed half-way, therefore sees either the old file or the complete new one
under the final name, never a partial file (DESIGN: "Data safety"). Files made in memory (the
NetCDF-4 results, :func:`armimpedance.report.store.netcdf_bytes`) are written with
``os.write`` (:func:`write_all`): libhdf5 crashes the process (SIGSEGV) when its own write fails
for lack of space, where Python raises ``OSError``; a failed write names the final path.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path

#: Pattern of the temporary files, ``.NAME.RANDOM.tmp`` (hidden, so a crash leaves nothing that
#: looks like a result; a user's ``.notes.tmp`` does not match).
TEMP_GLOB = ".?*.?*.tmp"
#: Largest single ``os.write`` (bytes).
_BLOCK = 1 << 24


@contextlib.contextmanager
def staged(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on a clean exit move it to ``path`` atomically.

    The caller writes the whole file to the yielded path. On an exception the temporary file
    is removed and ``path`` is left untouched. Nesting ``staged`` blocks and writing every file
    in the innermost one commits them all only after all were written.
    """
    final = Path(path)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{final.name}.", suffix=".tmp", dir=final.parent)
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        yield tmp
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        # mkstemp makes the file private (0600); results are meant to be read by others.
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, final)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        if exc.filename is None and exc.errno is not None:  # e.g. a full disk: name the file
            raise OSError(exc.errno, exc.strerror, str(final)) from exc
        raise
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    _fsync_dir(final.parent)


def put_bytes(tmp: Path, data: bytes | memoryview) -> None:
    """Write ``data`` into the file ``tmp`` with ``os.write`` (no C library's own I/O: a full
    disk is an ``OSError`` here, never a crash inside it), in blocks."""
    view = memoryview(data).cast("B")
    fd = os.open(tmp, os.O_WRONLY | os.O_TRUNC | getattr(os, "O_NOFOLLOW", 0))
    try:
        done = 0
        while done < len(view):
            done += os.write(fd, view[done : done + _BLOCK])
        os.fsync(fd)  # every file of a set on disk before the first is renamed
    finally:
        os.close(fd)


def write_bytes(path: str | os.PathLike[str], data: bytes | memoryview) -> Path:
    """Write ``data`` to ``path`` atomically and return the path."""
    return write_all({Path(path): data})[0]


def write_all(files: Mapping[Path, bytes | memoryview]) -> list[Path]:
    """Write each file's bytes atomically, renaming them into place only after all were
    written: a failure (a full disk: ``OSError`` naming the file) leaves every previous file
    in place and no temporary behind. Returns the paths."""
    with contextlib.ExitStack() as stack:
        for path, data in files.items():
            put_bytes(stack.enter_context(staged(path)), data)
    return list(files)


def remove_stale(directories: Iterable[Path]) -> int:
    """Remove the temporary files (:data:`TEMP_GLOB`) a killed writer left in ``directories``
    (links and non-files left alone, linked directories not entered); returns how many.

    Only the holder of the directory's lock may call it: another writer's files look the same.
    """
    count = 0
    for d in directories:
        if d.is_dir() and not d.is_symlink():
            for p in d.glob(TEMP_GLOB):
                if p.is_file() and not p.is_symlink():
                    p.unlink(missing_ok=True)
                    count += 1
    return count


def _fsync_dir(directory: Path) -> None:
    # Makes the rename itself durable; not every platform lets a directory be opened.
    with contextlib.suppress(OSError):
        fd = os.open(directory, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
