"""Issue 20, item 1: why the elbow is weak — each muscle's share of the joint stiffness R.

At the seed postures that matter (shoulder 45°, elbow 90° in the planar two-link angles of
human.joint_space; the seed's medial x01–x03 and posterior y01–y03), for the default MyoArm
with ``hill`` and with ``srs_series`` (floor 0.02, no co-contraction; every other value the
default config's), through the model's own linearisation (no trial is simulated):

* R = Jᵀ K_ref J (N·m/rad, rows torque, columns angle, (shoulder, elbow)) and each muscle's
  share of it, split into active force–length slope, passive force, short-range stiffness
  spring and moment-arm change (model.mujoco.stiffness_parts, reference.endpoint_share: the
  shares sum to R to round-off, printed);
* the holding activations, the passive generalised forces they balance, and the same hold at
  floor 0 and with the muscles' passive force switched off (the issue's hypothesis);
* MyoArm's muscle parameters beside MoBL-ARMS's (F0, optimal fibre length, tendon slack length,
  pennation, musculotendon length and moment arms at the same joint angles), if a MoBL-ARMS
  file is given: ``--model PATH`` or the environment variable ``ARMIMPEDANCE_MOBL_ARMS``
  (docs/validation.md says where to get it; it is not shipped).

    python benchmarks/bench_joint_stiffness.py [--model MOBL_ARMS.osim] [--figure OUT.png]
                                               [--quick]   # s45e90 and x01 only

Prints markdown tables; writes a figure (stacked bars per muscle for R_ss, R_ee, R_se at
shoulder 45°, elbow 90°; default results/bench_joint_stiffness.png).
"""

from __future__ import annotations

import argparse
import os
import sys
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

from armimpedance.config import load_config
from armimpedance.errors import ModelError
from armimpedance.hold import holding_activations
from armimpedance.hold.muscle_stiffness import muscle_springs
from armimpedance.human.joint_space import planar_arm, to_joint
from armimpedance.model.kinematics import two_link_fk
from armimpedance.model.mujoco.myoarm import MOBL_TENDON_SLACK_LENGTHS
from armimpedance.model.mujoco.plant import MuJoCoPlant
from armimpedance.model.mujoco.stiffness_parts import StiffnessParts
from armimpedance.model.osim_file import check_osim_file
from armimpedance.model.reference import endpoint_reference, endpoint_share, settled_motion
from armimpedance.model.registry import build_engine
from armimpedance.posture import Posture, solve_posture
from armimpedance.report.findings import MEDIAL_X, POSTERIOR_Y
from armimpedance.sweep import seed_postures

MODELS = ("hill", "srs_series")
FLOOR = 0.02
CO_CONTRACTION = 0.1  # the co-contraction case, at s45e90 only (and floor 0)
#: item 1 was measured on the defaults before item 2's calibration; pinned so it stays that study
PINNED = {"muscle_stiffness.gamma": 23.4, "arm.joint_damping": 1.0}
CAUSES = ("active", "passive", "spring", "geometry")
CAUSE_LABEL = {
    "active": "active F–L",
    "passive": "passive",
    "spring": "SRS",
    "geometry": "moment-arm change",
}
ENTRIES = (("R_ss", 0, 0), ("R_ee", 1, 1), ("R_se", 0, 1))
#: the solved coordinates whose passive forces the hold balances
SOLVED = ("elv_angle_r", "shoulder_elv_r", "shoulder_rot_r", "elbow_flexion_r")
#: planar angles of the issue's posture, rad
SHOULDER_45_ELBOW_90 = (np.pi / 4, np.pi / 2)
SLOPE_STEP = 1e-2  # rad: the moment-arm slope's difference step (the same in both models)
SHOWN = 0.15  # N·m/rad: muscles whose share of some entry exceeds this are listed


@dataclass(frozen=True)
class Study:
    label: str
    model: str
    posture: Posture
    q_deg: np.ndarray
    r_total: np.ndarray  # (2, 2) from K_ref
    shares: dict[str, np.ndarray]  # cause → (n_muscle, 2, 2)
    non_muscle: np.ndarray  # (2, 2): braces, joint springs, supports
    activations: np.ndarray
    parts: StiffnessParts
    planar_arms: np.ndarray  # (n_muscle, 2) ∂l/∂(q_s, q_e) along the settled motion, m/rad


