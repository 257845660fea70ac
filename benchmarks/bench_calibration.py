"""Issue 20, item 2: each property calibrated by its own data, one global choice each.

Two choices, made one after the other, each by the data about its own property:

1. **Stiffness** — ``[muscle_stiffness] model`` (``hill``, ``srs_series``, ``srs_parallel``), its
   γ within its source's range (23.4 ± 2.4, the jackknife spread quoted with Cui et al. 2008's
   value; docs/muscle_stiffness.md, grade N), and the holding activity ``[hold]
   activation_floor`` (0–0.02 in steps of 0.0025) and ``co_contraction`` (0, 0.05, 0.1) — are
   chosen by the calibration set's **joint-stiffness** entries: each diagonal's size and the
   shoulder:elbow ratio R_ss/R_ee, each as |ln(model/human)| of the model's median over the 18
   seed postures, averaged (the "K error").
2. **Viscosity** — ``[arm] joint_damping`` (a factor on MyoArm's own joint damping, 0–1 in
   steps of 0.05) — is chosen, at the stiffness choice, by the calibration set's
   **joint-viscosity** entries in the same way (the "B error"; damping does not change K).

Every candidate is evaluated on the default MyoArm at the 18 seed postures through the model's
own linearisation (K_ref, B_ref: what the fit matches to 0.01 % in K and ≈ 1–2 % in B), so no
trial is simulated. Beside its errors, every candidate prints the seed findings (report.findings:
major axis vs hand→shoulder at the medial/posterior postures, eccentricity trends, statically
unstable postures) and the two physiological requirements of the brief: **stiffness rises with
activation** (both K_ref eigenvalues rise from co-contraction 0 to 0.1 at every seed posture,
for the candidate's model, γ and floor) and **no seed posture is unstable** (at any of the
co-contractions). The rule, stated before the run:

* admissible: both physiological requirements hold;
* among the admissible, those meeting the seed findings (angle < 20°, ρ > 0 along both lines)
  come first; if none does, the admissible ones are ranked all the same, and the output says so;
* the choice is the smallest K error among them. The held-out set is printed, never used.

    python benchmarks/bench_calibration.py [--quick]   # --quick: a 6-candidate grid, 4 postures

Prints markdown tables (docs/validation.md quotes them with the date of the run).
"""

from __future__ import annotations

import itertools
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, replace
from datetime import UTC, datetime

import numpy as np
import xarray as xr

from armimpedance.config import load_config
from armimpedance.hold import Hold, holding_activations
from armimpedance.hold.muscle_stiffness import muscle_springs
from armimpedance.human import compare, summarise
from armimpedance.human.compare import COMPARED, COMPONENT
from armimpedance.measurement import MeasureConfig
from armimpedance.model.mujoco.plant import MuJoCoPlant
from armimpedance.model.reference import endpoint_reference
from armimpedance.model.registry import build_engine
from armimpedance.posture import Posture, solve_posture
from armimpedance.report import findings as fnd
from armimpedance.report.schema import COL, CONDITION, ROW, XY
from armimpedance.sweep import PostureSpec, seed_postures

MODELS = ("hill", "srs_series", "srs_parallel")
#: γ's source range: 23.4 ± 2.4 (docs/muscle_stiffness.md); the Hill model has no γ.
GAMMAS = (21.0, 23.4, 25.8)
FLOORS = tuple(round(0.0025 * i, 4) for i in range(9))  # 0, 0.0025, …, 0.02
CO_CONTRACTIONS = (0.0, 0.05, 0.1)
DAMPINGS = tuple(round(0.05 * i, 2) for i in range(21))  # 0, 0.05, …, 1
#: the defaults before item 2, the "before" row
BEFORE = ("hill", 23.4, 0.02, 0.0, 1.0)
ANGLE_TARGET_DEG = fnd.ANGLE_TOLERANCE_DEG


@dataclass(frozen=True)
class Candidate:
    model: str
    gamma: float
    floor: float
    co_contraction: float
    joint_damping: float = 1.0

    @property
    def label(self) -> str:
        g = "" if self.model == "hill" else f" γ {self.gamma:g},"
        return f"{self.model},{g} floor {self.floor:g}, co-contraction {self.co_contraction:g}" + (
            "" if self.joint_damping == 1.0 else f", joint damping {self.joint_damping:g}"
        )

    @property
    def family(self) -> tuple[str, float, float]:
        """What the co-contraction requirement compares across: model, γ, floor."""
        return self.model, self.gamma, self.floor


