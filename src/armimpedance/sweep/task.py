"""What a dask worker runs for a sweep condition: variant → posture, hold, (springs), settle,
trials, fit, references.

Two units of work (``sweep.task_unit``). "trial" (default): DESIGN's (condition, direction)
trials after one settle per condition — :func:`settle_condition` settles and snapshots, one
:func:`condition_trial` per trial (the null trial and each direction) runs from that snapshot
on any worker, and :func:`finish_condition` fits the gathered trials. "condition": one task
per condition, :func:`run_condition`. Both give the same numbers, bit for bit (tested),
except with the reflex (≈ 1e-13 relative: nine trials per rollout call or one);
docs/sweep.md compares their throughput.

Every task measures with its process's engine (:mod:`armimpedance.sweep.worker`); every
per-condition change to it (muscle scaling, springs: :mod:`armimpedance.sweep.applied`) is
undone before the task returns, so results never depend on which conditions or trials a worker
ran before.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, replace

import xarray as xr

from armimpedance.config import Config, config_to_toml
from armimpedance.errors import ArmImpedanceError, ComputationError
from armimpedance.measurement import MeasureConfig, Measurement, Settled, conclude, measure, prepare
from armimpedance.model.engine import Engine, TrialSignals
from armimpedance.perturb import TrialPlan, concatenate_trials, perturbation_result, plan_trials
from armimpedance.sweep.applied import condition_applied
from armimpedance.sweep.clock import Stopwatch
from armimpedance.sweep.conditions import Condition
from armimpedance.sweep.dataset import measurements_to_dataset
from armimpedance.sweep.postures import PostureSpec
from armimpedance.sweep.reflex import ReflexEngine

__all__ = [
    "ConditionOutcome",
    "ReflexEngine",
    "SettledCondition",
    "TrialOutcome",
    "condition_dataset",
    "condition_trial",
    "finish_condition",
    "run_condition",
    "settle_condition",
    "sweep_measure_config",
]

#: Raw trial signals; kept per condition only with ``sweep.store_signals``.
SIGNALS = ("dX", "dV", "dF")


@dataclass(frozen=True)
class ConditionOutcome:
    """What a worker sends back: the condition's Dataset, or why it was skipped.

    ``status`` is "done" or "skipped" (the condition cannot be measured: out of reach, not
    holdable, not at rest — deterministic, so a rerun would fail again); ``seconds`` and
    ``cpu_seconds`` are the wall and CPU time on the worker, s (CPU below wall: the core was
    shared); ``pid`` the worker process. Once stored on the worker
    (:func:`~armimpedance.sweep.delivery.delivered`) it holds no Dataset but the file's
    ``sha256`` and ``size`` (bytes), and either the file's bytes (``payload``, for the client
    to write) or ``written`` = True (the worker wrote it).
    """

    label: str
    status: str
    dataset: xr.Dataset | None
    error: str
    seconds: float
    cpu_seconds: float
    pid: int
    payload: bytes | None = None
    sha256: str = ""
    size: int = 0
    written: bool = False


def run_condition(cond: Condition, cfg: Config) -> ConditionOutcome:
    """Measure one condition with the configuration ``cfg`` and return its Dataset.

    The co-contraction level is added to the holding activations in the null space of the
    holding moments (``sweep.co_contraction_mode = "null_space"``) or is the activation floor
    of the static optimisation ("floor"); either way the posture stays balanced (residual
    moment < 1e-3 N·m or the condition is skipped). The settle lasts ``sweep.settle_time``.
    ``[muscle_stiffness]`` springs are set at the held posture as in ``run``
    (:func:`~armimpedance.measurement.prepare`).
    Errors the package raises on purpose (unreachable, not holdable) mark the condition
    "skipped"; a stage of the measurement that broke unforeseen (a
    :class:`~armimpedance.errors.ComputationError`) marks it "failed" with the message; anything
    else propagates, so that dask retries the task.
    """
    clock = _Clock()
    mcfg = sweep_measure_config(cond, cfg)
    try:
        with condition_applied(cond, cfg, mcfg) as engine:
            meas = measure(cond.x, cond.y, mcfg, engine=engine)
            ds = condition_dataset(cond, cfg, meas, engine)
    except ArmImpedanceError as exc:
        return clock.outcome(cond.label, _status(exc), None, f"{type(exc).__name__}: {exc}")
    return clock.outcome(cond.label, "done", ds, "")


# ---------------------------------------------------------------- one task per trial
@dataclass(frozen=True)
class SettledCondition:
    """A condition settled on a worker: the snapshot its trials start from, or why not.

    ``skipped`` holds the outcome of a condition that cannot be measured (its trial and
    finishing tasks then pass it on); ``seconds`` / ``cpu_seconds`` the worker time so far.
    """

    cond: Condition
    settled: Settled | None
    plan: TrialPlan | None
    timings: dict[str, float]
    seconds: float
    cpu_seconds: float
    skipped: ConditionOutcome | None = None


@dataclass(frozen=True)
class TrialOutcome:
    """One trial's signals and the worker time it took (s); ``status`` and ``error``: why the
    trial has no signals when the package raised (as :func:`run_condition` would mark the
    condition), "" otherwise."""

    signals: TrialSignals | None
    seconds: float
    cpu_seconds: float
    status: str = ""
    error: str = ""


def settle_condition(cond: Condition, cfg: Config) -> SettledCondition:
    """First task of a condition (``sweep.task_unit = "trial"``): posture, hold, settle."""
    clock = _Clock()
    mcfg = sweep_measure_config(cond, cfg)
    try:
        with condition_applied(cond, cfg, mcfg) as engine:
            settled, timings = prepare(cond.x, cond.y, mcfg, engine=engine)
            plan = plan_trials(engine, settled.state, mcfg.protocol, offset=settled.offset)
    except ArmImpedanceError as exc:
        skip = clock.outcome(cond.label, _status(exc), None, f"{type(exc).__name__}: {exc}")
        return SettledCondition(cond, None, None, {}, skip.seconds, skip.cpu_seconds, skip)
    wall, cpu = clock.elapsed()
    return SettledCondition(cond, settled, plan, timings, wall, cpu)


def condition_trial(prior: SettledCondition, cfg: Config, index: int) -> TrialOutcome:
    """Trial ``index`` (0: the null trial, then one per direction) from the snapshot."""
    if prior.settled is None or prior.plan is None:
        return TrialOutcome(None, 0.0, 0.0)
    clock = _Clock()
    mcfg = sweep_measure_config(prior.cond, cfg)
    try:
        with condition_applied(prior.cond, cfg, mcfg, prior.settled.springs) as engine:
            sig = engine.simulate(
                prior.settled.state,
                prior.plan.xd[index : index + 1],
                prior.settled.hold.activations,
            )
    except ArmImpedanceError as exc:  # e.g. a diverging trial: the condition's, not dask's
        return TrialOutcome(None, *clock.elapsed(), _status(exc), f"{type(exc).__name__}: {exc}")
    return TrialOutcome(sig, *clock.elapsed())


def finish_condition(
    prior: SettledCondition, cfg: Config, *trials: TrialOutcome
) -> ConditionOutcome:
    """Last task of a condition: fit the gathered trials, references, the Dataset."""
    if prior.skipped is not None:
        return prior.skipped
    assert prior.settled is not None and prior.plan is not None
    clock = _Clock()
    mcfg = sweep_measure_config(prior.cond, cfg)
    status, ds, error = "done", None, next((t.error for t in trials if t.error), "")
    if error:  # a trial the package refused: the condition is marked as run_condition would
        status = next(t.status for t in trials if t.error)
    else:
        signals = [t.signals for t in trials if t.signals is not None]
        try:
            result = perturbation_result(prior.plan, concatenate_trials(signals))
            with condition_applied(prior.cond, cfg, mcfg, prior.settled.springs) as engine:
                timings = {**prior.timings, "trials": sum(t.seconds for t in trials)}
                meas = conclude(prior.settled, result, mcfg, engine=engine, timings=timings)
                ds = condition_dataset(prior.cond, cfg, meas, engine)
        except ArmImpedanceError as exc:
            status, error = _status(exc), f"{type(exc).__name__}: {exc}"
    wall, cpu = clock.elapsed()
    return ConditionOutcome(
        prior.cond.label,
        status,
        ds,
        error,
        prior.seconds + sum(t.seconds for t in trials) + wall,
        prior.cpu_seconds + sum(t.cpu_seconds for t in trials) + cpu,
        os.getpid(),
    )


# ---------------------------------------------------------------- shared
def _status(exc: ArmImpedanceError) -> str:
    """The status of a condition whose measurement raised ``exc``: "failed" for a stage that
    broke unforeseen (a rerun retries it), else "skipped"."""
    return "failed" if isinstance(exc, ComputationError) else "skipped"


class _Clock(Stopwatch):
    """Wall and CPU time since construction, for the outcomes."""

    def outcome(
        self, label: str, status: str, ds: xr.Dataset | None, error: str
    ) -> ConditionOutcome:
        return ConditionOutcome(label, status, ds, error, *self.elapsed(), os.getpid())


def condition_dataset(
    cond: Condition, cfg: Config, meas: Measurement, engine: Engine
) -> xr.Dataset:
    """The results Dataset of one condition measured on ``engine``, with its own variables
    (the springs' are the run's: :func:`~armimpedance.sweep.dataset.measurements_to_dataset`)."""
    spec = PostureSpec(cond.label, cond.x, cond.y, cond.line)
    ds = measurements_to_dataset(
        [spec],
        [meas],
        config_toml=config_to_toml(cfg),
        engine=str(engine.describe().get("engine", engine.name)),
        model=cfg.engine.model,
        extra={
            "posture": [cond.posture],
            "co_contraction": [cond.level],
            "variant": [cond.variant],
            "reflex": [int(cfg.sweep.reflex.enabled)],
            "max_residual_moment": [meas.hold.max_residual],
            "co_contraction_added": [meas.hold.added],
        },
    )
    ds["line"] = ds["line"].astype(str)
    kind = {"null_space": "added in the null space", "floor": "activation floor"}
    ds["co_contraction"].attrs.update(
        units="1", long_name=f"co-contraction level ({kind[cfg.sweep.co_contraction_mode]})"
    )
    ds["co_contraction_added"].attrs.update(
        units="1", long_name="mean activation added over the least-effort holding pattern"
    )
    ds["max_residual_moment"].attrs.update(units="N·m", long_name="largest unbalanced moment")
    if not cfg.sweep.store_signals:
        ds = ds.drop_vars([*SIGNALS, "time"])
    return ds


def sweep_measure_config(cond: Condition, cfg: Config) -> MeasureConfig:
    """The measurement settings of one condition: its co-contraction, its hand force and the
    sweep's settle."""
    mcfg = cfg.measure_config()
    protocol = replace(mcfg.protocol, settle_time=cfg.sweep.settle_time)
    if cfg.sweep.co_contraction_mode == "floor":  # the level replaces [hold] co_contraction
        hold = replace(mcfg.hold, activation_floor=cond.level, co_contraction=0.0)
    else:
        hold = replace(mcfg.hold, co_contraction=cond.level)
    hold = replace(hold, hand_force=cond.hand_force)
    return replace(mcfg, protocol=protocol, hold=hold)
