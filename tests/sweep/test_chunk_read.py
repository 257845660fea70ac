"""A chunk of condition files read at once (sweep/chunk_read.py): the Dataset is the one the
files opened one by one with xarray and concatenated make, and files of another layout are
read that way instead."""

from __future__ import annotations

import io

import numpy as np
import pytest
import xarray as xr
from tests.sweep.fake_conditions import fake_dataset, template

from armimpedance.config import load_config
from armimpedance.sweep.chunk_read import combine_raw
from armimpedance.sweep.combine import combine
from armimpedance.sweep.condition_file import condition_bytes
from armimpedance.sweep.conditions import sweep_conditions

POINTS = {"kind": "points", "points": [[0.1 + 0.01 * i, 0.3] for i in range(5)]}


def _files() -> list[bytes]:
    """Condition files whose text differs in width and whose numbers hold NaN."""
    base = template()
    out = []
    for i, cond in enumerate(sweep_conditions(load_config(overrides={"sweep.grid": POINTS}))):
        ds = fake_dataset(base, cond).assign(
            quality=("condition", ["ok" if i % 2 else "near-singular: read with care é"]),
            variant=("condition", ["v" * (i + 1)]),
        )
        if i == 3:
            ds["K"][0, 0, 1] = np.nan
        out.append(condition_bytes(ds))
    return out


def _one_by_one(datas: list[bytes]) -> list[xr.Dataset]:
    parts = []
    for data in datas:
        with xr.open_dataset(io.BytesIO(data), engine="scipy", decode_timedelta=False) as f:
            parts.append(f.load())
    return parts


def test_a_chunk_is_the_files_opened_one_by_one_and_concatenated() -> None:
    datas = _files()
    fast = combine_raw(datas, lambda: pytest.fail("the chunk was read file by file"))
    parts = _one_by_one(datas)
    slow = combine(parts, attrs=dict(parts[0].attrs))
    assert fast.identical(slow)
    assert list(fast.variables) == list(slow.variables)
    assert fast["quality"].values[0] == "near-singular: read with care é"
    assert np.isnan(fast["K"].values[3, 0, 1]) and fast["variant"].values[4] == "vvvvv"


def test_files_of_another_layout_are_read_one_by_one() -> None:
    datas = _files()
    ds = xr.open_dataset(io.BytesIO(datas[2]), engine="scipy", decode_timedelta=False).load()
    ds["K"].attrs["units"] = "kN/m"  # an attribute the stack cannot share
    datas[2] = condition_bytes(ds)
    calls: list[int] = []

    def fallback() -> list[xr.Dataset]:
        calls.append(1)
        return _one_by_one(datas)

    got = combine_raw(datas, fallback)
    parts = _one_by_one(datas)
    assert calls == [1] and got.identical(combine(parts, attrs=dict(parts[0].attrs)))
