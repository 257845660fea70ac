"""A fake condition task for the store tests: a stored-size results Dataset at once, no
simulation. :func:`fake_task` returns a closure, so that dask ships it by value to the worker
processes of the shared cluster (tests/sweep/conftest.py)."""

from __future__ import annotations

import hashlib
import os

import xarray as xr

from armimpedance.report import synthetic_dataset
from armimpedance.sweep.task import ConditionOutcome

CREATED = "2026-12-13T00:00:00+00:00"


def template() -> xr.Dataset:
    """One condition of a synthetic results Dataset, as a sweep stores it."""
    ds = synthetic_dataset(n_x=2, n_y=1, seed=3, n_time=10, created=CREATED)
    ds = ds.drop_vars([v for v in ds.variables if "time" in ds[v].dims])
    return ds.isel(condition=[0])


def fake_dataset(base: xr.Dataset, cond) -> xr.Dataset:  # type: ignore[no-untyped-def]
    """``base`` relabelled as ``cond``, its K scaled by a number drawn from the label."""
    scale = 1 + int(hashlib.sha256(cond.label.encode()).hexdigest()[:6], 16) / 2**24
    return base.assign(
        K=base["K"] * scale,
        posture=("condition", [cond.posture]),
        co_contraction=("condition", [cond.level]),
        variant=("condition", [cond.variant]),
        quality=("condition", ["ok"]),
    ).assign_coords(condition=[cond.label])


def fake_task():  # type: ignore[no-untyped-def]
    """A per-condition task (``Sweep.run(task=…)``) returning :func:`fake_dataset` at once."""
    base = template()

    def task(cond, cfg):  # type: ignore[no-untyped-def]
        ds = fake_dataset(base, cond)
        return ConditionOutcome(cond.label, "done", ds, "", 0.001, 0.001, os.getpid())

    return task
