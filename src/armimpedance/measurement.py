"""One posture measured end to end: posture → hold → settle → perturb → identify → reference.

Each stage is isolated: an exception the package did not raise on purpose (a ZeroDivisionError
in the kinematics, a LinAlgError in a solve) becomes a :class:`ComputationError` naming the
stage and the target, with the original message, so that the caller can record it as the
failure of that one posture and go on with the others.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Iterator
from dataclasses import dataclass, field, replace

import numpy as np

from armimpedance.errors import ArmImpedanceError, ComputationError
from armimpedance.hold import Hold, holding_activations
from armimpedance.hold.hand_force import force_stiffness
from armimpedance.hold.muscle_stiffness import (
    MuscleStiffness,
    Springs,
    muscle_springs,
    spring_needs,
)
from armimpedance.identify import ImpedanceFit, Trial, fit_impedance, two_link_endpoint_inertia
from armimpedance.model.engine import (
    Engine,
    Linearisable,
    Linearisation,
    MuscleEditing,
    refuse_missing,
)
from armimpedance.model.kinematics import planar_arm
from armimpedance.model.params import PlantConfig
from armimpedance.model.reference import EndpointReference, endpoint_reference
from armimpedance.model.registry import build_engine
from armimpedance.perturb import (
    PerturbationProtocol,
    PerturbationResult,
    run_perturbations,
    setpoint_offset,
    settle,
)
from armimpedance.posture import Posture, solve_posture


@dataclass(frozen=True)
class Holding:
    """``[hold]``: the holding activations' floor, the co-contraction added (1), and the hand
    force held (N, task frame: the force the hand exerts on the handle).

    ``co_contraction`` is added in the null space of the holding moments; a sweep replaces it
    per condition (``[sweep] co_contraction``), and ``hand_force`` likewise
    (``[sweep] hand_force``).
    """

    activation_floor: float = 0.02
    co_contraction: float = 0.0
    hand_force: tuple[float, float] = (0.0, 0.0)


@dataclass(frozen=True)
class Identification:
    """``[identification]``: options of :func:`armimpedance.identify.fit_impedance` (s)."""

    window: float | None = None  # None: the identify package's default
    polyorder: int | None = None
    confidence: float = 0.95
    #: "savgol" (default), "gradient", or "integral" (robust to displacement noise)
    derivative: str = "savgol"


@dataclass(frozen=True)
class Cylinder:
    """``[cylinder]``: the seed's comparison arm, uniform cylinders (radii in m) with the
    model's masses."""

    upper_radius: float = 0.04
    forearm_radius: float = 0.035


@dataclass(frozen=True)
class MeasureConfig:
    """Everything one posture measurement depends on: one field per config section
    (``plant`` gathers the plant's sections; :mod:`armimpedance.config`)."""

    plant: PlantConfig = field(default_factory=PlantConfig)
    hold: Holding = field(default_factory=Holding)
    muscle_stiffness: MuscleStiffness = field(default_factory=MuscleStiffness)
    protocol: PerturbationProtocol = field(default_factory=PerturbationProtocol)
    identification: Identification = field(default_factory=Identification)
    cylinder: Cylinder = field(default_factory=Cylinder)


