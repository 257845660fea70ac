"""A chunk of checked condition files → one flat Dataset, decoded once for the chunk.

Opening each NetCDF-3 condition file with xarray costs ≈ 8–20 ms (a backend, lazy arrays, CF
decoding of ≈ 50 variables, then a concat of hundreds of one-condition Datasets), which made
the streamed combine ≈ 20 ms per condition. Here each file's bytes (already checked: size,
SHA-256, NetCDF-3) are parsed with SciPy's NetCDF-3 reader, the raw variables of the chunk
are stacked into preallocated arrays along ``condition``, and xarray decodes the stack once
(:func:`xarray.decode_cf`, the same decoding ``open_dataset`` applies to each file). The
result is the Dataset :func:`~armimpedance.sweep.combine.combine` makes of the files opened one
by one (tested). Files whose layout differs from the chunk's first one (other variables,
dims, attributes or types; values that should be shared but are not) are not stacked: the
chunk is then read file by file as before, which gives the same result or the same error.
"""

from __future__ import annotations

import io
import pickle
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import xarray as xr
from scipy.io import netcdf_file

from armimpedance.sweep.combine import combine


class _Mismatch(Exception):
    """The chunk's files are not of one layout (read them one by one)."""


def _text(value: Any) -> Any:
    # what xarray's SciPy backend does to attributes (_FillValue kept as it is)
    return value.decode("utf-8", "replace") if isinstance(value, bytes) else value


def raw_condition(data: bytes) -> dict[str, Any]:
    """The raw (undecoded) content of one condition file's NetCDF-3 ``data``: global
    attributes and, per variable, (dims, native-endian array, attributes)."""
    with netcdf_file(io.BytesIO(data), "r", mmap=False) as f:
        variables = {}
        for name, var in f.variables.items():
            attrs = {k: v if k == "_FillValue" else _text(v) for k, v in var._attributes.items()}
            values = np.asarray(var.data)
            native = values.astype(values.dtype.newbyteorder("="), copy=True)
            variables[name] = (tuple(var.dimensions), native, attrs)
        # types and attributes in one string: files whose strings are equal agree on them
        meta = pickle.dumps([(n, v[1].dtype.str, v[2]) for n, v in variables.items()])
        attrs = {k: _text(v) for k, v in f._attributes.items()}
        return {"attrs": attrs, "variables": variables, "meta": meta}


def _same_value(x: Any, y: Any) -> bool:
    if isinstance(x, str) or isinstance(y, str):
        return type(x) is type(y) and x == y
    a, b = np.asarray(x), np.asarray(y)
    nan = a.dtype.kind in "fc"
    return a.dtype == b.dtype and a.shape == b.shape and np.array_equal(a, b, equal_nan=nan)


def _same_attrs(a: dict[str, Any], b: dict[str, Any]) -> bool:
    return a.keys() == b.keys() and all(_same_value(a[k], b[k]) for k in a)


def _stacked(raws: Sequence[dict[str, Any]]) -> xr.Dataset:
    """The raw variables of ``raws`` stacked along ``condition`` (text padded with NUL to the
    widest, which the decoding strips), undecoded; :class:`_Mismatch` if their layouts differ."""
    first = raws[0]["variables"]
    if any(raw["variables"].keys() != first.keys() for raw in raws):
        raise _Mismatch("variables")
    same_meta = all(raw["meta"] == raws[0]["meta"] for raw in raws)
    out: dict[str, xr.Variable] = {}
    for name, (dims, values, attrs) in first.items():
        parts = [raw["variables"][name] for raw in raws]
        if not same_meta and any(
            p[1].dtype != values.dtype or not _same_attrs(p[2], attrs) for p in parts
        ):
            raise _Mismatch(name)
        if not (dims and dims[0] == "condition"):  # the same in every file (concat "minimal")
            if any(p[0] != dims or not np.array_equal(p[1], values) for p in parts):
                raise _Mismatch(name)
            out[name] = xr.Variable(dims, values, attrs)
            continue
        char = values.dtype == np.dtype("S1") and len(dims) >= 2
        keep = -1 if char else len(dims)  # a text variable's last dim is its width
        for d, v, _ in parts:
            same = d[:keep] == dims[:keep] and v.shape[:keep] == values.shape[:keep]
            if not same or v.ndim != values.ndim or v.shape[0] != 1:
                raise _Mismatch(name)
        shape = (len(parts), *values.shape[1:])
        if char:
            shape = (*shape[:-1], max(v.shape[-1] for _, v, _ in parts))
            dims = (*dims[:-1], f"string{shape[-1]}")
        stack = np.zeros(shape, dtype=values.dtype)
        for i, (_, v, _) in enumerate(parts):
            if char:
                stack[i, ..., : v.shape[-1]] = v[0]
            else:
                stack[i] = v[0]
        out[name] = xr.Variable(dims, stack, attrs)
    return xr.Dataset(out, attrs=raws[0]["attrs"])


def combine_raw(datas: Sequence[bytes], fallback: Callable[[], list[xr.Dataset]]) -> xr.Dataset:
    """The flat Dataset of the checked condition files ``datas`` (in order), as
    :func:`combine` makes of them opened one by one (``fallback()``: those Datasets, the path
    taken when the files are not of one layout or do not decode together). Its attributes
    are the first file's; no encoding is kept."""
    try:
        flat = xr.decode_cf(_stacked([raw_condition(d) for d in datas]), decode_timedelta=False)
    except Exception:  # any difference: the file-by-file path decides (same result or error)
        parts = fallback()
        return combine(parts, attrs=dict(parts[0].attrs)) if parts else xr.Dataset()
    flat = flat.drop_encoding()
    # xarray's order: the data variables, then the coordinates (each in the file's order)
    data = {n: flat.variables[n] for n in flat.data_vars}
    coords = {n: flat.variables[n] for n in flat.coords}
    return xr.Dataset(data, coords=coords, attrs=flat.attrs)