def at_angles(engine: MuJoCoPlant, q: tuple[float, float]) -> Posture:
    """The posture whose planar (shoulder, elbow) angles are ``q`` (rad), by a few corrections."""
    target = np.array([0.0, 0.45])
    for _ in range(6):
        p = solve_posture(engine, float(target[0]), float(target[1]))
        arm = planar_arm(np.zeros(2), p.elbow[:2], p.hand[:2])
        err = np.asarray(q) - arm.q[0]
        if np.abs(err).max() < 1e-3:
            return p
        target = two_link_fk(np.asarray(q), l1=float(arm.l1[0]), l2=float(arm.l2[0]))
    return p


def study(
    engine: MuJoCoPlant,
    label: str,
    p: Posture,
    model: str,
    co_contraction: float = 0.0,
    floor: float = FLOOR,
) -> Study:
    mcfg = load_config(overrides={"muscle_stiffness.model": model} | PINNED).measure_config()
    u = p.coordinates
    hold = holding_activations(engine, p, floor=floor, co_contraction=co_contraction)
    try:
        if mcfg.muscle_stiffness.adds_springs:
            sp = muscle_springs(engine, u, hold.activations, mcfg.muscle_stiffness)
            engine.set_muscle_springs(sp.stiffness, sp.rest_length)
        lin = engine.linearise(u, hold.activations)
        parts = engine.stiffness_parts(u, hold.activations)
    finally:
        engine.reset_muscles()
    arm = planar_arm(np.zeros(2), p.elbow[:2], p.hand[:2])
    jac = arm.jacobians()[0]
    shares = {c: to_joint(endpoint_share(lin, getattr(parts, c)), jac) for c in CAUSES}
    rest = to_joint(endpoint_share(lin, parts.other - parts.support), jac)
    r_total = to_joint(endpoint_reference(lin).K, jac)
    planar = parts.moment_arm @ settled_motion(lin) @ jac
    name = model if co_contraction == 0 else f"{model}, co-contraction {co_contraction:g}"
    name = name if floor == FLOOR else f"{name}, floor {floor:g}"
    return Study(
        label,
        name,
        p,
        np.degrees(arm.q[0]),
        r_total,
        shares,
        rest,
        hold.activations,
        parts,
        planar,
    )


def postures(engine: MuJoCoPlant, quick: bool) -> dict[str, Posture]:
    out = {"s45e90": at_angles(engine, SHOULDER_45_ELBOW_90)}
    for s in seed_postures()[: 1 if quick else None]:
        medial = s.line == "x" and s.x <= MEDIAL_X + 1e-9
        posterior = s.line == "y" and s.y <= POSTERIOR_Y + 1e-9
        if medial or posterior:
            out[s.label] = solve_posture(engine, s.x, s.y)
    return out


def summary(studies: list[Study]) -> None:
    print("## R and its parts, summed over the muscles (N·m/rad)\n")
    print(
        "| posture | (q_s, q_e) ° | model | entry | R (K_ref) | active F–L | passive | SRS | "
        "moment-arm change | non-muscle | Σ − R | largest shares |"
    )
    print("|---" * 12 + "|")
    for s in studies:
        per_muscle = sum(s.shares.values())
        for name, i, j in ENTRIES:
            parts = [float(s.shares[c][:, i, j].sum()) for c in CAUSES]
            err = sum(parts) + s.non_muscle[i, j] - s.r_total[i, j]
            order = np.argsort(-np.abs(per_muscle[:, i, j]))[:4]
            top = ", ".join(f"{NAMES[k]} {per_muscle[k, i, j]:.1f}" for k in order)
            q = f"({s.q_deg[0]:.0f}, {s.q_deg[1]:.0f})"
            print(
                f"| {s.label} | {q} | {s.model} | {name} | {s.r_total[i, j]:.2f} | "
                + " | ".join(f"{v:.2f}" for v in parts)
                + f" | {s.non_muscle[i, j]:.2f} | {err:.1e} | {top} |"
            )
    print()


