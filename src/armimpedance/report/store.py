"""Results storage: ``impedance.nc`` (the Dataset) and ``impedance.csv`` (its flat view,
:mod:`.table`), with their SHA-256 in ``impedance.sha256`` (:mod:`.checksums`).

All are data only (never pickle), written atomically, and never silently overwritten; reading
checks the checksums.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import xarray as xr

from armimpedance.errors import StoreError
from armimpedance.report.atomic import write_all
from armimpedance.report.checksums import (
    CHECKSUM_NAME,
    checksum_text,
    read_checksums,
    sha256,
    verify,
)
from armimpedance.report.schema import validate_dataset, validate_sweep
from armimpedance.report.table import csv_bytes, flat_columns
from armimpedance.report.untrusted import read_netcdf4

CSV_NAME = "impedance.csv"
NETCDF_NAME = "impedance.nc"
#: The NetCDF writer of every NetCDF-4 file the package writes (results, sweep.nc).
NETCDF_ENGINE = "h5netcdf"
#: A posture or variant label read back from a file: what the config allows it to be.
LABEL_PATTERN = re.compile(r"[A-Za-z0-9][A-Za-z0-9_-]{0,63}")


def write_results(
    ds: xr.Dataset, out_dir: str | os.PathLike[str], *, overwrite: bool = False
) -> dict[str, Path]:
    """Write ``impedance.csv``, ``impedance.nc`` and their checksums ``impedance.sha256`` into
    ``out_dir`` atomically.

    The files are made in memory, written as temporaries beside their final names with
    ``os.write`` and renamed only after all were written
    (:func:`~armimpedance.report.atomic.write_all`), so a failure — a full disk: ``OSError``
    naming the file — leaves the previous files (or none) in place. The checksums are of the
    bytes written.

    Returns:
        ``{"csv": path, "netcdf": path, "checksums": path}``.

    Raises:
        ValueError: ``ds`` does not follow the schema.
        FileExistsError: a result file exists and ``overwrite`` is false (checked before
            anything is written).
    """
    validate_dataset(ds)
    columns = flat_columns(ds)
    out = Path(out_dir)
    paths = {"csv": out / CSV_NAME, "netcdf": out / NETCDF_NAME}
    existing = [str(p) for p in paths.values() if p.exists()]
    if existing and not overwrite:
        raise FileExistsError(
            f"results already exist: {', '.join(existing)}; "
            "pass --overwrite to replace them or choose another --out directory"
        )
    # Serialised in memory, written by Python: a full disk is one OSError naming the file.
    data = {CSV_NAME: csv_bytes(columns), NETCDF_NAME: netcdf_bytes(ds)}
    out.mkdir(parents=True, exist_ok=True)
    sums = out / CHECKSUM_NAME
    write_all(
        {
            paths["csv"]: data[CSV_NAME],
            paths["netcdf"]: data[NETCDF_NAME],
            sums: checksum_text(data).encode("ascii"),
        }
    )
    return {**paths, "checksums": sums}


def read_results(out_dir: str | os.PathLike[str]) -> xr.Dataset:
    """Load ``out_dir/impedance.nc`` (or a ``.nc`` path) fully into memory and close the file.

    The file may come from anyone: it is checked before it is read
    (:func:`~armimpedance.report.untrusted.read_netcdf4`: nothing stored outside it), and what
    it holds against the results schema. Where the directory has ``impedance.sha256``, the file
    read and the CSV beside it must have the SHA-256 recorded there (:mod:`.checksums`).
    Raises :class:`~armimpedance.errors.StoreError` with one line otherwise.
    """
    path = Path(out_dir)
    if path.is_dir() or path.suffix != ".nc":
        path = path / NETCDF_NAME
    if not path.is_file():
        raise FileNotFoundError(f"no results file {path}")
    sums = read_checksums(path.parent)
    csv = path.parent / CSV_NAME
    if sums is not None and CSV_NAME in sums and csv.is_file():
        verify(path.parent, CSV_NAME, sums, sha256(csv))
    ds = read_netcdf4(
        path,
        engine=NETCDF_ENGINE,
        check_digest=lambda digest: verify(path.parent, path.name, sums, digest),
    )
    try:
        validate_dataset(ds)
    except (ValueError, KeyError) as exc:
        raise StoreError(f"{path} is not a results file of armimpedance: {exc}") from exc
    return ds


def read_sweep(path: str | os.PathLike[str]) -> xr.Dataset:
    """A finished sweep's ``sweep.nc`` fully in memory, checked like :func:`read_results`: its
    posture and variant labels to be names (they title figures and name files), then against
    the sweep schema (:func:`~armimpedance.report.schema.validate_sweep`)."""
    p = Path(path)
    ds = read_netcdf4(p, engine=NETCDF_ENGINE)
    for name in ("posture", "variant"):
        if name not in ds.variables or "condition" not in ds.dims:
            raise StoreError(f"{p} is not a sweep's results file (no {name!r} per condition)")
        for value in ds[name].values.astype(str).ravel():
            if not LABEL_PATTERN.fullmatch(value):
                raise StoreError(
                    f"{p} is refused: {name} {value[:80]!r} is not a name (letters, digits, "
                    "'_' and '-', at most 64)"
                )
    try:
        validate_sweep(ds)
    except (ValueError, KeyError) as exc:
        raise StoreError(f"{p} is not a sweep's results file of armimpedance: {exc}") from exc
    return ds


def netcdf_bytes(ds: xr.Dataset) -> bytes | memoryview:
    """``ds`` as the bytes of a NetCDF-4 file (:data:`NETCDF_ENGINE`), made in memory (not
    copied again): libhdf5 never writes to a disk that may be full (it crashes the process
    when a write fails there)."""
    return _netcdf_ready(ds).to_netcdf(engine=NETCDF_ENGINE)


def _netcdf_ready(ds: xr.Dataset) -> xr.Dataset:
    """A copy whose object-dtype text variables are fixed-width unicode, which h5netcdf stores."""
    out = ds.copy()
    for name in list(out.variables):
        var = out[name]
        if var.dtype.kind == "O":
            text = var.astype(str)
            out = (
                out.assign_coords({name: text}) if name in out.coords else out.assign({name: text})
            )
    return out
