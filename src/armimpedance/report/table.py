"""The flat CSV view of a results Dataset: one row per ``condition``, one column per number.

The one place where a Dataset becomes a table: ``impedance.csv`` (:mod:`.store`), a sweep's
``sweep.csv`` and ``compare-engines``' ``engines.csv`` are all written here. A per-condition
scalar is a column of its own name, a (condition, row, col) matrix four columns
``NAME_xx``, ``NAME_xy``, ``NAME_yx``, ``NAME_yy`` (row label first). The CSV is a view of the
Dataset, never a second source of truth: floats are written with ``repr``, the shortest text
that reads back to the same double.
"""

from __future__ import annotations

import csv
import io
import os
from collections.abc import Mapping
from pathlib import Path
from typing import TextIO

import numpy as np
import pandas as pd
import xarray as xr

from armimpedance.report.schema import COL, CONDITION, CSV_COLUMNS, CSV_STANDARD_EXTRA, ROW, XY

#: The leading columns, in this order, whenever the Dataset has them (the results contract).
LEADING_COLUMNS: tuple[str, ...] = (*CSV_COLUMNS, *CSV_STANDARD_EXTRA)


def flat_columns(ds: xr.Dataset) -> dict[str, np.ndarray]:
    """The columns of the CSV view of ``ds``, in order.

    ``condition`` first, then those of :data:`LEADING_COLUMNS` that ``ds`` has, then every
    other per-condition variable or non-dimension coordinate in Dataset order. Variables with
    other dimensions (the raw signals) are not part of the table. Raises ``ValueError`` if two
    variables map to the same column.
    """
    found: dict[str, np.ndarray] = {}
    names = [*ds.data_vars, *(c for c in ds.coords if c not in ds.dims)]
    for name in map(str, names):
        var = ds[name]
        if var.dims == (CONDITION,):
            _add(found, name, var.values)
        elif set(var.dims) == {CONDITION, ROW, COL} and var.ndim == 3:
            for r in XY:
                for c in XY:
                    _add(found, f"{name}_{r}{c}", var.sel({ROW: r, COL: c}).values)
    found[CONDITION] = ds[CONDITION].values.astype(str)
    ordered = {k: found[k] for k in (CONDITION, *LEADING_COLUMNS) if k in found}
    ordered.update((k, v) for k, v in found.items() if k not in ordered)
    return ordered


def dataset_to_frame(ds: xr.Dataset) -> pd.DataFrame:
    """The CSV view of ``ds`` as a DataFrame (:func:`flat_columns`; units those of ``ds``)."""
    return pd.DataFrame(flat_columns(ds))


def csv_bytes(columns: Mapping[str, np.ndarray]) -> bytes:
    """``columns`` (name → one value per row) as the bytes of a UTF-8 CSV file."""
    text = io.StringIO(newline="")
    writer = csv.writer(text, lineterminator="\n")
    writer.writerow(columns)
    for row in zip(*columns.values(), strict=True):
        writer.writerow([_format(v) for v in row])
    return text.getvalue().encode("utf-8")


def write_csv(columns: Mapping[str, np.ndarray], path: str | os.PathLike[str]) -> Path:
    """Write ``columns`` (:func:`csv_bytes`) to ``path`` and return the path.

    Writes ``path`` directly: callers stage it with :func:`armimpedance.report.atomic.staged`
    (alone, or together with the files it belongs with).
    """
    Path(path).write_bytes(csv_bytes(columns))
    return Path(path)


def write_csv_rows(columns: Mapping[str, np.ndarray], f: TextIO, *, header: bool) -> None:
    """Append ``columns``' rows (after their header, if ``header``) to the open text file
    ``f`` (opened with ``newline=""``): a CSV written in parts is the one :func:`write_csv`
    writes at once."""
    writer = csv.writer(f, lineterminator="\n")
    if header:
        writer.writerow(columns)
    for row in zip(*columns.values(), strict=True):
        writer.writerow([_format(v) for v in row])


def _add(found: dict[str, np.ndarray], column: str, values: np.ndarray) -> None:
    if column in found:
        raise ValueError(f"two variables map to the CSV column {column!r}; rename one")
    found[column] = values


def _format(value: object) -> str:
    if isinstance(value, float | np.floating):
        return repr(float(value))
    if isinstance(value, np.generic):
        return str(value.item())
    return str(value)
