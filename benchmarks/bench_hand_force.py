"""Issue 20, item 3: joint stiffness against joint torque with a held hand force, from the
model's linearisation, beside Franklin & Milner's (2003) regression.

At a few seed postures the arm holds hand forces F (N, the hand's force on the handle) in
``N_DIRECTIONS`` directions at ``MAGNITUDES`` N (``[hold] hand_force``: the static optimisation
balances the passive moments plus Jᵀ·F). Each hold is linearised (no trial is simulated) and
read in the planar two-link angles of ``human.joint_space``:

* R_musc = Jᵀ K_ref J, with K_ref from the muscles' own joint stiffness (the joint stiffness
  proper: what the package's joint-space comparison reports), and
* R_hand = Jᵀ K_hand J, K_hand the endpoint stiffness a handle measures with the force held
  (K_ref with the force's geometric stiffness, :func:`armimpedance.hold.hand_force.
  force_stiffness`), for readers who convert a measured endpoint K without the correction;

τ = Jᵀ·F the planar joint torques. Per model, R_ss and R_ee are regressed on (|τ_s|, |τ_e|)
as Franklin & Milner's pooled regression is (τ = joint-torque magnitude), with one intercept
per posture (the slopes shared); per-posture slopes are printed too. Ratios model / human of
the four slopes, target [0.5, 2]×. Forces an arm cannot hold at a posture are reported in one
line and skipped.

    python benchmarks/bench_hand_force.py [--quick]   # --quick: one posture, 4 directions

A last table splits the slopes by cause (MuJoCo's ``stiffness_parts``: active force–length
slope, passive force, short-range-stiffness spring, moment-arm change, summed over the
muscles; and the rest: braces, joint springs, supports), which says which mechanism the
model's stiffness follows the torque by.

Prints markdown tables.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from datetime import UTC, datetime

import numpy as np

from armimpedance.config import load_config
from armimpedance.errors import PostureError
from armimpedance.hold import holding_activations
from armimpedance.hold.hand_force import force_stiffness
from armimpedance.hold.muscle_stiffness import muscle_springs
from armimpedance.human import entry
from armimpedance.human.joint_space import planar_arm, to_joint
from armimpedance.model.engine import MuscleEditing
from armimpedance.model.reference import endpoint_reference, endpoint_share
from armimpedance.model.registry import build_engine
from armimpedance.posture import solve_posture
from armimpedance.sweep import seed_postures

#: label → the configuration keys it sets: the two of item 3 (measured before item 2's
#: calibration, pinned so they stay that study) and the calibrated default
MODELS = {
    "hill": {"muscle_stiffness.model": "hill", "hold.activation_floor": 0.02},
    "srs_series": {
        "muscle_stiffness.model": "srs_series",
        "muscle_stiffness.gamma": 23.4,
        "hold.activation_floor": 0.02,
    },
    "default": {},
}
#: x02, x05 (also y05), y02, y07: medial, central, posterior, anterior
POSTURES = ("x02", "x05", "y02", "y07")
MAGNITUDES = (5.0, 10.0, 15.0)  # N
N_DIRECTIONS = 8
HUMAN = "franklin_milner_2003_joint_K"
TARGET = (0.5, 2.0)
SLOPES = (
    ("dR_ss/dτ_s", 0, 0),
    ("dR_ss/dτ_e", 0, 1),
    ("dR_ee/dτ_s", 1, 0),
    ("dR_ee/dτ_e", 1, 1),
)


@dataclass(frozen=True)
class Point:
    posture: str
    force: np.ndarray  # N
    tau: np.ndarray  # (shoulder, elbow) N·m
    r_musc: np.ndarray  # (2, 2) N·m/rad
    r_hand: np.ndarray
    max_activation: float
    causes: dict[str, np.ndarray]  # cause → (2, 2) N·m/rad, summed over the muscles


CAUSES = ("active", "passive", "spring", "geometry", "other")  # other: braces and supports


def points(model: str, labels: tuple[str, ...], n_dir: int) -> list[Point]:
    mcfg = load_config(overrides=MODELS[model]).measure_config()
    eng = build_engine(mcfg.plant)
    specs = {s.label: s for s in seed_postures()}
    dirs = np.arange(n_dir) * 2 * np.pi / n_dir
    forces = [np.zeros(2)] + [
        m * np.array([np.cos(d), np.sin(d)]) for m in MAGNITUDES for d in dirs
    ]
    out = []
    for label in labels:
        spec = specs[label]
        p = solve_posture(eng, spec.x, spec.y)
        u = p.coordinates
        arm = planar_arm(np.zeros(2), p.elbow[:2], p.hand[:2])
        jac = arm.jacobians()[0]
        for f in forces:
            force = (float(f[0]), float(f[1]))
            try:
                hold = holding_activations(
                    eng, p, floor=mcfg.hold.activation_floor, hand_force=force
                )
            except PostureError as exc:
                print(f"skipped {label} ({model}): {exc}")
                continue
            try:
                if mcfg.muscle_stiffness.adds_springs and isinstance(eng, MuscleEditing):
                    sp = muscle_springs(eng, u, hold.activations, mcfg.muscle_stiffness)
                    eng.set_muscle_springs(sp.stiffness, sp.rest_length)
                lin = eng.linearise(u, hold.activations)
                parts = eng.stiffness_parts(u, hold.activations)  # type: ignore[attr-defined]
            finally:
                if isinstance(eng, MuscleEditing):
                    eng.reset_muscles()
            k_musc = endpoint_reference(lin).K
            geo = force_stiffness(eng, u, f) if f.any() else np.zeros_like(lin.stiffness)
            k_hand = endpoint_reference(
                type(lin)(**{**lin.__dict__, "stiffness": lin.stiffness + geo})
            ).K
            out.append(
                Point(
                    label,
                    f,
                    jac.T @ f,
                    to_joint(k_musc, jac),
                    to_joint(k_hand, jac),
                    float(hold.activations.max()),
                    {c: to_joint(endpoint_share(lin, _part(parts, c)), jac) for c in CAUSES},
                )
            )
    return out


def _part(parts: object, cause: str) -> np.ndarray:
    """The (n, n) part of K_u of ``cause``: summed over the muscles, or the rest (braces,
    joint springs, minus the supports' geometric stiffness)."""
    if cause == "other":
        return np.asarray(parts.other - parts.support)  # type: ignore[attr-defined]
    return np.asarray(getattr(parts, cause)).sum(axis=0)


def regress(pts: list[Point], which: str) -> tuple[np.ndarray, dict[str, float]]:
    """Shared slopes (2 rows R_ss, R_ee × 2 columns |τ_s|, |τ_e|) with one intercept per
    posture; returns the slopes and the intercepts by posture (R_ss, R_ee averaged)."""
    labels = sorted({p.posture for p in pts})
    rows = []
    for p in pts:
        onehot = [1.0 if p.posture == lab else 0.0 for lab in labels]
        rows.append([*np.abs(p.tau), *onehot])
    x = np.array(rows)
    slopes = np.empty((2, 2))
    intercepts: dict[str, float] = {}
    for i in range(2):
        y = np.array(
            [(p.causes[which] if which in CAUSES else getattr(p, which))[i, i] for p in pts]
        )
        coef, *_ = np.linalg.lstsq(x, y, rcond=None)
        slopes[i] = coef[:2]
        for lab, c in zip(labels, coef[2:], strict=True):
            intercepts[f"{lab} R_{'ss' if i == 0 else 'ee'}"] = float(c)
    return slopes, intercepts


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="one posture, 4 directions")
    args = parser.parse_args()
    labels = POSTURES[1:2] if args.quick else POSTURES
    n_dir = 4 if args.quick else N_DIRECTIONS
    human = np.asarray(entry(HUMAN).torque_slope, dtype=float)
    print(f"# Joint stiffness vs joint torque, held hand force ({datetime.now(UTC):%Y-%m-%d})\n")
    print(
        f"postures {', '.join(labels)}; forces 0 and {', '.join(f'{m:g}' for m in MAGNITUDES)}"
        f" N in {n_dir} directions; human: {HUMAN} slopes {human.tolist()} "
        "(N·m/rad per N·m; τ: torque magnitude |τ|)\n"
    )
    print(
        "| model | R | " + " | ".join(s[0] for s in SLOPES) + " | ratios model/human | "
        "within [0.5, 2]× |"
    )
    print("|---" * 8 + "|")
    per_posture = []
    by_cause = []
    for model in MODELS:
        pts = points(model, labels, n_dir)
        by_cause += [(model, c, regress(pts, c)[0]) for c in CAUSES]
        for which in ("r_musc", "r_hand"):
            slopes, _ = regress(pts, which)
            ratio = slopes / human
            ok = sum(TARGET[0] <= r <= TARGET[1] for r in ratio.flat)
            vals = " | ".join(f"{slopes[i, j]:.2f}" for _, i, j in SLOPES)
            rats = ", ".join(f"{ratio[i, j]:.2f}" for _, i, j in SLOPES)
            print(f"| {model} | {which[2:]} | {vals} | {rats} | {ok} of 4 |")
            for lab in labels:
                sub = [p for p in pts if p.posture == lab]
                s, icpt = regress(sub, which)
                per_posture.append(
                    (model, which[2:], lab, s, icpt, max(p.max_activation for p in sub))
                )
    print("\n## Per posture (slopes; intercepts R at τ = 0; largest holding activation)\n")
    print(
        "| model | R | posture | "
        + " | ".join(s[0] for s in SLOPES)
        + " | R_ss(0) | R_ee(0) | max a |"
    )
    print("|---" * 10 + "|")
    for model, which, lab, s, icpt, amax in per_posture:
        vals = " | ".join(f"{s[i, j]:.2f}" for _, i, j in SLOPES)
        print(
            f"| {model} | {which} | {lab} | {vals} | {icpt[f'{lab} R_ss']:.2f} | "
            f"{icpt[f'{lab} R_ee']:.2f} | {amax:.3f} |"
        )
    print(
        "\n## The slopes by cause (all postures; N·m/rad per N·m; muscles summed; other: "
        "braces, joint springs and supports; the causes sum to the musc row)\n"
    )
    print("| model | cause | " + " | ".join(s[0] for s in SLOPES) + " |")
    print("|---" * 6 + "|")
    for model, cause, s in by_cause:
        print(f"| {model} | {cause} | " + " | ".join(f"{s[i, j]:.2f}" for _, i, j in SLOPES) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
