"""One finished condition's file: its bytes made once, stored atomically, read back only
after its checks."""

from __future__ import annotations

import hashlib
import io
from typing import TYPE_CHECKING, Any

import xarray as xr

if TYPE_CHECKING:
    from armimpedance.sweep.location import ConditionFiles

#: Per-condition files are NetCDF-3 written by SciPy: 7 ms per condition against 160 ms with
#: h5netcdf (38 variables), and the client writes them while the workers compute on the same
#: cores. NetCDF-3 has no 64-bit integers; the only integer variables are 0/1 flags.
CONDITION_ENGINE = "scipy"
#: Largest condition file read, bytes.
MAX_CONDITION_BYTES = 2**30
_NETCDF3 = (b"CDF\x01", b"CDF\x02")


def condition_bytes(ds: xr.Dataset) -> bytes:
    """The condition file of ``ds``: NetCDF-3 bytes (the same bits wherever they are made:
    the client, or the worker that measured it)."""
    import dask

    # xarray asks dask for its scheduler; on a dask worker the default answer is the worker's
    # client, which sends the scheduler a "worker-get-client" event each time: one message
    # per condition to the scheduler, for data that is in memory anyway.
    with dask.config.set(scheduler="synchronous"):
        return bytes(ds.to_netcdf(engine=CONDITION_ENGINE))


def check_condition_bytes(data: bytes, entry: dict[str, Any], *, parse: bool = True) -> str:
    """ "" if ``data`` are the bytes manifest ``entry`` recorded (size, SHA-256, NetCDF-3),
    else what is wrong with them."""
    if len(data) > MAX_CONDITION_BYTES:
        return f"its file is larger than {MAX_CONDITION_BYTES} bytes"
    if entry.get("bytes") is not None and len(data) != entry["bytes"]:
        return f"its file has {len(data)} bytes, not the {entry['bytes']} written (truncated?)"
    if entry.get("sha256") not in (None, hashlib.sha256(data).hexdigest()):
        return "its file changed after it was written (SHA-256 differs)"
    if parse and not data.startswith(_NETCDF3):
        return "its file is not a NetCDF-3 file"
    return ""


def checked_bytes(
    files: ConditionFiles, rel: str, entry: dict[str, Any]
) -> tuple[bytes | None, str]:
    """The bytes of the file ``rel`` in ``files`` and "", or None and what is wrong with the
    file (not a regular file, not the size or SHA-256 of manifest ``entry``, not NetCDF-3)."""
    data = files.read(rel, MAX_CONDITION_BYTES)
    if data is None:
        return None, "its file is missing or not a regular file"
    problem = check_condition_bytes(data, entry)
    return (None, problem) if problem else (data, "")


def parse_condition(data: bytes) -> tuple[xr.Dataset | None, str]:
    """The Dataset of checked condition bytes ``data`` fully in memory and "", or None and
    why they cannot be read."""
    try:
        with xr.open_dataset(
            io.BytesIO(data), engine=CONDITION_ENGINE, decode_timedelta=False
        ) as f:
            return f.load(), ""
    except Exception as exc:  # a file that passed the checks but does not parse
        return None, f"its file cannot be read ({type(exc).__name__}: {exc})"


def read_condition(
    files: ConditionFiles, rel: str, entry: dict[str, Any]
) -> tuple[xr.Dataset | None, str]:
    """The Dataset of the file ``rel`` in ``files`` fully in memory and "", or None and what is
    wrong with the file (:func:`checked_bytes`, :func:`parse_condition`)."""
    data, problem = checked_bytes(files, rel, entry)
    return (None, problem) if data is None else parse_condition(data)
