"""What in two arm models bears on K, B and M, read side by side (``compare-engines --model``).

An OpenSim ``.osim`` file (read with the opensim API, as the file gives it) and a MuJoCo plant
(the compiled model as it is measured: MyoArm's edits and calibrated joint damping applied):

* per muscle, matched by name: maximal isometric force F0 (N), optimal fibre length L0 (m),
  tendon slack length L_s (m), the wrapping surfaces and path points (sites) of its path, and
  which of shoulder and elbow it crosses (from the segments its path runs over);
* per segment (humerus, ulna, radius, hand = the hand body and every body distal to it,
  forearm + hand = the ulna and every body distal to it): mass
  (kg) and principal moments of inertia about its centre (kg·m², largest first, the bodies
  of the hand composed in the model's default pose);
* the joint damping each engine applies (N·m·s/rad): MuJoCo's ``dof_damping``; on OpenSim the
  ``CoordinateLimitForce`` elements, whose damping acts only beyond their limits, so that one
  whose limit lies beyond the whole coordinate range damps everywhere in it.

MuJoCo's F0, L0 and L_s are those the project derives from gainprm and lengthrange
(:mod:`armimpedance.model.mujoco.muscles`; docs/muscle_stiffness.md). The comparison of the
two models is :func:`match_muscles` and :func:`group_forces`; docs/opensim.md has the numbers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from armimpedance.model.params import PlantConfig

__all__ = [
    "SEGMENTS",
    "ModelProperties",
    "MuscleMatch",
    "MuscleProperties",
    "Segment",
    "group_forces",
    "match_muscles",
    "mujoco_properties",
    "opensim_properties",
]

#: Segments reported, proximal to distal; "forearm + hand" is the ulna and all distal to it.
SEGMENTS = ("humerus", "ulna", "radius", "hand", "forearm + hand")
#: segments made of a body and every body distal to it (the others are one body each)
_SUBTREES = ("hand", "forearm + hand")


@dataclass(frozen=True)
class MuscleProperties:
    """One muscle: F0 (N), L0 (m), L_s (m), wrapping surfaces and path sites of its path (counts),
    the joints it crosses (a subset of ("shoulder", "elbow"))."""

    name: str
    max_isometric_force: float
    optimal_fibre_length: float
    tendon_slack_length: float
    wrap_objects: int
    path_points: int
    crosses: tuple[str, ...]
    #: maximal contraction velocity, L0/s (the force–velocity curve's scale: B ∝ F/(vmax·L0))
    max_velocity: float = float("nan")


@dataclass(frozen=True)
class Segment:
    """A segment's mass (kg) and principal moments of inertia about its centre of mass
    (kg·m², largest first), its bodies taken together in the model's default pose (the hand:
    the hand body and every body distal to it); ``body`` names the segment's first body."""

    body: str
    mass: float
    moments: tuple[float, float, float]


@dataclass(frozen=True)
class ModelProperties:
    """The properties of one model that bear on K, B and M (units as the fields say)."""

    label: str
    muscles: tuple[MuscleProperties, ...]
    segments: dict[str, Segment]
    #: coordinate or joint → damping acting at the measured postures, N·m·s/rad
    joint_damping: dict[str, float]
    #: how the damping and anything else read was interpreted, one sentence each
    notes: tuple[str, ...] = field(default_factory=tuple)

    def muscle(self, name: str) -> MuscleProperties:
        return next(m for m in self.muscles if m.name == name)


@dataclass(frozen=True)
class MuscleMatch:
    """Muscles matched by name (in the first model's order) and those only one model has."""

    matched: tuple[tuple[MuscleProperties, MuscleProperties], ...]
    only_first: tuple[str, ...]
    only_second: tuple[str, ...]


def match_muscles(first: ModelProperties, second: ModelProperties) -> MuscleMatch:
    """Pair the muscles of ``first`` and ``second`` by exact name."""
    other = {m.name: m for m in second.muscles}
    pairs = tuple((m, other[m.name]) for m in first.muscles if m.name in other)
    mine = {m.name for m in first.muscles}
    return MuscleMatch(
        pairs,
        tuple(m.name for m in first.muscles if m.name not in other),
        tuple(m.name for m in second.muscles if m.name not in mine),
    )


def group_forces(props: ModelProperties, names: set[str] | None = None) -> dict[str, float]:
    """Σ F0 (N) of the muscles crossing the shoulder and of those crossing the elbow (a muscle
    crossing both counts in both), over ``names`` (default: all muscles)."""
    chosen = [m for m in props.muscles if names is None or m.name in names]
    return {
        joint: float(sum(m.max_isometric_force for m in chosen if joint in m.crosses))
        for joint in ("shoulder", "elbow")
    }


