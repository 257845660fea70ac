"""The sections of the run configuration: one pydantic model per ``[section]`` of the TOML.

:class:`armimpedance.config.Config` gathers them; every value has its unit in the field
description (see :mod:`armimpedance.config` for how the names map onto the stages' classes).
"""

from __future__ import annotations

import math
import numbers
import re
from typing import Annotated, Any, Literal

from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    field_validator,
)

from armimpedance.errors import ConfigError, one_line
from armimpedance.hold.muscle_stiffness import (
    DEFAULT_GAMMA,
    DEFAULT_MODEL,
    DEFAULT_TENDON_STRAIN,
)
from armimpedance.identify.fit import DEFAULT_POLYORDER, DEFAULT_WINDOW
from armimpedance.model.calibration import GENERIC
from armimpedance.model.params import TIMESTEP_RANGE, G

#: Hand targets farther than this from the shoulder (m, in x or y) are a unit mistake (cm, mm),
#: refused; nearer ones the arm cannot reach are measured as "out of reach" and reported.
TARGET_LIMIT = 3.0
#: What a variant name may be: it becomes part of file names and figure titles.
NAME_PATTERN = re.compile(r"[A-Za-z][A-Za-z0-9_-]{0,63}")
#: Hard ceiling of ``sweep.max_conditions``.
CONDITIONS_CEILING = 1_000_000


def _as_tuple(value: Any) -> Any:
    """TOML arrays arrive as lists; a fixed-length pair is a tuple (strict mode wants one)."""
    return tuple(value) if isinstance(value, list) else value


#: A pair of finite numbers given as a TOML array ``[a, b]``.
Pair = Annotated[tuple[float, float], BeforeValidator(_as_tuple)]


def _check_target(xy: Pair) -> tuple[float, float]:
    if max(abs(xy[0]), abs(xy[1])) > TARGET_LIMIT:
        raise ValueError(
            f"hand target {list(xy)} is more than {TARGET_LIMIT} m from the shoulder: "
            "positions are in metres"
        )
    return xy


def check_target(x: object, y: object, what: str = "hand target") -> tuple[float, float]:
    """(x, y) as floats, m; :class:`ConfigError` naming ``what`` and the argument unless each
    is a real number (not text, None, a bool or complex), finite and within
    :data:`TARGET_LIMIT` of the shoulder (farther: a unit mistake)."""
    for name, value in (("x", x), ("y", y)):
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            raise ConfigError(
                f"{what}: {name} = {one_line(repr(value), 40)} is a {type(value).__name__}, not "
                "a hand position in metres (a real number)"
            )
    fx, fy = float(x), float(y)  # type: ignore[arg-type]
    if not (math.isfinite(fx) and math.isfinite(fy)) or max(abs(fx), abs(fy)) > TARGET_LIMIT:
        raise ConfigError(
            f"{what} ({fx:g}, {fy:g}) is not a hand position within {TARGET_LIMIT:g} m of the "
            "shoulder; positions are in metres"
        )
    return fx, fy


#: Largest hand force accepted, N: far beyond what an arm holds (Franklin & Milner's forces stay
#: at 30 % of maximal torque); larger is a unit mistake.
FORCE_LIMIT = 500.0


def _check_force(f: tuple[float, float]) -> tuple[float, float]:
    if max(abs(f[0]), abs(f[1])) > FORCE_LIMIT:
        raise ValueError(
            f"hand force {list(f)} exceeds {FORCE_LIMIT:g} N in a component: forces are in newtons"
        )
    return (float(f[0]), float(f[1]))


class _Section(BaseModel):
    # strict: "0.002" is not a number and 1 is not true; allow_inf_nan: every number finite.
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)


