"""Issue 20: why short-range stiffness makes the relaxed MyoArm 3.7–4.7× too stiff.

On the calibration issue 20 chose (``srs_series``, γ 21, activation floor 0, no
co-contraction), the joint stiffness R = Jᵀ K_ref J is several times Franklin & Milner's relaxed
intercepts (R_ss 6.55, R_ee 10.24 N·m/rad, ``armimpedance.human``). Two mechanisms are measured,
each through the model's own linearisation (no trial is simulated), at shoulder 45°, elbow 90°
(s45e90, as in bench_joint_stiffness.py) and at the 18 seed postures:

(a) **short optimal fibre lengths.** k_f = γ·F_a/L0, and MyoArm's L0 (from MuJoCo's length-range
    normalisation) is shorter than MoBL-ARMS's for several muscles. The springs are recomputed
    with MoBL-ARMS's ``optimal_fiber_length`` where the file has the muscle (same F_a, same
    tendon); nothing else changes. Needs the file: ``--model PATH`` or
    ``ARMIMPEDANCE_MOBL_ARMS``.
(b) **activity that balances passive forces.** With no co-contraction and no floor, the hold's
    activations exist to balance the muscles' passive forces; their active force F_a sets k_f.
    Two counterfactuals: the springs from a hold solved with the passive forces off, put on the
    real arm at its real hold ("SRS of the non-passive activity"); and the arm with no passive
    forces at all (hold, springs and linearisation).

Per muscle at s45e90: held active and passive force, L0 (MyoArm / MoBL-ARMS), and the springs'
share of R_ss and R_ee in each case (``stiffness_parts``: the shares sum to R).

    python benchmarks/bench_srs_mechanism.py [--model MOBL_ARMS.osim] [--quick]   # s45e90, 3 seeds

Prints markdown tables (docs/validation.md quotes them with the date of the run).
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

from armimpedance.config import load_config
from armimpedance.errors import ModelError
from armimpedance.hold import holding_activations
from armimpedance.hold.muscle_stiffness import Springs, in_series, muscle_springs
from armimpedance.human.data import ENTRIES
from armimpedance.human.joint_space import planar_arm, to_joint
from armimpedance.model.mujoco.plant import MuJoCoPlant
from armimpedance.model.osim_file import check_osim_file
from armimpedance.model.reference import endpoint_reference, endpoint_share, settled_motion
from armimpedance.model.registry import build_engine
from armimpedance.posture import Posture, solve_posture
from armimpedance.sweep import seed_postures

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_joint_stiffness import SHOULDER_45_ELBOW_90, at_angles, mobl_parameters

#: issue 20's calibration (bench_calibration.py), stated here so the study does not move with
#: a later default
CALIBRATION = {
    "muscle_stiffness.model": "srs_series",
    "muscle_stiffness.gamma": 21.0,
    "hold.activation_floor": 0.0,
    "hold.co_contraction": 0.0,
}
HUMAN = "franklin_milner_2003_joint_K"
CASES = (
    "Hill alone (no springs)",
    "calibration",
    "(a) MoBL-ARMS's L0 in k_f",
    "(b) springs of the non-passive activity",
    "(b) passive forces × 0.5 (hold, springs, R)",
    "(b) passive forces × 0.25",
)
#: passive-force scales of the last two cases (0 leaves the relaxed arm with no stiffness)
SCALES = {CASES[4]: 0.5, CASES[5]: 0.25}
SHOWN = 0.5  # N·m/rad: muscles whose spring share of R_ss or R_ee exceeds this are listed


@dataclass
class Case:
    r: np.ndarray  # (2, 2) N·m/rad
    spring_share: np.ndarray  # (n_muscle, 2, 2) the springs' share of R
    springs: Springs | None
    active_force: np.ndarray  # N, the hold whose activity makes the springs
    passive_force: np.ndarray  # N, at the hold linearised
    planar_arms: np.ndarray  # (n_muscle, 2) ∂l/∂(q_s, q_e) along the settled motion, m/rad


@contextmanager
def edited(engine: MuJoCoPlant, springs: Springs | None, passive: float) -> Iterator[None]:
    """``springs`` on the arm muscles and their passive force scaled by ``passive`` (MuJoCo's
    biasprm[2]); the built muscles restored after."""
    try:
        if passive != 1.0:
            engine.model.actuator_biasprm[engine.index.muscle_ids, 2] *= passive
        if springs is not None:
            engine.set_muscle_springs(springs.stiffness, springs.rest_length)
        yield
    finally:
        engine.reset_muscles()


def scaled_fibre(springs: Springs, factor: np.ndarray) -> Springs:
    """``springs`` with k_f multiplied by ``factor`` (here L0_MyoArm / L0_MoBL), same tendon."""
    k_f = springs.fibre * factor
    k = in_series(k_f, springs.tendon)
    return Springs(springs.model, k, springs.rest_length, k_f, springs.tendon)


def linearised(
    engine: MuJoCoPlant,
    p: Posture,
    activations: np.ndarray,
    springs: Springs | None,
    spring_activations: np.ndarray,
    passive: float = 1.0,
) -> Case:
    """R and the springs' share of it, with ``springs`` set on the arm held by ``activations``."""
    u = p.coordinates
    with edited(engine, springs, passive):
        lin = engine.linearise(u, activations)
        parts = engine.stiffness_parts(u, activations)
    jac = planar_arm(np.zeros(2), p.elbow[:2], p.hand[:2]).jacobians()[0]
    return Case(
        to_joint(endpoint_reference(lin).K, jac),
        to_joint(endpoint_share(lin, parts.spring), jac),
        springs,
        engine.active_forces(u, spring_activations),
        parts.passive_force,
        parts.moment_arm @ settled_motion(lin) @ jac,
    )


