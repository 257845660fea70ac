"""Measuring a list of postures on a local process pool, with progress and failures kept apart.

Each worker process builds its engine once (:mod:`armimpedance.sweep.worker`; with one worker,
the calling process) and measures whole postures (settle + 9 trials + fit + references),
timing each (wall and CPU seconds in the process that measured it, the engine's build left
out) and sending back the engine's description, so that the calling process never builds an
engine of its own. Results do not depend on the number of workers: every posture starts from
its own inverse-kinematics solution and both engines are deterministic.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from armimpedance.errors import ArmImpedanceError
from armimpedance.measurement import MeasureConfig, Measurement, measure
from armimpedance.sweep.clock import Stopwatch
from armimpedance.sweep.dataset import measurements_to_dataset
from armimpedance.sweep.postures import PostureSpec
from armimpedance.sweep.worker import engine_for

if TYPE_CHECKING:
    import xarray as xr

    from armimpedance.config import Config


@dataclass
class RunOutcome:
    """Measured postures in input order, and the ones that failed with their error message.

    ``codes``: per failed label, the exit status its error stands for (2: the input — out of
    reach, not holdable; 1: a computation that failed), :attr:`exit_code` of the whole.
    ``seconds`` / ``cpu_seconds``: each measured posture's wall and CPU time (s), in the order
    of ``results``; ``engine``: the measuring engine's ``describe()["engine"]`` ("" if nothing
    was measured). ``unbuilt``: why the engine could not be built (the run stopped there; its
    exit status in ``codes`` of every posture not measured), "" if it was. ``stages``: wall
    seconds per stage summed over the postures measured, in the processes that measured them
    (``engine build`` and each key of ``Measurement.timings``; a target listed twice once).
    """

    specs: list[PostureSpec] = field(default_factory=list)
    results: list[Measurement] = field(default_factory=list)
    failed: dict[str, str] = field(default_factory=dict)
    codes: dict[str, int] = field(default_factory=dict)
    seconds: list[float] = field(default_factory=list)
    cpu_seconds: list[float] = field(default_factory=list)
    engine: str = ""
    unbuilt: str = ""
    stages: dict[str, float] = field(default_factory=dict)

    @property
    def exit_code(self) -> int:
        """0 if any posture was measured; else 2 if every failure was the input's, else 1."""
        if self.results:
            return 0
        return 2 if self.codes and all(c == 2 for c in self.codes.values()) else 1

    def timing_variables(self) -> dict[str, list[float]]:
        """The per-posture times as ``measurements_to_dataset(extra=…)`` takes them (s)."""
        return {"wall_seconds": self.seconds, "cpu_seconds": self.cpu_seconds}


@dataclass(frozen=True)
class Measured:
    """One posture measured: the Measurement, the wall and CPU seconds it took in the process
    that measured it (engine build excluded), and that engine's ``describe()["engine"]``;
    ``build_seconds``: the wall time of building that engine first (≈ 0 if it was reused)."""

    measurement: Measurement
    seconds: float
    cpu_seconds: float
    engine: str
    build_seconds: float = 0.0


@dataclass(frozen=True)
class _Failure:
    """Why one posture was not measured: the message and its exit status (picklable);
    ``unbuilt``: the engine itself could not be built (no other posture can be measured)."""

    message: str
    code: int
    unbuilt: bool = False


def _measure_one(spec: PostureSpec, cfg: MeasureConfig) -> Measured | _Failure:
    """One posture, timed; any exception becomes a recorded failure, never fatal to the run."""
    build = Stopwatch()
    try:
        engine = engine_for(cfg.plant)
    except ArmImpedanceError as exc:
        return _Failure(str(exc), exc.exit_code, unbuilt=True)
    except Exception as exc:
        return _Failure(f"{type(exc).__name__}: {exc}", 1, unbuilt=True)
    clock = Stopwatch()
    try:
        meas = measure(spec.x, spec.y, cfg, engine=engine)
    except ArmImpedanceError as exc:
        return _Failure(f"{type(exc).__name__}: {exc}", exc.exit_code)
    except Exception as exc:  # isolated: the other postures go on
        return _Failure(f"{type(exc).__name__}: {exc}", 1)
    wall, cpu = clock.elapsed()
    name = str(engine.describe().get("engine", engine.name))
    return Measured(meas, wall, cpu, name, build_seconds=clock.t0 - build.t0)


