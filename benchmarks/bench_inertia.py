"""Issue 20: why MyoArm's endpoint inertia is larger than the two-link cylinder arm's.

The seed compares its estimated inertia with a two-link arm of uniform cylinders "of the same
masses and lengths as the model's upper arm and forearm/hand" and finds it smaller; on the
default MyoArm the report finds the fitted M 1.14× the cylinder arm's (ellipse area, median).
Everything here is the model's own linearisation (no trial is simulated; M does not depend on
the activations or the muscle-stiffness model):

* Λ = (J N M⁻¹ Nᵀ Jᵀ)⁻¹ with every arm coordinate free (``endpoint_reference``, "free"), and
  with the braced coordinates (pro/supination, wrist deviation and flexion) locked ("locked"),
  and with the wrist alone locked (what the trials see: the wrist brace holds the hand at the
  perturbation's frequencies, and ``--run``'s fitted M follows that Λ);
* the joint-space inertia rebuilt body by body, Σ_b Tᵀ(m_b J_bᵀJ_b + J_ωᵀ I_b J_ω)T + armature
  + the elbow carriage, checked against the plant's own; with the braced coordinates locked
  Λ is linear in it, so each body's share of Λ is printed (the shares sum to Λ);
* the cylinder arm exactly as the report builds it (``measurement.conclude``: the plant's
  ``segment_properties``, ``[cylinder]`` radii), split into its two links the same way;
* MoBL-ARMS's own masses, centres of mass and inertias on MyoArm's bodies (their frames
  coincide), and MoBL-ARMS itself on the OpenSim engine, if a file is given: ``--model PATH`` or
  ``ARMIMPEDANCE_MOBL_ARMS`` (not shipped: docs/validation.md says where it comes from).

    python benchmarks/bench_inertia.py [--model MOBL_ARMS.osim] [--run RESULTS_DIR] [--quick]

(``--quick``: three postures; ``--run``: an ``armimpedance run`` of the seed postures, whose
fitted M is set beside Λ free and locked.)

Prints markdown tables (docs/validation.md quotes them with the date of the run).
"""

from __future__ import annotations

import argparse
import os
import sys
import xml.etree.ElementTree as ET
from collections.abc import Callable
from dataclasses import dataclass, replace
from datetime import UTC, datetime
from pathlib import Path

import mujoco
import numpy as np
from scipy.linalg import null_space

from armimpedance.config import load_config
from armimpedance.errors import ModelError, StoreError
from armimpedance.identify import two_link_endpoint_inertia
from armimpedance.identify.two_link import two_link_ik, two_link_jacobian, two_link_mass_matrix
from armimpedance.model.engine import Linearisation, SegmentProperties
from armimpedance.model.mujoco.experiment import CARRIAGE_MASS
from armimpedance.model.mujoco.plant import MuJoCoPlant
from armimpedance.model.mujoco.rhythm import coupling_jacobian
from armimpedance.model.osim_file import check_osim_file
from armimpedance.model.reference import endpoint_reference
from armimpedance.model.registry import build_engine
from armimpedance.posture import solve_posture
from armimpedance.report.findings import ellipse_size, shape_ratio
from armimpedance.report.schema import COL, CONDITION, ROW
from armimpedance.report.store import read_results
from armimpedance.sweep import seed_postures

#: the four solved coordinates; the three after them are braced
SOLVED = 4
CENTRAL = "x05"  # (0.23, 0.33) m, the seed's central posture
GIRDLE = ("clavicle_r", "clavphant_r", "scapula_r", "scapphant_r", "humphant_r", "humphant1_r")
GROUPS = ("shoulder girdle + phantoms", "humerus", "ulna", "radius", "hand", "rest")
#: MyoArm body ← MoBL-ARMS body (MyoArm's lunate_r / capitate_r sit at MoBL's proximal_row /
#: hand joint offsets, (0.018, −0.242, 0.025) and (0.003992, −0.015054, 0.002327) m)
MOBL_BODY = {
    "clavicle_r": "clavicle",
    "clavphant_r": "clavphant",
    "scapula_r": "scapula",
    "scapphant_r": "scapphant",
    "humphant_r": "humphant",
    "humphant1_r": "humphant1",
    "humerus_r": "humerus",
    "ulna_r": "ulna",
    "radius_r": "radius",
    "lunate_r": "proximal_row",
    "capitate_r": "hand",
}


