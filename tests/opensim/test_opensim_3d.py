"""The OpenSim backend's 3-D path (MoBL-ARMS layout) on the project's 3-D test arm."""

from __future__ import annotations

import dataclasses
import itertools
from functools import partial
from pathlib import Path

import numpy as np
import pytest

osim = pytest.importorskip("opensim", reason="the opensim package cannot be imported here")


from armimpedance.errors import ModelError  # noqa: E402
from armimpedance.hold import holding_activations  # noqa: E402
from armimpedance.measurement import Holding, MeasureConfig, measure  # noqa: E402
from armimpedance.model import endpoint_reference  # noqa: E402
from armimpedance.model.arms.small_arm_3d import SMALL_ARM_3D_MODEL, SmallArm3D  # noqa: E402
from armimpedance.model.differences import stiffness_and_damping  # noqa: E402
from armimpedance.model.opensim.layout import MoblLayout  # noqa: E402
from armimpedance.model.opensim.plant import OpenSimPlant  # noqa: E402
from armimpedance.model.opensim.small_arm_3d import build_small_arm_3d  # noqa: E402
from armimpedance.model.opensim.statics import reduced_force  # noqa: E402
from armimpedance.model.params import PlantConfig  # noqa: E402
from armimpedance.model.reference import low_frequency_impedance  # noqa: E402
from armimpedance.model.registry import build_engine  # noqa: E402
from armimpedance.perturb import PerturbationProtocol, minimum_jerk  # noqa: E402
from armimpedance.posture import solve_posture  # noqa: E402

# Shortened protocol (≈ 0.7 s of CPU time per simulated second here): 4 directions of 0.8 s
# after a 0.3 s settle, at the default activation floor 0.02. Measured when written: K 0.1 %,
# B 3.8 %, M 2.8 % from the reference; the full protocol's errors are in docs/opensim.md.
SHORT = PerturbationProtocol(duration=0.8, n_directions=4, settle_time=0.3)
PLANT = PlantConfig(engine="opensim", model=SMALL_ARM_3D_MODEL)
#: K_ref (N/m) of the 3-D test arm at (0.23, 0.33) m, activation floor 0.02, measured when its
#: wrapping surfaces were added; a change of the arm, the statics or the linearisation moves it
K_REF = np.array([[35.829, 26.682], [26.682, 40.552]])
#: the test arm's placeholder bodies (1e-4 kg, 1 kg·m²), neutralised when it is built
PLACEHOLDERS = ("clavphant", "humphant", "humphant1")


@pytest.fixture(scope="module")
def plant() -> OpenSimPlant:
    eng = build_engine(PLANT)
    assert isinstance(eng, OpenSimPlant)
    return eng


@pytest.fixture(scope="module")
def central(plant):
    cfg = MeasureConfig(plant=PLANT, protocol=SHORT, hold=Holding(0.02))
    return measure(0.23, 0.33, cfg, engine=plant)  # the registry's engine (fixture `plant`)


def test_layout_and_rhythm(plant):
    assert isinstance(plant.layout, MoblLayout) and plant.n_solved == 4
    assert plant.coordinate_names[:4] == (
        "elv_angle",
        "shoulder_elv",
        "shoulder_rot",
        "elbow_flexion",
    )
    arm = SmallArm3D()
    u = np.array([0.4, 1.5, 0.1, 1.2, 0.0, 0.0, 0.0])
    plant.set_arm(u)
    cs = plant.arm.model.getCoordinateSet()
    state = plant.arm.state
    # the rhythm is applied exactly when the arm is placed
    assert cs.get("clav_elevation").getValue(state) == pytest.approx(arm.elevation_rhythm * 1.5)
    # its slopes in the reduced coordinates: T's clavicle rows against the couplers
    t = plant.arm.coupling_jacobian(u)
    row = plant.arm.mob_all[plant.arm.names.index("clav_elevation")]
    assert t[row, 1] == pytest.approx(arm.elevation_rhythm, rel=1e-6)
    assert np.count_nonzero(np.abs(t[row]) > 1e-9) == 1


