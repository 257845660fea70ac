"""Running many conditions: the seed protocol, its results Dataset, and sweeps on dask.

The package is also callable: ``armimpedance.sweep(config, out=…, scheduler=…)`` runs a sweep
(see :func:`armimpedance.sweep.outputs.sweep`) and returns an ``xarray.Dataset`` with dims
(posture, co_contraction, variant, row, col). Making the module callable, rather than binding
a function of the same name in ``armimpedance``, keeps ``armimpedance.sweep.<name>`` working.
"""

from __future__ import annotations

import sys
import types
from typing import Any

import xarray as xr

from armimpedance.config import as_config
from armimpedance.sweep.conditions import PRESETS, Condition, sweep_conditions
from armimpedance.sweep.dataset import measurements_to_dataset
from armimpedance.sweep.distributed import Sweep
from armimpedance.sweep.outputs import sweep as run_sweep
from armimpedance.sweep.postures import PostureSpec, parse_postures, seed_postures
from armimpedance.sweep.runner import RunOutcome, outcome_dataset, run_postures

__all__ = [
    "PRESETS",
    "Condition",
    "PostureSpec",
    "RunOutcome",
    "Sweep",
    "measurements_to_dataset",
    "outcome_dataset",
    "parse_postures",
    "run_postures",
    "run_sweep",
    "seed_postures",
    "sweep_conditions",
]


class _CallableModule(types.ModuleType):
    def __call__(self, config: Any = None, *args: Any, **kwargs: Any) -> xr.Dataset:
        """Run a sweep: :func:`armimpedance.sweep.outputs.sweep`, ``config`` a Config, a
        TOML file's path, a mapping of sections or None (:func:`~armimpedance.config.as_config`)."""
        return run_sweep(as_config(config), *args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule
