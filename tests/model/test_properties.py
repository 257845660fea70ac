"""The K/B/M-relevant properties of two models (model/properties.py, report/model_table.py):
read on the 3-D test arm written to a file (its data are known) and on MyoArm as measured."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

osim = pytest.importorskip("opensim", reason="the opensim package cannot be imported here")

from armimpedance.config import load_config  # noqa: E402
from armimpedance.model.arms.small_arm_3d import SmallArm3D  # noqa: E402
from armimpedance.model.mujoco.myoarm import ARM_MUSCLES  # noqa: E402
from armimpedance.model.opensim.small_arm_3d import build_small_arm_3d  # noqa: E402
from armimpedance.model.params import Arm, PlantConfig  # noqa: E402
from armimpedance.model.properties import (  # noqa: E402
    group_forces,
    match_muscles,
    mujoco_properties,
    opensim_properties,
)
from armimpedance.report.model_table import group_sums, properties_markdown  # noqa: E402

pytestmark = pytest.mark.slow  # OpenSim


@pytest.fixture(scope="module")
def arm_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The 3-D test arm with two CoordinateLimitForces: one whose lower limit lies above the
    whole elbow range (damps everywhere, as MoBL-ARMS's ``*_damping`` elements do) and one
    that only acts beyond the range."""
    model = build_small_arm_3d()
    # limits in degrees, stiffness N·m/deg, damping N·m/(deg/s) (OpenSim's property comments)
    everywhere = osim.CoordinateLimitForce("elbow_flexion", 190, 1e-8, 190, 1e-8, 0.001745, 1)
    everywhere.setName("elbow_damping")
    beyond = osim.CoordinateLimitForce("shoulder_elv", 170, 10.0, 5, 10.0, 0.5, 1)
    beyond.setName("shoulder_ligaments")
    model.addForce(everywhere)
    model.addForce(beyond)
    model.finalizeConnections()
    path = tmp_path_factory.mktemp("arm") / "arm3d.osim"
    model.printToXML(str(path))
    return path


@pytest.fixture(scope="module")
def both(arm_file: Path):  # type: ignore[no-untyped-def]
    return opensim_properties(arm_file), mujoco_properties(load_config().measure_config().plant)


def test_the_file_properties_are_the_arm_data(both) -> None:  # type: ignore[no-untyped-def]
    osim_props, _ = both
    arm = SmallArm3D()
    assert [m.name for m in osim_props.muscles] == [m.name for m in arm.muscles]
    for data in arm.muscles:
        got = osim_props.muscle(data.name)
        assert got.max_isometric_force == data.max_force  # N
        assert got.optimal_fibre_length == data.optimal_length  # m
        assert got.wrap_objects == sum(data.name in w.muscles for w in arm.wraps)
        assert got.path_points == len(data.points)
        assert 0 < got.tendon_slack_length < 1  # m, set by the builder
    masses = {link.body: link.mass for link in arm.links}
    for seg in ("humerus", "ulna", "radius", "hand"):
        assert osim_props.segments[seg].mass == pytest.approx(masses[seg])  # kg
    # which joints a path crosses, from the bodies it runs over
    assert osim_props.muscle("DELT1").crosses == ("shoulder",)
    assert osim_props.muscle("TRIlong").crosses == ("shoulder", "elbow")
    assert osim_props.muscle("BRA").crosses == ("elbow",)
    assert osim_props.muscle("PT").crosses == ("elbow",)  # humerus to radius
    assert osim_props.muscle("SUP").crosses == ()  # ulna to radius: the forearm only


def test_coordinate_limit_damping_counts_only_where_it_acts(both) -> None:  # type: ignore[no-untyped-def]
    osim_props, _ = both
    # 0.001745 N·m/(deg/s) → N·m·s/rad; the ligament acts only outside [5, 170]°
    assert osim_props.joint_damping == {"elbow_flexion": pytest.approx(0.001745 * 180 / math.pi)}
    assert any("shoulder_ligaments" in n and "beyond" in n for n in osim_props.notes)


def test_muscles_are_matched_by_name_and_the_rest_listed(both) -> None:  # type: ignore[no-untyped-def]
    osim_props, mj = both
    mine = [m.name for m in SmallArm3D().muscles]
    match = match_muscles(osim_props, mj)
    assert [a.name for a, _ in match.matched] == [n for n in mine if n in ARM_MUSCLES]
    assert all(a.name == b.name for a, b in match.matched)
    assert match.only_first == tuple(n for n in mine if n not in ARM_MUSCLES)
    assert match.only_second == tuple(n for n in ARM_MUSCLES if n not in mine)
    assert {"PECM", "LAT", "BIC"} == set(match.only_first)
    page = properties_markdown(osim_props, mj)
    assert f"Only in arm3d.osim ({len(match.only_first)}): PECM, LAT, BIC." in page
    assert "F0 arm3d.osim (N)" in page and "L0 arm3d.osim (m)" in page


def test_myoarm_is_read_as_measured(both) -> None:  # type: ignore[no-untyped-def]
    _, mj = both
    assert [m.name for m in mj.muscles] == list(ARM_MUSCLES)
    biclong = mj.muscle("BIClong")
    assert biclong.crosses == ("shoulder", "elbow") and biclong.wrap_objects >= 1
    assert mj.muscle("DELT1").crosses == ("shoulder",)
    for m in mj.muscles:  # SI units: forces of N, lengths of cm to dm
        assert 10 < m.max_isometric_force < 5000 and 0.01 < m.optimal_fibre_length < 0.5
    own = mujoco_properties(PlantConfig(arm=Arm(joint_damping=1.0)))
    factor = 0.15  # MyoArm's calibrated [arm] joint_damping (model/calibration.py)
    for joint in ("shoulder_elv_r", "elbow_flexion_r"):
        assert mj.joint_damping[joint] == pytest.approx(factor * own.joint_damping[joint])


def test_the_sums_are_over_the_muscles_both_have(both) -> None:  # type: ignore[no-untyped-def]
    osim_props, mj = both
    sums = group_sums(osim_props, mj)
    names = {a.name for a, _ in match_muscles(osim_props, mj).matched}
    elbow = sum(m.max_isometric_force for m in osim_props.muscles
                if m.name in names and "elbow" in m.crosses)  # fmt: skip
    assert sums["F0 elbow"][0] == pytest.approx(elbow)
    assert sums["F0 elbow, all muscles"][0] == pytest.approx(group_forces(osim_props)["elbow"])
    assert sums["F0 elbow"][0] < sums["F0 elbow, all muscles"][0]  # BIC is unmatched
    parts = ("ulna", "radius", "proximal_row", "hand")  # the test arm's bodies from the elbow on
    hand = sum(link.mass for link in SmallArm3D().links if link.body in parts)
    assert sums["forearm + hand mass"][0] == pytest.approx(hand)
    whole = osim_props.segments["forearm + hand"].moments
    assert whole[0] > sum(osim_props.segments[s].moments[0] for s in ("ulna", "radius", "hand"))