def per_muscle_table(s: Study) -> None:
    tot = sum(s.shares.values())
    shown = np.where(np.abs(tot).reshape(len(NAMES), -1).max(axis=1) > SHOWN)[0]
    shown = shown[np.argsort(-np.abs(tot[shown]).sum(axis=(1, 2)))]
    p = s.parts
    print(f"### {s.label} (q_s {s.q_deg[0]:.1f}°, q_e {s.q_deg[1]:.1f}°), {s.model}\n")
    print(
        "| muscle | a | F_a N | F_p N | r_s mm | r_e mm | R_ss act/pas/srs/geo | "
        "R_ee act/pas/srs/geo | R_se | R_ss | R_ee |"
    )
    print("|---" * 11 + "|")
    for k in shown:

        def split(i: int, j: int, k: int = k) -> str:
            return " / ".join(f"{s.shares[c][k, i, j]:.2f}" for c in CAUSES)

        print(
            f"| {NAMES[k]} | {s.activations[k]:.3f} | {p.active_force[k]:.1f} | "
            f"{p.passive_force[k]:.1f} | {-1e3 * s.planar_arms[k, 0]:.1f} | "
            f"{-1e3 * s.planar_arms[k, 1]:.1f} | {split(0, 0)} | {split(1, 1)} | "
            f"{tot[k, 0, 1]:.2f} | {tot[k, 0, 0]:.2f} | {tot[k, 1, 1]:.2f} |"
        )
    rest = len(NAMES) - len(shown)
    others = np.delete(tot, shown, axis=0).sum(axis=0)
    print(
        f"| {rest} others | | | | | | | | {others[0, 1]:.2f} | {others[0, 0]:.2f} | "
        f"{others[1, 1]:.2f} |"
    )
    print(
        f"| non-muscle | | | | | | | | {s.non_muscle[0, 1]:.2f} | {s.non_muscle[0, 0]:.2f} | "
        f"{s.non_muscle[1, 1]:.2f} |"
    )
    print(
        f"| R (K_ref) | | | | | | | | {s.r_total[0, 1]:.2f} | {s.r_total[0, 0]:.2f} | "
        f"{s.r_total[1, 1]:.2f} |\n"
    )


def holds(engine: MuJoCoPlant, posture_map: dict[str, Posture]) -> None:
    """The hypothesis: the activations balance passive forces, not the floor."""
    print("## The hold: activations and the passive forces they balance (hill)\n")
    print(
        "Passive generalised force b (N·m, the muscles' passive force and the braces at a = 0) "
        "on the solved coordinates; activations at floor 0.02 and 0, and at floor 0.02 with the "
        "muscles' passive force switched off.\n"
    )
    print(
        "| posture | b: elv-plane / elevation / rotation / elbow | mean a (0.02) | mean a (0) | "
        "mean a (no passive) | Σ F_a (0.02) N | Σ F_a (0) N | Σ F_a (no passive) N | "
        "Σ F_p N | largest passive moments at the elbow (N·m) |"
    )
    print("|---" * 10 + "|")
    ids = engine.index.muscle_ids
    m = engine.model
    for label, p in posture_map.items():
        u = p.coordinates
        _, b = engine.muscle_force_map(u)
        sel = [COORDS.index(c) for c in SOLVED]
        h2 = holding_activations(engine, p, floor=FLOOR)
        h0 = holding_activations(engine, p, floor=0.0)
        parts = engine.stiffness_parts(u, h2.activations)
        fa2 = engine.active_forces(u, h2.activations).sum()
        fa0 = engine.active_forces(u, h0.activations).sum()
        ie = COORDS.index("elbow_flexion_r")
        elbow_passive = -parts.passive_force * parts.moment_arm[:, ie]  # N·m, + flexing
        top = np.argsort(-np.abs(elbow_passive))[:3]
        # the muscles' passive force scale off for one hold, restored at once
        saved = m.actuator_biasprm[ids, 2].copy()
        try:
            m.actuator_biasprm[ids, 2] = 0.0
            hn = holding_activations(engine, p, floor=FLOOR)
            fan = engine.active_forces(u, hn.activations).sum()
        finally:
            m.actuator_biasprm[ids, 2] = saved
        print(
            f"| {label} | {' / '.join(f'{b[i]:.2f}' for i in sel)} | "
            f"{h2.activations.mean():.4f} | {h0.activations.mean():.4f} | "
            f"{hn.activations.mean():.4f} | {fa2:.0f} | {fa0:.0f} | {fan:.0f} | "
            f"{parts.passive_force.sum():.0f} | "
            + ", ".join(f"{NAMES[k]} {elbow_passive[k]:+.2f}" for k in top)
            + " |"
        )
    print()
    # The activations of the muscles that carry the most, at the posture
    p = posture_map["s45e90"]
    h2 = holding_activations(engine, p, floor=FLOOR)
    h0 = holding_activations(engine, p, floor=0.0)
    top = np.argsort(-h2.activations)[:10]
    print(
        "s45e90, the ten most active muscles (floor 0.02 → floor 0): "
        + ", ".join(f"{NAMES[k]} {h2.activations[k]:.3f} → {h0.activations[k]:.3f}" for k in top)
        + "\n"
    )