def test_shoulder_level_puts_the_elbow_at_the_origin_height(plant):
    plant.set_arm(plant.layout.neutral(plant.geometry))
    assert abs(plant.elbow_position()[2]) < 1e-9
    assert 1.0 < plant.geometry.elevation_horizontal < 2.1


def test_support_jacobian_matches_finite_differences(plant):
    post = solve_posture(plant, 0.23, 0.33)
    u = post.coordinates
    jc = plant.support_jacobian(u)
    fd = np.empty_like(jc)
    h = 1e-6
    for i in range(len(u)):
        e = np.zeros(len(u))
        e[i] = h
        plant.set_arm(u + e)
        hi = [plant.elbow_position()[2], plant.grip_position()[2]]
        plant.set_arm(u - e)
        lo = [plant.elbow_position()[2], plant.grip_position()[2]]
        fd[:, i] = (np.array(hi) - np.array(lo)) / (2 * h)
    assert np.abs(jc).max() > 0.01  # the supports do constrain the 3-D arm
    np.testing.assert_allclose(jc, fd, atol=1e-8)


def test_3d_regression_matches_its_own_reference(central, plant):
    err = central.relative_errors()
    assert err["K"] < 0.05 and err["B"] < 0.05 and err["M"] < 0.05, err
    assert central.fit.vaf > 0.99
    np.testing.assert_allclose(central.reference.K, K_REF, rtol=0.01)
    assert np.linalg.norm(central.posture.hand[:2] - [0.23, 0.33]) < 1e-6
    assert abs(central.posture.elbow[2]) < 1e-6
    for k, ang in enumerate(central.trials.directions):
        end = central.trials.dX[k, -1]
        assert end @ [np.cos(ang), np.sin(ang)] > 0.7 * 0.002
    # the elbow stayed in the shoulder-level plane and the hand at handle height in the trials
    assert plant.last_heights.shape[0] == 5
    assert np.abs(plant.last_heights).max() < 1e-6
    # the elbow support carries the vertical load the muscles leave
    assert central.support_load[0] > 1.0


def _rel(x: np.ndarray, y: np.ndarray) -> float:
    return float(np.linalg.norm(x - y) / np.linalg.norm(y))


def test_the_reference_needs_the_support_loads_and_the_rhythm_slopes(central, plant):
    """The fit (within 5 % of K_ref) is far from a reference without the geometric stiffness
    of the support loads or without the rhythm's slopes: both pieces are measured, not assumed
    (measured: 7.8 % and 9.2 % away; 14 % and 10 % before the wrapping surfaces stiffened the
    arm)."""
    u, act = central.posture.coordinates, central.hold.activations
    lin = plant.linearise(u, act)
    assert lin.support_load[0] > 1.0 and lin.support_load[1] > 1.0  # elbow and handle, N
    muscles_only, _ = stiffness_and_damping(partial(reduced_force, plant.arm), u, act)
    no_geometry = endpoint_reference(dataclasses.replace(lin, stiffness=muscles_only))
    assert _rel(central.K, no_geometry.K) > 0.05
    arm = plant.arm
    full_t = arm.coupling_jacobian
    rows = arm.mob_all[[arm.names.index(d) for d in arm.rhythm.dependents]]

    def without_slopes(v: np.ndarray, step: float = 1e-6) -> np.ndarray:
        t = full_t(v, step)
        t[rows] = 0.0
        return t

    arm.coupling_jacobian = without_slopes
    try:
        no_rhythm = endpoint_reference(plant.linearise(u, act))
    finally:
        del arm.coupling_jacobian  # back to the method
    assert _rel(central.K, no_rhythm.K) > 0.05


def test_fitted_b_and_m_are_the_low_frequency_impedance(central, plant):
    """The reference is the linearisation of the system the trials simulate: with the braces
    held (issue 22) the fit's B and M are within 1 % of B_ref and Λ. With the braced
    coordinates left free in the reference, as before, they were ≈ 3 % off: the reference's
    definition, not the simulation (docs/opensim.md)."""
    lin = plant.linearise(central.posture.coordinates, central.hold.activations)
    k, b, m = low_frequency_impedance(lin)
    np.testing.assert_allclose(k, central.reference.K, atol=1e-9)
    assert _rel(central.M, central.reference.M) < 0.01
    assert _rel(central.B, central.reference.B) < 0.01
    assert _rel(central.M, m) < 0.01
    assert _rel(central.B, b) < 0.01
    n_held = len(plant.experiment.held_names)
    assert n_held == 3  # pro/sup, deviation, flexion
    free = dataclasses.replace(
        lin,
        support_jacobian=lin.support_jacobian[:-n_held],
        support_load=lin.support_load[:-n_held],
    )
    assert _rel(central.M, endpoint_reference(free).M) > 0.02  # the old definition's gap