@dataclass(frozen=True)
class Inertial:
    """A body's mass (kg), centre of mass (m) and inertia tensor about it (kg·m²), body frame."""

    mass: float
    com: np.ndarray
    tensor: np.ndarray


def size(a: np.ndarray) -> float:
    """The report's ellipse size (area, kg²) of one 2 × 2 inertia."""
    return float(ellipse_size(a[None])[0])


def shape(a: np.ndarray) -> float:
    """The report's axis ratio (major / minor) of one 2 × 2 inertia."""
    return float(shape_ratio(a[None])[0])


def myoarm_inertials(m: mujoco.MjModel) -> dict[str, Inertial]:
    out = {}
    for b in range(1, m.nbody):
        r = np.zeros(9)
        mujoco.mju_quat2Mat(r, m.body_iquat[b])
        r = r.reshape(3, 3)
        tensor = r @ np.diag(m.body_inertia[b]) @ r.T
        out[m.body(b).name] = Inertial(float(m.body_mass[b]), m.body_ipos[b].copy(), tensor)
    return out


def mobl_inertials(path: Path) -> dict[str, Inertial]:
    """Every ``<Body>`` of an OpenSim 4 file: mass, mass_center, inertia (xx yy zz xy xz yz)."""
    out = {}
    for e in ET.parse(path).getroot().iter("Body"):
        try:
            xx, yy, zz, xy, xz, yz = (float(v) for v in e.findtext("inertia", "").split())
            com = np.array([float(v) for v in e.findtext("mass_center", "").split()])
            mass = float(e.findtext("mass", "nan"))
        except ValueError:
            continue
        t = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
        out[str(e.get("name"))] = Inertial(mass, com, t)
    return out


def hand_bodies(m: mujoco.MjModel) -> list[str]:
    """lunate_r and every body welded below it (the rigid hand)."""
    root = m.body("lunate_r").id
    out = []
    for b in range(m.nbody):
        k = b
        while k > 0 and k != root:
            k = m.body_parentid[k]
        if k == root:
            out.append(m.body(b).name)
    return out


def group_of(m: mujoco.MjModel) -> Callable[[str], str]:
    hand = set(hand_bodies(m))

    def group(name: str) -> str:
        if name in GIRDLE:
            return GROUPS[0]
        if name in hand:
            return "hand"
        return {"humerus_r": "humerus", "ulna_r": "ulna", "radius_r": "radius"}.get(name, "rest")

    return group


def with_mobl(
    m: mujoco.MjModel, mine: dict[str, Inertial], mobl: dict[str, Inertial], phantom: float
) -> dict[str, Inertial]:
    """MyoArm's bodies with MoBL-ARMS's inertial parameters: MoBL's hand (proximal_row, hand)
    replaces MyoArm's whole hand; the phantoms keep the neutralised inertia both engines give
    them (``[arm] phantom_inertia``), with MoBL's mass."""
    out = {n: v for n, v in mine.items() if n not in hand_bodies(m)}
    for name, theirs in MOBL_BODY.items():
        src = mobl[theirs]
        tensor = np.eye(3) * phantom if name in GIRDLE and "phant" in name else src.tensor
        out[name] = Inertial(src.mass, src.com, tensor)
    return out