@dataclass(frozen=True)
class Outcome:
    candidate: Candidate
    k_error: float  # mean |ln| of R_ss, R_ee and R_ss/R_ee against the stiffness entries
    b_error: float  # the same over the viscosity entries' diagonals and ratios
    diagonals: dict[str, tuple[float, float, float]]  # entry → (ss, ee, ss:ee) model/human
    sizes: dict[str, float]  # entry → median size ratio
    splits: dict[str, str]
    held_out_size: float
    held_out_inside: float
    angle_deg: float
    rho_x: float
    rho_y: float
    unstable: int
    eigenvalues: np.ndarray  # (posture, 2) of K_ref, ascending, N/m

    @property
    def meets_seed(self) -> bool:
        return self.angle_deg < ANGLE_TARGET_DEG and self.rho_x > 0 and self.rho_y > 0


def measure_config(c: Candidate) -> MeasureConfig:
    cfg = load_config(
        overrides={
            "muscle_stiffness.model": c.model,
            "muscle_stiffness.gamma": c.gamma,
            "hold.activation_floor": c.floor,
            "hold.co_contraction": c.co_contraction,
            "arm.joint_damping": c.joint_damping,
        }
    )
    return cfg.measure_config()


class Holds:
    """The holding activations per (floor, co-contraction, posture): the model and γ do not
    change them (the springs rest at the held length), so they are solved once."""

    def __init__(self, engine: MuJoCoPlant, postures: dict[str, Posture]) -> None:
        self.engine, self.postures = engine, postures
        self._cache: dict[tuple[float, float, str], Hold] = {}

    def get(self, c: Candidate, label: str) -> Hold:
        key = (c.floor, c.co_contraction, label)
        if key not in self._cache:
            self._cache[key] = holding_activations(
                self.engine, self.postures[label], floor=c.floor, co_contraction=c.co_contraction
            )
        return self._cache[key]


def references(
    engine: MuJoCoPlant, specs: Sequence[PostureSpec], holds: Holds, c: Candidate
) -> xr.Dataset:
    """K_ref, B_ref, Λ at every posture under candidate ``c``, in the impedance.nc layout."""
    mcfg = measure_config(c)
    postures = holds.postures
    mats: dict[str, list[np.ndarray]] = {"Kref": [], "Bref": [], "Mref": []}
    for s in specs:
        p = postures[s.label]
        hold = holds.get(c, s.label)
        try:
            if mcfg.muscle_stiffness.adds_springs:
                sp = muscle_springs(engine, p.coordinates, hold.activations, mcfg.muscle_stiffness)
                engine.set_muscle_springs(sp.stiffness, sp.rest_length)
            ref = endpoint_reference(engine.linearise(p.coordinates, hold.activations))
        finally:
            engine.reset_muscles()
        for name, m in zip(mats, (ref.K, ref.B, ref.M), strict=True):
            mats[name].append(m)
    hand = np.array([postures[s.label].hand[:2] for s in specs])
    elbow = np.array([postures[s.label].elbow[:2] for s in specs])
    dims = (CONDITION, ROW, COL)
    data = {name: (dims, np.array(v)) for name, v in mats.items()}
    data.update(
        hand_x=(CONDITION, hand[:, 0]),
        hand_y=(CONDITION, hand[:, 1]),
        elbow_x=(CONDITION, elbow[:, 0]),
        elbow_y=(CONDITION, elbow[:, 1]),
        x=(CONDITION, [s.x for s in specs]),
        y=(CONDITION, [s.y for s in specs]),
        line=(CONDITION, [s.line for s in specs]),
    )
    return xr.Dataset(
        data, coords={CONDITION: [s.label for s in specs], ROW: list(XY), COL: list(XY)}
    )


