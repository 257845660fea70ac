"""Endpoint impedance of the linearised arm: the ground truth the regression is checked against."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import null_space

from armimpedance.errors import PostureError
from armimpedance.model.engine import Linearisation


@dataclass(frozen=True)
class EndpointReference:
    """K_ref (N/m), B_ref (N·s/m) and Λ (kg) at the hand, 2×2 in the task frame (x, y)."""

    K: np.ndarray
    B: np.ndarray
    M: np.ndarray


#: Largest condition number of Nᵀ A N accepted: beyond it the arm has a free mode the matrix
#: (nearly) does not restrain, and whether LAPACK meets a zero pivot is a matter of rounding.
#: The arms' own stay below 1e3 (measured 2026-12-15 over the 18 seed postures, with and without
#: co-contraction: MyoArm ≤ 7.8e2, its K at (0.23, 0.43); the small arm ≤ 2.7e2).
MAX_FREE_CONDITION = 1e12
#: Largest condition number of the hand Jacobian over the free motions, J N, accepted: the
#: reduction's rounding grows like 2e-14·cond(J N)² (tests/model/test_constrained_reference.py),
#: so beyond 1e6 the reference has fewer than two correct digits. The seed postures: ≤ 21 (MyoArm
#: at (0.48, 0.33), nearly stretched).
MAX_HAND_CONDITION = 1e6


def _reduce(matrix: np.ndarray, jac: np.ndarray, basis: np.ndarray, what: str) -> np.ndarray:
    """(J N (Nᵀ A N)⁻¹ Nᵀ Jᵀ)⁻¹: the Schur complement of A over the arm's free motions."""
    jn = jac @ basis
    a = basis.T @ matrix @ basis
    if np.linalg.cond(a) > MAX_FREE_CONDITION:
        raise PostureError(
            f"the arm's {what} matrix is singular at this posture: a free mode is unrestrained"
        )
    try:
        return np.linalg.inv(jn @ np.linalg.solve(a, jn.T))
    except np.linalg.LinAlgError as exc:
        raise PostureError(
            f"the hand's {what} is unbounded at this posture: the arm's {what} matrix is "
            "indefinite and cancels along a hand direction"
        ) from exc


def endpoint_reference(lin: Linearisation) -> EndpointReference:
    """Endpoint K, B, M from the joint-space linearisation.

    The supports (elbow height, hand height) are ideal constraints: motions are restricted to
    N = null(J_support). With the hand displaced, the arm's remaining degrees of freedom settle
    at their own equilibrium, so K_ref is the Schur complement of K_u over them,
    K_ref = (J N (Nᵀ K_u N)⁻¹ Nᵀ Jᵀ)⁻¹; B_ref and Λ are formed in the same way from D_u and M_u
    (Λ is the operational-space inertia (J M⁻¹ Jᵀ)⁻¹ with the constraints included).
    """
    basis = null_space(lin.support_jacobian)
    if np.linalg.cond(lin.hand_jacobian @ basis) > MAX_HAND_CONDITION:
        raise PostureError(
            "the hand cannot move in every planar direction at this posture (the hand "
            "Jacobian over the free motions is singular: a stretched or folded arm); choose a "
            "target inside the workspace"
        )
    return EndpointReference(
        K=_reduce(lin.stiffness, lin.hand_jacobian, basis, "stiffness"),
        B=_reduce(lin.damping, lin.hand_jacobian, basis, "damping"),
        M=_reduce(lin.inertia, lin.hand_jacobian, basis, "inertia"),
    )


def _settled_maps(lin: Linearisation) -> tuple[np.ndarray, np.ndarray]:
    """P = N A⁻¹ (J N)ᵀ C⁻¹ and Q (A, C transposed), A = Nᵀ K_u N, C = J N A⁻¹ (J N)ᵀ."""
    basis = null_space(lin.support_jacobian)
    jn = lin.hand_jacobian @ basis
    a = basis.T @ lin.stiffness @ basis
    if np.linalg.cond(a) > MAX_FREE_CONDITION:
        raise PostureError("the arm's stiffness matrix is singular at this posture")
    right = np.linalg.solve(a, jn.T)  # A⁻¹ (J N)ᵀ
    left = np.linalg.solve(a.T, jn.T)  # A⁻ᵀ (J N)ᵀ
    return basis @ right @ np.linalg.inv(jn @ right), basis @ left @ np.linalg.inv(jn @ left)


def settled_motion(lin: Linearisation) -> np.ndarray:
    """P (n × 2, rad/m): the arm coordinates' static motion when the hand is displaced by x
    (m, task frame) and the rest of the arm settles at its own equilibrium, u = P·x."""
    return _settled_maps(lin)[0]


def endpoint_share(lin: Linearisation, part: np.ndarray) -> np.ndarray:
    """The hand stiffness (N/m, 2×2 task frame) that ``part`` of K_u makes at this posture.

    With the hand displaced by x the free arm settles at u = P·x (:func:`settled_motion`) and
    K_ref = Qᵀ K_u P exactly, Q as P with A and C transposed (the same when K_u is symmetric).
    The share of a part S of K_u is Qᵀ S P: linear in S, so the shares of parts that sum to
    K_u sum to K_ref. ``part`` may be (…, n, n).
    """
    p, q = _settled_maps(lin)
    return q.T @ np.asarray(part, dtype=float) @ p


def low_frequency_impedance(lin: Linearisation) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """K (N/m), B (N·s/m), M (kg) of the endpoint impedance Z(s) = K + sB + s²M + … of the
    linearised, supported arm, expanded at s = 0 with every free arm motion in its dynamic
    response.

    With P = (Nᵀ K_u N)⁻¹ and A = J N: C(s) = A (Nᵀ(K_u + sD_u + s²M_u)N)⁻¹ Aᵀ = C0 − sC1 + s²C2,
    C0 = A P Aᵀ, C1 = A P D P Aᵀ, C2 = A(P D P D P − P M P)Aᵀ; Z = C⁻¹. K equals K_ref; B and M
    differ from B_ref and Λ (Schur complements of D_u and M_u alone) where the braced forearm
    and wrist are held by their stiffness during a slow push rather than free.
    """
    basis = null_space(lin.support_jacobian)
    a = lin.hand_jacobian @ basis
    kz, dz, mz = (basis.T @ x @ basis for x in (lin.stiffness, lin.damping, lin.inertia))
    p = np.linalg.inv(kz)
    c0, c1 = a @ p @ a.T, a @ p @ dz @ p @ a.T
    c2 = a @ (p @ dz @ p @ dz @ p - p @ mz @ p) @ a.T
    k = np.linalg.inv(c0)
    return k, k @ c1 @ k, k @ c1 @ k @ c1 @ k - k @ c2 @ k
