"""Muscle paths fitted about a posture: each length a polynomial in the arm's coordinates.

On MoBL-ARMS two thirds of a dynamics evaluation is the 50 muscles' wrapped paths
(docs/opensim.md). A trial moves the joints by a fraction of a degree about the held posture,
where each path's length is a smooth function of the reduced coordinates u. :func:`fit_paths`
samples the wrapped model there (a Latin hypercube in u ± ``span``, the shoulder rhythm applied
exactly by the bare arm) and fits each length by least squares; :func:`apply_paths` gives the
polynomials to OpenSim as ``FunctionBasedPath`` s (``MultivariatePolynomialFunction``), whose
moment arms and lengthening speeds are the polynomial's derivatives. A path whose error on
held-out samples exceeds ``tolerance`` (wrapping that switches on or off inside the span) keeps
its geometry. The plant gives the fitted paths to the statics and the reference linearisation
as well as to the trials, so the reference stays the linearisation of the system simulated;
docs/opensim.md has them measured against the wrapped paths.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from scipy.stats import qmc

import opensim as osim
from armimpedance.errors import SimulationError
from armimpedance.model.opensim.arm import BareArm

__all__ = ["PathFit", "apply_paths", "exponents", "fit_paths"]

#: a moment arm below this (m) is no dependence on the coordinate
MOMENT_ARM_THRESHOLD = 1e-6


def exponents(dim: int, order: int) -> list[tuple[int, ...]]:
    """The monomials of a ``MultivariatePolynomialFunction`` of ``dim`` arguments and total
    ``order``, in its coefficients' order (ascending powers, the last argument innermost)."""
    if dim == 1:
        return [(p,) for p in range(order + 1)]
    return [(p, *rest) for p in range(order + 1) for rest in exponents(dim - 1, order - p)]


def _design(z: np.ndarray, exps: list[tuple[int, ...]]) -> np.ndarray:
    """Monomials of the rows of ``z`` (n, dim): (n, len(exps))."""
    powers = np.asarray(exps)
    return np.prod(z[:, None, :] ** powers[None, :, :], axis=2)


def _unscaled(
    coef: np.ndarray, exps: list[tuple[int, ...]], centre: np.ndarray, scale: np.ndarray
) -> np.ndarray:
    """Coefficients in the raw coordinates q of Σ c_α Π ((q − centre)/scale)^α: each factor
    expanded binomially (exact; the scaled fit is the well-conditioned one)."""
    index = {e: k for k, e in enumerate(exps)}
    out = np.zeros(len(exps))
    for c, alpha in zip(coef, exps, strict=True):
        per_axis = [
            [(k, math.comb(a, k) * (-x0) ** (a - k) / s**a) for k in range(a + 1)]
            for a, x0, s in zip(alpha, centre, scale, strict=True)
        ]
        for combo in itertools.product(*per_axis):
            beta = tuple(k for k, _ in combo)
            out[index[beta]] += c * math.prod(w for _, w in combo)
    return out


@dataclass(frozen=True)
class PathFit:
    """Polynomial muscle lengths about ``centre`` (rad) of ``coordinates``.

    ``paths``: the coordinates' component paths (as a FunctionBasedPath names its arguments);
    ``functions``: muscle → (indices of the coordinates it depends on, coefficients in raw
    radians, OpenSim's order); ``error``: every muscle's largest |ΔL| on the held-out samples,
    m; ``kept``: the muscles left wrapped (error above ``tolerance``, m); ``span`` (rad) the
    half-width sampled, ``order`` the polynomials' total order.
    """

    coordinates: tuple[str, ...]
    paths: tuple[str, ...]
    centre: np.ndarray
    span: float
    order: int
    tolerance: float
    functions: dict[str, tuple[tuple[int, ...], np.ndarray]]
    error: dict[str, float]
    kept: tuple[str, ...]

    def describe(self) -> str:
        worst = max(self.error, key=self.error.__getitem__)
        kept = f"; kept wrapped: {', '.join(self.kept)}" if self.kept else ""
        return (
            f"{len(self.functions)} of {len(self.error)} muscle paths fitted (order "
            f"{self.order}, ±{math.degrees(self.span):g}°): held-out error ≤ "
            f"{self.error[worst]:.1e} m ({worst}){kept}"
        )

    def outside(self, values: np.ndarray) -> float:
        """How far (rad) the farthest row of ``values`` (n, len(coordinates)) lies outside
        the fitted box; 0 inside."""
        over = np.abs(np.asarray(values) - self.centre) - self.span
        return float(max(over.max(initial=0.0), 0.0))


