"""The task graphs a sweep submits to dask, and the one gather of what finished together.

Per condition (``sweep.task_unit = "trial"``, default): a settle task, one task per trial from
its snapshot, and a finish task, which alone sends a result back. ``"condition"`` (or a custom
task): one task per condition, or per ``sweep.conditions_per_task`` conditions
(:mod:`.batched`). With a store, the last task of each stores what it made on the worker as
its :class:`~.delivery.Sink` says.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any

from armimpedance.config import Config
from armimpedance.sweep.batched import batches, run_batch
from armimpedance.sweep.conditions import Condition
from armimpedance.sweep.delivery import Sink, delivered
from armimpedance.sweep.task import (
    ConditionOutcome,
    condition_trial,
    finish_condition,
    run_condition,
    settle_condition,
)

Task = Callable[[Condition, Config], ConditionOutcome]


def _same(value: Any) -> Any:
    """The task whose result is ``value`` (the configuration every condition task takes)."""
    return value


def submit_conditions(
    client: Any, prefix: str, todo: list[Condition], cfg: Config, task: Task, sink: Sink | None
) -> dict[Any, list[Condition]]:
    """Submit every condition of ``todo`` (keys ``prefix-<label>``); future of its
    ConditionOutcome (or of a list of them, ``conditions_per_task`` > 1) → its conditions."""
    retries = cfg.sweep.retries
    keys = [f"{prefix}-{c.label}" for c in todo]
    # The configuration travels once per worker, not with each task: the result of a task
    # (not scattered data, which is lost with the worker holding it; a task is recomputed).
    shared = client.submit(_same, cfg, key=f"{prefix}-config", retries=retries)
    if cfg.sweep.task_unit == "condition" or task is not run_condition:
        # One graph for all (client.map): far cheaper per condition than one submit each.
        fn = task if sink is None else functools.partial(delivered, task, sink)
        per = cfg.sweep.conditions_per_task
        if per > 1:
            groups = batches(todo, per)
            n = len(groups)
            futs = client.map(run_batch, [fn] * n, groups, [shared] * n, [retries] * n,
                              key=[f"{prefix}-{g[0].label}+{len(g)}" for g in groups],
                              retries=retries, pure=False)  # fmt: skip
            return dict(zip(futs, groups, strict=True))
        # pure=False: the keys are given, so dask need not hash every condition for a token
        # (0.09 ms of the client's CPU per condition)
        futs = client.map(fn, todo, [shared] * len(keys), key=keys, retries=retries, pure=False)
        return {f: [c] for f, c in zip(futs, todo, strict=True)}
    n_trials = cfg.protocol.n_directions + 1
    return {
        _submit_trials(client, c, key, shared, sink, retries, n_trials): [c]
        for c, key in zip(todo, keys, strict=True)
    }


def _submit_trials(
    client: Any, cond: Condition, key: str, cfg: Any, sink: Sink | None, retries: int, n: int
) -> Any:
    """settle → one task per trial → finish. Later stages rank higher, so that started
    conditions finish (and are stored) before new ones settle."""
    settled = client.submit(settle_condition, cond, cfg, key=f"{key}-settle", retries=retries)
    trials = [
        client.submit(
            condition_trial, settled, cfg, i, key=f"{key}-t{i}", retries=retries, priority=1
        )
        for i in range(n)
    ]
    last = (finish_condition,) if sink is None else (delivered, finish_condition, sink)
    return client.submit(*last, settled, cfg, *trials, key=key, retries=retries, priority=2)


def gathered(client: Any, batch: list[Any], *, direct: bool) -> dict[str, Any]:
    """Key → result of the finished futures of ``batch``, in one gather; {} if that fails
    (each is then fetched alone, and its own error recorded)."""
    finished = [f for f in batch if f.status == "finished"]
    try:
        return dict(
            zip((f.key for f in finished), client.gather(finished, direct=direct), strict=True)
        )
    except Exception:
        return {}
