"""The braced coordinates held during the trials (``Stepping.hold_braced``, issue 22)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

osim = pytest.importorskip("opensim", reason="the opensim package cannot be imported here")

from armimpedance.hold import holding_activations  # noqa: E402
from armimpedance.model.arms.small_arm_3d import SMALL_ARM_3D_MODEL  # noqa: E402
from armimpedance.model.opensim.plant import OpenSimPlant  # noqa: E402
from armimpedance.model.opensim.trial import Stepping  # noqa: E402
from armimpedance.model.params import Arm, PlantConfig  # noqa: E402
from armimpedance.perturb import minimum_jerk  # noqa: E402
from armimpedance.posture import solve_posture  # noqa: E402

ARM = Arm()
PLANT = PlantConfig(engine="opensim", model=SMALL_ARM_3D_MODEL, arm=ARM)
BRACED = ("pro_sup", "deviation", "flexion")
NSTEP = 300  # 0.15 s: the 0.1 s rise and what follows it


def _push(stepping: Stepping):
    """A 2 mm push along x and the braced coordinates' values along it (rad), read from the
    trial's final state and from the state after a second, null trial of the same length."""
    plant = OpenSimPlant(PLANT, stepping=stepping)
    post = solve_posture(plant, 0.23, 0.33)
    hold = holding_activations(plant, post, floor=0.02)
    state = plant.place(post.coordinates, hold.activations)
    t = (np.arange(NSTEP) + 1) * plant.timestep
    xd = np.tile(post.hand[:2], (1, NSTEP, 1))
    xd[0, :, 0] += 0.002 * minimum_jerk(t, 0.1)
    sig = plant.simulate(state, xd, hold.activations)
    exp = plant.experiment
    cs = exp.model.getCoordinateSet()
    plant.set_state(sig.final_states[0])
    angles = np.array([cs.get(n).getValue(exp.state) for n in BRACED])
    return plant, sig, angles


@pytest.fixture(scope="module")
def both():
    return _push(Stepping()), _push(Stepping(hold_braced=False))


def test_braced_coordinates_stay_at_their_held_angles(both):
    (plant, _, held), (_, _, sprung) = both
    target = np.array([ARM.pro_sup, ARM.wrist_deviation, ARM.wrist_flexion])
    np.testing.assert_allclose(held, target, atol=1e-9)
    assert np.abs(sprung - target).max() > 1e-6  # on their springs they move
    assert "braced pro_sup, deviation, flexion held" in plant.describe()["trials"]


def test_held_braces_move_the_handle_as_the_springs_do(both):
    """The braces are stiff against the arm: holding them changes the handle's displacement
    and the hand's force by well under 1 % of their largest values."""
    (_, held, _), (_, sprung, _) = both
    d_h, d_s = (s.position[0] - s.position[0, 0] for s in (held, sprung))
    assert np.abs(d_s).max() > 4e-4
    assert np.abs(d_h - d_s).max() < 0.01 * np.abs(d_s).max()
    assert np.abs(held.force[0] - sprung.force[0]).max() < 0.01 * np.abs(sprung.force[0]).max()


def test_braces_are_held_where_the_arm_is_placed(both):
    """Placed with the braced coordinates away from their defaults (and held angles), they
    stay there: the lock takes the placed value, not the one it had when the model was built."""
    (plant, _, _), _ = both
    post = solve_posture(plant, 0.23, 0.33)
    hold = holding_activations(plant, post, floor=0.02)
    u = post.coordinates.copy()
    u[plant.n_solved :] += np.array([0.1, 0.03, -0.05])
    state = plant.place(u, hold.activations)
    xd = np.tile(plant.handle_position(), (1, 40, 1))
    sig = plant.simulate(state, xd, hold.activations)
    exp = plant.experiment
    plant.set_state(sig.final_states[0])
    cs = exp.model.getCoordinateSet()
    angles = np.array([cs.get(n).getValue(exp.state) for n in BRACED])
    np.testing.assert_allclose(angles, u[plant.n_solved :], atol=1e-9)


def test_stepped_loop_keeps_its_springs():
    assert not Stepping.stepped().hold_braced
    assert dataclasses.replace(Stepping(), hold_braced=False) != Stepping()