def joint_inertia(
    eng: MuJoCoPlant, u: np.ndarray, bodies: dict[str, Inertial]
) -> dict[str, np.ndarray]:
    """Each body's Tᵀ(m JᵀJ + J_ωᵀ I J_ω)T at ``u`` (kg·m², arm coordinates), the joints'
    armature and the elbow carriage."""
    m, d = eng.model, eng.data
    eng.set_arm(u)
    mujoco.mj_comPos(m, d)
    t = coupling_jacobian(m, d.qpos, eng.index.arm_dadr)
    out = {}
    for name, b in bodies.items():
        k = m.body(name).id
        r = d.xmat[k].reshape(3, 3)
        jp, jr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
        mujoco.mj_jac(m, d, jp, jr, d.xpos[k] + r @ b.com, k)
        part = b.mass * jp.T @ jp + jr.T @ (r @ b.tensor @ r.T) @ jr
        out[name] = t.T @ part @ t
    out["armature"] = t.T @ np.diag(m.dof_armature) @ t
    je = np.zeros((3, m.nv))
    mujoco.mj_jacSite(m, d, je, None, eng.index.sites["elbow_centre"])
    out["elbow carriage"] = CARRIAGE_MASS * t.T @ je[:2].T @ je[:2] @ t
    return out


def locked_map(lin: Linearisation) -> np.ndarray:
    """G with Λ_locked = Gᵀ M_u[:4, :4] G: the braced coordinates locked, the supports kept, the
    two remaining motions mapped to the hand (J N square)."""
    n = null_space(lin.support_jacobian[:, :SOLVED])
    return n @ np.linalg.inv(lin.hand_jacobian[:, :SOLVED] @ n)


def free_inertia(lin: Linearisation, mq: np.ndarray, n: int | None = None) -> np.ndarray:
    """Λ (kg) for the joint-space inertia ``mq`` with the first ``n`` coordinates free and the
    rest locked (default: every coordinate free)."""
    k = slice(0, n)
    return endpoint_reference(
        replace(
            lin,
            stiffness=lin.stiffness[k, k],
            damping=lin.damping[k, k],
            inertia=mq[k, k],
            hand_jacobian=lin.hand_jacobian[:, k],
            support_jacobian=lin.support_jacobian[:, k],
        )
    ).M


def cylinder(hand: np.ndarray, seg: SegmentProperties, r1: float, r2: float) -> dict:
    """Λ_cyl (as the report) and its two links' shares (M is linear in each link's mass)."""
    geo = {"l1": seg.upper_length, "l2": seg.forearm_length}
    q = two_link_ik(hand, **geo, elbow="ccw")
    j_inv = np.linalg.inv(two_link_jacobian(q, **geo))

    def mq(m2_scale: float) -> np.ndarray:
        return two_link_mass_matrix(
            q, **geo, m1=seg.upper_mass, m2=m2_scale * seg.forearm_mass, r1=r1, r2=r2
        )

    link2 = mq(2.0) - mq(1.0)
    total = two_link_endpoint_inertia(
        hand, **geo, m1=seg.upper_mass, m2=seg.forearm_mass, r1=r1, r2=r2, elbow="ccw"
    )
    return {
        "total": total,
        "upper arm": j_inv.T @ (mq(1.0) - link2) @ j_inv,
        "forearm + hand": j_inv.T @ link2 @ j_inv,
        "m2": seg.forearm_mass,
    }


def lumped(eng: MuJoCoPlant, bodies: dict[str, Inertial], names: list[str]) -> Inertial:
    """The bodies ``names`` as one rigid body at the arm as placed: mass (kg), centre (m) and
    tensor about it (kg·m²), world frame."""
    m, d = eng.model, eng.data
    mass, first, tensor = 0.0, np.zeros(3), np.zeros((3, 3))
    parts = []
    for n in names:
        b, k = bodies[n], m.body(n).id
        r = d.xmat[k].reshape(3, 3)
        c = d.xpos[k] + r @ b.com
        parts.append((b.mass, c, r @ b.tensor @ r.T))
        mass += b.mass
        first += b.mass * c
    com = first / mass
    for mb, c, t in parts:
        off = c - com
        tensor += t + mb * (off @ off * np.eye(3) - np.outer(off, off))
    return Inertial(mass, com, tensor)