def _crosses(levels: list[int]) -> tuple[str, ...]:
    """Joints a path crosses, from the segment levels of its points (0 trunk … 4 hand)."""
    lo, hi = min(levels), max(levels)
    out = []
    if lo == 0 and hi >= 1:
        out.append("shoulder")
    if lo <= 1 and hi >= 2:
        out.append("elbow")
    return tuple(out)


def _principal(inertia: np.ndarray) -> tuple[float, float, float]:
    vals = sorted(np.linalg.eigvalsh(inertia).tolist(), reverse=True)
    return (vals[0], vals[1], vals[2])


#: (mass kg, centre of mass m, inertia about it kg·m², all in one frame) of one body
Part = tuple[float, np.ndarray, np.ndarray]


def _composite(parts: list[Part]) -> tuple[float, tuple[float, float, float]]:
    """Mass (kg) and principal moments (kg·m², about the common centre of mass) of rigidly
    joined bodies: Σ (R I Rᵀ + m(|r|²1 − r rᵀ)), r from the common centre."""
    mass = sum(p[0] for p in parts)
    centre = sum(p[0] * p[1] for p in parts) / mass
    total = np.zeros((3, 3))
    for m, c, inertia in parts:
        r = c - centre
        total += inertia + m * (r @ r * np.eye(3) - np.outer(r, r))
    return float(mass), _principal(total)


# ------------------------------------------------------------------------------ OpenSim
def opensim_properties(
    path: str | Path, body_map: tuple[tuple[str, str], ...] = ()
) -> ModelProperties:
    """The properties of the ``.osim`` file at ``path`` as the file gives them (ModelError,
    exit 2, for a file that is not a readable OpenSim model or lacks a role body)."""
    import opensim as osim
    from armimpedance.model.opensim.io import configure_logging, load_model
    from armimpedance.model.opensim.roles import distal_bodies, find_roles

    configure_logging()
    model = load_model(path)
    roles = find_roles(model, body_map, str(path))
    bodies = model.getBodySet()
    names = [bodies.get(i).getName() for i in range(bodies.getSize())]
    radius = next((b for b in ("radius", "radius_r") if b in names), None)
    level = {b: 0 for b in names}
    chain = [("humerus", 1), ("forearm", 2), ("hand", 4)]
    for role, lv in chain:
        for b in distal_bodies(model, roles[role]):
            level[b] = lv
    if radius is not None:
        for b in distal_bodies(model, radius):
            level[b] = max(level.get(b, 0), 3)
    muscles = []
    ms = model.getMuscles()
    for i in range(ms.getSize()):
        mus = ms.get(i)
        gp = osim.GeometryPath.safeDownCast(mus.getPath())
        points = gp.getPathPointSet()
        bodies_on = [
            points.get(k).getParentFrame().findBaseFrame().getName()
            for k in range(points.getSize())
        ]
        muscles.append(
            MuscleProperties(
                mus.getName(),
                float(mus.getMaxIsometricForce()),
                float(mus.getOptimalFiberLength()),
                float(mus.getTendonSlackLength()),
                int(gp.getWrapSet().getSize()),
                int(points.getSize()),
                _crosses([level.get(b, 0) for b in bodies_on]),
                float(mus.getMaxContractionVelocity()),
            )
        )
    seg_bodies = {"humerus": roles["humerus"], "ulna": roles["forearm"], "hand": roles["hand"]}
    seg_bodies["forearm + hand"] = roles["forearm"]
    if radius is not None:
        seg_bodies["radius"] = radius
    state = model.initSystem()  # the default pose: where the hand's bodies sit relative
    segments = {}
    for seg in SEGMENTS:
        if seg in seg_bodies:
            root = seg_bodies[seg]
            members = distal_bodies(model, root) if seg in _SUBTREES else [root]
            parts = [_osim_part(bodies.get(b), state) for b in members]
            segments[seg] = Segment(root, *_composite(parts))
    damping, notes = _limit_force_damping(model)
    return ModelProperties(Path(path).name, tuple(muscles), segments, damping, notes)


def _osim_part(body: Any, state: Any) -> Part:
    """``body``'s mass, centre and inertia about the centre in ground, at ``state``."""
    inertia = body.getInertia()
    (xx, yy, zz), (xy, xz, yz) = (
        [v.get(k) for k in range(3)] for v in (inertia.getMoments(), inertia.getProducts())
    )
    local = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    rot = body.getTransformInGround(state).R()
    r = np.array([[rot.get(i, j) for j in range(3)] for i in range(3)])
    centre = body.findStationLocationInGround(state, body.getMassCenter())
    return float(body.getMass()), np.array([centre.get(k) for k in range(3)]), r @ local @ r.T