def test_hand_stays_on_the_handle_and_the_rhythm_holds(plant):
    post = solve_posture(plant, 0.23, 0.33)
    hold = holding_activations(plant, post, floor=0.1)
    state = plant.place(post.coordinates, hold.activations)
    n = 200
    t = (np.arange(n) + 1) * plant.timestep
    xd = np.tile(post.hand[:2], (1, n, 1))
    xd[0, :, 0] += 0.002 * minimum_jerk(t, 0.05)
    sig = plant.simulate(state, xd, hold.activations)
    assert sig.position[0, -1, 0] - sig.position[0, 0, 0] > 2e-4  # the handle did move
    np.testing.assert_allclose(sig.grip[0], sig.position[0], atol=1e-9)
    final = osim.State(plant.experiment.state)
    final.setQ(osim.Vector([float(v) for v in sig.final_states[0][1 : 1 + final.getNQ()]]))
    cs = plant.experiment.model.getCoordinateSet()
    values = {c: cs.get(c).getValue(final) for c in plant.arm.names}
    rhythm = plant.arm.rhythm
    exact = rhythm.complete({c: values[c] for c in plant.coordinate_names})
    for dep in rhythm.dependents:
        assert values[dep] == pytest.approx(exact[dep], abs=1e-9)


@pytest.fixture(scope="module")
def arm_file(tmp_path_factory) -> Path:
    """The 3-D test arm written to .osim, as a user's MoBL-layout file would be."""
    path = tmp_path_factory.mktemp("osim3d") / "arm3d.osim"
    build_small_arm_3d().printToXML(str(path))
    return path


def test_file_model_takes_the_3d_path(arm_file, plant):
    from_file = OpenSimPlant(PlantConfig(engine="opensim", model=str(arm_file)))
    assert isinstance(from_file.layout, MoblLayout)
    assert [line.split(":")[0] for line in from_file.audit] == list(PLACEHOLDERS)
    a = solve_posture(from_file, 0.23, 0.33).coordinates
    b = solve_posture(plant, 0.23, 0.33).coordinates
    np.testing.assert_allclose(a, b, atol=1e-9)


def test_3d_model_without_forearm_lists_candidates_and_bodies(arm_file, tmp_path):
    text = arm_file.read_text(encoding="utf-8").replace("ulna", "cubitus")
    renamed = tmp_path / "cubitus.osim"
    renamed.write_text(text, encoding="utf-8")
    with pytest.raises(
        ModelError, match=r"lacks the forearm \(looked for forearm, ulna, ulna_r\) body; .*cubitus"
    ):
        OpenSimPlant(PlantConfig(engine="opensim", model=str(renamed)))
    mapped = OpenSimPlant(
        PlantConfig(engine="opensim", model=str(renamed), body_map=(("forearm", "cubitus"),))
    )
    assert isinstance(mapped.layout, MoblLayout) and mapped.roles["forearm"] == "cubitus"


