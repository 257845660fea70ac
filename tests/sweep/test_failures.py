"""A task that raises, and one whose worker dies, are retried once, then recorded as failed.

Both task graphs (docs/sweep.md, Execution): one task per condition (a custom ``task``, which
``Sweep.run`` always runs per condition) and the default one task per trial (settle → nine
trials → finish), into which a failure is injected by replacing the trial function the sweep
submits (``sweep.submission.condition_trial``); and several conditions per task. The injected
functions are defined inside the tests, so that dask ships them by value to the worker
processes of the shared cluster (tests/sweep/conftest.py).
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest

from armimpedance.config import load_config
from armimpedance.errors import ComputationError
from armimpedance.sweep import Sweep, submission
from armimpedance.sweep.conditions import sweep_conditions
from armimpedance.sweep.task import run_condition

pytestmark = pytest.mark.slow

OVERRIDES = {
    "sweep.settle_time": 0.5,
    "protocol.duration": 0.6,
    "sweep.grid": {"kind": "points", "points": [[0.23, 0.33], [0.13, 0.33], [0.23, 0.23]]},
}


def _statuses(out: Path) -> dict[str, dict]:
    manifest = json.loads((out / "manifest.json").read_text())
    return {c["posture"]: c for c in manifest["conditions"].values()}


def test_failing_tasks_are_retried_then_recorded_and_the_sweep_goes_on(
    tmp_path: Path, cluster: str
) -> None:
    cfg = load_config(overrides=OVERRIDES)
    attempts = tmp_path / "attempts"
    attempts.mkdir()

    def flaky(cond, config):  # type: ignore[no-untyped-def]
        (attempts / f"{cond.posture}-{os.getpid()}-{len(list(attempts.iterdir()))}").touch()
        if cond.posture == "g001":
            raise RuntimeError("boom")
        if cond.posture == "g002":
            os._exit(3)  # the worker process dies mid-task
        return run_condition(cond, config)

    plan = Sweep(cfg, tmp_path / "out")
    ds = plan.run(scheduler=cluster, task=flaky)
    status = _statuses(tmp_path / "out")
    assert status["g000"]["status"] == "done"
    assert status["g001"]["status"] == "failed" and "RuntimeError: boom" in status["g001"]["error"]
    assert status["g002"]["status"] == "failed" and "KilledWorker" in status["g002"]["error"]
    tries = [p.name.split("-")[0] for p in attempts.iterdir()]
    assert tries.count("g001") == 2 and tries.count("g002") == 2  # one retry each
    assert np.isfinite(ds["K"].sel(posture="g000").values).all()
    assert np.isnan(ds["K"].sel(posture=["g001", "g002"]).values).all()
    # A rerun tries the failed conditions again and leaves the finished one alone.
    assert [c.posture for c in Sweep(cfg, tmp_path / "out").todo] == ["g001", "g002"]


def test_in_a_task_of_several_conditions_a_failing_one_fails_alone(
    tmp_path: Path, cluster: str
) -> None:
    """``conditions_per_task`` = 3, all three conditions in one task: g001 raises every time
    (tried twice, then failed with its error), g002 raises once (its retry succeeds); g000 and
    g002 are done, their numbers those of one task each, and a rerun tries only g001."""
    cfg = load_config(
        overrides={**OVERRIDES, "sweep.task_unit": "condition", "sweep.conditions_per_task": 3}
    )
    attempts = tmp_path / "attempts"
    attempts.mkdir()

    def flaky(cond, config):  # type: ignore[no-untyped-def]
        tried = len(list(attempts.glob(f"{cond.posture}-*")))
        (attempts / f"{cond.posture}-{tried}-{os.getpid()}").touch()
        if cond.posture == "g001" or (cond.posture == "g002" and tried == 0):
            raise RuntimeError("boom")
        return run_condition(cond, config)

    ds = Sweep(cfg, tmp_path / "out").run(scheduler=cluster, task=flaky)
    status = _statuses(tmp_path / "out")
    assert status["g000"]["status"] == status["g002"]["status"] == "done"
    assert status["g001"]["status"] == "failed" and "RuntimeError: boom" in status["g001"]["error"]
    pids = {p.name.split("-")[2] for p in attempts.iterdir()}
    assert len(pids) == 1  # one task ran them all, on one worker
    assert _tries(attempts) == {"g000": 1, "g001": 2, "g002": 2}
    for cond in sweep_conditions(cfg):
        if cond.posture == "g001":
            continue
        clean = run_condition(cond, cfg)
        assert clean.dataset is not None
        got = ds.sel(posture=cond.posture, co_contraction=cond.level, variant=cond.variant)
        np.testing.assert_array_equal(got["K"].values, clean.dataset["K"].values[0])
    assert np.isnan(ds["K"].sel(posture="g001").values).all()
    assert [c.posture for c in Sweep(cfg, tmp_path / "out").todo] == ["g001"]


def _tries(attempts: Path) -> dict[str, int]:
    """How often each ``<posture>-t<trial>`` (or ``<posture>``) went through the injected
    function."""
    tried: dict[str, int] = {}
    for p in attempts.iterdir():
        parts = p.name.split("-")
        key = "-".join(parts[:2]) if parts[1].startswith("t") else parts[0]
        tried[key] = tried.get(key, 0) + 1
    return tried


def test_a_failing_trial_task_fails_its_condition_and_a_retried_one_changes_nothing(
    tmp_path: Path, cluster: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The default graph: g000's trial 3 raises once (the retry succeeds), g001's trial 3
    always raises. g000 is done with the numbers of an undisturbed measurement, g001 fails
    with its trial's error after two tries (``sweep.retries`` = 1), g002 is untouched, and a
    rerun tries only g001 again."""
    cfg = load_config(overrides=OVERRIDES)
    assert cfg.sweep.task_unit == "trial" and cfg.sweep.retries == 1
    attempts = tmp_path / "attempts"
    attempts.mkdir()
    trial = submission.condition_trial

    def injected(prior, config, index):  # type: ignore[no-untyped-def]
        name = f"{prior.cond.posture}-t{index}"
        tried = len(list(attempts.glob(f"{name}-*")))
        (attempts / f"{name}-{tried}-{os.getpid()}").touch()
        if name == "g000-t3" and tried == 0:
            raise RuntimeError("once")
        if name == "g001-t3":
            raise RuntimeError("boom")
        return trial(prior, config, index)

    monkeypatch.setattr(submission, "condition_trial", injected)
    ds = Sweep(cfg, tmp_path / "out").run(scheduler=cluster)
    status = _statuses(tmp_path / "out")
    assert status["g000"]["status"] == status["g002"]["status"] == "done"
    assert status["g001"]["status"] == "failed" and "RuntimeError: boom" in status["g001"]["error"]
    tried = _tries(attempts)
    assert tried["g001-t3"] == tried["g000-t3"] == 2
    # the per-trial graph ran: every condition settled and its trials went through the
    # injected function (the null trial and the eight directions of each)
    assert {f"g{g:03d}-t{i}" for g in (0, 2) for i in range(9)} <= set(tried)
    # the retried trial changed nothing: g000 equals one undisturbed task per condition
    (cond,) = [c for c in sweep_conditions(cfg) if c.posture == "g000"]
    clean = run_condition(cond, cfg)
    assert clean.status == "done" and clean.dataset is not None
    got = ds.sel(posture="g000", co_contraction=cond.level, variant=cond.variant)
    for name in ("K", "B", "M", "Kref", "Bref", "Mref", "vaf"):
        np.testing.assert_array_equal(got[name].values, clean.dataset[name].values[0], name)
    assert np.isnan(ds["K"].sel(posture="g001").values).all()
    assert [c.posture for c in Sweep(cfg, tmp_path / "out").todo] == ["g001"]


