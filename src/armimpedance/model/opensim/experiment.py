"""The experiment around the arm: braces, the seed's manipulandum, couplings, supports, controls.

The builders add components to an OpenSim model (the layout, :mod:`.layout`, chooses which);
:class:`Experiment` holds the built model with its working state and places it at rest.
Gravity is zero; the manipulandum is the seed's planar two-link one. Its PD law is either the
model's own force elements (:mod:`.pdlaw`) or, for the stepped trials, a massless
CoordinateActuator about z at each joint (:mod:`.trial`).
"""

from __future__ import annotations

import math

import numpy as np

import opensim as osim
from armimpedance.errors import ModelError, SimulationError
from armimpedance.model.opensim.arm import BareArm
from armimpedance.model.opensim.frames import TASK_IN_GROUND, task_axes_frame
from armimpedance.model.opensim.pdlaw import SETPOINT, SetPoint
from armimpedance.model.opensim.recording import StateLayout, StepAccelerations
from armimpedance.model.params import Bracing, Controller, Manipulandum

__all__ = [
    "CARRIAGE_COORDINATES",
    "CARRIAGE_MASS",
    "Experiment",
    "add_coordinate_braces",
    "add_elbow_carriage",
    "add_holding_controller",
    "add_line_coupling",
    "add_manipulandum",
    "add_point_coupling",
    "add_wrist_bushing",
    "fill_state",
    "state_array",
]

CARRIAGE_MASS = 1e-3  # kg, the elbow carriage (MuJoCo plant: the same 1 g)
CARRIAGE_COORDINATES = ("carriage_x", "carriage_y")
#: the PrescribedController holding the muscle excitations constant
CONTROLLER = "holding_excitations"


# ----------------------------------------------------------------- braces (on the arm model)
def add_wrist_bushing(model: osim.Model, wrist: osim.Joint, held: float, br: Bracing) -> None:
    """The wrist brace: a rotational bushing between forearm and hand at the held angle (rad)."""
    # rest: the joint's parent frame turned by the held angle about the wrist axis (its z)
    rest = osim.PhysicalOffsetFrame()
    rest.setName("wrist_brace_rest")
    rest.setParentFrame(wrist.getParentFrame())
    rest.set_orientation(osim.Vec3(0.0, 0.0, float(held)))
    model.addComponent(rest)
    k, d = br.wrist_stiffness, br.wrist_damping
    bushing = osim.BushingForce(
        "wrist_brace",
        rest,
        wrist.getChildFrame(),
        osim.Vec3(0),
        osim.Vec3(k, k, k),
        osim.Vec3(0),
        osim.Vec3(d, d, d),
    )
    model.addForce(bushing)


def add_coordinate_braces(
    model: osim.Model, names: tuple[str, ...], held: np.ndarray, br: Bracing
) -> None:
    """Forearm cuff and two-axis wrist brace: springs on pro/sup, deviation and flexion
    (``names``), resting at the held angles (rad), as the MuJoCo plant's joint springs.

    A BushingForce between radius and hand would need the held orientation composed across
    MoBL-ARMS's radiocarpal and coupled midcarpal joints; on the coordinates themselves the
    brace is exactly what the reference assumes.
    """
    values = (
        (br.prosup_stiffness, br.prosup_damping),
        (br.wrist_stiffness, br.wrist_damping),
        (br.wrist_stiffness, br.wrist_damping),
    )
    for name, rest, (k, d) in zip(names, held, values, strict=True):
        spring = osim.SpringGeneralizedForce(name)
        spring.setName(f"brace_{name}")
        spring.setStiffness(float(k))
        spring.setRestLength(float(rest))
        spring.setViscosity(float(d))
        model.addForce(spring)


# ----------------------------------------------------------------- the manipulandum
def add_manipulandum(model: osim.Model, man: Manipulandum, origin: np.ndarray) -> osim.Body:
    """The two links, pin joints ``manip_q1``, ``manip_q2`` and actuators ``pd_torque1``,
    ``pd_torque2`` (N·m, unbounded); the base at ``man.base`` in the task frame whose origin
    is ``origin`` (m, ground). Returns the second link (the handle at x = l2 on it)."""
    ground = model.getGround()
    base = task_axes_frame(ground, "manip_base", origin + TASK_IN_GROUND @ [*man.base, 0.0])
    parent: osim.PhysicalFrame = base
    mass2, com2, inertia2 = man.link2_inertial  # link 2 carries the handle mass
    for i, (com, mass, inertia) in enumerate(
        ((man.l1 / 2, man.m1, man.inertia1), (com2, mass2, inertia2)), start=1
    ):
        body = osim.Body(
            f"manip_link{i}",
            mass,
            osim.Vec3(com, 0, 0),
            osim.Inertia(1e-6, inertia, inertia),
        )
        model.addBody(body)
        joint = osim.PinJoint(
            f"manip_joint{i}",
            parent,
            osim.Vec3(man.l1 if i == 2 else 0.0, 0, 0),
            osim.Vec3(0),
            body,
            osim.Vec3(0),
            osim.Vec3(0),
        )
        joint.upd_coordinates(0).setName(f"manip_q{i}")
        model.addJoint(joint)
        act = osim.CoordinateActuator(f"manip_q{i}")
        act.setName(f"pd_torque{i}")
        act.setOptimalForce(1.0)
        act.setMinControl(-math.inf)
        act.setMaxControl(math.inf)
        model.addForce(act)
        parent = body
    return body


