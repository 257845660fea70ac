"""Several conditions in one dask task (``[sweep] conditions_per_task``).

The client's and the scheduler's cost is per task (a message each way, a key, a journal
line's share of an fsync): a sweep of 10⁵ short conditions sent one task each spends as much
of the client's CPU on messaging as a worker spends measuring. Grouping ``n`` conditions into
one task divides that cost by ``n``. Inside the task each condition is still its own unit: one
that raises is retried ``retries`` times on the spot and then recorded failed with its error,
and the others go on. A worker that dies takes the whole task with it; dask retries the task
(``retries``) and then every condition in it fails with KilledWorker, as one task would.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import Any

from armimpedance.sweep.conditions import Condition
from armimpedance.sweep.task import ConditionOutcome


def batches(conditions: list[Condition], n: int) -> list[list[Condition]]:
    """``conditions`` in order, ``n`` to a group (the last may be shorter)."""
    if n < 1:
        raise ValueError(f"conditions per task must be ≥ 1, got {n}")
    return [conditions[i : i + n] for i in range(0, len(conditions), n)]


class Outcomes:
    """The outcomes of one task's conditions, in order: one object, not a list, so that dask
    sends it as one pickled frame (a list's items are serialized one by one, each with its
    own header: ≈ 3× the bytes and the time on the worker, the scheduler and the client)."""

    __slots__ = ("items",)

    def __init__(self, items: list[ConditionOutcome]) -> None:
        self.items = items

    def __reduce__(self) -> tuple[Any, ...]:
        return (Outcomes, (self.items,))


def run_batch(
    fn: Callable[[Condition, Any], ConditionOutcome],
    conditions: list[Condition],
    config: Any,
    retries: int,
) -> Outcomes:
    """``fn(condition, config)`` for each of ``conditions`` on this worker, one outcome each
    (:class:`Outcomes`); an exception is retried ``retries`` times, then that condition's
    outcome is "failed" with ``"<Type>: <message>"`` (the text a failed one-condition task
    records)."""
    out = []
    for cond in conditions:
        error = ""
        for _ in range(retries + 1):
            try:
                out.append(fn(cond, config))
                break
            except Exception as exc:  # that condition's failure, not the batch's
                error = f"{type(exc).__name__}: {exc}"
        else:
            out.append(ConditionOutcome(cond.label, "failed", None, error, 0.0, 0.0, os.getpid()))
    return Outcomes(out)