@dataclass(frozen=True)
class Measurement:
    """The result of :func:`measure` at one posture (task frame, SI units)."""

    target: tuple[float, float]
    posture: Posture
    hold: Hold
    trials: PerturbationResult
    fit: ImpedanceFit
    reference: EndpointReference
    M_cyl: np.ndarray
    support_load: np.ndarray
    timings: dict[str, float]
    #: what ``[muscle_stiffness]`` added, and its springs (None: the Hill model alone)
    muscle_stiffness: MuscleStiffness = field(default_factory=MuscleStiffness)
    springs: Springs | None = None

    @property
    def K(self) -> np.ndarray:
        """Fitted endpoint stiffness, N/m."""
        return self.fit.K

    @property
    def B(self) -> np.ndarray:
        """Fitted endpoint viscosity, N·s/m."""
        return self.fit.B

    @property
    def M(self) -> np.ndarray:
        """Fitted endpoint inertia, kg."""
        return self.fit.M

    @property
    def hand_force(self) -> np.ndarray:
        """The hand force held (N, task frame; the hand's force on the handle)."""
        return np.asarray(self.hold.hand_force, dtype=float)

    @property
    def joint_torque(self) -> np.ndarray:
        """(shoulder, elbow) torques the held force requires, N·m: Jᵀ·F with J the planar
        two-link Jacobian of the settled posture (shoulder at the origin; as the joint-space
        comparison reads it, :mod:`armimpedance.human.joint_space`)."""
        arm = planar_arm(np.zeros(2), self.trials.elbow[:2], self.trials.hand[:2])
        return arm.jacobians()[0].T @ self.hand_force

    def relative_errors(self) -> dict[str, float]:
        """‖fit − reference‖_F / ‖reference‖_F for K, B and M."""
        ref = self.reference
        return {
            name: float(np.linalg.norm(est - r) / np.linalg.norm(r))
            for name, est, r in (("K", self.K, ref.K), ("B", self.B, ref.B), ("M", self.M, ref.M))
        }


#: Below this VAF the second-order model misses more than 1 % of the force variance (the seed
#: protocol's fits on the default model reach ≥ 0.9997).
QUALITY_MIN_VAF = 0.99
#: A handle displaced beyond this multiple of the commanded amplitude means the arm gave way:
#: the position-controlled handle reaches 92–95 % of the command when the arm is stable.
QUALITY_MAX_DISPLACEMENT = 1.25
#: A holding activation this close to 1 leaves the muscle no reserve: the posture is at the
#: edge of what the arm can hold, and the response need not be linear.
QUALITY_SATURATION = 0.999


def quality_flags(meas: Measurement, amplitude: float) -> list[str]:
    """Why a measurement should be read with care (empty: nothing found), in words.

    Checks the fit's VAF, the largest handle displacement against the commanded ``amplitude``
    (m), saturated holding activations, and whether the model's own K_ref is positive definite
    (if not, the held arm is statically unstable in some direction).
    """
    flags = []
    if meas.fit.vaf < QUALITY_MIN_VAF:
        flags.append(f"VAF {meas.fit.vaf:.3f} < {QUALITY_MIN_VAF}")
    reached = max_displacement(meas)
    if reached > QUALITY_MAX_DISPLACEMENT * amplitude:
        flags.append(
            f"nonlinear: the handle moved {1e3 * reached:.1f} mm for a "
            f"{1e3 * amplitude:g} mm command"
        )
    if meas.hold.activations.max() >= QUALITY_SATURATION:
        flags.append("a holding activation is saturated (1)")
    k_sym = 0.5 * (meas.reference.K + meas.reference.K.T)
    if np.linalg.eigvalsh(k_sym)[0] <= 0.0:
        flags.append("K_ref not positive definite (statically unstable direction)")
    return flags


def max_displacement(meas: Measurement) -> float:
    """Largest handle displacement |dX| over all directions and samples, m."""
    return float(np.linalg.norm(meas.trials.dX, axis=-1).max())


@dataclass(frozen=True)
class Settled:
    """A posture solved, held and settled: what its perturbation trials start from."""

    target: tuple[float, float]
    posture: Posture
    hold: Hold
    state: np.ndarray  # the engine's full state after settling (the snapshot)
    springs: Springs | None = None  # set on the engine while settling; the trials need them
    #: the PD set-point's shift for a held hand force, m (None: no force)
    offset: np.ndarray | None = None