def segment_table(
    eng: MuJoCoPlant,
    u: np.ndarray,
    sets: dict[str, dict[str, Inertial]],
    seg: SegmentProperties,
    radii: tuple[float, float],
) -> None:
    m, d = eng.model, eng.data
    eng.set_arm(u)
    joint = {
        "shoulder": d.xpos[m.body("humerus_r").id].copy(),
        "elbow": d.site_xpos[eng.index.sites["elbow_centre"]].copy(),
        "wrist": d.xpos[m.body("lunate_r").id].copy(),
    }
    print(
        f"## The segments, at {CENTRAL} (arm as placed there; world frame, vertical = z)\n\n"
        "Per segment: mass; its centre's distance from the proximal joint centre (GH, elbow "
        "centre, wrist = lunate origin); principal moments about its centre; the moment about "
        "the vertical axis through its centre (I_zz, the one the planar arm turns about) and "
        "through the proximal joint (I_zz + m·(horizontal distance)²).\n"
    )
    print(
        "| segment | model | mass kg | centre from joint mm | principal I g·m² | "
        "I_zz g·m² | I_zz about joint g·m² |"
    )
    print("|---" * 7 + "|")
    hand = [n for n in hand_bodies(m)]
    rows = (
        ("shoulder girdle + phantoms", list(GIRDLE), "shoulder"),
        ("humerus (upper arm)", ["humerus_r"], "shoulder"),
        ("ulna", ["ulna_r"], "elbow"),
        ("radius", ["radius_r"], "elbow"),
        ("hand", hand, "wrist"),
        ("forearm + hand", ["ulna_r", "radius_r", *hand], "elbow"),
    )
    for label, names, at in rows:
        for model, bodies in sets.items():
            present = [n for n in names if n in bodies and bodies[n].mass > 0]
            if not present:
                continue
            b = lumped(eng, bodies, present)
            off = b.com - joint[at]
            izz = b.tensor[2, 2]
            print(
                f"| {label} | {model} | {b.mass:.4f} | {1e3 * np.linalg.norm(off):.1f} | "
                + " / ".join(f"{1e3 * v:.3f}" for v in np.linalg.eigvalsh(b.tensor)[::-1])
                + f" | {1e3 * izz:.3f} | {1e3 * (izz + b.mass * off[:2] @ off[:2]):.3f} |"
            )
    for label, mass, length, r in (
        ("link 1 (upper arm)", seg.upper_mass, seg.upper_length, radii[0]),
        ("link 2 (forearm + hand)", seg.forearm_mass, seg.forearm_length, radii[1]),
    ):
        i_c = mass * (3 * r**2 + length**2) / 12
        print(
            f"| {label} | cylinder (r {1e3 * r:.0f} mm, l {1e3 * length:.1f} mm) | {mass:.4f} | "
            f"{1e3 * length / 2:.1f} | {1e3 * i_c:.3f} / {1e3 * i_c:.3f} / "
            f"{1e3 * mass * r**2 / 2:.3f} | {1e3 * i_c:.3f} | "
            f"{1e3 * (i_c + mass * length**2 / 4):.3f} |"
        )
    print()


@dataclass
class AtPosture:
    label: str
    free: dict[str, np.ndarray]  # variant → Λ with every coordinate free, kg
    locked: dict[str, np.ndarray]  # variant → Λ with the braced coordinates locked, kg
    shares: dict[str, np.ndarray]  # group → its share of the locked Λ (MyoArm), kg
    cyl: dict[str, dict]  # cylinder arm per mass set
    check: float  # max |Σ_b M_b − M_u|, kg·m²
    wrist_locked: np.ndarray  # MyoArm's Λ with the wrist locked, pro/supination free, kg


