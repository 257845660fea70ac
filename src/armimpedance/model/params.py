"""Parameters of the simulated experiment, as frozen dataclasses (SI units throughout)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from armimpedance.model.kinematics import reach, two_link_ik

#: Standard gravity, m/s². The seed writes its gains as multiples of "g".
G = 9.81


@dataclass(frozen=True)
class Manipulandum:
    """``[manipulandum]``: planar two-link manipulandum.

    Seed: links 0.30 m and 0.25 m, 0.0037 and 0.0013 kg·m².

    Links are uniform slender cylinders, so each mass follows from its moment of inertia about
    the centre of mass: m = 12·I / l² (0.493 kg and 0.250 kg for the seed values).
    ``base`` is the first joint's position in the task frame (m), chosen so that every seed
    posture lies between 0.14 m and 0.49 m from it, well inside the 0.05–0.55 m annulus the
    links can reach and away from both singularities.

    ``handle_mass`` (kg) is a point mass on link 2 at the handle point: the robot's handle,
    which the seed does not give. The force sensor sits between it and the hand, so it never
    enters the measured M; it keeps MuJoCo's hand–handle coupling stable at dt = 1 ms
    (0.2 kg; docs/numerics.md). ``link2_inertial`` is link 2 with it.
    """

    l1: float = 0.30
    l2: float = 0.25
    inertia1: float = 0.0037
    inertia2: float = 0.0013
    base: tuple[float, float] = (0.25, 0.62)
    handle_radius: float = 0.015
    handle_mass: float = 0.2

    @property
    def m1(self) -> float:
        """Mass of link 1, kg (slender cylinder about its centre)."""
        return 12.0 * self.inertia1 / self.l1**2

    @property
    def m2(self) -> float:
        """Mass of link 2, kg (slender cylinder about its centre)."""
        return 12.0 * self.inertia2 / self.l2**2

    @property
    def link2_inertial(self) -> tuple[float, float, float]:
        """Link 2 with the handle mass: mass (kg), centre of mass along it (m from its joint)
        and moment of inertia about that centre (kg·m²)."""
        m2, mh, half = self.m2, self.handle_mass, self.l2 / 2
        mass = m2 + mh
        com = (m2 * half + mh * self.l2) / mass
        inertia = self.inertia2 + m2 * (half - com) ** 2 + mh * (self.l2 - com) ** 2
        return mass, com, inertia

    def inverse_kinematics(self, hand_xy: np.ndarray) -> tuple[float, float]:
        """Joint angles (rad) placing the handle at ``hand_xy`` (task frame, m), elbow to the left.

        Raises ``ValueError`` when the point is outside the annulus the links reach.
        """
        r, lo, hi = reach(hand_xy, self.base, self.l1, self.l2)
        if not lo < r < hi:
            raise ValueError(
                f"handle target {tuple(np.round(hand_xy, 4))} m is {r:.3f} m from the "
                f"manipulandum base; it reaches {lo:.3f}–{hi:.3f} m. Move Manipulandum.base."
            )
        return two_link_ik(hand_xy, self.base, l1=self.l1, l2=self.l2, elbow="ccw")


@dataclass(frozen=True)
class Controller:
    """``[controller]``: handle PD law τ = Jᵀ[Km(Xd − X) − Bm Ẋ].

    Seed: Km = 400·g N/m, Bm = 150·g N·s/m.
    """

    stiffness: float = 400.0 * G
    damping: float = 150.0 * G


@dataclass(frozen=True)
class Contact:
    """``[contact]``: hand–handle coupling (MuJoCo: a soft ``connect`` between grip and handle).

    The seed's elastic-foundation contact (25e6 N/m, 0.4 s/m) is, at the hand's ≈2 kg endpoint
    inertia, a ≈1.8 ms oscillator: stiffer than a 1 ms step can resolve. A constraint with time
    constant ``time_constant`` (default 2·dt) and damping ratio 1 is the stiffest that stays
    stable; it keeps hand–handle slip to microns (DESIGN). A bilateral connect needs no friction
    model: it is the no-slip limit of the seed's grip.
    """

    time_constant: float | None = None  # s; None: 2·dt
    damping_ratio: float = 1.0
    #: s, of the elbow-in-plane support; it carries no measured force, so softer is harmless
    support_time_constant: float | None = None  # None: 2·dt
    #: s, of MyoArm's shoulder-rhythm joint couplings. myo-sim ships 0.02 s, which lets the
    #: shoulder girdle leave the rhythm under load and lowers the fitted inertia by ≈30 %
    #: against the rhythm-exact reference (docs/model.md); 2·dt makes the rhythm kinematic.
    rhythm_time_constant: float | None = None  # None: 2·dt


@dataclass(frozen=True)
class Bracing:
    """``[bracing]``: springs for the wrist brace and the forearm cuff (rest = held angle).

    A stiff wrist brace makes the wrist nearly rigid in series with the arm (compliance r²/k at
    the grip, r ≈ 0.05 m: 2.5e-5 m/N for 100 N·m/rad, ≪ the arm's ≈1e-2 m/N). Pro/supination is
    a free mode with a point coupling; at 1 N·m/rad it relaxes with a ≈0.3 s time constant that
    a second-order fit over 1.2 s cannot follow (errors up to 22 % at posterior postures), at
    20 N·m/rad the fit agrees with the reference within 3 % everywhere (docs/model.md).
    """

    wrist_stiffness: float = 100.0  # N·m/rad, deviation and flexion
    wrist_damping: float = 1.0  # N·m·s/rad
    prosup_stiffness: float = 20.0  # N·m/rad
    prosup_damping: float = 0.1  # N·m·s/rad


#: Time steps (s) at which the default formulation was measured stable and within the
#: discretisation criterion over the seed postures (docs/numerics.md); others are refused.
TIMESTEP_RANGE = (0.00025, 0.001)
#: Steps above this (s) need a handle mass of at least :data:`MIN_HANDLE_MASS` (kg) on MuJoCo:
#: without it the hand–handle coupling diverges while settling (docs/numerics.md).
HANDLE_MASS_FREE_STEP = 0.0005
MIN_HANDLE_MASS = 0.05


@dataclass(frozen=True)
class Numerics:
    """``[numerics]``: time step and integrator (convergence study: docs/numerics.md)."""

    timestep: float = 0.00075  # s; the convergence study in docs/numerics.md chose it
    integrator: str = "implicitfast"
    solver_iterations: int = 100
    solver_tolerance: float = 1e-8
    #: OpenSim trials' muscle paths: "wrapped" (the model's geometry at every evaluation) or
    #: "fitted" (polynomials about each posture, :mod:`armimpedance.model.opensim.fitted_paths`)
    muscle_paths: str = "wrapped"


@dataclass(frozen=True)
class Arm:
    """``[arm]``: the redundancy choice of the inverse kinematics and the arm model's edits.

    The hand point (3 equations) and the elbow height (1) fix four coordinates (elevation plane,
    elevation, humeral rotation, elbow flexion); the forearm and wrist are held at the angles
    here (rad).
    """

    pro_sup: float = 0.0
    wrist_deviation: float = 0.0
    wrist_flexion: float = 0.0
    #: placeholder rotational inertia of helper bodies is replaced by this, kg·m²
    phantom_inertia: float = 1e-5
    #: leave placeholder bodies as the model has them (OpenSim: bodies of ≤ 1 g with ≥ 1e-3
    #: kg·m², e.g. MoBL-ARMS's 1e-4 kg, 1 kg·m² clavphant, scapphant, humphant, humphant1); for
    #: showing what they do to the endpoint inertia, never for results
    keep_placeholders: bool = False
    #: keep MyoArm's 31 hand muscles. They are never excited, and on the finger-less arm they
    #: exert no moment (slack extrinsic muscles; intrinsic ones span no remaining joint): K_ref
    #: and B_ref agree to < 1e-9 over the workspace (docs/model.md). Dropping them and their
    #: tendons (the default) makes each step ≈ 40 % cheaper.
    hand_muscles: bool = False
    #: factor on the model's own damping of the arm's joints (shoulder girdle and humerus
    #: chain, elbow, forearm rotation), 1; 1 = as the model file gives it, 0 = none. Not the
    #: wrist (``[bracing]``), the manipulandum or the supports; the forearm brace's damping
    #: stays a floor on pro/supination. MyoArm's (myo-sim 0.2.4: 1.05 N·m·s/rad shoulder
    #: chain, 0.75 elbow, 0.5 pro/supination) makes most of B_ref (docs/model.md). MuJoCo
    #: only (the small arm has none: a no-op); the OpenSim engine refuses a value other than 1.
    joint_damping: float = 1.0


@dataclass(frozen=True)
class PlantConfig:
    """Everything that defines the simulated arm + manipulandum system.

    Each field is the config section of the same name (``engine``, ``model`` and ``body_map``
    are ``[engine]``'s ``name``, ``model`` and ``body_map``).
    """

    manipulandum: Manipulandum = field(default_factory=Manipulandum)
    controller: Controller = field(default_factory=Controller)
    contact: Contact = field(default_factory=Contact)
    bracing: Bracing = field(default_factory=Bracing)
    numerics: Numerics = field(default_factory=Numerics)
    arm: Arm = field(default_factory=Arm)
    #: physics engine: "mujoco" (default) or "opensim"
    engine: str = "mujoco"
    #: myo-sim model name (MuJoCo) or path to a user's .osim file (OpenSim)
    model: str = "myoarm_r"
    #: role → body/frame name overrides for user models, e.g. (("hand", "hand_r"),)
    body_map: tuple[tuple[str, str], ...] = ()