def seed_findings(ds: xr.Dataset) -> tuple[float, float, float, int]:
    """Mean angle (deg) of the K_ref major axis to hand→shoulder at the medial/posterior
    postures, Spearman ρ of its eccentricity along x and y, postures not positive definite."""
    k = ds["Kref"].transpose(CONDITION, ROW, COL).values
    hand = np.column_stack([ds["hand_x"].values, ds["hand_y"].values])
    line, x, y = ds["line"].values.astype(str), ds["x"].values, ds["y"].values
    angles = fnd.angle_to_shoulder_deg(k, hand)[fnd.medial_or_posterior(ds)]
    angle = float(np.nanmean(angles)) if np.isfinite(angles).any() else float("nan")
    ecc = fnd.shape_ratio(k)
    rho = []
    for name, pos in (("x", x), ("y", y)):
        on = line == name
        rho.append(fnd.trend(pos[on], ecc[on])[0] if on.sum() >= 3 else float("nan"))
    unstable = int(fnd.not_positive_definite(k).sum())
    return angle, rho[0], rho[1], unstable


def diagonal_errors(cmp: xr.Dataset, key: str) -> tuple[float, float, float]:
    """Model/human of an entry's ss and ee components (medians over its postures) and of their
    ratio ss/ee (the ratio of the medians of the per-posture ratios)."""
    model = cmp["human_model_component"].sel(entry=key)
    human = cmp["human_value"].sel(entry=key)
    ss, ee = (model.sel({COMPONENT: c}).values for c in ("ss", "ee"))
    hs, he = (float(human.sel({COMPONENT: c})) for c in ("ss", "ee"))
    return (
        float(np.nanmedian(ss)) / hs,
        float(np.nanmedian(ee)) / he,
        float(np.nanmedian(ss / ee)) / (hs / he),
    )


def _mean_abs_log(values: Sequence[float]) -> float:
    v = np.asarray(values, float)
    return float(np.mean(np.abs(np.log(v)))) if len(v) and (v > 0).all() else float("inf")


def evaluate(
    engine: MuJoCoPlant, specs: Sequence[PostureSpec], holds: Holds, c: Candidate
) -> Outcome:
    ds = references(engine, specs, holds, c)
    cmp = compare(ds, source="reference")
    sizes, splits, diagonals = {}, {}, {}
    errors: dict[str, list[float]] = {"joint_stiffness": [], "joint_viscosity": []}
    for i, key in enumerate(cmp["entry"].values.astype(str)):
        if str(cmp["human_status"].values[i]) != COMPARED:
            continue
        sizes[key] = float(cmp["human_size_ratio_median"].values[i])
        splits[key] = str(cmp["human_split"].values[i])
        quantity = str(cmp["human_quantity"].values[i])
        in_verdicts = bool(cmp["human_in_verdicts"].values[i])
        if splits[key] == "calibration" and in_verdicts and quantity in errors:
            diagonals[key] = diagonal_errors(cmp, key)
            errors[quantity].extend(diagonals[key])
    held = summarise(cmp, "held_out")
    k = ds["Kref"].transpose(CONDITION, ROW, COL).values
    return Outcome(
        c,
        _mean_abs_log(errors["joint_stiffness"]),
        _mean_abs_log(errors["joint_viscosity"]),
        diagonals,
        sizes,
        splits,
        held.size_ratio_joint_K,
        held.inside_fraction,
        *seed_findings(ds),
        np.linalg.eigvalsh(0.5 * (k + np.swapaxes(k, 1, 2))),
    )


def rises_with_activation(outcomes: Sequence[Outcome]) -> dict[tuple[str, float, float], bool]:
    """Per (model, γ, floor): both K_ref eigenvalues rise from the lowest co-contraction to the
    highest at every posture (True), or not."""
    out = {}
    for family in {o.candidate.family for o in outcomes}:
        rows = sorted(
            (o for o in outcomes if o.candidate.family == family),
            key=lambda o: o.candidate.co_contraction,
        )
        out[family] = len(rows) > 1 and bool((rows[-1].eigenvalues > rows[0].eigenvalues).all())
    return out


def choose(outcomes: Sequence[Outcome]) -> tuple[Outcome | None, bool, dict]:
    """The rule of the module docstring: (choice or None, whether it meets the seed findings,
    per family whether stiffness rises with activation)."""
    rises = rises_with_activation(outcomes)
    stable = {f: all(o.unstable == 0 for o in outcomes if o.candidate.family == f) for f in rises}
    admissible = [o for o in outcomes if rises[o.candidate.family] and stable[o.candidate.family]]
    seed = [o for o in admissible if o.meets_seed]
    pool = seed or admissible
    best = min(pool, key=lambda o: o.k_error) if pool else None
    return best, bool(seed), rises


