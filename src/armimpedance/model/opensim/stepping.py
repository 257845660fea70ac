"""How OpenSim trials are integrated: the scheme, the sampling period and the integrator."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import opensim as osim
from armimpedance.errors import ConfigError

__all__ = ["INTEGRATORS", "Stepping"]

#: OpenSim's integrators by the names :class:`Stepping` takes
INTEGRATORS = {
    "cpodes": osim.Manager.IntegratorMethod_CPodes,
    "rkm": osim.Manager.IntegratorMethod_RungeKuttaMerson,
    "rkf": osim.Manager.IntegratorMethod_RungeKuttaFeldberg,
    "rk3": osim.Manager.IntegratorMethod_RungeKutta3,
    "rk2": osim.Manager.IntegratorMethod_RungeKutta2,
}


@dataclass(frozen=True)
class Stepping:
    """How trials are integrated.

    ``scheme``: ``"integrated"`` or ``"stepped"`` (module docstring); ``period`` (s): the
    sampling period of the signals (stepped: also the period over which the PD torques are
    held); ``integrator`` (a key of :data:`INTEGRATORS`) and its ``accuracy`` (stepped: of each
    period's Manager). :meth:`stepped` is the first loop exactly as it was.

    Integrated, the explicit integrators' steps are limited by stability, not accuracy (the
    handle's damping Bm on its effective mass: ≈ 2.6 ms for Runge–Kutta–Merson, 1.85 ms for
    RK3), except during the set-point's rise. Merson at 1e-7, the default and the stepped
    loop's own, was the cheapest over the seed protocol (RK3 is cheaper at rest, dearer
    during the rise); K, B, M differ by < 0.01 % between Merson at 1e-6…1e-8, Fehlberg and
    RK3; 1e-6 lets the handle chatter at rest (8e-4 N in the 3-D arm's null trial against
    8e-5 N at 1e-7). ``max_step`` (s) caps the step: by default 2.5 ms, just under the step
    the 3-D test arm's stability allows Merson at rest (2.6 ms, the median step uncapped).
    Uncapped, the error control rides that limit: one attempt in six is rejected at rest
    (98 of 554 over a 1.2 s null trial, 4 evaluations wasted each) and the handle chatters
    (8e-5 N); capped, none is rejected (480 steps, 10 % fewer evaluations) and the null
    trial's hand force is 6e-9 N. A model whose limit is lower is not slowed by the cap
    (``max_step=None`` to lift it where the limit is higher). CPodes (implicit) steps much
    further during a push but stalls at rest (``benchmarks/bench_opensim.py``,
    docs/opensim.md).

    ``hold_braced`` (default): the braced coordinates (3-D: pro/sup, deviation, flexion;
    planar: the wrist) are locked at their held angles during the trials, the brace taken as
    rigid. On MoBL-ARMS the hand's small rotational inertia (≈ 1e-4 kg·m²) about the grip,
    against the braces' and wrist muscles' damping, is the mode that limits Merson's step
    (1.27 ms at rest, 0.6 ms in the rise); held, the step reaches the 2.5 ms cap at rest and
    a trial needs ≈ 2.4× fewer evaluations, with K, B, M within 0.3 % of the sprung braces'
    (docs/opensim.md). ``False``: the braces are the springs of ``[bracing]`` in the trials
    too, as before.
    """

    scheme: Literal["integrated", "stepped"] = "integrated"
    period: float = 5e-4
    integrator: str = "rkm"
    accuracy: float = 1e-7
    max_step: float | None = 2.5e-3
    hold_braced: bool = True

    def __post_init__(self) -> None:
        if self.scheme not in ("integrated", "stepped"):
            raise ConfigError(f"Stepping.scheme {self.scheme!r}: use 'integrated' or 'stepped'")
        if self.integrator not in INTEGRATORS:
            raise ConfigError(
                f"Stepping.integrator {self.integrator!r}: use one of {', '.join(INTEGRATORS)}"
            )

    @classmethod
    def stepped(cls) -> Stepping:
        """The first loop: PD torques held over 0.5 ms, Runge–Kutta–Merson at 1e-7 per period."""
        return cls(
            scheme="stepped",
            period=5e-4,
            integrator="rkm",
            accuracy=1e-7,
            max_step=None,
            hold_braced=False,
        )