def mobl_parameters(path: Path) -> dict[str, dict[str, float]]:
    """F0 (N), L0, L_s (m), pennation (rad) of each Millard2012EquilibriumMuscle in ``path``."""
    out = {}
    root = ET.parse(path).getroot()
    for e in root.iter():
        if not e.tag.endswith("Muscle") or e.get("name") is None:
            continue
        try:
            out[e.get("name")] = {
                t: float(e.findtext(t, "nan"))
                for t in (
                    "max_isometric_force",
                    "optimal_fiber_length",
                    "tendon_slack_length",
                    "pennation_angle_at_optimal",
                )
            }
        except ValueError:
            continue
    return out


def mobl_geometry(path: Path, coords: dict[str, np.ndarray]) -> dict[str, dict]:
    """Musculotendon length (m), moment arms −∂l/∂q (m), the elbow moment arm's slope
    −∂²l/∂q_e² (m/rad), and at activation 0.02 (muscles equilibrated) the passive fibre force
    (N) and normalised fibre length of MoBL-ARMS's arm muscles at MyoArm's coordinate values
    (same names without ``_r``), the couplers assembled."""
    import opensim

    model = opensim.Model(str(path))
    state = model.initSystem()
    cs = model.getCoordinateSet()

    def place(u: np.ndarray) -> None:
        for name, value in zip(COORDS, u, strict=True):
            cs.get(name.removesuffix("_r")).setValue(state, float(value), False)
        model.assemble(state)
        model.realizePosition(state)

    def lengths() -> np.ndarray:
        muscles = model.getMuscles()
        return np.array([muscles.get(n).getLength(state) for n in NAMES])

    out = {}
    h = 1e-5
    for label, u in coords.items():
        place(u)
        length = lengths()
        arms = {}
        for c in ("elv_angle_r", "shoulder_elv_r", "elbow_flexion_r"):
            k = COORDS.index(c)
            up, dn = u.copy(), u.copy()
            up[k] += h
            dn[k] -= h
            place(up)
            lp = lengths()
            place(dn)
            arms[c] = -(lp - lengths()) / (2 * h)
        e = COORDS.index("elbow_flexion_r")
        up, dn = u.copy(), u.copy()
        up[e] += SLOPE_STEP
        dn[e] -= SLOPE_STEP
        place(up)
        lp = lengths()
        place(dn)
        slope = -(lp - 2 * length + lengths()) / SLOPE_STEP**2
        place(u)
        muscles = model.getMuscles()
        for n in NAMES:
            muscles.get(n).setActivation(state, FLOOR)
        model.equilibrateMuscles(state)
        model.realizeDynamics(state)
        passive = np.array([muscles.get(n).getPassiveFiberForce(state) for n in NAMES])
        norm = np.array([muscles.get(n).getNormalizedFiberLength(state) for n in NAMES])
        out[label] = {
            "length": length,
            **arms,
            "elbow_slope": slope,
            "passive": passive,
            "normalised": norm,
        }
    return out


def myoarm_geometry(engine: MuJoCoPlant, u: np.ndarray) -> dict[str, np.ndarray]:
    """The same quantities as :func:`mobl_geometry` on MyoArm (MuJoCo's normalised length
    L = range₀ + (l − lengthrange₀)/L0)."""
    a = np.full(len(NAMES), FLOOR)
    parts = engine.stiffness_parts(u, a)
    _, length = engine.muscle_state(u, a)
    out = {"length": length, "passive": parts.passive_force}
    for c in ("elv_angle_r", "shoulder_elv_r", "elbow_flexion_r"):
        out[c] = -parts.moment_arm[:, COORDS.index(c)]
    e = COORDS.index("elbow_flexion_r")
    step = np.zeros(len(u))
    step[e] = SLOPE_STEP
    up = engine.stiffness_parts(u + step, a).moment_arm[:, e]
    dn = engine.stiffness_parts(u - step, a).moment_arm[:, e]
    out["elbow_slope"] = -(up - dn) / (2 * SLOPE_STEP)
    m, ids = engine.model, engine.index.muscle_ids
    lr0, rng0 = m.actuator_lengthrange[ids, 0], m.actuator_gainprm[ids, 0]
    out["normalised"] = rng0 + (length - lr0) / engine.optimal_fibre_lengths()
    return out


