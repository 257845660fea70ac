"""``[arm] joint_damping``: a factor on the arm joints' own damping (docs/model.md).

It scales MyoArm's damping of the shoulder chain, elbow and forearm rotation and nothing else,
1 builds today's model bit for bit, 0 takes MyoArm's viscosity out of B_ref, the fit still
matches the reference with it, and the OpenSim engine refuses it before any work.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from typer.testing import CliRunner

from armimpedance.cli.main import app
from armimpedance.config import load_config
from armimpedance.errors import ConfigError
from armimpedance.hold import holding_activations
from armimpedance.measurement import measure
from armimpedance.model import Arm, MuJoCoPlant, PlantConfig, endpoint_reference
from armimpedance.model.mujoco import SmallArmMuJoCo
from armimpedance.model.mujoco import plant as plant_module
from armimpedance.posture import solve_posture

#: MyoArm's own damping, N·m·s/rad (myo-sim 0.2.4, models/arm/assets/myoarm_r_assets.xml line
#: 18 class "myoarm" and line 47 "myoarm_elbow"; myoarm_r_chain.xml line 303 pro_sup_r).
SHOULDER, ELBOW, PRO_SUP = 1.05, 0.75, 0.5
#: The brace's damping (``[bracing]`` defaults), a floor on pro/supination and the wrist.
PROSUP_BRACE, WRIST_BRACE = 0.1, 1.0
#: MyoArm's shoulder girdle and humerus chain (every joint above the elbow).
ARM_CHAIN = (
    "sternoclavicular_r2_r",
    "sternoclavicular_r3_r",
    "unrotscap_r3_r",
    "unrotscap_r2_r",
    "acromioclavicular_r2_r",
    "acromioclavicular_r3_r",
    "acromioclavicular_r1_r",
    "unrothum_r1_r",
    "unrothum_r3_r",
    "unrothum_r2_r",
    "elv_angle_r",
    "shoulder_elv_r",
    "shoulder1_r2_r",
    "shoulder_rot_r",
)


def _damping(plant: MuJoCoPlant) -> dict[str, float]:
    m = plant.model
    return {m.joint(j).name: float(m.dof_damping[m.jnt_dofadr[j]]) for j in range(m.njnt)}


def _model_bytes(plant: MuJoCoPlant) -> bytes:
    buf = np.empty(mujoco.mj_sizeModel(plant.model), np.uint8)
    mujoco.mj_saveModel(plant.model, None, buf)
    return buf.tobytes()


def _b_ref(plant: MuJoCoPlant, x: float = 0.23, y: float = 0.33) -> np.ndarray:
    posture = solve_posture(plant, x, y)
    hold = holding_activations(plant, posture)
    return endpoint_reference(plant.linearise(posture.coordinates, hold.activations)).B


@pytest.fixture(scope="module")
def undamped() -> MuJoCoPlant:
    return MuJoCoPlant(PlantConfig(arm=Arm(joint_damping=0.0)))


def test_the_default_has_myoarms_damping_and_the_brace(plant) -> None:
    damping = _damping(plant)
    assert plant.damped_joints == (*ARM_CHAIN, "elbow_flexion_r", "pro_sup_r")
    assert all(damping[n] == SHOULDER for n in ARM_CHAIN)
    assert damping["elbow_flexion_r"] == ELBOW and damping["pro_sup_r"] == PRO_SUP
    assert damping["deviation_r"] == damping["flexion_r"] == WRIST_BRACE  # > MyoArm's 0.25


@pytest.mark.parametrize("factor", [0.0, 0.4, 2.5])
def test_the_factor_scales_the_arm_joints_only(plant, factor) -> None:
    scaled = MuJoCoPlant(PlantConfig(arm=Arm(joint_damping=factor)))
    before, after = _damping(plant), _damping(scaled)
    assert scaled.damped_joints == plant.damped_joints
    for name, value in before.items():
        if name == "pro_sup_r":  # the brace's damping stays a floor
            assert after[name] == max(value * factor, PROSUP_BRACE), name
        elif name in plant.damped_joints:
            assert after[name] == value * factor, name
        else:  # wrist brace, elbow carriage, manipulandum
            assert after[name] == value, name
    # nothing else of the model moves
    for field in ("dof_armature", "jnt_stiffness", "body_mass", "body_inertia", "actuator_gainprm"):
        np.testing.assert_array_equal(getattr(scaled.model, field), getattr(plant.model, field))
    info = scaled.describe()["joint_damping"]
    assert info["factor"] == factor
    assert info["damping"] == {n: after[n] for n in plant.damped_joints}
    assert f"arm joint damping × {factor:g}" in scaled.describe()["audit"][-1]


def test_one_builds_the_model_bit_for_bit_as_without_the_edit(plant, monkeypatch) -> None:
    monkeypatch.setattr(plant_module, "scale_joint_damping", lambda *args: ())
    assert _model_bytes(MuJoCoPlant()) == _model_bytes(plant)


def test_the_small_arm_has_no_joint_damping_so_the_factor_is_a_no_op() -> None:
    one, zero = (
        SmallArmMuJoCo(PlantConfig(model="small_arm", arm=Arm(joint_damping=f))) for f in (1, 0)
    )
    assert one.damped_joints == ("shoulder", "elbow")
    assert _model_bytes(zero) == _model_bytes(one)


def test_b_ref_with_and_without_myoarms_damping(plant, undamped) -> None:
    """Measured 2026-12-18 (this function; docs/model.md), N·s/m at (0.23, 0.33) m:
    1 → [[10.1509, 5.3889], [5.3889, 58.474]], 0 → [[3.8238, 4.7388], [4.7388, 9.2413]].
    Zeroing the brace's damping too (pro/supination 0.1, wrist 1.0, what the finding that
    motivated the key did) gives [[3.7229, 4.5450], [4.5450, 8.8675]]."""
    np.testing.assert_allclose(
        _b_ref(plant), [[10.1509, 5.3889], [5.3889, 58.474]], rtol=0, atol=1e-4
    )
    np.testing.assert_allclose(
        _b_ref(undamped), [[3.8238, 4.7388], [4.7388, 9.2413]], rtol=0, atol=1e-4
    )
    m, bare = undamped.model, undamped.model.dof_damping.copy()
    try:
        for name in ("pro_sup_r", "deviation_r", "flexion_r"):
            m.dof_damping[m.joint(name).dofadr[0]] = 0.0
        np.testing.assert_allclose(
            _b_ref(undamped), [[3.7229, 4.5450], [4.5450, 8.8675]], rtol=0, atol=1e-4
        )
    finally:
        m.dof_damping[:] = bare


def test_the_key_is_read_and_its_range_enforced() -> None:
    assert load_config(overrides={"arm.joint_damping": 0}).measure_config().plant.arm == Arm(
        joint_damping=0.0
    )
    for bad in (-0.1, 10.5):
        with pytest.raises(ConfigError, match="joint_damping"):
            load_config(overrides={"arm.joint_damping": bad})


@pytest.mark.parametrize("command", [["measure", "0.23", "0.33"], ["run", "--out", "x"]])
def test_opensim_refuses_a_factor_in_one_line_before_any_work(tmp_path, command) -> None:
    cfg = tmp_path / "c.toml"
    cfg.write_text("[arm]\njoint_damping = 0.0\n", encoding="utf-8")
    res = CliRunner().invoke(app, [*command, "--engine", "opensim", "--config", str(cfg)])
    assert res.exit_code == 2
    lines = [ln for ln in res.output.splitlines() if ln.strip()]
    assert lines == [
        "error: arm.joint_damping = 0: the opensim engine does not scale joint damping "
        '(use [engine] name = "mujoco", or joint_damping = 1)'
    ]
    assert not (tmp_path / "x").exists()


@pytest.mark.slow
def test_the_fit_matches_the_reference_without_myoarms_damping() -> None:
    """MyoArm at (0.23, 0.33) m with ``[arm] joint_damping = 0``, default protocol, measured
    2026-12-18 (``armimpedance measure 0.23 0.33 --config F.toml``): K 0.02 %, B 1.66 %,
    M 2.19 %, VAF 0.99999. Margins as tests/pipeline/test_measure.py's (1.5 on B and M)."""
    # the configuration measured then: the Hill arm at floor 0.02 (before issue 20's calibration)
    pinned = {"muscle_stiffness.model": "hill", "hold.activation_floor": 0.02}
    cfg = load_config(overrides={"arm.joint_damping": 0.0} | pinned).measure_config()
    meas = measure(0.23, 0.33, cfg)
    err = meas.relative_errors()
    print("relative errors vs reference:", err, "VAF", meas.fit.vaf)
    np.testing.assert_allclose(meas.reference.B, [[3.8238, 4.7388], [4.7388, 9.2413]], atol=1e-4)
    assert err["K"] < 6e-4
    assert err["B"] < 0.025
    assert err["M"] < 0.033
    assert 1 - meas.fit.vaf < 5e-5