class EngineSection(_Section):
    name: Literal["mujoco", "opensim"] = Field("mujoco", description="physics engine")
    model: str = Field(
        "myoarm_r", description="myo-sim model name (mujoco) or path to a .osim file (opensim)"
    )
    body_map: dict[str, str] = Field(
        default_factory=dict, description="role → body name overrides for .osim models"
    )

    @field_validator("model")
    @classmethod
    def _model(cls, v: str) -> str:
        return _printable(v, 4096)

    @field_validator("body_map")
    @classmethod
    def _body_map(cls, v: dict[str, str]) -> dict[str, str]:
        for role, body in v.items():
            _printable(role, 256)
            _printable(body, 256)
        return v


def _printable(v: str, limit: int) -> str:
    """``v`` if it is 1–``limit`` printable characters (a name or a path)."""
    if not 0 < len(v) <= limit or not v.isprintable():
        raise ValueError(f"{v[:64]!r}… must be 1–{limit} printable characters")
    return v


class PosturesSection(_Section):
    preset: Literal["seed", "custom"] = Field(
        "seed", description="'seed': the paper's x- and y-lines; 'custom': the points below"
    )
    points: list[Pair] = Field(
        default_factory=list, description="hand targets [[x, y], …] in m (task frame)"
    )

    @field_validator("points")
    @classmethod
    def _targets(cls, v: list[tuple[float, float]]) -> list[tuple[float, float]]:
        return [_check_target(xy) for xy in v]


class ManipulandumSection(_Section):
    l1: float = Field(0.30, gt=0.05, le=1.0, description="link 1 length, m")
    l2: float = Field(0.25, gt=0.05, le=1.0, description="link 2 length, m")
    inertia1: float = Field(
        0.0037, gt=0, le=1.0, description="link 1 inertia about its centre, kg·m²"
    )
    inertia2: float = Field(
        0.0013, gt=0, le=1.0, description="link 2 inertia about its centre, kg·m²"
    )
    base: Pair = Field((0.25, 0.62), description="base joint position (x, y), m")
    handle_mass: float = Field(
        0.2,
        ge=0,
        le=2.0,
        description="point mass of the handle on link 2, kg; outside the measured force",
    )

    @field_validator("base")
    @classmethod
    def _near_shoulder(cls, v: tuple[float, float]) -> tuple[float, float]:
        if max(abs(v[0]), abs(v[1])) > 2.0:
            raise ValueError(f"base {list(v)} is more than 2 m from the shoulder (m)")
        return v


class ControllerSection(_Section):
    stiffness: float = Field(400 * G, gt=0, le=1e6, description="PD stiffness Km, N/m (400·g)")
    damping: float = Field(150 * G, ge=0, le=1e6, description="PD damping Bm, N·s/m (150·g)")


class ContactSection(_Section):
    time_constant: float = Field(
        0.0, ge=0, le=0.1, description="hand–handle coupling time constant, s; 0 = 2·timestep"
    )
    damping_ratio: float = Field(1.0, gt=0, le=10, description="coupling damping ratio, 1")
    support_time_constant: float = Field(
        0.0, ge=0, le=0.1, description="elbow-plane support time constant, s; 0 = 2·timestep"
    )
    rhythm_time_constant: float = Field(
        0.0, ge=0, le=0.1, description="shoulder-rhythm coupling time constant, s; 0 = 2·timestep"
    )


class BracingSection(_Section):
    wrist_stiffness: float = Field(100.0, ge=0, le=1e4, description="wrist brace, N·m/rad")
    wrist_damping: float = Field(1.0, ge=0, le=1e3, description="wrist brace, N·m·s/rad")
    prosup_stiffness: float = Field(20.0, ge=0, le=1e4, description="forearm brace, N·m/rad")
    prosup_damping: float = Field(0.1, ge=0, le=1e3, description="forearm brace, N·m·s/rad")


