"""Muscle stiffness added to the Hill model at the held posture: short-range stiffness springs.

One home for the springs of ``[muscle_stiffness]``, used by ``run``, ``measure`` and ``sweep``
(docs/muscle_stiffness.md has the formulas, units and sources). Per arm muscle:

* ``"hill"``: nothing added (the engine's Hill model alone);
* ``"srs_series"``: fibre short-range stiffness k_f = γ·F_a/L0 on the *active* held force F_a
  (N; L0 the optimal fibre length, m) in series with a linear tendon k_t = F0/(ε0·L_s) (F0 the
  maximal isometric force, N; L_s the tendon slack length, m; ε0 the tendon strain at F0):
  k = k_f·k_t/(k_f + k_t). This is the structure Cui et al. 2008 describe, "a force-dependent
  active stiffness connected in series with a constant passive stiffness" (abstract,
  PMC2488157). A tendon of no length (L_s ≤ 0, see :func:`tendon_stiffness`) is rigid: k = k_f;
* ``"srs_parallel"``: k = γ·F/L0 on the whole held tension F (active + passive), no tendon —
  the sweeps' SRS before issue 11, kept for comparison.

Each spring lies along the musculotendon path and rests at the held length, so it exerts no
force there: the holding activations are unchanged, and the simulation, the hold and the
model's linearisation (the reference) all contain it. The Hill model's own force–length
stiffness stays in parallel.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, Protocol

import numpy as np

from armimpedance.errors import ConfigError, ModelError
from armimpedance.model.calibration import GENERIC
from armimpedance.model.engine import MuscleEditing

#: The models ``[muscle_stiffness] model`` may name.
MODELS = ("hill", "srs_series", "srs_parallel")
#: The model of an arm nobody calibrated: the engine's Hill muscle alone. A calibrated arm
#: (MyoArm) has its own default, :mod:`armimpedance.model.calibration`.
DEFAULT_MODEL: Literal["hill", "srs_series", "srs_parallel"] = "hill"
assert GENERIC.muscle_stiffness == DEFAULT_MODEL
#: γ, dimensionless: Cui et al. 2008 (J Biomech 41:1945), read only second hand (grade N,
#: docs/muscle_stiffness.md): "Normalized active short-range stiffness gain k_srs (Cui et al.
#: 2008 default: 23.4)" in a public OpenSim plugin header (Millard12EqMuscleWithAfferents)
#: whose repository the copy read does not name; "uniform γ = 23.4 (±2.4, jackknife)" in an
#: unnamed public literature review (the PPR-1 note of armimpedance.human.data, §2.2).
DEFAULT_GAMMA = GENERIC.gamma
#: γ's source range, the jackknife spread quoted with it (23.4 ± 2.4; the same grade N note):
#: the calibration (issue 20) chooses within it.
GAMMA_RANGE = (21.0, 25.8)
#: ε0, tendon strain at maximal isometric force: OpenSim 4.6's ``TendonForceLengthCurve``
#: default ``getStrainAtOneNormForce()`` = 0.049 (read from the installed opensim; Millard
#: et al. 2013's curve, the paper not read).
DEFAULT_TENDON_STRAIN = 0.049


@dataclass(frozen=True)
class MuscleStiffness:
    """``[muscle_stiffness]``: the stiffness added to every arm muscle (module docstring).

    ``gamma`` γ (1), ``tendon_strain`` ε0 (1, used by ``"srs_series"`` only).
    """

    model: str = DEFAULT_MODEL
    gamma: float = DEFAULT_GAMMA
    tendon_strain: float = DEFAULT_TENDON_STRAIN

    def __post_init__(self) -> None:
        if self.model not in MODELS:
            raise ConfigError(f"muscle_stiffness.model {self.model!r}: use one of {MODELS}")

    @property
    def adds_springs(self) -> bool:
        """Whether the model puts springs on the muscles (an engine must edit them)."""
        return self.model != "hill"


@dataclass(frozen=True)
class Springs:
    """The springs of one held posture, per arm muscle in the engine's order.

    ``stiffness`` k (N/m) and ``rest_length`` (m, the held musculotendon length) are what the
    engine is given; ``fibre`` k_f and ``tendon`` k_t (N/m, ``inf`` for a rigid tendon) are
    the parts, for the record (``"srs_parallel"``: ``fibre`` = k, ``tendon`` = inf).
    """

    model: str
    stiffness: np.ndarray
    rest_length: np.ndarray
    fibre: np.ndarray
    tendon: np.ndarray

    @property
    def total(self) -> float:
        """Σk over the arm muscles, N/m (a summary, recorded per posture)."""
        return float(np.sum(self.stiffness))


class MuscleEditingEngine(MuscleEditing, Protocol):
    """An engine that can hold springs on its muscles (the only role needed here)."""


def tendon_stiffness(max_force: np.ndarray, slack_length: np.ndarray, strain: float) -> np.ndarray:
    """Linear tendon stiffness k_t = F0/(ε0·L_s), N/m, from F0 (N), L_s (m) and ε0 (1).

    A tendon with L_s ≤ 0 has no compliance to add: ``inf``, i.e. rigid. (MuJoCo's
    normalisation gives four MyoArm muscles one; since issue 20 they take MoBL-ARMS's,
    docs/muscle_stiffness.md.)
    """
    f0 = np.asarray(max_force, dtype=float)
    ls = np.asarray(slack_length, dtype=float)
    out = np.full(f0.shape, np.inf)
    ok = ls > 0.0
    out[ok] = f0[ok] / (strain * ls[ok])
    return out


def in_series(k_fibre: np.ndarray, k_tendon: np.ndarray) -> np.ndarray:
    """k_f·k_t/(k_f + k_t), N/m, elementwise; a rigid tendon (inf) leaves k_f, k_f = 0 gives 0."""
    kf = np.asarray(k_fibre, dtype=float)
    kt = np.asarray(k_tendon, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        series = kf * kt / (kf + kt)
    return np.where(np.isinf(kt), kf, np.where(kf + kt > 0.0, series, 0.0))


def muscle_springs(
    engine: MuscleEditingEngine, u: np.ndarray, activations: np.ndarray, options: MuscleStiffness
) -> Springs:
    """The springs of ``options`` at arm coordinates ``u`` (rad) held by ``activations`` (1).

    Reads the held forces and lengths from the engine (nothing is set); ``options.model`` must
    add springs (not ``"hill"``).
    """
    if not options.adds_springs:
        raise ModelError('muscle_springs: model "hill" adds no springs')
    tension, length = engine.muscle_state(u, activations)
    l0 = engine.optimal_fibre_lengths()
    if options.model == "srs_parallel":
        k = options.gamma * np.maximum(tension, 0.0) / l0
        return Springs(options.model, k, np.asarray(length), k, np.full(k.shape, np.inf))
    active = engine.active_forces(u, activations)
    k_f = options.gamma * np.maximum(active, 0.0) / l0
    slack, f0 = engine.tendon_properties()
    k_t = tendon_stiffness(f0, slack, options.tendon_strain)
    return Springs(options.model, in_series(k_f, k_t), np.asarray(length), k_f, k_t)


def spring_needs(options: MuscleStiffness) -> dict[str, type]:
    """The option that needs muscle editing → :class:`MuscleEditing` (none for "hill"), for
    :func:`~armimpedance.model.engine.refuse_missing`."""
    if not options.adds_springs:
        return {}
    return {f'muscle_stiffness.model = "{options.model}"': MuscleEditing}
