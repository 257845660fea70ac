"""A finished sweep's derived files, streamed: ``sweep.nc`` and ``sweep.csv`` from the
condition files, in memory bounded whatever the number of conditions.

The condition files are read :data:`CHUNK` at a time, each checked (size, SHA-256) as it is
read (:meth:`~armimpedance.sweep.store.SweepStore.load`); each chunk is combined as the
in-memory path combines everything (:func:`~armimpedance.sweep.combine.combine`) and appended:
the first chunk is written by xarray with ``condition`` an unlimited dimension (HDF5-chunked
along it), the next ones by h5netcdf, which grows that dimension and fills the new rows; the
CSV gets the chunk's rows. The result is the file the in-memory path writes (tested:
identical Datasets read back). NetCDF only: Zarr is not installed with the package.

A sweep of one chunk or less is combined in memory and written as bytes with ``os.write``
(:func:`write_sweep_outputs`): a full disk is one ``OSError`` naming the file, the previous
files left as they were (issue 23). A larger one streams through libhdf5, which can crash on a
full disk, so the free space is checked first against the condition files' total size (the
flat file is smaller than the sum of the condition files it is made of): too little is one
``OSError`` (ENOSPC) naming ``sweep.nc``, before anything is written; the store stays, and the
same command combines once there is room.

The report's maps are drawn from ``sweep.nc`` as read back (:func:`sweep`, the command line).
"""

from __future__ import annotations

import errno
import os
import shutil
from pathlib import Path
from typing import Any

import xarray as xr

from armimpedance.config import Config, as_config
from armimpedance.errors import StoreError
from armimpedance.report.atomic import staged, write_all
from armimpedance.report.store import NETCDF_ENGINE, netcdf_bytes
from armimpedance.report.table import csv_bytes, flat_columns, write_csv_rows
from armimpedance.sweep.chunk_read import combine_raw
from armimpedance.sweep.combine import failures_attr, to_axes
from armimpedance.sweep.distributed import FLAT_CSV, FLAT_NETCDF, Sweep

#: Condition files read and appended at a time (≈ 12 kB each in memory).
CHUNK = 512


def _along(var: xr.Variable) -> bool:
    return bool(var.dims) and var.dims[0] == "condition"


def _first(flat: xr.Dataset, path: Path) -> None:
    encoding = {
        name: {"chunksizes": (CHUNK, *var.shape[1:])}
        for name, var in flat.variables.items()
        if _along(var)
    }
    flat.to_netcdf(path, engine=NETCDF_ENGINE, unlimited_dims=["condition"], encoding=encoding)


def _append(f: Any, flat: xr.Dataset, first: xr.Dataset) -> None:
    """Append the rows of ``flat`` to the open h5netcdf file ``f`` (written from ``first``)."""
    along = {n for n, v in first.variables.items() if _along(v)}
    names = {n for n, v in flat.variables.items() if _along(v)}
    if names != along:
        raise StoreError(
            "the condition files do not hold the same variables (e.g. "
            f"{sorted(names ^ along)[:4]}); they were written by different versions: "
            "rerun the sweep in a new --out directory"
        )
    for name, var in flat.variables.items():
        if name not in along and not var.equals(first.variables[name]):
            raise StoreError(
                f"the condition files disagree on {name!r}, which is the same for every "
                "condition; rerun the sweep in a new --out directory"
            )
    n0 = f.dimensions["condition"].size
    f.resize_dimension("condition", n0 + flat.sizes["condition"])
    for name in along:
        values = flat.variables[name].values
        if values.dtype.kind == "U":  # stored as variable-length text
            values = values.astype(object)
        f.variables[name][n0:] = values


def write_sweep_outputs(flat: xr.Dataset, out: str | os.PathLike[str]) -> dict[str, Path]:
    """Write ``sweep.nc`` and ``sweep.csv`` of ``flat`` beside the store, made in memory and
    renamed into place together (:func:`~armimpedance.report.atomic.write_all`): a full disk
    is one ``OSError`` naming the file, the previous ones and the store left as they were."""
    root = Path(out)
    paths = {"netcdf": root / FLAT_NETCDF, "csv": root / FLAT_CSV}
    write_all({paths["netcdf"]: netcdf_bytes(flat), paths["csv"]: csv_bytes(flat_columns(flat))})
    return paths


def _room_for(plan: Sweep, path: Path) -> None:
    """OSError (ENOSPC) naming ``path`` if the disk has less free space than the condition
    files take (the streamed file's bound, with its CSV)."""
    store = plan.store
    assert store is not None
    entries = store.manifest["conditions"]
    need = sum(int(entries[label].get("bytes") or 0) for label in store.done_labels())
    free = shutil.disk_usage(path.parent).free
    if free < need:
        raise OSError(
            errno.ENOSPC,
            f"{os.strerror(errno.ENOSPC)}: {free} bytes free, the combined files need up to {need}",
            str(path),
        )