def prepare(
    x: float, y: float, config: MeasureConfig | None = None, *, engine: Engine | None = None
) -> tuple[Settled, dict[str, float]]:
    """Solve the posture at (x, y) m, its holding activations, and settle there.

    ``engine`` defaults to a new one for ``config.plant``, built by the engine registry.
    With a ``config.muscle_stiffness`` model other than "hill" the springs are computed at the
    held posture and set on the engine (left set: the trials and the references need them;
    :func:`measure` and the sweep restore the muscles), and the hold is solved again with
    them on (they rest at the held lengths, so it is the same hold to rounding).
    Returns the snapshot and the stage timings (s). Raises the package's errors if the target
    is out of reach, cannot be held, or the hand is not at rest after the settle, and
    :class:`~armimpedance.errors.ConfigError` if the engine cannot hold springs.
    """
    cfg = config or MeasureConfig()
    eng = engine or build_engine(cfg.plant)
    refuse_missing(eng, spring_needs(cfg.muscle_stiffness))
    t0 = time.perf_counter()
    with stage("solving the posture", (x, y)):
        posture = solve_posture(eng, x, y, arm=cfg.plant.arm)
    with stage("the holding activations", (x, y)):
        hold = _hold(eng, posture, cfg.hold)
    springs = None
    if cfg.muscle_stiffness.adds_springs and isinstance(eng, MuscleEditing):
        with stage("the muscle-stiffness springs", (x, y)):
            options = cfg.muscle_stiffness
            springs = muscle_springs(eng, posture.coordinates, hold.activations, options)
            eng.set_muscle_springs(springs.stiffness, springs.rest_length)
        with stage("the holding activations", (x, y)):
            hold = _hold(eng, posture, cfg.hold)
    t1 = time.perf_counter()
    offset = setpoint_offset(hold.hand_force, cfg.plant.controller.stiffness)
    with stage("settling", (x, y)):
        state = eng.place(posture.coordinates, hold.activations)
        force = None if offset is None else np.asarray(hold.hand_force)
        settled, _ = settle(
            eng,
            state,
            hold.activations,
            posture.hand[:2],
            cfg.protocol,
            hand_force=force,
            offset=offset,
        )
    timings = {"posture+hold": t1 - t0, "settle": time.perf_counter() - t1}
    return Settled((float(x), float(y)), posture, hold, settled, springs, offset), timings


def _hold(eng: Engine, posture: Posture, options: Holding) -> Hold:
    return holding_activations(
        eng,
        posture,
        floor=options.activation_floor,
        co_contraction=options.co_contraction,
        hand_force=options.hand_force,
    )


def conclude(
    settled: Settled,
    trials: PerturbationResult,
    config: MeasureConfig | None = None,
    *,
    engine: Linearisable | None = None,
    timings: dict[str, float] | None = None,
) -> Measurement:
    """Fit M, B, K to the trials from ``settled`` and compute the model's references.

    ``engine`` is the one that settled (default: a new one for ``config.plant``).
    """
    cfg = config or MeasureConfig()
    eng = engine or build_engine(cfg.plant)
    timings = dict(timings or {})
    t0 = time.perf_counter()
    with stage("fitting M, B, K", settled.target):
        fit = fit_trials(trials, cfg.identification)
    t1 = time.perf_counter()
    posture, hold = settled.posture, settled.hold
    with stage("the model's references", settled.target):
        lin = with_hand_force(eng, eng.linearise(posture.coordinates, hold.activations), settled)
        reference = endpoint_reference(lin)
        seg = eng.segment_properties()
        m_cyl = two_link_endpoint_inertia(
            posture.hand[:2],
            l1=seg.upper_length,
            l2=seg.forearm_length,
            m1=seg.upper_mass,
            m2=seg.forearm_mass,
            r1=cfg.cylinder.upper_radius,
            r2=cfg.cylinder.forearm_radius,
            elbow="ccw",
        )
    timings.update(fit=t1 - t0, reference=time.perf_counter() - t1)
    return Measurement(
        target=settled.target,
        posture=posture,
        hold=hold,
        trials=trials,
        fit=fit,
        reference=reference,
        M_cyl=np.asarray(m_cyl),
        support_load=lin.support_load,
        timings=timings,
        muscle_stiffness=cfg.muscle_stiffness,
        springs=settled.springs,
    )


