"""The calibrated defaults of an arm: what a configuration holds where it sets nothing.

Four choices are properties of the arm model rather than of the experiment, so their defaults
are the model's: the muscle-stiffness model and its γ (``[muscle_stiffness] model``,
``gamma``), the holding activity's floor (``[hold] activation_floor``) and the factor on the
model's own joint damping (``[arm] joint_damping``). A value a configuration sets explicitly
always stands; :class:`~armimpedance.config.Config` fills only the unset ones, so the stored
configuration of every run names the values it used.

* **MyoArm on MuJoCo** (``myoarm_r``, the default arm): chosen by the human calibration set,
  each property by the data about it (issue 20, item 2; ``python
  benchmarks/bench_calibration.py``, docs/validation.md "Each property calibrated by its own
  data"). Stiffness (model, γ, floor) by the joint-stiffness entries, among the candidates whose
  stiffness rises with activation and with no seed posture unstable; then the joint damping by
  the joint-viscosity entries.
* **Every other arm** (the test arms built in code, a user's ``.osim`` on OpenSim): the engine's
  Hill muscle alone, the floor of 0.02 that DESIGN §4 takes from CMC solutions, and the model
  file's joint damping as it is. None of them was calibrated, and OpenSim cannot add springs.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["GENERIC", "MYOARM", "Calibration", "calibration_for"]


@dataclass(frozen=True)
class Calibration:
    """Default values of the model-dependent keys (units: γ and the floor 1, damping factor 1)."""

    muscle_stiffness: str
    gamma: float
    activation_floor: float
    joint_damping: float
    #: where the values come from, in words a reader can follow
    basis: str

    def keys(self) -> dict[tuple[str, str], float | str]:
        """(section, key) → value, as the configuration spells them."""
        return {
            ("muscle_stiffness", "model"): self.muscle_stiffness,
            ("muscle_stiffness", "gamma"): self.gamma,
            ("hold", "activation_floor"): self.activation_floor,
            ("arm", "joint_damping"): self.joint_damping,
        }


GENERIC = Calibration(
    "hill", 23.4, 0.02, 1.0, "not calibrated: the engine's Hill muscles, DESIGN §4's floor"
)
#: bench_calibration.py, 2026-12-19: srs_series at the low end of γ's source range (23.4 ± 2.4)
#: and floor 0, the admissible candidate closest to Franklin & Milner's relaxed joint stiffness
#: (still 4.7× / 3.7× it: docs/validation.md says why); joint damping 0.15 × MyoArm's, closest
#: to Tsuji 1995 and Gomi & Osu 1998's joint viscosity.
MYOARM = Calibration(
    "srs_series",
    21.0,
    0.0,
    0.15,
    "calibrated on the human calibration set (issue 20; docs/validation.md)",
)
_CALIBRATED = {("mujoco", "myoarm_r"): MYOARM}


def calibration_for(engine: str, model: str) -> Calibration:
    """The defaults of ``model`` on ``engine`` (:data:`GENERIC` for any arm not calibrated)."""
    return _CALIBRATED.get((engine, model), GENERIC)