def cases(engine: MuJoCoPlant, p: Posture, l0_ratio: np.ndarray | None) -> dict[str, Case]:
    mcfg = load_config(overrides=CALIBRATION).measure_config()
    opts, floor = mcfg.muscle_stiffness, mcfg.hold.activation_floor
    u = p.coordinates
    a = holding_activations(engine, p, floor=floor).activations
    sp = muscle_springs(engine, u, a, opts)
    with edited(engine, None, passive=0.0):
        a_np = holding_activations(engine, p, floor=floor).activations
    out = {
        CASES[0]: linearised(engine, p, a, None, a),
        CASES[1]: linearised(engine, p, a, sp, a),
    }
    if l0_ratio is not None:
        out[CASES[2]] = linearised(engine, p, a, scaled_fibre(sp, l0_ratio), a)
    # an all-zero hold adds no springs: muscle_springs then gives k = 0
    out[CASES[3]] = linearised(engine, p, a, muscle_springs(engine, u, a_np, opts), a_np)
    for name, scale in SCALES.items():
        with edited(engine, None, passive=scale):
            a_s = holding_activations(engine, p, floor=floor).activations
            sp_s = muscle_springs(engine, u, a_s, opts)
        out[name] = linearised(engine, p, a_s, sp_s, a_s, passive=scale)
    return out


def human_intercepts() -> tuple[float, float]:
    entry = next(e for e in ENTRIES if e.key == HUMAN)
    values = {v.component: v.value for v in entry.components}
    return values["ss"], values["ee"]


def l0_ratios(engine: MuJoCoPlant, path: Path | None) -> tuple[np.ndarray | None, np.ndarray]:
    """L0_MyoArm / L0_MoBL per muscle (1 where the file lacks the muscle), and MoBL's L0 (m,
    NaN where missing); (None, NaNs) without a file."""
    mine = engine.optimal_fibre_lengths()
    if path is None:
        return None, np.full(len(mine), np.nan)
    mobl = mobl_parameters(path)
    theirs = np.array(
        [mobl.get(n, {}).get("optimal_fiber_length", np.nan) for n in engine.muscle_names]
    )
    ratio = np.where(np.isfinite(theirs) & (theirs > 0), mine / theirs, 1.0)
    return ratio, theirs