def add_line_coupling(
    model: osim.Model, link2: osim.Body, handle: float, hand: osim.Body, grip: osim.Vec3
) -> None:
    """Hold the grip point on the handle's vertical axis (``handle`` m along ``link2``).

    A PointOnLineConstraint constrains exactly the two planar directions; a PointConstraint
    would add a third, vertical row that a planar arm already satisfies (a redundant
    constraint). docs/opensim.md compares it with the paper's elastic foundation.
    """
    coupling = osim.PointOnLineConstraint(
        link2, osim.Vec3(0, 0, 1), osim.Vec3(handle, 0, 0), hand, grip
    )
    coupling.setName("hand_handle")
    model.addConstraint(coupling)


def add_point_coupling(
    model: osim.Model, link2: osim.Body, handle: float, hand: osim.Body, grip: osim.Vec3
) -> None:
    """A PointConstraint between the grip point inside the hand and the handle centre: the
    planar rows are the measured coupling, the vertical row carries the hand (a support)."""
    coupling = osim.PointConstraint(link2, osim.Vec3(handle, 0, 0), hand, grip)
    coupling.setName("hand_handle")
    model.addConstraint(coupling)


def add_elbow_carriage(
    model: osim.Model, origin: np.ndarray, forearm: osim.Body, elbow: osim.Vec3
) -> None:
    """The elbow support: a 1 g carriage sliding in the shoulder-level plane through
    ``origin`` (m, ground; two translations of a CustomJoint along task x and y), tied to the
    elbow centre (``elbow`` m in ``forearm``) by a PointConstraint, as the MuJoCo plant's
    slider and ``connect``."""
    frame = task_axes_frame(model.getGround(), "carriage_plane", origin)
    carriage = osim.Body(
        "elbow_carriage", CARRIAGE_MASS, osim.Vec3(0), osim.Inertia(1e-8, 1e-8, 1e-8)
    )
    model.addBody(carriage)
    st = osim.SpatialTransform()
    for axis, cname in zip(
        (st.upd_translation1(), st.upd_translation2()), CARRIAGE_COORDINATES, strict=True
    ):
        axis.append_coordinates(cname)
        axis.set_function(osim.LinearFunction(1.0, 0.0))
    joint = osim.CustomJoint(
        "carriage_slide",
        frame,
        osim.Vec3(0),
        osim.Vec3(0),
        carriage,
        osim.Vec3(0),
        osim.Vec3(0),
        st,
    )
    model.addJoint(joint)
    tie = osim.PointConstraint(carriage, osim.Vec3(0), forearm, elbow)
    tie.setName("elbow_support")
    model.addConstraint(tie)


def add_holding_controller(model: osim.Model, muscles: tuple[str, ...]) -> None:
    """A PrescribedController holding each muscle's excitation constant (0 until set), one
    ``Constant`` per muscle in the order of ``muscles`` (:meth:`Experiment.set_activations`
    changes their values in place)."""
    ctrl = osim.PrescribedController()
    ctrl.setName(CONTROLLER)
    for name in muscles:
        ctrl.addActuator(model.getMuscles().get(name))
        ctrl.prescribeControlForActuator(name, osim.Constant(0.0))
    model.addController(ctrl)


# ----------------------------------------------------------------- the built experiment
def state_array(s: osim.State) -> np.ndarray:
    """An OpenSim state as the vector [t, Q, U, Z]."""
    q, u, z = s.getQ(), s.getU(), s.getZ()
    return np.array(
        [s.getTime()]
        + [q.get(i) for i in range(q.size())]
        + [u.get(i) for i in range(u.size())]
        + [z.get(i) for i in range(z.size())]
    )


def fill_state(s: osim.State, arr: np.ndarray) -> None:
    """Set ``s`` from a vector [t, Q, U, Z] of :func:`state_array`."""
    nq, nu, nz = s.getNQ(), s.getNU(), s.getNZ()
    if arr.shape[0] != 1 + nq + nu + nz:
        raise SimulationError(f"state vector of length {arr.shape[0]}, expected {1 + nq + nu + nz}")
    s.setTime(float(arr[0]))
    s.setQ(osim.Vector([float(v) for v in arr[1 : 1 + nq]]))
    s.setU(osim.Vector([float(v) for v in arr[1 + nq : 1 + nq + nu]]))
    if nz:
        s.setZ(osim.Vector([float(v) for v in arr[1 + nq + nu :]]))