def test_compliant_muscles_of_a_user_model_are_made_rigid(tmp_path):
    """A user's file with Thelen2003Muscles (which cannot ignore activation dynamics): they are
    replaced by rigid-tendon Millard muscles with the same parameters and path, and the arm
    still holds a posture."""
    model = build_small_arm_3d()
    fs = model.updForceSet()
    thelens = []
    for i in reversed(range(fs.getSize())):
        rigid = osim.RigidTendonMuscle.safeDownCast(fs.get(i))
        thelen = osim.Thelen2003Muscle(
            rigid.getName(),
            rigid.getMaxIsometricForce(),
            rigid.getOptimalFiberLength(),
            rigid.getTendonSlackLength(),
            0.0,
        )
        thelen.set_path(rigid.get_path())
        thelens.append(thelen)
        fs.remove(i)
    for thelen in reversed(thelens):
        model.addForce(thelen)
    model.finalizeConnections()
    path = tmp_path / "thelen.osim"
    model.printToXML(str(path))
    assert "Thelen2003Muscle" in path.read_text(encoding="utf-8")
    plant = OpenSimPlant(PlantConfig(engine="opensim", model=str(path)))
    muscles = [a for a in plant.audit if "placeholder" not in a]
    assert len(muscles) == len(SmallArm3D().muscles)
    assert all("Thelen2003Muscle → rigid-tendon Millard" in a for a in muscles)
    assert plant.arm.state.getNZ() == 0
    post = solve_posture(plant, 0.23, 0.33)
    assert holding_activations(plant, post, floor=0.05).max_residual < 1e-3


def test_the_3d_test_arm_is_refused_on_mujoco():
    from armimpedance.errors import ConfigError

    with pytest.raises(ConfigError, match="OpenSim engine only"):
        build_engine(PlantConfig(model=SMALL_ARM_3D_MODEL))


# ----------------------------------------------------------------- placeholders and wrapping
def _size_ratio(m: np.ndarray, m_cyl: np.ndarray) -> float:
    """‖M‖/‖M_cyl‖ (Frobenius): how large the fitted inertia is against the cylinder arm's."""
    return float(np.linalg.norm(m) / np.linalg.norm(m_cyl))


def test_fitted_inertia_with_placeholders_neutralised(central, plant):
    """Issue 13's target: with the placeholder bodies given ``phantom_inertia``, M is within
    5 % of its reference and of the cylinder arm's size (0.4–1.6×). Measured: 2.8 %, 1.01×."""
    assert [line.split(":")[0] for line in plant.audit] == list(PLACEHOLDERS)
    assert all(line.endswith("→ 1e-05 kg·m²") for line in plant.audit)
    assert _rel(central.M, central.reference.M) < 0.05
    assert 0.4 < _size_ratio(central.M, central.M_cyl) < 1.6


def test_kept_placeholders_make_the_inertia_far_off(central):
    """With ``[arm] keep_placeholders`` the 1 kg·m² of the shoulder's helper bodies reach the
    hand: the fit still follows its (placeholder-laden) reference, but M is far from the
    cylinder arm and from the neutralised arm's. Measured: 8.9× M_cyl, M_yy 23.4 kg."""
    kept = dataclasses.replace(PLANT, arm=dataclasses.replace(PLANT.arm, keep_placeholders=True))
    plant = OpenSimPlant(kept)
    assert all("kept (arm.keep_placeholders)" in line for line in plant.audit)
    res = measure(0.23, 0.33, MeasureConfig(plant=kept, protocol=SHORT), engine=plant)
    assert _rel(res.M, res.reference.M) < 0.1
    assert _size_ratio(res.M, res.M_cyl) > 4.0
    assert _rel(res.M, central.M) > 2.0


def test_wrapping_surfaces_are_engaged_at_the_test_posture(central, plant):
    """The test arm wraps a path over a cylinder, an ellipsoid and a torus, as MoBL-ARMS does,
    and each path is longer than the straight line through its points at (0.23, 0.33) m."""
    plant.set_arm(central.posture.coordinates)
    arm, kinds = plant.arm, {}
    for wrap in SmallArm3D().wraps:
        for name in wrap.muscles:
            path = osim.Muscle.safeDownCast(arm.model.getForceSet().get(name)).getGeometryPath()
            assert path.getWrapSet().getSize() == 1
            points = path.getPathPointSet()
            ground = [
                np.array(points.get(i).getLocationInGround(arm.state).to_numpy())
                for i in range(points.getSize())
            ]
            straight = sum(np.linalg.norm(b - a) for a, b in itertools.pairwise(ground))
            assert path.getLength(arm.state) - straight > 5e-5, name  # m: at least 0.05 mm
            kinds[wrap.kind] = path.getWrapSet().get(0).getWrapObject().getConcreteClassName()
    assert kinds == {
        "ellipsoid": "WrapEllipsoid",
        "cylinder": "WrapCylinder",
        "torus": "WrapTorus",
    }