def variants(
    m: mujoco.MjModel, mine: dict[str, Inertial], mobl: dict[str, Inertial] | None, phantom: float
) -> dict[str, dict[str, Inertial]]:
    """MyoArm's inertial parameters and the one-at-a-time changes the tables compare."""
    hand = hand_bodies(m)
    no_spin = {
        n: (Inertial(b.mass, b.com, 0 * b.tensor) if n in hand and n != "lunate_r" else b)
        for n, b in mine.items()
    }
    out = {"MyoArm": mine, "MyoArm, hand bones' own inertia 0": no_spin}
    if mobl is None:
        return out
    theirs = with_mobl(m, mine, mobl, phantom)
    out["MyoArm, MoBL's hand"] = {
        **{n: b for n, b in mine.items() if n not in hand},
        **{n: theirs[n] for n in ("lunate_r", "capitate_r")},
    }
    out["MyoArm, MoBL's radius"] = {**mine, "radius_r": theirs["radius_r"]}
    out["MyoArm, MoBL's girdle"] = {**mine, **{n: theirs[n] for n in GIRDLE}}
    out["MyoArm, MoBL's humerus + ulna"] = {
        **mine,
        **{n: theirs[n] for n in ("humerus_r", "ulna_r")},
    }
    out["MoBL's inertial parameters on MyoArm"] = theirs
    return out


def forearm_mass(m: mujoco.MjModel, bodies: dict[str, Inertial]) -> float:
    hand = set(hand_bodies(m))
    return sum(b.mass for n, b in bodies.items() if n in hand or n in ("ulna_r", "radius_r"))


def at_posture(
    eng: MuJoCoPlant,
    label: str,
    u: np.ndarray,
    hand: np.ndarray,
    sets: dict[str, dict[str, Inertial]],
    seg: SegmentProperties,
    radii: tuple[float, float],
) -> AtPosture:
    lin = eng.linearise(u, np.zeros(len(eng.muscle_names)))
    g = locked_map(lin)
    free, locked, cyl, shares = {}, {}, {}, {}
    check, wrist_only = 0.0, np.full((2, 2), np.nan)
    group = group_of(eng.model)
    for name, bodies in sets.items():
        parts = joint_inertia(eng, u, bodies)
        mq = sum(parts.values())
        free[name] = free_inertia(lin, mq)
        locked[name] = g.T @ mq[:SOLVED, :SOLVED] @ g
        if name == "MyoArm":  # the wrist alone locked, pro/supination free
            wrist_only = free_inertia(lin, mq, SOLVED + 1)
        mass = replace(seg, forearm_mass=forearm_mass(eng.model, bodies))
        cyl[name] = cylinder(hand, mass, *radii)
        if name == "MyoArm":
            check = float(np.abs(mq - lin.inertia).max())
            for part, mb in parts.items():
                key = group(part) if part in bodies else part
                shares[key] = shares.get(key, 0) + g.T @ mb[:SOLVED, :SOLVED] @ g
    return AtPosture(label, free, locked, shares, cyl, check, wrist_only)


