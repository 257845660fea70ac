"""The arm + manipulandum system on OpenSim 4.6 (``opensim`` on PyPI); implements Engine.

The arm comes from a user's ``.osim`` file or is built in code (``PlantConfig.model =
"small_arm"`` or ``"small_arm_3d"``); its coordinates say its layout (:mod:`.layout`), which
decides how it is braced, coupled to the handle, supported and reduced. The plant composes:

* the bare arm (:mod:`.arm`): a copy of the arm without the manipulandum, its constraints off
  (the rhythm applied explicitly), for the posture, the statics (:mod:`.statics`) and the
  linearisation;
* the experiment (:mod:`.experiment`): the arm with the seed's manipulandum, the coupling, the
  supports and the holding controller, stepped by :mod:`.trial`.

Frames: OpenSim's convention (x anterior, y up, z to the right) is turned into the task frame of
DESIGN (x right, y anterior, z up) with the shoulder joint centre as origin (:mod:`.frames`).
docs/opensim.md has the measured numbers and the limits.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

import opensim as osim
from armimpedance.errors import ModelError, SimulationError
from armimpedance.model.arms.small_arm import SMALL_ARM_MODEL
from armimpedance.model.arms.small_arm_3d import SMALL_ARM_3D_MODEL
from armimpedance.model.engine import Linearisation, SegmentProperties, TrialSignals
from armimpedance.model.kinematics import two_link_ik
from armimpedance.model.opensim import statics, trial
from armimpedance.model.opensim.arm import BareArm
from armimpedance.model.opensim.experiment import (
    Experiment,
    add_holding_controller,
    add_manipulandum,
)
from armimpedance.model.opensim.fitted_paths import PathFit, apply_paths, fit_paths
from armimpedance.model.opensim.io import configure_logging, load_model
from armimpedance.model.opensim.layout import LAYOUTS, Layout, find_layout
from armimpedance.model.opensim.pdlaw import add_pd_law
from armimpedance.model.opensim.placeholders import neutralise_placeholders
from armimpedance.model.opensim.roles import find_roles
from armimpedance.model.opensim.small_arm import build_small_arm
from armimpedance.model.opensim.small_arm_3d import build_small_arm_3d
from armimpedance.model.params import Arm, PlantConfig

__all__ = ["OpenSimPlant"]


def _arm_model(model: str, small_arm_muscle: str) -> tuple[osim.Model, str]:
    """The arm model ``PlantConfig.model`` names, and a description of where it came from."""
    if model == SMALL_ARM_MODEL:
        source = f"small_arm ({small_arm_muscle} muscle curves, built in code)"
        return build_small_arm(muscle=small_arm_muscle), source
    if model == SMALL_ARM_3D_MODEL:
        source = "small_arm_3d (MoBL-ARMS layout, MuJoCo muscle curves, built in code)"
        return build_small_arm_3d(), source
    return load_model(model), str(model)


class OpenSimPlant:
    """An arm holding the handle of the seed's manipulandum on OpenSim; implements Engine.

    ``small_arm_muscle`` picks the small arm's muscle curves ("mujoco" or "millard");
    ``layouts`` the layout classes tried, in order, on the arm's coordinates; ``stepping`` how
    trials are integrated (:class:`.trial.Stepping`: in the engine by default, or stepped
    from Python as the first version did).
    After building: ``roles`` (role → body), ``layout``, ``arm`` (:class:`.BareArm`),
    ``geometry`` (task origin, grip), ``experiment`` (:class:`.Experiment`), ``audit`` (the
    changes made to the arm model: placeholder inertia replaced, muscles made rigid, …),
    ``locked`` (coordinates locked at their default) and,
    after :meth:`simulate`, ``last_heights``. With ``[numerics] muscle_paths = "fitted"``
    the first call at a new posture fits the muscle paths about it (:mod:`.fitted_paths`):
    the statics, the reference and the experiment then use them; ``path_fit`` is the last fit
    (else None).
    """

    name = "opensim"

    def __init__(
        self,
        config: PlantConfig | None = None,
        *,
        small_arm_muscle: str = "mujoco",
        layouts: Sequence[type[Layout]] = LAYOUTS,
        stepping: trial.Stepping | None = None,
    ) -> None:
        configure_logging()
        self.config = config or PlantConfig()
        self.stepping = stepping or trial.Stepping()
        arm_model, self.source = _arm_model(self.config.model, small_arm_muscle)
        self.roles = find_roles(arm_model, self.config.body_map, self.source)
        self.layout = find_layout(arm_model, self.source, layouts)
        arm_model.setGravity(osim.Vec3(0, 0, 0))
        self.audit = neutralise_placeholders(arm_model, self.config.arm)
        rhythm, changes = self.layout.prepare(arm_model, self.config, self.roles, self.source)
        self.audit += changes
        arm_model.finalizeConnections()
        bare = osim.Model(arm_model)  # arm + brace: statics, linearisation, kinematics
        bare.setName("arm")
        self.layout.release(bare)
        self.arm = BareArm(bare, self.layout.coordinates, rhythm, self.roles, self.source)
        self.locked = self.layout.locked(self.arm, self.source)
        if not self.arm.muscles:
            raise ModelError(f"the OpenSim model {self.source} has no muscles")
        self.geometry = self.layout.locate(self.arm, self.source)
        self.arm.anchor(self.geometry.origin, self.geometry.grip)
        neutral = self.layout.neutral(self.geometry)
        self._segments = statics.segment_properties(self.arm, self.roles, neutral)
        fitted = self.config.numerics.muscle_paths == "fitted"
        #: the arm model before the experiment is added, for rebuilding it with fitted paths
        self._template = osim.Model(arm_model) if fitted else None
        self._rhythm_owner = arm_model  # the rhythm's functions live in it: keep it alive
        self.path_fit: PathFit | None = None
        self._forces_arm = self.arm  # the bare arm whose muscles the statics use
        #: with fitted paths: the largest distance (rad) of a reduced coordinate from the
        #: fit's centre at the end of the last trials
        self.last_excursion = 0.0
        self.experiment = self._experiment(arm_model)
        #: task-frame heights (m) of the elbow and grip, (ntrial, nstep, 2), of the last
        #: :meth:`simulate`: a diagnostic of the supports (the Engine signals are planar)
        self.last_heights = np.empty((0, 0, 2))

    def _experiment(self, model: osim.Model) -> Experiment:
        """The arm model with the manipulandum, the layout's coupling and supports, the
        coordinates nothing holds locked, the holding controller and, for integrated trials,
        the PD law's force elements."""
        man, gains = self.config.manipulandum, self.config.controller
        link2 = add_manipulandum(model, man, self.arm.frame.origin)
        self.layout.attach(model, link2, self.arm, man.l2)
        for name in self.locked:
            model.updCoordinateSet().get(name).set_locked(True)
        add_holding_controller(model, self.arm.muscles)
        if self.stepping.scheme == "integrated":
            add_pd_law(model, link2, man, gains, self.arm.frame.origin)
        model.finalizeConnections()
        lay = self.layout
        held = lay.coordinates[lay.n_solved :] if self.stepping.hold_braced else ()
        return Experiment(model, self.arm, lay.supports, man, gains, held)

    # ----------------------------------------------------------------- Posable
    @property
    def n_solved(self) -> int:
        return self.layout.n_solved

    @property
    def coordinate_names(self) -> tuple[str, ...]:
        return self.layout.coordinates

    def coordinate_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Ranges of the arm coordinates, rad."""
        return self.arm.coordinate_bounds()

    def fixed_values(self, arm: Arm) -> np.ndarray:
        """The held coordinates, rad: the wrist (planar); pro/sup, deviation, flexion (3-D)."""
        return self.layout.fixed_values(arm)

    def initial_guesses(self, target: np.ndarray) -> list[np.ndarray]:
        """The elbow lateral to the shoulder→hand line (a right arm), rad."""
        seg = self._segments
        phi, flexion = two_link_ik(target, l1=seg.upper_length, l2=seg.forearm_length)
        return self.layout.initial_guesses(phi, flexion, self.geometry)

    def set_arm(self, u: np.ndarray) -> None:
        """Set the arm coordinates (rad) on the bare arm, the shoulder rhythm applied exactly,
        and realise its kinematics."""
        self.arm.set(u)

    def grip_position(self) -> np.ndarray:
        """Grip point in the task frame (x, y, z), m, for the current kinematics."""
        return self.arm.grip_position()

    def elbow_position(self) -> np.ndarray:
        """Elbow joint centre in the task frame (x, y, z), m, for the current kinematics."""
        return self.arm.elbow_position()

    # ----------------------------------------------------------------- Holdable
    @property
    def muscle_names(self) -> tuple[str, ...]:
        return self.arm.muscles

    def muscle_force_map(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(A, b) with τ = A·a + b at rest at coordinates ``u`` (N·m per unit activation, N·m)."""
        return statics.muscle_force_map(self.statics_arm(u), u)

    def support_jacobian(self, u: np.ndarray) -> np.ndarray:
        """Rows ∂z/∂u (m/rad) of the elbow and hand heights, the two supports (elbow carriage,
        handle). Identically zero for a planar arm (it cannot leave the plane)."""
        return self.layout.support_jacobian(self.arm, u)

    # ----------------------------------------------------------------- Perturbable
    @property
    def timestep(self) -> float:
        """Sampling and control period, s."""
        return self.stepping.period

    def place(self, u: np.ndarray, activations: np.ndarray) -> np.ndarray:
        """The whole system at rest at arm coordinates ``u`` with the handle at the grip (3-D:
        the rhythm applied, the elbow carriage under the elbow).

        Returns the state vector [t, Q, U, Z] of the experiment model.
        """
        self.statics_arm(u)
        self.experiment.set_activations(activations)
        self.arm.set(u)
        return self.experiment.place(self.config.manipulandum)

    def statics_arm(self, u: np.ndarray) -> BareArm:
        """The bare arm for the statics at ``u``; with fitted paths, fitted about ``u`` (the
        experiment rebuilt with them) unless they already are."""
        if self._template is None:
            return self.arm
        u = np.asarray(u, dtype=float)
        if self.path_fit is None or not np.array_equal(self.path_fit.centre, u):
            fit = fit_paths(self.arm, u)
            bare = osim.Model(self.arm.model)
            apply_paths(bare, fit)
            bare.finalizeConnections()
            arm = self.arm
            self._forces_arm = BareArm(bare, arm.coordinates, arm.rhythm, self.roles, self.source)
            self._forces_arm.anchor(arm.frame.origin, arm.grip)
            model = osim.Model(self._template)
            apply_paths(model, fit)
            self.experiment = self._experiment(model)
            self.path_fit = fit
        return self._forces_arm

    def set_state(self, state: np.ndarray) -> None:
        """Restore a state vector from :meth:`place` or a trial's final state."""
        self.experiment.set_state(state)

    def simulate(
        self, state: np.ndarray, xd: np.ndarray, activations: np.ndarray, *, nthread: int = 1
    ) -> TrialSignals:
        """Run trials from ``state`` with set-point sequences ``xd`` (ntrial, nstep, 2), m.

        Integrated (default): one Manager per trial, the PD law in the model, the signals
        sampled every period by reporters; stepped: the PD torques held over each period, a
        new Manager per period (:mod:`.trial`). ``nthread`` is accepted for the interface;
        OpenSim trials run one after another. The elbow and grip heights go to
        :attr:`last_heights`.
        """
        del nthread
        self.experiment.set_activations(activations)
        cfg = self.config
        signals, self.last_heights = trial.simulate(
            self.experiment, self.stepping, cfg.controller, cfg.manipulandum, state, xd
        )
        if self.path_fit is not None:
            self._check_in_fit(signals.final_states)
        return signals

    def _check_in_fit(self, finals: np.ndarray) -> None:
        """SimulationError if a trial ended with the arm outside the box its paths were fitted
        in (the polynomials would be extrapolated); ``last_excursion`` (rad) records the
        largest distance of a reduced coordinate from the fit's centre."""
        assert self.path_fit is not None
        layout = self.experiment.layout
        cols = [1 + layout.q_index[layout.coordinates.index(p)] for p in self.path_fit.paths]
        values = np.asarray(finals)[:, cols]
        self.last_excursion = float(np.abs(values - self.path_fit.centre).max())
        if (beyond := self.path_fit.outside(values)) > 0:
            raise SimulationError(
                f"a trial ended {np.degrees(beyond):.2f}° outside the ±"
                f"{np.degrees(self.path_fit.span):g}° the muscle paths were fitted in; use "
                '[numerics] muscle_paths = "wrapped"'
            )

    def handle_position(self) -> np.ndarray:
        """Handle centre in the task frame (x, y), m, for the experiment's current state."""
        q = self.experiment.manipulandum_angles()
        return trial.handle_kinematics(self.config.manipulandum, q)[0]

    # ----------------------------------------------------------------- Linearisable
    def linearise(
        self, u: np.ndarray, activations: np.ndarray, *, step: float = 1e-6
    ) -> Linearisation:
        """K = −∂τ/∂u, D = −∂τ/∂u̇ at rest with activations held (central differences), the
        arm's mass matrix and the hand Jacobian, in the arm coordinates (:mod:`.statics`).

        3-D: K includes the geometric stiffness of the support loads, −∂(J_c(u)ᵀλ)/∂u at fixed
        λ, and the mass matrix TᵀM(q)T the elbow carriage's 1 g (as the MuJoCo plant).

        With the braces held during the trials (``Stepping.hold_braced``, the default) the
        held coordinates are constraints here too, rows of ``support_jacobian``: the reference
        is the linearisation of the system the trials simulate (issue 22: with them free, Λ
        let the light hand turn about the grip and was 20 % below the fitted M on MoBL-ARMS).
        """
        lin = statics.linearise(self.statics_arm(u), self.layout, u, activations, step=step)
        held = [self.coordinate_names.index(n) for n in self.experiment.held_names]
        if not held:
            return lin
        rows = np.eye(len(self.coordinate_names))[held]
        return dataclasses.replace(
            lin,
            support_jacobian=np.vstack([lin.support_jacobian, rows]),
            support_load=np.concatenate([lin.support_load, np.zeros(len(held))]),
        )

    def segment_properties(self) -> SegmentProperties:
        """Masses (kg) and lengths (m) of the upper arm and forearm + hand, for M_cyl, with
        the arm at the layout's neutral posture (3-D: forward at shoulder level); measured
        once, when the plant is built."""
        return self._segments

    def describe(self) -> dict[str, object]:
        """Sizes and additions of the built model, for logs and reports."""
        info: dict[str, object] = {
            "engine": f"opensim {osim.__version__}",
            "model": self.source,
            "roles": dict(self.roles),
            "arm_coordinates": list(self.coordinate_names),
            "arm_muscles": list(self.muscle_names),
            "timestep": self.timestep,
            "trials": (
                f"{self.stepping.scheme}: {self.stepping.integrator} at accuracy "
                f"{self.stepping.accuracy:g}, sampled every {self.stepping.period:g} s"
                + (
                    f", steps ≤ {self.stepping.max_step:g} s"
                    if self.stepping.scheme == "integrated" and self.stepping.max_step
                    else ""
                )
                + (
                    f"; braced {', '.join(self.experiment.held_names)} held"
                    if self.experiment.held_names
                    else ""
                )
            ),
            "audit": list(self.audit),
            "muscle_paths": (
                "wrapped (the model's geometry)"
                if self._template is None
                else "fitted about each posture"
                + (f"; last: {self.path_fit.describe()}" if self.path_fit else "")
            ),
        }
        info.update(self.layout.describe(self.geometry, self.arm.rhythm, self.locked))
        return info