class Experiment:
    """The arm holding the handle: the built model and its working ``state``.

    ``arm`` is the bare arm it was built from (same coordinates and muscles);
    ``supports`` the coordinates of the supports placed under the arm (the elbow carriage's
    x and y), empty if none; ``man`` and ``gains`` the manipulandum and its PD gains. If the
    model carries the PD law as force elements (:func:`.pdlaw.add_pd_law`), ``setpoint`` reaches
    its set-point (else None); ``layout`` says where each coordinate sits in a stored state.
    ``held`` names the braced coordinates locked at the angles :meth:`place` puts them at (a
    rigid brace: ``Stepping.hold_braced``), empty to leave them on their springs.
    """

    def __init__(
        self,
        model: osim.Model,
        arm: BareArm,
        supports: tuple[str, ...],
        man: Manipulandum,
        gains: Controller,
        held: tuple[str, ...] = (),
    ) -> None:
        self.model = model
        self.held_names = held
        self.arm = arm
        self.support_names = supports
        self.man, self.gains = man, gains
        self._activations = np.full(len(arm.muscles), np.nan)
        self.state = model.initSystem()
        self._index()

    def _index(self) -> None:
        m = self.model
        cs = m.getCoordinateSet()
        self.pd = [
            osim.CoordinateActuator.safeDownCast(m.getForceSet().get(f"pd_torque{i}"))
            for i in (1, 2)
        ]
        self.mq = [cs.get(f"manip_q{i}") for i in (1, 2)]
        self.all_coords = [cs.get(c) for c in self.arm.names]
        self.supports = [cs.get(c) for c in self.support_names]
        self.held = [cs.get(c) for c in self.held_names]
        ctrl = osim.PrescribedController.safeDownCast(m.getControllerSet().get(CONTROLLER))
        funcs = ctrl.get_ControlFunctions()  # one Constant per muscle, in the muscles' order
        self._excitations = [
            osim.Constant.safeDownCast(funcs.get(i)) for i in range(len(self.arm.muscles))
        ]
        self.hand = m.getBodySet().get(self.arm.hand_body.getName())
        self.forearm = m.getBodySet().get(self.arm.forearm_body.getName())
        in_engine = m.getForceSet().contains(SETPOINT)
        self.setpoint = SetPoint(m, self.man, self.gains) if in_engine else None
        self.layout = StateLayout(m, self.state)
        #: the manipulandum's accelerations at each integrator step (integrated trials only:
        #: the stepped loop's Managers would run the analysis every period)
        self.step_accelerations = StepAccelerations(m, self.mq) if in_engine else None

    def set_activations(self, activations: np.ndarray) -> None:
        """Hold the muscle excitations at ``activations``: the controller's constants are set
        in place (it reads them at every evaluation), so the system is not rebuilt."""
        a = np.asarray(activations, dtype=float)
        if np.array_equal(a, self._activations):
            return
        for const, val in zip(self._excitations, a, strict=True):
            const.setValue(float(val))
        self.state.setTime(self.state.getTime())  # invalidates what the controls fed
        self._activations = a.copy()

    def place(self, man: Manipulandum) -> np.ndarray:
        """The system at rest where the bare arm is (its coordinates copied), the supports
        under the elbow and the handle at the grip; returns the state vector [t, Q, U, Z]."""
        arm = self.arm
        grip = arm.grip_position()
        s = self.state
        s.setTime(0.0)
        for c in self.held:  # a locked coordinate keeps its value: unlocked to be placed
            c.setLocked(s, False)
        for bare_c, c in zip(arm.all_coords, self.all_coords, strict=True):
            c.setValue(s, bare_c.getValue(arm.state), False)
        if self.supports:
            elbow = arm.elbow_position()
            for c, v in zip(self.supports, elbow[:2], strict=True):
                c.setValue(s, float(v), False)
        try:
            q1, q2 = man.inverse_kinematics(grip[:2])
        except ValueError as exc:
            raise ModelError(str(exc)) from exc
        self.mq[0].setValue(s, q1, False)
        self.mq[1].setValue(s, q2, False)
        s.setU(osim.Vector(s.getNU(), 0.0))
        for c in self.held:  # locked where placed: the lock holds the value it finds
            c.setLocked(s, True)
        self.model.realizePosition(s)
        return state_array(s)

    def set_state(self, state: np.ndarray) -> None:
        """Restore a state vector [t, Q, U, Z]."""
        fill_state(self.state, state)
        self.model.realizeVelocity(self.state)

    def manipulandum_angles(self) -> np.ndarray:
        """The manipulandum's joint angles (rad) in the current state."""
        return np.array([c.getValue(self.state) for c in self.mq])