def parameters(engine: MuJoCoPlant, path: Path | None, posture_map: dict[str, Posture]) -> None:
    l0 = engine.optimal_fibre_lengths()
    slack, f0 = engine.tendon_properties()
    print("## MyoArm's muscle parameters beside MoBL-ARMS's\n")
    if path is None:
        print(
            "(no MoBL-ARMS file: pass --model PATH or set ARMIMPEDANCE_MOBL_ARMS; "
            "MyoArm's values only)\n"
        )
    mobl = mobl_parameters(path) if path else {}
    labels = [lb for lb in ("s45e90", "y01") if lb in posture_map]
    geo_my = {lb: myoarm_geometry(engine, posture_map[lb].coordinates) for lb in labels}
    geo_mb = mobl_geometry(path, {lb: posture_map[lb].coordinates for lb in labels}) if path else {}
    print(
        "MyoArm / MoBL-ARMS. At s45e90 (the same coordinates in both): musculotendon length l, "
        "normalised fibre length L/L0 and passive fibre force F_p at activation 0.02 (MoBL: "
        "muscles equilibrated), moment arms r = −∂l/∂q (mm: positive flexes the elbow, moves "
        "the elevation plane forward, elevates) and the elbow moment arm's slope ∂r_e/∂q_e "
        "(mm/rad); the elbow moment arm at y01 too.\n"
    )
    print(
        "| muscle | F0 N | L0 mm | L_s mm | pennation ° | l mm | L/L0 | F_p N | r elbow mm | "
        "∂r_e/∂q_e mm/rad | r elv-plane mm | r elevation mm | r elbow at y01 mm |"
    )
    print("|---" * 13 + "|")
    for k, n in enumerate(NAMES):
        mb = mobl.get(n)

        def pair(mine: float, key: str, scale: float = 1.0, fmt: str = ".1f", mb=mb) -> str:
            if mb is None:
                return f"{mine * scale:{fmt}}"
            return f"{mine * scale:{fmt}} / {mb[key] * scale:{fmt}}"

        def gpair(label: str, key: str, scale: float = 1e3, k: int = k, fmt: str = ".1f") -> str:
            mine = scale * geo_my[label][key][k]
            if not geo_mb:
                return f"{mine:{fmt}}"
            return f"{mine:{fmt}} / {scale * geo_mb[label][key][k]:{fmt}}"

        pen = f"{np.degrees(mb['pennation_angle_at_optimal']):.0f}" if mb else "–"
        print(
            f"| {n} | {pair(f0[k], 'max_isometric_force')} | "
            f"{pair(l0[k], 'optimal_fiber_length', 1e3)} | "
            f"{pair(slack[k], 'tendon_slack_length', 1e3)} | 0 / {pen} | "
            f"{gpair('s45e90', 'length')} | {gpair('s45e90', 'normalised', 1, fmt='.2f')} | "
            f"{gpair('s45e90', 'passive', 1)} | {gpair('s45e90', 'elbow_flexion_r')} | "
            f"{gpair('s45e90', 'elbow_slope')} | "
            f"{gpair('s45e90', 'elv_angle_r')} | {gpair('s45e90', 'shoulder_elv_r')} | "
            f"{gpair('y01', 'elbow_flexion_r') if 'y01' in geo_my else '–'} |"
        )
    print()