def _chunk(plan: Sweep, labels: list[str], attrs: bool) -> xr.Dataset | None:
    """The flat Dataset of the condition files of ``labels`` that pass their checks (None if
    none does), with the sweep's attributes if ``attrs``; each one that fails is left out,
    marked failed for the next run and named in ``plan.notes``."""
    store = plan.store
    assert store is not None
    good: dict[str, bytes] = {}

    def note(label: str) -> None:
        plan.notes.append(f"{label}: {store.problems[label]}; left out, rerun to recompute it")

    for label in labels:
        try:
            good[label] = store.load_bytes(label)
        except StoreError:
            note(label)

    def one_by_one() -> list[xr.Dataset]:
        parts = []
        for label, data in good.items():
            try:
                parts.append(store.load(label, data))
            except StoreError:
                note(label)
        return parts

    if not good:
        return None
    flat = combine_raw(list(good.values()), one_by_one)
    if "condition" not in flat.dims:
        return None
    engine = str(flat.attrs.get("engine", ""))
    flat.attrs = plan.flat_attrs(engine) if attrs else {}
    return flat


def write_streamed(plan: Sweep, *, chunk: int = CHUNK) -> dict[str, Path]:
    """Write ``sweep.nc`` and ``sweep.csv`` of ``plan``'s store (atomically) by streaming its
    finished condition files; return their paths. A file that fails its checks is left out,
    marked failed for the next run and named in ``plan.notes``; with none left,
    :meth:`~armimpedance.sweep.distributed.Sweep.nothing_measured` raises."""
    import h5netcdf

    store = plan.store
    assert store is not None
    root = store.root
    paths = {"netcdf": root / FLAT_NETCDF, "csv": root / FLAT_CSV}
    labels = store.done_labels()
    if len(labels) <= chunk:  # one chunk: in memory anyway, so written as bytes
        flat = _chunk(plan, labels, True)
        if flat is None:
            plan.nothing_measured()
        flat.attrs["failed"] = failures_attr(plan.errors())
        return write_sweep_outputs(flat, root)
    _room_for(plan, paths["netcdf"])
    first: xr.Dataset | None = None
    header: list[str] = []
    with staged(paths["netcdf"]) as nc, staged(paths["csv"]) as csv_path:
        with open(csv_path, "w", newline="", encoding="utf-8") as text:
            for i in range(0, len(labels), chunk):
                flat = _chunk(plan, labels[i : i + chunk], first is None)
                if flat is None:
                    continue
                columns = flat_columns(flat)
                opening = first is None
                if first is None:
                    _first(flat, nc)
                    first, header = flat.isel(condition=slice(0, 0)), list(columns)
                else:
                    if set(columns) != set(header):
                        raise StoreError(
                            "the condition files do not give the same CSV columns (e.g. "
                            f"{sorted(set(columns) ^ set(header))[:4]}); rerun the sweep in a "
                            "new --out directory"
                        )
                    columns = {k: columns[k] for k in header}  # the first chunk's order
                    with h5netcdf.File(nc, "a") as f:
                        _append(f, flat, first)
                write_csv_rows(columns, text, header=opening)
            if first is None:
                plan.nothing_measured()
        with h5netcdf.File(nc, "a") as f:  # files found changed while streaming
            f.attrs["failed"] = failures_attr(plan.errors())
    return paths


def sweep(
    config: Config | str | os.PathLike[str] | None = None,
    *,
    out: str | os.PathLike[str] | None = None,
    scheduler: str | None = None,
    workers: int = 0,
    report: bool = True,
    security: Any = None,
) -> xr.Dataset:
    """Run a sweep and return it as an ``xarray.Dataset`` on the condition axes.

    Args:
        config: a :class:`~armimpedance.config.Config`, a TOML file, or None for defaults.
        out: sweep directory; given, finished conditions are stored there as they end, a rerun
            skips them, and ``sweep.nc``, ``sweep.csv`` (streamed) and ``report.html`` (drawn
            from ``sweep.nc``) are written at the end (with ``report``). None keeps everything
            in memory.
        scheduler: address of a running dask scheduler; None starts a local cluster
            (loopback only, no dashboard), or the batch jobs of the config's ``[cluster]``.
        workers: local worker processes, 0 = one per core.
        security: ``distributed.security.Security`` for a ``tls://`` scheduler.

    Returns:
        dims (``posture``, ``co_contraction``, ``variant``, ``row``, ``col``): fitted K, B, M,
        references, CIs, fit quality; NaN for skipped or failed conditions (listed in
        ``attrs["failed"]``).
    """
    from armimpedance.report.store import read_sweep

    with Sweep(as_config(config), out) as plan:
        plan.run(scheduler=scheduler, workers=workers, security=security, combine=out is None)
        if out is None:
            flat = plan.flat()
        else:
            flat = read_sweep(write_streamed(plan)["netcdf"])
            if report:
                from armimpedance.report.maps import write_sweep_report

                write_sweep_report(flat, out)
    return to_axes(flat, plan.conditions)


__all__ = ["CHUNK", "FLAT_CSV", "FLAT_NETCDF", "sweep", "write_streamed", "write_sweep_outputs"]