def mobl_engine(path: Path) -> tuple[object, dict[str, tuple[np.ndarray, np.ndarray]]] | None:
    """MoBL-ARMS on the OpenSim engine: Λ free and locked at each seed posture, and its own
    cylinder arm's; None (and a line saying why) if OpenSim cannot be used."""
    try:
        cfg = load_config(overrides={"engine.name": "opensim", "engine.model": str(path)})
        return build_engine(cfg.measure_config().plant), {}
    except (ImportError, ModelError) as exc:
        print(f"(MoBL-ARMS on the OpenSim engine skipped: {exc})\n")
        return None


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--model", help="MoBL-ARMS .osim (default: $ARMIMPEDANCE_MOBL_ARMS)")
    ap.add_argument("--quick", action="store_true", help="three seed postures")
    ap.add_argument("--run", help="a results directory of the seed postures: its fitted M too")
    args = ap.parse_args()
    path = args.model or os.environ.get("ARMIMPEDANCE_MOBL_ARMS")
    try:
        file = check_osim_file(path) if path else None
        fitted = fitted_inertia(args.run) if args.run else {}
    except (ModelError, StoreError, FileNotFoundError) as exc:
        print(f"bench_inertia: {exc}", file=sys.stderr)
        return 2
    print(f"bench_inertia, {datetime.now(UTC).isoformat(timespec='seconds')}\n")
    cfg = load_config().measure_config()
    eng = build_engine(cfg.plant)
    assert isinstance(eng, MuJoCoPlant)  # the default engine: the study is on MyoArm
    seg = eng.segment_properties()
    radii = (cfg.cylinder.upper_radius, cfg.cylinder.forearm_radius)
    mine = myoarm_inertials(eng.model)
    mobl = mobl_inertials(file) if file else None
    sets = variants(eng.model, mine, mobl, cfg.plant.arm.phantom_inertia)
    specs = seed_postures()
    if args.quick:
        specs = [s for s in specs if s.label in ("x01", CENTRAL, "y08")]
    postures = {s.label: solve_posture(eng, s.x, s.y) for s in specs}
    results = [
        at_posture(eng, lb, p.coordinates, p.hand[:2], sets, seg, radii)
        for lb, p in postures.items()
    ]
    osim = mobl_engine(file) if file else None
    mobl_rows = {}
    if osim is not None:
        plant = osim[0]
        oseg = plant.segment_properties()
        for s in specs:
            p = solve_posture(plant, s.x, s.y)
            lin = plant.linearise(p.coordinates, np.full(len(plant.muscle_names), 0.02))
            g = locked_map(lin)
            mobl_rows[s.label] = (
                endpoint_reference(lin).M,
                g.T @ lin.inertia[:SOLVED, :SOLVED] @ g,
                cylinder(p.hand[:2], oseg, *radii)["total"],
            )
    ratios(results, mobl_rows)
    if fitted:
        against_fit(results, fitted)
    one_at_a_time(results)
    central = next((r for r in results if r.label == CENTRAL), results[0])
    shares(central)
    segment_table(eng, postures[central.label].coordinates, sets_for_table(sets), seg, radii)
    if osim is not None:
        print(f"MoBL-ARMS on the OpenSim engine: {osim[0].segment_properties()}\n")
    return 0


def fitted_inertia(run: str) -> dict[str, np.ndarray]:
    """Condition label → fitted M (kg) of a results directory."""
    ds = read_results(run)
    m = ds["M"].transpose(CONDITION, ROW, COL).values
    return {str(c): m[i] for i, c in enumerate(ds[CONDITION].values)}


def against_fit(results: list[AtPosture], fitted: dict[str, np.ndarray]) -> None:
    print("## The fitted M against Λ free and locked (size ratio; the run given)\n")
    print(
        "| posture | fitted / free | fitted / locked | fitted / wrist alone locked | "
        "fitted / cylinder |"
    )
    print("|---|---|---|---|---|")
    cols: list[list[float]] = [[], [], [], []]
    for r in results:
        if r.label not in fitted:
            continue
        f = fitted[r.label]
        vals = [size(f) / size(r.free["MyoArm"]), size(f) / size(r.locked["MyoArm"])]
        vals += [size(f) / size(r.wrist_locked), size(f) / size(r.cyl["MyoArm"]["total"])]
        for c, v in zip(cols, vals, strict=True):
            c.append(v)
        print(f"| {r.label} | " + " | ".join(f"{v:.3f}" for v in vals) + " |")
    if cols[0]:
        print("| **median** | " + " | ".join(f"**{np.median(c):.3f}**" for c in cols) + " |")
    print()


def sets_for_table(sets: dict[str, dict[str, Inertial]]) -> dict[str, dict[str, Inertial]]:
    keep = ("MyoArm", "MoBL's inertial parameters on MyoArm")
    return {("MoBL-ARMS" if k != "MyoArm" else k): v for k, v in sets.items() if k in keep}