def _row(o: Outcome, entries: Sequence[str], rises: dict) -> str:
    diag = " | ".join(
        "/".join(f"{v:.2f}" for v in o.diagonals.get(k, (np.nan,) * 3)) for k in entries
    )
    return (
        f"| {o.candidate.label} | {o.k_error:.3f} | {o.b_error:.3f} | {diag} | "
        f"{o.held_out_size:.2f} | {o.held_out_inside:.2f} | {o.angle_deg:.1f} | "
        f"{o.rho_x:.2f} | {o.rho_y:.2f} | {o.unstable} | "
        f"{'yes' if rises.get(o.candidate.family) else 'no'} |"
    )


def print_table(outcomes: Sequence[Outcome], entries: Sequence[str], rises: dict) -> None:
    print(
        "| candidate | K error | B error | "
        + " | ".join(f"{k} ss/ee/ratio" for k in entries)
        + " | held-out size | inside | angle ° | ρ x | ρ y | unstable | rises |"
    )
    print("|---" * (len(entries) + 10) + "|")
    for o in outcomes:
        print(_row(o, entries, rises))


def main() -> None:
    quick = "--quick" in sys.argv
    print(f"bench_calibration, {datetime.now(UTC).isoformat(timespec='seconds')}")
    specs = seed_postures()[::5] if quick else seed_postures()
    if quick:
        grid = [
            Candidate(m, 23.4, f, co)
            for m, f, co in itertools.product(("hill", "srs_series"), (0.02,), CO_CONTRACTIONS)
        ]
    else:
        grid = [
            Candidate(m, g, f, co)
            for m, g, f, co in itertools.product(MODELS, GAMMAS, FLOORS, CO_CONTRACTIONS)
            if m != "hill" or g == BEFORE[1]
        ]
    engine = build_engine(measure_config(grid[0]).plant)
    assert isinstance(engine, MuJoCoPlant)  # the default engine: the study is on MyoArm
    arm = measure_config(grid[0]).plant.arm
    holds = Holds(engine, {s.label: solve_posture(engine, s.x, s.y, arm=arm) for s in specs})
    t = time.perf_counter()
    outcomes = [evaluate(engine, specs, holds, c) for c in grid]
    print(f"{len(grid)} candidates × {len(specs)} postures in {time.perf_counter() - t:.1f} s\n")
    k_entries = [k for k, v in outcomes[0].diagonals.items() if "_K" in k]
    b_entries = [k for k in outcomes[0].diagonals if k not in k_entries]
    best, meets_seed, rises = choose(outcomes)
    print("## 1. Stiffness: every candidate, by K error\n")
    print_table(sorted(outcomes, key=lambda o: o.k_error), k_entries + b_entries, rises)
    before = next((o for o in outcomes if o.candidate == Candidate(*BEFORE)), None)
    if before is not None:
        print(f"\nbefore: {before.candidate.label}: K error {before.k_error:.3f}")
    if best is None:
        print("\nno candidate is admissible (stiffness rising with activation, none unstable)")
        return
    print(
        f"\nchoice: {best.candidate.label}: K error {best.k_error:.3f}; "
        + (
            "meets the seed findings"
            if meets_seed
            else "no admissible candidate meets the seed "
            f"findings (angle < {ANGLE_TARGET_DEG:g}°, ρ > 0 along both lines)"
        )
    )
    print(
        f"held-out median joint-K size ratio {best.held_out_size:.3f}, inside the human spread "
        f"{best.held_out_inside:.2f} (reported, not used)"
    )
    print("\n## 2. Viscosity: [arm] joint_damping at the stiffness choice, by B error\n")
    damped = []
    for d in DAMPINGS[::4] if quick else DAMPINGS:
        c = replace(best.candidate, joint_damping=d)
        plant = build_engine(measure_config(c).plant)
        assert isinstance(plant, MuJoCoPlant)
        damped.append(evaluate(plant, specs, holds, c))  # damping leaves the holds as they are
    print_table(damped, k_entries + b_entries, rises)
    b_best = min(damped, key=lambda o: o.b_error)
    print(
        f"\nchoice: joint_damping {b_best.candidate.joint_damping:g}: B error {b_best.b_error:.3f}"
    )


if __name__ == "__main__":
    main()