def summary(results: dict[str, dict[str, Case]], human: tuple[float, float]) -> None:
    print("## R against Franklin & Milner's relaxed intercepts\n")
    print(
        f"R_ss / {human[0]}, R_ee / {human[1]} N·m/rad and R_ss / R_ee; s45e90 alone and the "
        "median over the seed postures (R in N·m/rad in brackets).\n"
    )
    print("| case | s45e90 R_ss× | R_ee× | R_ss/R_ee | seed median R_ss× | R_ee× | R_ss/R_ee |")
    print("|---" * 7 + "|")
    seeds = [v for k, v in results.items() if k != "s45e90"]
    for name in CASES:
        if name not in results["s45e90"]:
            continue

        def cells(rs: list[np.ndarray]) -> str:
            ss = float(np.median([r[0, 0] for r in rs]))
            ee = float(np.median([r[1, 1] for r in rs]))
            ratio = float(np.median([r[0, 0] / r[1, 1] for r in rs]))
            return f"{ss / human[0]:.2f} ({ss:.1f}) | {ee / human[1]:.2f} ({ee:.1f}) | {ratio:.2f}"

        seed_cells = cells([c[name].r for c in seeds]) if seeds else "– | – | –"
        print(f"| {name} | {cells([results['s45e90'][name].r])} | {seed_cells} |")
    print()
    held, per = [], []
    for c in (v[CASES[1]] for v in seeds):
        tau = np.abs((c.active_force[:, None] * c.planar_arms).sum(axis=0))
        held.append(tau)
        per.append(c.spring_share[:, [0, 1], [0, 1]].sum(axis=0) / tau)
    if seeds:
        h, q = np.median(held, axis=0), np.median(per, axis=0)
        print(
            f"Seed postures, median: the calibration hold's active torque (balancing the passive "
            f"forces) |τ_s| {h[0]:.2f}, |τ_e| {h[1]:.2f} N·m; the springs' R per N·m held "
            f"R_ss/τ_s {q[0]:.1f}, R_ee/τ_e {q[1]:.1f} N·m/rad per N·m.\n"
        )


def per_muscle(
    names: tuple[str, ...], at: dict[str, Case], l0: np.ndarray, l0_mobl: np.ndarray
) -> None:
    base = at[CASES[1]]
    print("## Per muscle at s45e90: the springs' share of R (N·m/rad)\n")
    print(
        "F_a: held active force (calibration hold / the hold with passive forces off); F_p: "
        "passive force at the calibration hold; k_f = γF_a/L0 (kN/m). SRS share of R_ss and "
        "R_ee: calibration / (a) MoBL L0 / (b) non-passive activity.\n"
    )
    print("| muscle | F_a N | F_p N | L0 mm MyoArm / MoBL | k_f kN/m | SRS R_ss | SRS R_ee |")
    print("|---" * 7 + "|")
    share = base.spring_share
    shown = np.where(np.abs(share[:, [0, 1], [0, 1]]).max(axis=1) > SHOWN)[0]
    shown = shown[np.argsort(-np.abs(share[shown][:, [0, 1], [0, 1]]).sum(axis=1))]
    keys = [CASES[1], CASES[2], CASES[3]]
    for k in shown:

        def split(i: int, k: int = k) -> str:
            return " / ".join(
                f"{at[c].spring_share[k, i, i]:.2f}" if c in at else "–" for c in keys
            )

        assert base.springs is not None
        mb = f"{1e3 * l0_mobl[k]:.0f}" if np.isfinite(l0_mobl[k]) else "–"
        print(
            f"| {names[k]} | {max(base.active_force[k], 0):.1f} / "
            f"{max(at[CASES[3]].active_force[k], 0):.1f} | "
            f"{max(base.passive_force[k], 0):.0f} | {1e3 * l0[k]:.0f} / {mb} | "
            f"{1e-3 * base.springs.fibre[k]:.2f} | {split(0)} | {split(1)} |"
        )
    rest = np.delete(share, shown, axis=0).sum(axis=0)
    print(f"| {len(names) - len(shown)} others | | | | | {rest[0, 0]:.2f} | {rest[1, 1]:.2f} |")
    for name in keys:
        if name in at:
            s = at[name].spring_share.sum(axis=0)
            print(f"| Σ springs, {name} | | | | | {s[0, 0]:.2f} | {s[1, 1]:.2f} |")
    print()