def _limit_force_damping(model: Any) -> tuple[dict[str, float], tuple[str, ...]]:
    """Damping (N·m·s/rad) of the CoordinateLimitForce elements that act over their whole
    coordinate's range (a limit beyond the range), and a note per element read."""
    import opensim as osim

    fs = model.getForceSet()
    damping: dict[str, float] = {}
    notes = []
    for i in range(fs.getSize()):
        force = osim.CoordinateLimitForce.safeDownCast(fs.get(i))
        if force is None:
            continue
        coord = model.getCoordinateSet().get(force.getPropertyByName("coordinate").toString())
        rotational = coord.getMotionType() == 1  # OpenSim: 1 rotational, 2 translational
        to_si = 180.0 / math.pi if rotational else 1.0  # the element's units are per degree
        lo = float(force.getPropertyByName("lower_limit").toString())
        hi = float(force.getPropertyByName("upper_limit").toString())
        r0, r1 = coord.getRangeMin(), coord.getRangeMax()
        if rotational:
            r0, r1 = math.degrees(r0), math.degrees(r1)
        d = float(force.getPropertyByName("damping").toString()) * to_si
        everywhere = lo >= r1 or hi <= r0
        where = "over the whole range" if everywhere else f"beyond [{lo:g}, {hi:g}]"
        notes.append(f"{force.getName()} on {coord.getName()}: damping {d:.4g} {where}")
        if everywhere and d > 0:
            damping[coord.getName()] = damping.get(coord.getName(), 0.0) + d
    return damping, tuple(notes)


# ------------------------------------------------------------------------------- MuJoCo
def mujoco_properties(plant: PlantConfig) -> ModelProperties:
    """The properties of the MuJoCo arm ``plant`` builds, read off the compiled model the
    measurement uses (MyoArm as ``run`` measures it: ``load_config().measure_config().plant``,
    which carries its calibrated joint damping)."""
    import mujoco

    from armimpedance.model.mujoco.statics import _descends
    from armimpedance.model.registry import build_engine

    eng: Any = build_engine(plant)
    m, lay = eng.model, eng.layout
    levels = [(lay.humerus_body, 1), (lay.forearm_body, 2), ("radius_r", 3), (lay.hand_body, 4)]
    roots = [(m.body(b).id, lv) for b, lv in levels if _has_body(m, b)]

    def level(body: int) -> int:
        return max((lv for root, lv in roots if _descends(m, body, root)), default=0)

    ids = np.asarray(eng.muscle_ids)
    slack, f0 = eng.tendon_properties()
    l0 = eng.optimal_fibre_lengths()
    geoms = {int(mujoco.mjtWrap.mjWRAP_SPHERE), int(mujoco.mjtWrap.mjWRAP_CYLINDER)}
    muscles = []
    for k, name in enumerate(eng.muscle_names):
        act = int(ids[k])
        wraps, sites, lvls = 0, 0, []
        if m.actuator_trntype[act] == mujoco.mjtTrn.mjTRN_TENDON:
            ten = int(m.actuator_trnid[act, 0])
            for w in range(m.tendon_adr[ten], m.tendon_adr[ten] + m.tendon_num[ten]):
                kind = int(m.wrap_type[w])
                if kind == int(mujoco.mjtWrap.mjWRAP_SITE):
                    sites += 1
                    lvls.append(level(int(m.site_bodyid[m.wrap_objid[w]])))
                elif kind in geoms:
                    wraps += 1
        muscles.append(
            MuscleProperties(
                str(name),
                float(f0[k]),
                float(l0[k]),
                float(slack[k]),
                wraps,
                sites,
                _crosses(lvls) if lvls else (),
                float(m.actuator_gainprm[act, 6]),  # MuJoCo's vmax, L0/s
            )
        )
    data = mujoco.MjData(m)
    mujoco.mj_kinematics(m, data)  # the model's reference pose (qpos0)

    def part(b: int) -> Part:
        r = data.ximat[b].reshape(3, 3)
        return float(m.body_mass[b]), data.xipos[b].copy(), r @ np.diag(m.body_inertia[b]) @ r.T

    segments = {}
    names = (lay.humerus_body, lay.forearm_body, "radius_r", lay.hand_body, lay.forearm_body)
    for seg, body in zip(SEGMENTS, names, strict=True):
        if _has_body(m, body):
            b = m.body(body).id
            subtree = [i for i in range(m.nbody) if _descends(m, i, b)]
            members = subtree if seg in _SUBTREES else [b]
            segments[seg] = Segment(body, *_composite([part(i) for i in members]))
    damping = {n: float(m.dof_damping[m.joint(n).dofadr[0]]) for n in eng.damped_joints}
    note = (
        f"dof_damping as measured: the model's own × [arm] joint_damping "
        f"{plant.arm.joint_damping:g}",
    )
    return ModelProperties(f"{plant.model} (MuJoCo)", tuple(muscles), segments, damping, note)


def _has_body(m: Any, name: str) -> bool:
    try:
        m.body(name)
    except KeyError:
        return False
    return True