class NumericsSection(_Section):
    timestep: float = Field(
        0.00075, description="simulation step, s (0.25–1 ms: the range measured, docs/numerics.md)"
    )
    integrator: Literal["implicitfast", "implicit", "euler", "rk4"] = Field(
        "implicitfast", description="MuJoCo integrator"
    )
    muscle_paths: Literal["wrapped", "fitted"] = Field(
        "wrapped",
        description="OpenSim trials: the muscles' wrapped paths, or polynomials fitted about "
        "each posture (docs/opensim.md)",
    )

    @field_validator("timestep")
    @classmethod
    def _measured_range(cls, v: float) -> float:
        lo, hi = TIMESTEP_RANGE
        if not lo <= v <= hi:
            raise ValueError(
                f"{v:g} s is outside {lo:g}–{hi:g} s, the steps at which the formulation was "
                "measured stable (docs/numerics.md)"
            )
        return v


class ArmSection(_Section):
    pro_sup: float = Field(0.0, ge=-1.5708, le=1.5708, description="forearm rotation held, rad")
    wrist_deviation: float = Field(0.0, ge=-0.17, le=0.43, description="wrist deviation, rad")
    wrist_flexion: float = Field(0.0, ge=-0.78, le=0.78, description="wrist flexion, rad")
    phantom_inertia: float = Field(
        1e-5,
        gt=0,
        le=1e-2,
        description="inertia given to placeholder helper bodies (MyoArm, .osim), kg·m²",
    )
    keep_placeholders: bool = Field(
        False, description="leave a .osim's placeholder bodies as they are (OpenSim)"
    )
    hand_muscles: bool = Field(
        False,
        description="keep MyoArm's idle hand muscles (same numbers, ≈40 % slower)",
    )
    joint_damping: float = Field(
        GENERIC.joint_damping,
        ge=0,
        le=10,
        description="factor on the arm joints' own damping, 1 = model's, 0 = none (MuJoCo), 1",
    )


class HoldSection(_Section):
    activation_floor: float = Field(
        GENERIC.activation_floor,
        ge=0,
        lt=1,
        description="minimum activation of every arm muscle (co-contraction), 1",
    )
    co_contraction: float = Field(
        0.0,
        ge=0,
        lt=1,
        description="activation added to every arm muscle, balanced; sweeps replace it, 1",
    )
    hand_force: Pair = Field(
        (0.0, 0.0),
        description="force [Fx, Fy] the hand holds on the handle (task frame); sweeps replace "
        "it, N",
    )

    @field_validator("hand_force")
    @classmethod
    def _force(cls, v: tuple[float, float]) -> tuple[float, float]:
        return _check_force(v)


class MuscleStiffnessSection(_Section):
    model: Literal["hill", "srs_series", "srs_parallel"] = Field(
        DEFAULT_MODEL,
        description="hill, srs_series or srs_parallel (docs/muscle_stiffness.md)",
    )
    gamma: float = Field(
        DEFAULT_GAMMA, gt=0, le=100, description="short-range stiffness factor γ, 1 (per L0)"
    )
    tendon_strain: float = Field(
        DEFAULT_TENDON_STRAIN,
        gt=0,
        le=0.5,
        description="tendon strain ε0 at maximal isometric force, 1 (srs_series)",
    )


class ProtocolSection(_Section):
    amplitude: float = Field(0.002, gt=0, le=0.02, description="perturbation size, m")
    duration: float = Field(1.2, gt=0.1, le=10, description="trial length, s")
    rise_time: float = Field(0.1, gt=0, le=1, description="minimum-jerk rise of Xd, s")
    n_directions: int = Field(8, ge=2, le=72, description="equally spaced directions")
    settle_time: float = Field(0.5, gt=0, le=30, description="settling before the snapshot, s")
    rest_speed: float = Field(1e-4, gt=0, le=1, description="handle speed counted as rest, m/s")
    rest_force: float = Field(0.5, gt=0, le=100, description="planar hand force counted as rest, N")

    @field_validator("rise_time")
    @classmethod
    def _rise_shorter_than_trial(cls, v: float, info: Any) -> float:
        dur = info.data.get("duration")
        if dur is not None and v >= dur:
            raise ValueError(f"must be shorter than protocol.duration ({dur} s)")
        return v


