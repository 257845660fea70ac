"""One finished condition's file: written atomically, read back only after its checks."""

from __future__ import annotations

import hashlib
import io
from pathlib import Path
from typing import Any

import xarray as xr

from armimpedance.report.atomic import write_bytes
from armimpedance.report.checksums import sha256

#: Per-condition files are NetCDF-3 written by SciPy: 7 ms per condition against 160 ms with
#: h5netcdf (38 variables), and the client writes them while the workers compute on the same
#: cores. NetCDF-3 has no 64-bit integers; the only integer variables are 0/1 flags.
CONDITION_ENGINE = "scipy"
#: Largest condition file read, bytes.
MAX_CONDITION_BYTES = 2**30
_NETCDF3 = (b"CDF\x01", b"CDF\x02")


def write_condition(path: Path, ds: xr.Dataset) -> tuple[str, int]:
    """Write ``ds`` atomically to ``path``; its SHA-256 and size in bytes. The file is made in
    memory and written with ``os.write`` (:func:`~armimpedance.report.atomic.write_bytes`): a
    full disk is one ``OSError`` naming ``path``."""
    data = bytes(ds.to_netcdf(engine=CONDITION_ENGINE))
    write_bytes(path, data)
    return sha256(data), len(data)


def read_condition(path: Path, entry: dict[str, Any]) -> tuple[xr.Dataset | None, str]:
    """The Dataset at ``path`` fully in memory and "", or None and what is wrong with the file
    (not a regular file, not the size or SHA-256 of manifest ``entry``, not NetCDF-3, or not
    readable)."""
    problem = ""
    data = b""
    if path.is_symlink() or not path.is_file():
        problem = "its file is missing or not a regular file"
    else:
        with path.open("rb") as f:
            data = f.read(MAX_CONDITION_BYTES + 1)
        if entry.get("bytes") is not None and len(data) != entry["bytes"]:
            problem = f"its file has {len(data)} bytes, not the {entry['bytes']} written"
        elif entry.get("sha256") not in (None, hashlib.sha256(data).hexdigest()):
            problem = "its file changed after it was written (SHA-256 differs)"
        elif not data.startswith(_NETCDF3):
            problem = "its file is not a NetCDF-3 file"
    if not problem:
        try:
            with xr.open_dataset(
                io.BytesIO(data), engine=CONDITION_ENGINE, decode_timedelta=False
            ) as f:
                return f.load(), ""
        except Exception as exc:  # a file that passed the checks but does not parse
            problem = f"its file cannot be read ({type(exc).__name__}: {exc})"
    return None, problem
