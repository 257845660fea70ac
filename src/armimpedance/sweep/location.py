"""Where a sweep's condition files live: the sweep directory, a shared path, or an object store.

By default the files are ``DIR/conditions/<label>.nc`` beside the manifest. ``[sweep]
store_url`` puts them elsewhere: a path every worker mounts (``/shared/x`` or ``file:///shared/x``)
or an fsspec URL (``s3://bucket/prefix``, ``gcs://…``; ``memory://`` in tests), under
``<url>/<sweep id>/conditions/<label>.nc`` (the sweep id keeps sweeps of other configurations
apart; two directories of one sweep would write the same bits). The manifest, journal and lock
stay in ``DIR`` on the client.

A :class:`ConditionFiles` is a small picklable value (the URL or path; the file system is
built in each process), so the workers get it with their tasks and write there themselves
(:mod:`armimpedance.sweep.delivery`). Writes are atomic: a local file is written under a
temporary name, fsync'd and renamed; an object store's put replaces the object at once; other
fsspec file systems get a temporary name and a move. Reads are bounded and never follow links.
"""

from __future__ import annotations

import os
import secrets
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from armimpedance.errors import ConfigError

#: fsspec protocols whose put replaces the object atomically (no partial object is visible).
ATOMIC_PUT = ("s3", "s3a", "gs", "gcs", "abfs", "abfss", "az", "memory")


@dataclass(frozen=True)
class ConditionFiles:
    """The place of a sweep's condition files: ``url`` (an fsspec URL, "" for a local
    directory) or ``path`` (local base directory; the files are ``path/<rel>``)."""

    path: str = ""
    url: str = ""

    @property
    def local(self) -> bool:
        """Whether the files are on a file system this process opens directly."""
        return not self.url

    def describe(self) -> str:
        """The place, as the user wrote it (for messages)."""
        return self.url or self.path

    def local_path(self, rel: str) -> Path:
        """The local path of ``rel`` (only for :attr:`local` places)."""
        return Path(self.path) / rel

    def _target(self, rel: str) -> tuple[Any, str]:
        import fsspec

        protocol, _, rest = self.url.partition("://")
        return fsspec.filesystem(protocol), f"{rest.rstrip('/')}/{rel}"

    # ------------------------------------------------------------------ writing
    def write(self, rel: str, data: bytes) -> None:
        """Put ``data`` at ``rel`` atomically (the directory is made if missing)."""
        if self.local:
            from armimpedance.report.atomic import write_bytes

            write_bytes(self.local_path(rel), data)
            return
        fs, target = self._target(rel)
        protocol = self.url.partition("://")[0]
        if protocol in ATOMIC_PUT:
            fs.pipe_file(target, data)
            return
        parent, _, name = target.rpartition("/")
        tmp = f"{parent}/.{name}.{secrets.token_hex(4)}.tmp"
        fs.pipe_file(tmp, data)
        fs.mv(tmp, target)

    def remove(self, rel: str) -> None:
        """Remove ``rel`` if it is there."""
        if self.local:
            self.local_path(rel).unlink(missing_ok=True)
            return
        fs, target = self._target(rel)
        if fs.exists(target):
            fs.rm_file(target)

    # ------------------------------------------------------------------ reading
    def read(self, rel: str, limit: int) -> bytes | None:
        """The bytes at ``rel`` (at most ``limit`` + 1, so that a larger file shows), or None
        if there is no regular file there (missing, a link, a directory)."""
        if self.local:
            path = self.local_path(rel)
            if path.is_symlink() or not path.is_file():
                return None
            with path.open("rb") as f:
                return f.read(limit + 1)
        fs, target = self._target(rel)
        try:
            with fs.open(target, "rb") as f:
                return bytes(f.read(limit + 1))
        except (FileNotFoundError, IsADirectoryError):
            return None

    def make_dirs(self, rel: str) -> None:
        """Make the directory ``rel`` (object stores have none to make)."""
        if self.local:
            Path(self.local_path(rel)).mkdir(parents=True, exist_ok=True)
            return
        fs, target = self._target(rel)
        fs.makedirs(target, exist_ok=True)


def condition_files(url: str, root: str | os.PathLike[str] | None, sweep_id: str) -> ConditionFiles:
    """The place of the condition files: ``root`` (the sweep directory) when ``url`` is "",
    else ``url/<sweep_id>``. Refused in one line (:class:`ConfigError`) before anything runs:
    a URL whose scheme has no fsspec driver installed (naming what to install), or a store_url
    without a sweep directory."""
    if not url:
        return ConditionFiles(path=str(root) if root is not None else "")
    if root is None:
        raise ConfigError(
            f"[sweep] store_url {url[:120]!r} needs a sweep directory (--out / out=) for the "
            "manifest; give one, or leave store_url out for an in-memory sweep"
        )
    protocol, sep, rest = url.partition("://")
    if not sep:  # a plain path: a shared file system
        return ConditionFiles(path=str(Path(url).absolute() / sweep_id))
    if protocol == "file":
        return ConditionFiles(path=str(Path(rest).absolute() / sweep_id))
    check_driver(protocol, url)
    return ConditionFiles(url=f"{url.rstrip('/')}/{sweep_id}")


def check_driver(protocol: str, url: str) -> None:
    """Raise :class:`ConfigError` unless fsspec has an importable driver for ``protocol``."""
    try:
        import fsspec
    except ImportError:
        raise ConfigError(
            f"[sweep] store_url {url[:120]!r}: fsspec is not installed (pip install fsspec "
            "and the driver of the store, e.g. s3fs or gcsfs)"
        ) from None
    try:
        fsspec.get_filesystem_class(protocol)
    except ImportError as exc:  # fsspec names the package: "Install s3fs to access S3"
        raise ConfigError(
            f"[sweep] store_url {url[:120]!r}: no fsspec driver for {protocol!r} is installed "
            f"({exc}); install it on the client and every worker, or use a shared path"
        ) from None
    except ValueError:
        raise ConfigError(
            f"[sweep] store_url {url[:120]!r}: fsspec knows no protocol {protocol!r}; write "
            "s3://bucket/prefix, gcs://bucket/prefix, or a path every worker mounts"
        ) from None
