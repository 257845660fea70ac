"""Why the fitted M differs from Λ on a file: Λ against the low-frequency expansion of the
same linearised arm and against Λ with the braced coordinates held.

    python benchmarks/osim_inertia.py --model PATH.osim [--x 0.23 --y 0.33]
    (or ARMIMPEDANCE_MOBL=PATH.osim; ``--model small_arm_3d``: the 3-D test arm, a smoke run)

Λ (the reference) is the Schur complement of the mass matrix over every free motion, the
braced forearm and wrist coordinates included; during a slow push they are held by their
braces. The low-frequency expansion Z(s) = K + sB + s²M of the linearised, supported arm
(every free motion in its dynamic response) gives the M a second-order fit approaches; Λ
with pro/sup, deviation and flexion held is its stiff-brace limit. No simulation is run.
"""

from __future__ import annotations

import argparse
import os

import numpy as np
from scipy.linalg import null_space

from armimpedance.hold import holding_activations
from armimpedance.model.engine import Linearisation
from armimpedance.model.opensim.plant import OpenSimPlant
from armimpedance.model.params import PlantConfig
from armimpedance.model.reference import endpoint_reference, low_frequency_impedance
from armimpedance.posture import solve_posture

FLOOR = 0.02
BRACED = ("pro_sup", "deviation", "flexion")


def held(
    lin: Linearisation, names: tuple[str, ...], coords: tuple[str, ...], what: str = "inertia"
) -> np.ndarray:
    """Λ (or K_ref, B_ref: ``what``) with the coordinates ``names`` held (their rows added to
    the support Jacobian)."""
    rows = np.zeros((len(names), len(coords)))
    for i, n in enumerate(names):
        rows[i, coords.index(n)] = 1.0
    basis = null_space(np.vstack([lin.support_jacobian, rows]))
    jn = lin.hand_jacobian @ basis
    mat = getattr(lin, what)
    return np.linalg.inv(jn @ np.linalg.solve(basis.T @ mat @ basis, jn.T))


def fastest_modes(
    lin: Linearisation, rows: np.ndarray, coords: tuple[str, ...], n: int = 3
) -> tuple[np.ndarray, str]:
    """The ``n`` largest |λ| (1/s) of M s² + D s + K = 0 on the arm with the grip held (its x, y
    and the supports fixed) and ``rows`` (coordinates held) added: the fast modes a trial's
    explicit integrator has to resolve while the handle barely moves; and the coordinates the
    fastest one moves most (shares of its mode shape). Empty if nothing is left free."""
    basis = null_space(np.vstack([lin.support_jacobian, lin.hand_jacobian, rows]))
    if basis.shape[1] == 0:
        return np.zeros(0), "no free motion"
    k, d, m = (basis.T @ x @ basis for x in (lin.stiffness, lin.damping, lin.inertia))
    size = k.shape[0]
    minv = np.linalg.inv(m)
    companion = np.block([[np.zeros((size, size)), np.eye(size)], [-minv @ k, -minv @ d]])
    lam, vec = np.linalg.eig(companion)
    order = np.argsort(np.abs(lam))[::-1]
    shape = np.abs(basis @ vec[:size, order[0]])
    shape /= shape.sum()
    top = np.argsort(shape)[::-1][:3]
    return np.abs(lam[order[:n]]), ", ".join(f"{coords[i]} {shape[i]:.2f}" for i in top)


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", default=os.environ.get("ARMIMPEDANCE_MOBL"))
    ap.add_argument("--x", type=float, default=0.23)
    ap.add_argument("--y", type=float, default=0.33)
    ap.add_argument("--fit", type=float, nargs=4, help="a fitted M (xx xy yx yy, kg) to compare")
    args = ap.parse_args()
    if not args.model:
        ap.error("give the .osim by --model or ARMIMPEDANCE_MOBL")
    plant = OpenSimPlant(PlantConfig(engine="opensim", model=args.model))
    post = solve_posture(plant, args.x, args.y)
    hold = holding_activations(plant, post, floor=FLOOR)
    lin = plant.linearise(post.coordinates, hold.activations)
    ref = endpoint_reference(lin)
    k_lf, b_lf, m_lf = low_frequency_impedance(lin)
    coords = plant.coordinate_names
    rows = {
        "Λ (reference: braced coordinates free)": ref.M,
        "low-frequency M": m_lf,
        "Λ, pro/sup + deviation + flexion held": held(lin, BRACED, coords),
        "Λ, deviation + flexion held": held(lin, BRACED[1:], coords),
        "Λ, pro/sup held": held(lin, BRACED[:1], coords),
    }
    print(
        f"posture ({args.x}, {args.y}) m; low-frequency K vs K_ref {100 * _rel(k_lf, ref.K):.3f} "
        f"%, B vs B_ref {100 * _rel(b_lf, ref.B):.2f} %"
    )
    for what, r in (("stiffness", ref.K), ("damping", ref.B)):
        for n in (BRACED, BRACED[1:]):
            h = held(lin, n, coords, what)
            print(
                f"{what} with {'+'.join(n)} held: {np.round(h, 3).tolist()}"
                f" vs reference {100 * _rel(h, r):.2f} %"
            )
    print(f"K_ref {np.round(ref.K, 3).tolist()}  B_ref {np.round(ref.B, 3).tolist()}")
    none = np.zeros((0, len(coords)))
    braced = np.zeros((3, len(coords)))
    for i, n in enumerate(BRACED):
        braced[i, coords.index(n)] = 1.0
    for name, r in (("braces as springs", none), ("braces held", braced)):
        lam, moves = fastest_modes(lin, r, coords)
        limit = f"{1e3 * 3.5 / lam[0]:.2f} ms" if len(lam) else "none"
        print(
            f"grip held, {name}: fastest |λ| {np.round(lam, 1).tolist()} 1/s ({moves}) → "
            f"Merson's real-axis limit 3.5/|λ|: {limit}"
        )
    fit = None if args.fit is None else np.array(args.fit).reshape(2, 2)
    for name, m in rows.items():
        line = f"{name:42s} {np.round(m, 4).tolist()}  vs Λ {100 * _rel(m, ref.M):6.2f} %"
        if fit is not None:
            line += f"; fit vs it {100 * _rel(fit, m):6.2f} %"
        print(line)


if __name__ == "__main__":
    main()