def test_a_trial_that_kills_its_worker_fails_its_condition_with_killed_worker(
    tmp_path: Path, cluster: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The default graph, one condition whose trial 5 kills its worker every time: it is
    tried twice, the condition fails with KilledWorker, and a rerun tries it again. One
    condition only: dask charges a worker's death to every task the worker was given, so a
    second condition's trials could share the doomed worker and fail with it."""
    cfg = load_config(
        overrides={**OVERRIDES, "sweep.grid": {"kind": "points", "points": [[0.23, 0.33]]}}
    )
    attempts = tmp_path / "attempts"
    attempts.mkdir()
    trial = submission.condition_trial

    def injected(prior, config, index):  # type: ignore[no-untyped-def]
        name = f"{prior.cond.posture}-t{index}"
        (attempts / f"{name}-{len(list(attempts.glob(f'{name}-*')))}-{os.getpid()}").touch()
        if index == 5:
            os._exit(3)
        return trial(prior, config, index)

    monkeypatch.setattr(submission, "condition_trial", injected)
    with pytest.raises(ComputationError, match="no condition of the sweep could be measured"):
        Sweep(cfg, tmp_path / "out").run(scheduler=cluster)
    (status,) = _statuses(tmp_path / "out").values()
    assert status["status"] == "failed" and "KilledWorker" in status["error"]
    assert _tries(attempts)["g000-t5"] == 2
    assert [c.posture for c in Sweep(cfg, tmp_path / "out").todo] == ["g000"]


@pytest.mark.parametrize(
    ("message", "input_only"),
    [
        ("skipped: PostureError: (0.9, 0.9) m is out of reach", True),
        ("skipped: ConfigError: the hand force cannot be held", True),
        ("skipped: SimulationError: the trial diverged", False),  # a computation, as in `run`
        ("skipped: IdentificationError: the fit is singular", False),
        ("failed: ComputationError: the references failed", False),
        ("skipped: NotAnError: text", False),
    ],
)
def test_a_sweep_of_only_failed_conditions_exits_as_run_does(message: str, input_only: bool):
    """Issue 23 item 11: a sweep whose every condition diverged exited 2 (bad input), where
    `run` exits 1; now only conditions refused for their input make it exit 2."""
    from armimpedance.sweep.distributed import _input_error

    assert _input_error(message) is input_only