class IdentificationSection(_Section):
    window: float = Field(
        DEFAULT_WINDOW,
        gt=0,
        le=0.5,
        description="Savitzky–Golay window, s (docs/identification.md)",
    )
    polyorder: int = Field(DEFAULT_POLYORDER, ge=1, le=8, description="Savitzky–Golay order")
    confidence: float = Field(0.95, gt=0.5, lt=1, description="confidence level of the CIs, 1")
    derivative: Literal["savgol", "gradient", "integral"] = Field(
        "savgol", description="how dẊ, dẌ are formed (integral: robust to displacement noise)"
    )


class CylinderSection(_Section):
    upper_radius: float = Field(0.04, ge=0, le=0.2, description="upper-arm cylinder radius, m")
    forearm_radius: float = Field(0.035, ge=0, le=0.2, description="forearm cylinder radius, m")


class RunSection(_Section):
    workers: int = Field(0, ge=0, le=256, description="worker processes; 0 = one per core")
    out: str = Field("results", description="output directory")
    exports: list[Literal["sto", "mot", "mat", "csv"]] = Field(
        default_factory=list, description="files `run` also writes to exports/ (docs/exports.md)"
    )

    @field_validator("out")
    @classmethod
    def _out(cls, v: str) -> str:
        return _printable(v, 4096)


class HumanSection(_Section):
    data: str = Field(
        "",
        description="CSV of a lab's human measurements; empty = the package's (docs/validation.md)",
    )

    @field_validator("data")
    @classmethod
    def _data(cls, v: str) -> str:
        return v if v == "" else _printable(v, 4096)


class GridSection(_Section):
    kind: Literal["postures", "rectangular", "polar", "points"] = Field(
        "postures",
        description="postures ([postures] section), rectangular, polar or points",
    )
    x: Pair = Field((0.03, 0.43), description="rectangular grid x range, m")
    y: Pair = Field((0.18, 0.48), description="rectangular grid y range, m")
    nx: int = Field(5, ge=1, le=200, description="rectangular grid points along x")
    ny: int = Field(4, ge=1, le=200, description="rectangular grid points along y")
    radius: Pair = Field((0.30, 0.50), description="polar grid radii from the shoulder, m")
    angle: Pair = Field((45.0, 120.0), description="polar grid angles from +x towards +y, degrees")
    n_radius: int = Field(3, ge=1, le=200, description="polar grid radii")
    n_angle: int = Field(4, ge=1, le=360, description="polar grid angles")
    points: list[Pair] = Field(
        default_factory=list, description="hand targets [[x, y], …] in m for kind = 'points'"
    )

    @field_validator("points")
    @classmethod
    def _targets(cls, v: list[tuple[float, float]]) -> list[tuple[float, float]]:
        return [_check_target(xy) for xy in v]

    @field_validator("x", "y", "radius", "angle")
    @classmethod
    def _ordered_range(cls, v: tuple[float, float]) -> tuple[float, float]:
        if not v[0] <= v[1]:
            raise ValueError(f"range {list(v)} must be [low, high] with low ≤ high")
        if max(abs(v[0]), abs(v[1])) > 360:
            raise ValueError(f"range {list(v)} is implausible (m or degrees)")
        return v


class ReflexSection(_Section):
    enabled: bool = Field(False, description="stretch reflex on every arm muscle")
    velocity_gain: float = Field(
        0.1, ge=0, le=10, description="excitation per fibre lengthening speed, 1/(L0/s)"
    )
    length_gain: float = Field(
        1.0, ge=0, le=100, description="excitation per fibre length change, 1/L0"
    )
    delay: float = Field(0.025, gt=0, le=0.2, description="transport delay, s")