def measure(
    x: float,
    y: float,
    config: MeasureConfig | None = None,
    *,
    engine: Engine | None = None,
    nthread: int = 1,
) -> Measurement:
    """Measure the endpoint impedance at hand position (x, y) m in the task frame.

    Solves the posture, computes the holding activations, settles the arm, runs the null trial
    and the perturbations, fits M, B, K and computes the model's own references. ``engine``
    defaults to a new one for ``config.plant`` (pass one to measure many postures);
    ``nthread`` threads step the trials where the engine can (the numbers do not change).
    Muscle-stiffness springs (``config.muscle_stiffness``) are on for the whole measurement
    and the engine's muscles are restored as built on exit (``reset_muscles``), error or not.
    Without ``config``, :class:`MeasureConfig`'s engine-neutral defaults are used (Hill
    muscles, activation floor 0.02), also on MyoArm: its calibrated defaults
    (:mod:`armimpedance.model.calibration`) come through a :class:`~armimpedance.config.Config`
    (``load_config().measure_config()``, as the CLI, :func:`armimpedance.measure` and sweeps do).
    """
    cfg = config or MeasureConfig()
    eng = engine or build_engine(cfg.plant)
    try:
        settled, timings = prepare(x, y, cfg, engine=eng)
        t0 = time.perf_counter()
        with stage("the perturbation trials", (x, y)):
            trials = run_perturbations(
                eng,
                settled.state,
                settled.hold.activations,
                cfg.protocol,
                nthread=nthread,
                offset=settled.offset,
            )
        timings["trials"] = time.perf_counter() - t0
        return conclude(settled, trials, cfg, engine=eng, timings=timings)
    finally:
        if cfg.muscle_stiffness.adds_springs and isinstance(eng, MuscleEditing):
            eng.reset_muscles()


def with_hand_force(engine: object, lin: Linearisation, settled: Settled) -> Linearisation:
    """``lin`` with the geometric stiffness of the held hand force added to K_u
    (:func:`armimpedance.hold.hand_force.force_stiffness`); unchanged without a force."""
    if not settled.hold.holds_force:
        return lin
    u = settled.posture.coordinates
    extra = force_stiffness(engine, u, np.asarray(settled.hold.hand_force))
    return replace(lin, stiffness=lin.stiffness + extra)


@contextlib.contextmanager
def stage(what: str, target: tuple[float, float]) -> Iterator[None]:
    """Turn an exception the package did not raise on purpose into a :class:`ComputationError`
    naming ``what`` failed at ``target`` (m); the package's own errors pass unchanged."""
    try:
        yield
    except (ArmImpedanceError, MemoryError):
        raise
    except Exception as exc:
        x, y = (f"{v:.3f}" if abs(v) < 1e4 else f"{v:.3g}" for v in map(float, target))
        message = f"{what} at ({x}, {y}) m failed: {type(exc).__name__}: {exc}"
        raise ComputationError(message) from exc


def fit_trials(trials: PerturbationResult, options: Identification) -> ImpedanceFit:
    """Fit M, B, K to one posture's perturbation trials."""
    kwargs: dict[str, object] = {
        "confidence": options.confidence,
        "derivative": options.derivative,
    }
    if options.window is not None:
        kwargs["window"] = options.window
    if options.polyorder is not None:
        kwargs["polyorder"] = options.polyorder
    items = [
        Trial(time=trials.time, dX=trials.dX[i], dF=trials.dF[i], direction=float(d))
        for i, d in enumerate(trials.directions)
    ]
    return fit_impedance(items, **kwargs)  # type: ignore[arg-type]