def balance(names: tuple[str, ...], c: Case, n: int = 8) -> None:
    """Who pulls passively at s45e90, who holds against it (planar joint torques), and the
    springs' stiffness per unit of the torque held, beside Franklin & Milner's slopes."""
    tau_p = -c.passive_force[:, None] * c.planar_arms  # N·m, + flexes / moves anteriorly
    tau_a = -c.active_force[:, None] * c.planar_arms
    srs = c.spring_share[:, [0, 1], [0, 1]]  # (n_muscle, 2): R_ss, R_ee shares
    slopes = next(e for e in ENTRIES if e.key == HUMAN).torque_slope
    held = np.abs(tau_a.sum(axis=0))
    print("## The hold at s45e90: passive forces and the activity that balances them\n")
    print(
        f"Planar joint torques (N·m, shoulder / elbow; positive turns the joint "
        f"counter-clockwise, i.e. flexes the elbow). Σ passive: {tau_p[:, 0].sum():.2f} / "
        f"{tau_p[:, 1].sum():.2f}; Σ active: {tau_a[:, 0].sum():.2f} / {tau_a[:, 1].sum():.2f}. "
        f"The springs' R per N·m held: Σ SRS R_ss / |Σ τ_s| = {srs[:, 0].sum() / held[0]:.1f}, "
        f"Σ SRS R_ee / |Σ τ_e| = {srs[:, 1].sum() / held[1]:.1f} N·m/rad per N·m (Franklin & "
        f"Milner's slopes ∂R_ss/∂τ_s {slopes[0][0]}, ∂R_ee/∂τ_e {slopes[1][1]}).\n"
    )
    print(
        "| largest passive | F_p N | τ_s | τ_e | largest active | F_a N | τ_s | τ_e | "
        "SRS R_ss | SRS R_ee |"
    )
    print("|---" * 10 + "|")
    top_p = np.argsort(-c.passive_force)[:n]
    top_a = np.argsort(-c.active_force)[:n]
    for i, j in zip(top_p, top_a, strict=True):
        print(
            f"| {names[i]} | {c.passive_force[i]:.0f} | {tau_p[i, 0]:.2f} | {tau_p[i, 1]:.2f} | "
            f"{names[j]} | {c.active_force[j]:.0f} | {tau_a[j, 0]:.2f} | {tau_a[j, 1]:.2f} | "
            f"{srs[j, 0]:.2f} | {srs[j, 1]:.2f} |"
        )
    print()


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--model", help="MoBL-ARMS .osim (default: $ARMIMPEDANCE_MOBL_ARMS)")
    ap.add_argument("--quick", action="store_true", help="s45e90 and three seed postures")
    args = ap.parse_args()
    path = args.model or os.environ.get("ARMIMPEDANCE_MOBL_ARMS")
    try:
        file = check_osim_file(path) if path else None
    except ModelError as exc:
        print(f"bench_srs_mechanism: {exc}", file=sys.stderr)
        return 2
    print(f"bench_srs_mechanism, {datetime.now(UTC).isoformat(timespec='seconds')}")
    print(f"calibration: {CALIBRATION}\n")
    engine = build_engine(load_config(overrides=CALIBRATION).measure_config().plant)
    assert isinstance(engine, MuJoCoPlant)  # the default engine: the study is on MyoArm
    ratio, l0_mobl = l0_ratios(engine, file)
    if file is None:
        print("(no MoBL-ARMS file: pass --model PATH or set ARMIMPEDANCE_MOBL_ARMS; (a) skipped)\n")
    specs = seed_postures()
    if args.quick:
        specs = [s for s in specs if s.label in ("x01", "x05", "y08")]
    postures = {"s45e90": at_angles(engine, SHOULDER_45_ELBOW_90)}
    postures.update({s.label: solve_posture(engine, s.x, s.y) for s in specs})
    results = {label: cases(engine, p, ratio) for label, p in postures.items()}
    summary(results, human_intercepts())
    per_muscle(engine.muscle_names, results["s45e90"], engine.optimal_fibre_lengths(), l0_mobl)
    balance(engine.muscle_names, results["s45e90"][CASES[1]])
    return 0


if __name__ == "__main__":
    sys.exit(main())