def fit_paths(
    arm: BareArm,
    u: np.ndarray,
    *,
    span: float = math.radians(2.0),
    order: int = 3,
    samples: int = 240,
    held_out: int = 80,
    tolerance: float = 1e-6,
    seed: int = 0,
) -> PathFit:
    """Fit every muscle length of ``arm`` about reduced coordinates ``u`` (rad) on the wrapped
    paths, sampled in u ± ``span`` (rad); ``tolerance`` (m) on the held-out samples decides
    which paths are replaced. Leaves the bare arm at ``u``."""
    u = np.asarray(u, dtype=float)
    ms = arm.model.getMuscles()
    muscles = [ms.get(i) for i in range(ms.getSize())]

    def lengths(q: np.ndarray) -> np.ndarray:
        arm.set(q)
        return np.array([m.getLength(arm.state) for m in muscles])

    n, h = len(u), 1e-4
    eye = np.eye(n) * h
    slopes = np.stack([(lengths(u + e) - lengths(u - e)) / (2 * h) for e in eye], axis=1)
    depends = np.abs(slopes) > MOMENT_ARM_THRESHOLD
    z_fit = qmc.LatinHypercube(d=n, seed=seed).random(samples) * 2 - 1
    z_test = qmc.LatinHypercube(d=n, seed=seed + 1).random(held_out) * 2 - 1
    l_fit = np.array([lengths(u + span * z) for z in z_fit])
    l_test = np.array([lengths(u + span * z) for z in z_test])
    arm.set(u)
    functions: dict[str, tuple[tuple[int, ...], np.ndarray]] = {}
    error: dict[str, float] = {}
    kept = []
    for j, mus in enumerate(muscles):
        name = mus.getName()
        cols = tuple(int(c) for c in np.flatnonzero(depends[j]))
        if not cols:  # spans no coordinate that moves: a constant length
            error[name] = float(np.abs(l_test[:, j] - l_fit[:, j].mean()).max())
            kept.append(name)
            continue
        exps = exponents(len(cols), order)
        coef, *_ = np.linalg.lstsq(_design(z_fit[:, cols], exps), l_fit[:, j], rcond=None)
        error[name] = float(np.abs(_design(z_test[:, cols], exps) @ coef - l_test[:, j]).max())
        if error[name] > tolerance:
            kept.append(name)
            continue
        scale = np.full(len(cols), span)
        functions[name] = (cols, _unscaled(coef, exps, u[list(cols)], scale))
    return PathFit(
        coordinates=arm.coordinates,
        paths=tuple(
            arm.model.getCoordinateSet().get(c).getAbsolutePathString() for c in arm.coordinates
        ),
        centre=u.copy(),
        span=span,
        order=order,
        tolerance=tolerance,
        functions=functions,
        error=error,
        kept=tuple(kept),
    )


def apply_paths(model: osim.Model, fit: PathFit) -> None:
    """Replace the paths of ``fit``'s muscles in ``model`` (which has the same coordinates) by
    FunctionBasedPaths; the model is to be finalised afterwards."""
    forces = model.updForceSet()
    for name, (cols, coef) in fit.functions.items():
        muscle = osim.Muscle.safeDownCast(forces.get(name))
        if muscle is None:
            raise SimulationError(f"fitted path for {name!r}, which is not a muscle here")
        function = osim.MultivariatePolynomialFunction()
        function.setDimension(len(cols))
        function.setOrder(fit.order)
        function.setCoefficients(osim.Vector([float(c) for c in coef]))
        args = osim.StdVectorString()
        for c in cols:
            args.append(fit.paths[c])
        path = osim.FunctionBasedPath()
        path.setName("path")
        path.setCoordinatePaths(args)
        path.setLengthFunction(function)
        muscle.set_path(path)
