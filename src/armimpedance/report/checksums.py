"""Checksums of a run's result files: ``impedance.sha256`` beside ``impedance.nc``.

The file is in ``sha256sum`` format (``<hex>  <name>``, one line per file), so
``sha256sum -c impedance.sha256`` checks a results directory without the package. It is
written with the results (:func:`~armimpedance.report.store.write_results`, from the bytes
written) and checked by every reader of them
(:func:`~armimpedance.report.store.read_results`): a file that changed after it was written —
one flipped bit, a CSV edited in a spreadsheet — is named, not published. A checksum file is
read as untrusted text: at most :data:`MAX_BYTES`, lines of the one format, known names only.
"""

from __future__ import annotations

import hashlib
import re
from collections.abc import Mapping
from pathlib import Path
from typing import IO

from armimpedance.errors import StoreError
from armimpedance.input_files import read_input_file

CHECKSUM_NAME = "impedance.sha256"
#: Largest checksum file read (a few lines are expected).
MAX_BYTES = 4096
_LINE = re.compile(r"([0-9a-f]{64}) [ *]([A-Za-z0-9._-]{1,64})")


def sha256(source: Path | IO[bytes] | bytes | memoryview) -> str:
    """The SHA-256 (hex) of the file at ``source`` (a path or an open binary file, read from
    where it stands to its end, in blocks), or of the bytes ``source``."""
    if isinstance(source, bytes | memoryview):
        return hashlib.sha256(source).hexdigest()
    h = hashlib.sha256()
    if isinstance(source, Path):
        with source.open("rb") as f:
            return sha256(f)
    for block in iter(lambda: source.read(1 << 20), b""):
        h.update(block)
    return h.hexdigest()


def checksum_text(files: Mapping[str, Path | bytes | memoryview]) -> str:
    """The checksum file's text for ``files`` (final name → the file holding its bytes, or
    the bytes)."""
    return "".join(f"{sha256(source)}  {name}\n" for name, source in files.items())


def read_checksums(directory: Path) -> dict[str, str] | None:
    """File name → SHA-256 from ``directory``'s checksum file; None if there is none (results
    written before checksums). Raises :class:`StoreError` for a file that is not one."""
    path = directory / CHECKSUM_NAME
    if not path.exists() and not path.is_symlink():
        return None
    data = read_input_file(
        path, "checksum file", StoreError, hint="restore it or rerun", limit=MAX_BYTES, links=False
    )
    sums: dict[str, str] = {}
    for number, line in enumerate(data.decode("ascii", "replace").splitlines(), 1):
        match = _LINE.fullmatch(line)
        if match is None:
            raise StoreError(
                f"{path} line {number} is not '<sha256>  <file name>'; results write it so "
                "(restore it or rerun)"
            )
        sums[match.group(2)] = match.group(1)
    return sums


def unverified_warning(directory: Path) -> str | None:
    """The warning for results in ``directory`` that have no checksum file (written before
    checksums, or it was removed); None when they have one."""
    if read_checksums(directory) is not None:
        return None
    return (
        f"{directory} has no {CHECKSUM_NAME} (results written before checksums, or it was "
        "removed): a change to impedance.nc cannot be detected"
    )


def verify(directory: Path, name: str, sums: dict[str, str] | None, actual: str) -> None:
    """Raise :class:`StoreError` naming ``directory/name`` if its SHA-256 ``actual`` is not the
    one ``sums`` recorded (nothing recorded for it: nothing to check)."""
    expected = (sums or {}).get(name)
    if expected is not None and actual != expected:
        raise StoreError(
            f"{directory / name} changed after it was written (its SHA-256 is not the one in "
            f"{CHECKSUM_NAME}); its numbers cannot be trusted: restore the file or rerun"
        )
