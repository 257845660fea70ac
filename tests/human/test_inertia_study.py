"""docs/validation.md's "Why the inertia is larger than the cylinder arm's", from the study.

Runs ``benchmarks/bench_inertia.py``'s analysis at x05 (0.23, 0.33) m (the model's
linearisation, no trial simulated) and checks the numbers the section quotes to the digits
printed there (measured 2026-12-19 by ``python benchmarks/bench_inertia.py``). The MoBL-ARMS
rows need the file, which is not shipped, so they are the benchmark's (``--model FILE``), not
a test that CI would always skip.
"""

from __future__ import annotations

import numpy as np
import pytest

from armimpedance.config import load_config
from armimpedance.model.reference import endpoint_reference
from armimpedance.model.registry import build_engine
from armimpedance.posture import solve_posture

from .studies import load_study, rounds_to

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def bench():  # type: ignore[no-untyped-def]
    module = load_study("bench_inertia.py")
    cfg = load_config().measure_config()
    engine = build_engine(cfg.plant)
    posture = solve_posture(engine, 0.23, 0.33)
    radii = (cfg.cylinder.upper_radius, cfg.cylinder.forearm_radius)
    return module, engine, posture, radii, cfg.plant.arm.phantom_inertia


def _at(bench, mobl=None):  # type: ignore[no-untyped-def]
    module, engine, p, radii, phantom = bench
    sets = module.variants(engine.model, module.myoarm_inertials(engine.model), mobl, phantom)
    seg = engine.segment_properties()
    return module.at_posture(engine, "x05", p.coordinates, p.hand[:2], sets, seg, radii)


def test_the_bodies_rebuild_the_inertia_and_the_shares_sum(bench) -> None:  # type: ignore[no-untyped-def]
    r = _at(bench)
    assert r.check < 1e-12
    np.testing.assert_allclose(sum(r.shares.values()), r.locked["MyoArm"], atol=1e-12)


def test_the_documented_sizes_and_shares(bench) -> None:  # type: ignore[no-untyped-def]
    module, *_ = bench
    r = _at(bench)
    cyl = r.cyl["MyoArm"]["total"]
    assert rounds_to(module.size(r.free["MyoArm"]) / module.size(cyl), "1.054")
    assert rounds_to(module.size(r.locked["MyoArm"]) / module.size(cyl), "1.143")
    assert rounds_to(module.size(r.wrist_locked) / module.size(cyl), "1.137")
    spinless = r.locked["MyoArm, hand bones' own inertia 0"]
    assert rounds_to(module.size(spinless) / module.size(cyl), "1.104")
    for (i, j), printed in {(0, 0): "0.746", (0, 1): "-0.274", (1, 1): "2.373"}.items():
        assert rounds_to(r.locked["MyoArm"][i, j], printed)
    for (i, j), printed in {(0, 0): "0.659", (0, 1): "-0.329", (1, 1): "2.411"}.items():
        assert rounds_to(cyl[i, j], printed)
    fore = sum(r.shares[k] for k in ("ulna", "radius", "hand"))
    assert rounds_to(fore[0, 0], "0.722")
    assert rounds_to(r.cyl["MyoArm"]["forearm + hand"][0, 0], "0.634")


def test_the_handle_mass_is_not_in_the_arms_inertia(bench) -> None:  # type: ignore[no-untyped-def]
    """The sensed force is the hand's: Λ must not change with the manipulandum's handle mass."""
    _, engine, p, _, _ = bench
    a = np.zeros(len(engine.muscle_names))
    heavy = build_engine(
        load_config(overrides={"manipulandum.handle_mass": 1.0}).measure_config().plant
    )
    assert heavy.model.body("manip_link2").mass[0] > engine.model.body("manip_link2").mass[0]
    np.testing.assert_allclose(
        endpoint_reference(heavy.linearise(p.coordinates, a)).M,
        endpoint_reference(engine.linearise(p.coordinates, a)).M,
        rtol=0,
        atol=1e-12,
    )