def ratios(results: list[AtPosture], mobl_rows: dict) -> None:
    print("## Size of Λ against the cylinder arm's (ellipse area ratio)\n")
    print(
        "free: every arm coordinate free (the report's reference Λ); locked: pro/supination "
        "and wrist locked; wrist alone locked: what the trials see (the fitted M follows it, "
        "docs/validation.md). "
        "Each cylinder arm has the masses of its row's model.\n"
    )
    head = ["posture", "MyoArm free", "MyoArm locked", "wrist alone locked", "free/locked"]
    theirs = "MoBL's inertial parameters on MyoArm"
    if theirs in results[0].free:
        head += ["MoBL params on MyoArm free", "locked"]
    if mobl_rows:
        head += ["MoBL-ARMS (OpenSim) free", "locked"]
    head.append("max |Σ_b M_b − M_u| kg·m²")
    print("| " + " | ".join(head) + " |")
    print("|---" * len(head) + "|")
    cols: list[list[float]] = [[] for _ in head[1:-1]]
    shapes: list[list[float]] = [[] for _ in head[1:-1]]
    for r in results:
        pairs = [(r.free["MyoArm"], r.cyl["MyoArm"]["total"])]
        pairs += [(r.locked["MyoArm"], r.cyl["MyoArm"]["total"])]
        pairs += [(r.wrist_locked, r.cyl["MyoArm"]["total"])]
        pairs += [(r.free["MyoArm"], r.locked["MyoArm"])]
        if theirs in r.free:
            pairs += [(r.free[theirs], r.cyl[theirs]["total"])]
            pairs += [(r.locked[theirs], r.cyl[theirs]["total"])]
        if mobl_rows:
            f, lk, c3 = mobl_rows[r.label]
            pairs += [(f, c3), (lk, c3)]
        vals = [size(a) / size(b) for a, b in pairs]
        for c, sh, v, (a, b) in zip(cols, shapes, vals, pairs, strict=True):
            c.append(v)
            sh.append(shape(a) / shape(b))
        print(f"| {r.label} | " + " | ".join(f"{v:.3f}" for v in vals) + f" | {r.check:.1e} |")
    print("| **median** | " + " | ".join(f"**{np.median(c):.3f}**" for c in cols) + " | |")
    print(
        "| axis-ratio ratio, median | "
        + " | ".join(f"{np.median(c):.3f}" for c in shapes)
        + " | |\n"
    )


def one_at_a_time(results: list[AtPosture]) -> None:
    print("## One change at a time: the locked Λ's size, median over the postures\n")
    print("| MyoArm with | size / MyoArm's | size / its cylinder arm's | forearm + hand kg |")
    print("|---|---|---|---|")
    base = [size(r.locked["MyoArm"]) for r in results]
    for name in results[0].locked:
        rel = [size(r.locked[name]) / b for r, b in zip(results, base, strict=True)]
        cyl = [size(r.locked[name]) / size(r.cyl[name]["total"]) for r in results]
        mass = results[0].cyl[name]
        print(f"| {name} | {np.median(rel):.3f} | {np.median(cyl):.3f} | {mass['m2']:.4f} |")
    print()


def shares(r: AtPosture) -> None:
    print(f"## Each segment's share of the locked Λ at {r.label} (kg; the shares sum to Λ)\n")
    print("| part | Λ_xx | Λ_xy | Λ_yy |")
    print("|---|---|---|---|")
    total = sum(r.shares.values())
    for k in (*GROUPS, "armature", "elbow carriage"):
        if k in r.shares:
            a = r.shares[k]
            print(f"| MyoArm {k} | {a[0, 0]:.4f} | {a[0, 1]:.4f} | {a[1, 1]:.4f} |")
    print(f"| **MyoArm, sum** | {total[0, 0]:.4f} | {total[0, 1]:.4f} | {total[1, 1]:.4f} |")
    lk = r.locked["MyoArm"]
    print(f"| MyoArm locked Λ | {lk[0, 0]:.4f} | {lk[0, 1]:.4f} | {lk[1, 1]:.4f} |")
    for k in ("upper arm", "forearm + hand", "total"):
        a = r.cyl["MyoArm"][k]
        print(f"| cylinder {k} | {a[0, 0]:.4f} | {a[0, 1]:.4f} | {a[1, 1]:.4f} |")
    print()


if __name__ == "__main__":
    sys.exit(main())
