"""Several conditions in one task (``[sweep] conditions_per_task``): the grouping and what a
task of them returns, without dask (the sweep on a cluster: test_failures, test_sweep)."""

from __future__ import annotations

import pytest

from armimpedance.config import load_config
from armimpedance.errors import ConfigError
from armimpedance.sweep.batched import Outcomes, batches, run_batch
from armimpedance.sweep.conditions import sweep_conditions
from armimpedance.sweep.store import sweep_id
from armimpedance.sweep.submission import submit_conditions
from armimpedance.sweep.task import ConditionOutcome

POINTS = {"kind": "points", "points": [[0.2 + 0.01 * i, 0.3] for i in range(7)]}


def test_groups_keep_the_order_and_the_last_is_shorter() -> None:
    conds = sweep_conditions(load_config(overrides={"sweep.grid": POINTS}))
    groups = batches(conds, 3)
    assert [len(g) for g in groups] == [3, 3, 1]
    assert [c for g in groups for c in g] == conds
    assert batches(conds, 100) == [conds]
    with pytest.raises(ValueError, match="≥ 1"):
        batches(conds, 0)


def test_a_condition_that_raises_is_retried_then_failed_and_the_others_go_on() -> None:
    conds = sweep_conditions(load_config(overrides={"sweep.grid": POINTS}))[:3]
    calls: list[str] = []

    def fn(cond, config):  # type: ignore[no-untyped-def]
        calls.append(cond.label)
        if cond is conds[1]:
            raise RuntimeError("boom")
        return ConditionOutcome(cond.label, "done", None, "", 1.0, 1.0, 0)

    out = run_batch(fn, conds, None, retries=2).items
    assert [o.label for o in out] == [c.label for c in conds]
    assert [o.status for o in out] == ["done", "failed", "done"]
    assert out[1].error == "RuntimeError: boom" and out[1].dataset is None
    assert calls.count(conds[1].label) == 3 and calls.count(conds[0].label) == 1


def test_the_grouping_is_an_execution_choice_and_is_bounded() -> None:
    """A stored sweep resumes with another ``conditions_per_task``; 0 and 10⁵ are refused."""
    base = load_config(overrides={"sweep.grid": POINTS})
    grouped = load_config(overrides={"sweep.grid": POINTS, "sweep.conditions_per_task": 50})
    assert sweep_id(grouped) == sweep_id(base)
    for bad in (0, 100_000):
        with pytest.raises(ConfigError, match="conditions_per_task"):
            load_config(overrides={"sweep.conditions_per_task": bad})


def test_a_task_of_conditions_travels_as_one_frame() -> None:
    """dask serializes a list's items one by one (each its own header and frame); the
    outcomes of a task go as one object: fewer bytes, less CPU on every hop."""
    from distributed.protocol import deserialize, serialize

    conds = sweep_conditions(load_config(overrides={"sweep.grid": POINTS}))

    def fn(cond, config):  # type: ignore[no-untyped-def]
        return ConditionOutcome(cond.label, "done", None, "", 1.0, 1.0, 0, sha256="ab", size=9)

    out = run_batch(fn, conds, None, retries=0)
    chain = ["dask", "msgpack", "pickle"]  # what dask's comms offer
    header, frames = serialize(out, serializers=chain)
    assert len(frames) == 1
    back = deserialize(header, frames, deserializers=chain)
    assert isinstance(back, Outcomes) and back.items == out.items


def test_the_client_does_not_hash_every_condition_to_submit_them() -> None:
    """The keys are given: ``pure=False`` spares dask's token of all the conditions."""
    seen: list[dict] = []  # type: ignore[type-arg]

    class Client:
        def submit(self, *args, **kw):  # type: ignore[no-untyped-def]
            return object()

        def map(self, fn, *its, **kw):  # type: ignore[no-untyped-def]
            seen.append(kw)
            return [object() for _ in its[0]]

    for per in (1, 3):
        cfg = load_config(
            overrides={"sweep.grid": POINTS, "sweep.task_unit": "condition",
                       "sweep.conditions_per_task": per}
        )  # fmt: skip
        conds = sweep_conditions(cfg)
        futs = submit_conditions(Client(), "p", conds, cfg, lambda c, k: None, None)
        assert sum(len(g) for g in futs.values()) == len(conds)
    assert [kw.get("pure") for kw in seen] == [False, False]


def test_a_condition_file_made_on_a_worker_sends_the_scheduler_nothing(cluster: str) -> None:
    """xarray's writer asked dask for its scheduler, which on a worker logged a
    "worker-get-client" event on the scheduler for every condition file made there."""
    from dask.distributed import Client
    from tests.sweep.fake_conditions import template

    from armimpedance.sweep.condition_file import condition_bytes

    with Client(cluster, set_as_default=False) as client:
        before = len(client.get_events("worker-get-client"))
        ds = template()
        made = client.gather(client.map(condition_bytes, [ds] * 4, pure=False))
        assert len(client.get_events("worker-get-client")) == before
    assert made == [condition_bytes(ds)] * 4  # the same bits as on the client