def figure(studies: list[Study], out: Path) -> None:
    from matplotlib.figure import Figure

    chosen = [s for s in studies if s.label == "s45e90" and s.model in MODELS]
    fig = Figure(figsize=(13, 9.5), layout="constrained")
    axes = fig.subplots(3, len(chosen), sharex="col", squeeze=False)
    colours = {
        "active": "#c0392b",
        "passive": "#1f5fa8",
        "spring": "#e69f00",
        "geometry": "#7f7f7f",
    }
    for col, s in enumerate(chosen):
        tot = sum(s.shares.values())
        keep = np.where(np.abs(tot).reshape(len(NAMES), -1).max(axis=1) > SHOWN)[0]
        keep = keep[np.argsort(-np.abs(tot[keep]).sum(axis=(1, 2)))]
        x = np.arange(len(keep) + 1)
        names = [NAMES[k] for k in keep] + ["non-muscle"]
        for row, (name, i, j) in enumerate(ENTRIES):
            ax = axes[row, col]
            pos, neg = np.zeros(len(x)), np.zeros(len(x))
            for c in CAUSES:
                v = np.append(s.shares[c][keep, i, j], 0.0)
                ax.bar(x, np.maximum(v, 0), bottom=pos, color=colours[c], label=CAUSE_LABEL[c])
                ax.bar(x, np.minimum(v, 0), bottom=neg, color=colours[c])
                pos += np.maximum(v, 0)
                neg += np.minimum(v, 0)
            rest = s.non_muscle[i, j]
            ax.bar(x[-1], rest, color="#222222", label="braces, supports")
            net = np.append(tot[keep, i, j], rest)
            ax.plot(x, net, "_", color="black", ms=14, mew=2, label="net share")
            lo = min(neg.min(), net.min(), rest, 0.0)
            hi = max(pos.max(), net.max(), rest, 0.0)
            ax.set_ylim(lo - 0.08 * (hi - lo), hi + 0.08 * (hi - lo))
            ax.axhline(0, color="black", lw=0.6)
            ax.set_ylabel(f"{name} share, N·m/rad")
            ax.set_title(
                f"{s.model}: {name} = {s.r_total[i, j]:.1f} N·m/rad "
                f"(q_s {s.q_deg[0]:.0f}°, q_e {s.q_deg[1]:.0f}°)",
                fontsize=10,
            )
            ax.grid(axis="y", lw=0.3)
            if row == 2:
                ax.set_xticks(x, names, rotation=60, fontsize=8)
            if row == 0 and col == 0:
                ax.legend(fontsize=8, loc="upper right")
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=130)
    print(f"figure: {out}")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--model", help="MoBL-ARMS .osim (default: $ARMIMPEDANCE_MOBL_ARMS)")
    ap.add_argument("--figure", default="results/bench_joint_stiffness.png")
    ap.add_argument("--quick", action="store_true", help="s45e90 and x01 only")
    args = ap.parse_args()
    path = args.model or os.environ.get("ARMIMPEDANCE_MOBL_ARMS")
    try:
        mobl = check_osim_file(path) if path else None
    except ModelError as exc:
        print(f"bench_joint_stiffness: {exc}", file=sys.stderr)
        return 2
    print(f"bench_joint_stiffness, {datetime.now(UTC).isoformat(timespec='seconds')}\n")
    engine = build_engine(load_config(overrides=PINNED).measure_config().plant)
    assert isinstance(engine, MuJoCoPlant)  # the default engine: the study is on MyoArm
    global NAMES, COORDS
    NAMES, COORDS = engine.muscle_names, engine.coordinate_names
    posture_map = postures(engine, args.quick)
    studies = [study(engine, lb, p, m) for m in MODELS for lb, p in posture_map.items()]
    studies.append(study(engine, "s45e90", posture_map["s45e90"], "hill", CO_CONTRACTION))
    for m in MODELS:  # the floor 0 → 0.02
        studies.append(study(engine, "s45e90", posture_map["s45e90"], m, floor=0.0))
    summary(studies)
    print(
        "## Per muscle (N·m/rad; F tensions at the hold; r_s, r_e: −∂l/∂q_s, −∂l/∂q_e along the "
        "arm's settled motion, mm/rad, MyoArm)\n"
    )
    for s in studies:
        per_muscle_table(s)
    holds(engine, posture_map)
    parameters(engine, mobl, posture_map)
    figure(studies, Path(args.figure))
    return check_slack_lengths(mobl) if mobl else 0


def check_slack_lengths(path: Path) -> int:
    """0 if MyoArm's four replacement slack lengths equal the file's ``tendon_slack_length``
    (the values ``model/mujoco/myoarm.py`` cites), else 1 with the differences printed."""
    found = {
        e.get("name"): float(e.findtext("tendon_slack_length", "nan"))
        for e in ET.parse(path).getroot().iter("Millard2012EquilibriumMuscle")
    }
    wrong = {
        n: (v, found.get(n)) for n, v in MOBL_TENDON_SLACK_LENGTHS.items() if found.get(n) != v
    }
    if wrong:
        print(f"replacement slack lengths differ from {path} (ours, the file's): {wrong}")
        return 1
    print(f"the four replacement slack lengths equal {path}'s own")
    return 0


NAMES: tuple[str, ...] = ()
COORDS: tuple[str, ...] = ()

if __name__ == "__main__":
    sys.exit(main())