def default_workers() -> int:
    """One worker per available core."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def run_postures(
    specs: Sequence[PostureSpec],
    cfg: MeasureConfig,
    *,
    workers: int = 0,
    progress: Callable[[PostureSpec, Measured | str], None] | None = None,
) -> RunOutcome:
    """Measure every posture; ``workers`` ≤ 0 means one process per core, 1 means in-process.

    A posture that raises, or whose worker process dies, is a failure of that posture alone
    (its message in :attr:`RunOutcome.failed`); the others are measured. An engine that cannot
    be built stops the run at the first posture that tried (:attr:`RunOutcome.unbuilt`).
    ``progress(spec, result)`` gets the :class:`Measured` posture or the failure's message;
    an exception it raises (the posture could not be kept) ends the run, the postures not
    begun cancelled.
    A hand target listed twice (the seed's (0.23, 0.33), on both lines) is measured once and
    reported on each of its lines: the measurement depends on the target alone.
    """
    first: dict[tuple[float, float], int] = {}
    copies: dict[int, list[int]] = {}
    for i, spec in enumerate(specs):
        copies.setdefault(first.setdefault((spec.x, spec.y), i), []).append(i)
    unique = list(copies)
    n = workers if workers > 0 else default_workers()
    n = min(n, len(unique)) or 1
    done: dict[int, Measured | _Failure] = {}

    def report(i: int) -> None:
        for j in copies[i]:
            done[j] = done[i]
            if progress:
                res = done[j]
                progress(specs[j], res.message if isinstance(res, _Failure) else res)

    def unbuilt() -> bool:
        return any(isinstance(r, _Failure) and r.unbuilt for r in done.values())

    if n == 1:
        for i in unique:
            done[i] = _measure_one(specs[i], cfg)
            report(i)
            if unbuilt():
                break
    else:
        with ProcessPoolExecutor(max_workers=n) as pool:
            futures = {pool.submit(_measure_one, specs[i], cfg): i for i in unique}
            try:
                for fut in as_completed(futures):
                    i = futures[fut]
                    try:
                        done[i] = fut.result()
                    except BrokenProcessPool as exc:
                        done[i] = _Failure(f"its worker process died ({exc})", 1)
                    except Exception as exc:  # e.g. a result that cannot be unpickled
                        done[i] = _Failure(f"{type(exc).__name__}: {exc}", 1)
                    report(i)
                    if unbuilt():  # every other worker would fail the same way
                        pool.shutdown(wait=True, cancel_futures=True)
                        break
            except BaseException:  # progress failed (a full disk) or an interrupt: no more
                pool.shutdown(wait=True, cancel_futures=True)
                raise
    return _outcome(specs, done)


def _outcome(specs: Sequence[PostureSpec], done: dict[int, Measured | _Failure]) -> RunOutcome:
    out = RunOutcome()
    counted: set[int] = set()  # id() of each Measured summed into the stages
    first = next((r for r in done.values() if isinstance(r, _Failure) and r.unbuilt), None)
    if first is not None:
        out.unbuilt = first.message
    for i, spec in enumerate(specs):
        res = done.get(i, first)
        if isinstance(res, Measured):
            out.specs.append(spec)
            out.results.append(res.measurement)
            out.seconds.append(res.seconds)
            out.cpu_seconds.append(res.cpu_seconds)
            if id(res) not in counted:  # a target listed twice was measured once
                counted.add(id(res))
                own = getattr(res.measurement, "timings", {})  # the tests' stand-ins have none
                timings = {"engine build": res.build_seconds, **own}
                for stage, sec in timings.items():
                    out.stages[stage] = out.stages.get(stage, 0.0) + sec
            out.engine = out.engine or res.engine
        elif res is not None:
            out.failed[spec.label] = res.message
            out.codes[spec.label] = res.code
    return out


def outcome_dataset(outcome: RunOutcome, cfg: Config, *, engine: str | None = None) -> xr.Dataset:
    """The results Dataset (impedance.nc layout) of a run of ``cfg``: its measured postures
    with their wall and CPU seconds, the config as TOML, engine and model in attrs, and the
    failed postures in ``attrs["failed"]`` when there are any.

    ``engine``: what to record as the engine; default the measuring worker's
    ``describe()["engine"]`` (with its version), else ``cfg.engine.name``.
    """
    from armimpedance.config import config_to_toml

    ds = measurements_to_dataset(
        outcome.specs,
        outcome.results,
        config_toml=config_to_toml(cfg),
        engine=engine or outcome.engine or cfg.engine.name,
        model=cfg.engine.model,
        extra=outcome.timing_variables(),
    )
    if outcome.failed:
        ds.attrs["failed"] = failed_attr(outcome.failed)
    return ds


def failed_attr(failed: dict[str, str]) -> str:
    """The results' ``attrs["failed"]``: each posture not measured and why."""
    return "; ".join(f"{k}: {v}" for k, v in failed.items())