class SweepSection(_Section):
    co_contraction: list[float] = Field(
        default_factory=lambda: [0.0],
        description="co-contraction levels: activation added to every arm muscle, 1",
    )
    co_contraction_mode: Literal["null_space", "floor"] = Field(
        "null_space",
        description="null_space (added, balanced) or floor (docs/sweep.md)",
    )
    hand_force: list[Pair] = Field(
        default_factory=lambda: [(0.0, 0.0)],
        description="hand forces [[Fx, Fy], …] held on the handle (replace [hold] hand_force), N",
    )
    settle_time: float = Field(
        0.5,
        gt=0,
        le=30,
        description="settling per condition, s (replaces protocol.settle_time)",
    )
    variants: list[str] = Field(
        default_factory=lambda: ["healthy"],
        description="presets or [sweep.custom] names (docs/sweep.md)",
    )
    custom: dict[str, dict[str, float]] = Field(
        default_factory=dict,
        description="free variants: name → {muscle = force factor}",
    )
    store_signals: bool = Field(
        False, description="keep the raw trial signals in the per-condition files"
    )
    retries: int = Field(1, ge=0, le=5, description="re-runs of a task that raised (execution)")
    task_unit: Literal["trial", "condition"] = Field(
        "trial", description="one dask task per trial, or per condition (execution)"
    )
    conditions_per_task: int = Field(
        1,
        ge=1,
        le=10_000,
        description="conditions in one task when task_unit = condition: fewer, longer tasks "
        "cost the client and the scheduler less per condition (execution)",
    )
    connect_timeout: float = Field(
        15.0,
        ge=1,
        le=600,
        description="longest wait to reach a --scheduler, handshake included, s (execution)",
    )
    worker_wait: float = Field(
        60.0,
        ge=1,
        le=86_400,
        description="longest wait on a --scheduler without workers, at the start or after "
        "all left, s (execution)",
    )
    store_writes: Literal["auto", "workers", "client"] = Field(
        "auto", description="who writes condition files: auto, workers or client (execution)"
    )
    store_url: str = Field(
        "", description="condition files elsewhere: shared path or fsspec URL (execution)"
    )
    max_conditions: int = Field(
        100_000,
        ge=1,
        le=CONDITIONS_CEILING,
        description="largest sweep run: more conditions are refused before planning (execution)",
    )
    grid: GridSection = Field(default_factory=GridSection)
    reflex: ReflexSection = Field(default_factory=ReflexSection)

    @field_validator("store_url")
    @classmethod
    def _store_url(cls, v: str) -> str:
        return v if v == "" else _printable(v, 4096)

    @field_validator("co_contraction")
    @classmethod
    def _levels(cls, v: list[float]) -> list[float]:
        if not v:
            raise ValueError("give at least one level")
        if any(not 0 <= x < 1 for x in v) or len(set(v)) != len(v):
            raise ValueError(f"levels {v} must be distinct values in [0, 1)")
        return v

    @field_validator("hand_force")
    @classmethod
    def _forces(cls, v: list[tuple[float, float]]) -> list[tuple[float, float]]:
        if not v:
            raise ValueError("give at least one hand force, e.g. [[0, 0]]")
        forces = [_check_force(f) for f in v]
        if len(set(forces)) != len(forces):
            raise ValueError(f"hand forces {[list(f) for f in forces[:8]]} must be distinct")
        return forces

    @field_validator("variants")
    @classmethod
    def _variants(cls, v: list[str]) -> list[str]:
        if not v or len(set(v)) != len(v):
            raise ValueError(f"variants {v[:8]} must be a non-empty list of distinct names")
        for name in v:
            _check_name(name, "variant")
        return v

    @field_validator("custom")
    @classmethod
    def _custom(cls, v: dict[str, dict[str, float]]) -> dict[str, dict[str, float]]:
        for name, table in v.items():
            _check_name(name, "variant")
            for muscle in table:
                if not 0 < len(muscle) <= 64 or not muscle.isprintable():
                    raise ValueError(
                        f"muscle name {muscle[:64]!r} in {name!r} must be 1–64 printable characters"
                    )
        return v


def _check_name(name: str, what: str) -> None:
    if not NAME_PATTERN.fullmatch(name):
        raise ValueError(
            f"{what} name {name[:80]!r} must start with a letter and have at most 64 letters, "
            "digits, '_' or '-' (it names files and figures)"
        )
