"""Muscle paths fitted about each posture (``[numerics] muscle_paths = "fitted"``) on the
project's 3-D test arm, whose wrapped paths OpenSim turns into forces consistently (no moving
path points): there the fitted paths must reproduce the wrapped ones."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

osim = pytest.importorskip("opensim", reason="the opensim package cannot be imported here")

from armimpedance.errors import ConfigError, SimulationError  # noqa: E402
from armimpedance.measurement import Holding, MeasureConfig, measure  # noqa: E402
from armimpedance.model.arms.small_arm_3d import SMALL_ARM_3D_MODEL  # noqa: E402
from armimpedance.model.opensim import fitted_paths  # noqa: E402
from armimpedance.model.opensim import plant as plant_module  # noqa: E402
from armimpedance.model.opensim.fitted_paths import _design, _unscaled, exponents  # noqa: E402
from armimpedance.model.opensim.plant import OpenSimPlant  # noqa: E402
from armimpedance.model.params import Numerics, PlantConfig  # noqa: E402
from armimpedance.model.registry import build_engine, check_plant, find_entry  # noqa: E402
from armimpedance.perturb import PerturbationProtocol  # noqa: E402
from armimpedance.posture import solve_posture  # noqa: E402

pytestmark = pytest.mark.slow

SHORT = PerturbationProtocol(duration=0.8, n_directions=4, settle_time=0.3)
WRAPPED = PlantConfig(engine="opensim", model=SMALL_ARM_3D_MODEL)
FITTED = dataclasses.replace(WRAPPED, numerics=Numerics(muscle_paths="fitted"))


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


def _polynomial(dim: int, order: int, coef: np.ndarray) -> osim.MultivariatePolynomialFunction:
    f = osim.MultivariatePolynomialFunction()
    f.setDimension(dim)
    f.setOrder(order)
    f.setCoefficients(osim.Vector([float(c) for c in coef]))
    return f


@pytest.mark.parametrize(("dim", "order"), [(1, 3), (2, 2), (3, 3), (5, 3)])
def test_exponents_are_opensims_term_order(dim, order):
    exps = exponents(dim, order)
    assert len(exps) == math.comb(dim + order, order)
    x = np.random.default_rng(dim).uniform(-2, 2, dim)
    terms = _polynomial(dim, order, np.zeros(len(exps))).getTermValues(osim.Vector(list(x)))
    got = np.array([terms.get(k) for k in range(terms.size())])
    np.testing.assert_allclose(got, _design(x[None], exps)[0], rtol=1e-13)


def test_raw_coefficients_give_the_scaled_polynomial_in_opensim():
    """The fit is made in (q − centre)/span; OpenSim evaluates the expanded coefficients at q."""
    rng = np.random.default_rng(1)
    dim, order = 3, 3
    exps = exponents(dim, order)
    coef = rng.normal(size=len(exps))
    centre, scale = np.array([1.7, -0.6, 0.3]), np.full(dim, math.radians(2))
    raw = _unscaled(coef, exps, centre, scale)
    f = _polynomial(dim, order, raw)
    for q in centre + scale * rng.uniform(-1, 1, (5, dim)):
        want = _design(((q - centre) / scale)[None], exps)[0] @ coef
        # rounding: the expanded terms' sizes, not the value's, set it
        size = np.abs(raw) @ _design(np.abs(q)[None], exps)[0]
        assert abs(f.calcValue(osim.Vector(list(q))) - want) < 1e-14 * size


@pytest.fixture(scope="module")
def engines() -> tuple[OpenSimPlant, OpenSimPlant, np.ndarray]:
    wrapped, fitted = build_engine(WRAPPED), build_engine(FITTED)
    assert isinstance(wrapped, OpenSimPlant) and isinstance(fitted, OpenSimPlant)
    u = solve_posture(wrapped, 0.23, 0.33).coordinates
    return wrapped, fitted, u


def test_fitted_paths_give_the_wrapped_lengths_and_forces(engines):
    wrapped, fitted, u = engines
    a_w, b_w = wrapped.muscle_force_map(u)
    a_f, b_f = fitted.muscle_force_map(u)
    fit = fitted.path_fit
    assert fit is not None and not fit.kept, fit.describe()
    assert max(fit.error.values()) < 1e-7  # m, on held-out samples
    # generalised force per unit activation, per muscle and coordinate
    assert np.abs(a_f - a_w).max() < 1e-4 * np.abs(a_w).max()
    np.testing.assert_allclose(b_f, b_w, atol=1e-6 * np.abs(a_w).max())
    fitted.muscle_force_map(u)
    assert fitted.path_fit is fit  # the same posture is not fitted again


def test_fitted_trials_measure_the_wrapped_impedance(engines):
    """The decided numerics criterion (K, B within 0.5 %, M within 1 %), for the fitted paths
    against the wrapped ones, on the short protocol."""
    wrapped, fitted, _ = engines
    res = {}
    for name, plant, cfg in (("wrapped", wrapped, WRAPPED), ("fitted", fitted, FITTED)):
        mc = MeasureConfig(plant=cfg, protocol=SHORT, hold=Holding(0.02))
        res[name] = measure(0.23, 0.33, mc, engine=plant)
    w, f = res["wrapped"], res["fitted"]
    assert _rel(f.K, w.K) < 0.005
    assert _rel(f.B, w.B) < 0.005
    assert _rel(f.M, w.M) < 0.01
    assert _rel(f.K, f.reference.K) < 0.01
    # the trials stay well inside the fitted box
    assert 0 < fitted.last_excursion < 0.5 * fitted.path_fit.span


def test_a_trial_leaving_the_fitted_box_is_refused(monkeypatch):
    narrow = lambda arm, u: fitted_paths.fit_paths(arm, u, span=1e-6, tolerance=1.0)  # noqa: E731
    monkeypatch.setattr(plant_module, "fit_paths", narrow)
    mc = MeasureConfig(plant=FITTED, protocol=SHORT, hold=Holding(0.02))
    with pytest.raises(SimulationError, match=r'outside the ±.* muscle_paths = "wrapped"'):
        measure(0.23, 0.33, mc)


def test_mujoco_refuses_fitted_paths():
    plant = PlantConfig(numerics=Numerics(muscle_paths="fitted"))
    with pytest.raises(ConfigError, match=r"numerics.muscle_paths = \"fitted\".*mujoco"):
        check_plant(plant)
    assert find_entry(FITTED).fitted_paths
