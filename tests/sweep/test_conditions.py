"""Sweep conditions from the config: grids, levels, variants, validation (no simulation)."""

from __future__ import annotations

import tomllib

import numpy as np
import pytest

from armimpedance.config import Config, config_to_toml, load_config
from armimpedance.errors import ConfigError
from armimpedance.model.engine import refuse_missing
from armimpedance.sweep.applied import check_engine, requirements
from armimpedance.sweep.conditions import PRESETS, grid_postures, sweep_conditions, variant_scaling
from armimpedance.sweep.distributed import check_scheduler_address
from armimpedance.sweep.store import sweep_id

#: Muscle names of a made-up engine: conditions resolve variants against the engine's names.
MUSCLES = ("DELT1", "DELT2", "DELT3", "SUPSP", "INFSP", "BIClong", "TRIlong")


def _cfg(**sweep: object) -> Config:
    return load_config(overrides={f"sweep.{k}": v for k, v in sweep.items()})


def test_rectangular_grid_runs_x_fastest_over_the_ranges() -> None:
    cfg = _cfg(grid={"kind": "rectangular", "x": [0.0, 0.2], "y": [0.3, 0.4], "nx": 3, "ny": 2})
    pts = [(p.x, p.y) for p in grid_postures(cfg)]
    assert pts == [(0.0, 0.3), (0.1, 0.3), (0.2, 0.3), (0.0, 0.4), (0.1, 0.4), (0.2, 0.4)]


def test_polar_grid_is_centred_on_the_shoulder_in_degrees() -> None:
    cfg = _cfg(
        grid={"kind": "polar", "radius": [0.3, 0.4], "angle": [0, 90], "n_radius": 2, "n_angle": 2}
    )
    pts = np.array([(p.x, p.y) for p in grid_postures(cfg)])
    np.testing.assert_allclose(pts, [(0.3, 0.0), (0.0, 0.3), (0.4, 0.0), (0.0, 0.4)], atol=1e-7)
    np.testing.assert_allclose(np.hypot(*pts.T), [0.3, 0.3, 0.4, 0.4], atol=1e-7)


def test_default_grid_is_the_seed_postures() -> None:
    assert [p.label for p in grid_postures(Config())][:2] == ["x01", "x02"]
    assert len(grid_postures(Config())) == 18


def test_conditions_are_postures_times_levels_times_variants() -> None:
    cfg = _cfg(
        grid={"kind": "points", "points": [[0.23, 0.33], [0.13, 0.33]]},
        co_contraction=[0.02, 0.1, 0.2],
        variants=["healthy", "rotator_cuff_tear", "mine"],
        custom={"mine": {"BIClong": 0.5}},
    )
    conds = sweep_conditions(cfg)
    assert len(conds) == 2 * 3 * 3
    assert len({c.label for c in conds}) == len(conds)
    assert conds[0].label == "g000-a0.020-healthy"
    mine = next(c for c in conds if c.variant == "mine")
    scale = mine.muscle_scale(MUSCLES, "test")
    assert scale[MUSCLES.index("BIClong")] == 0.5
    assert sum(s != 1.0 for s in scale) == 1


def _scale(variant: str, names: tuple[str, ...] = MUSCLES) -> list[float]:
    return variant_scaling(variant, {}).factors(names).tolist()


def test_presets_scale_the_documented_muscles_by_name() -> None:
    cuff = _scale("rotator_cuff_tear")
    assert cuff[MUSCLES.index("SUPSP")] == 0.0 and cuff[MUSCLES.index("INFSP")] == 0.5
    delt = _scale("deltoid_weakness")
    assert [delt[MUSCLES.index(m)] for m in ("DELT1", "DELT2", "DELT3")] == [0.5] * 3
    assert _scale("healthy") == [1.0] * len(MUSCLES)
    assert not variant_scaling("healthy", {}).changes_muscles
    assert all(p.source for p in PRESETS.values())


def test_global_weakness_applies_to_whatever_muscles_the_engine_has() -> None:
    assert _scale("global_weakness") == [0.7] * len(MUSCLES)
    assert _scale("global_weakness", ("a", "b")) == [0.7, 0.7]


def test_a_variant_naming_muscles_the_engine_lacks_is_refused_not_applied_in_part() -> None:
    (cond,) = sweep_conditions(
        _cfg(grid={"kind": "points", "points": [[0.2, 0.3]]}, variants=["deltoid_weakness"])
    )
    with pytest.raises(ConfigError, match=r"unknown muscles \['DELT1', 'DELT2', 'DELT3'\]"):
        cond.muscle_scale(("shoulder_flexor", "elbow_flexor"), "mujoco engine's small_arm")


@pytest.mark.parametrize(
    ("sweep", "message"),
    [
        ({"variants": ["nope"]}, "neither a preset"),
        ({"variants": ["healthy"], "custom": {"healthy": {"BIClong": 0.5}}}, "shadow presets"),
        ({"variants": ["mine"], "custom": {"mine": {"BIClong": -1.0}}}, "must lie in"),
    ],
)
def test_bad_variants_are_refused_with_the_reason(sweep: dict, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        sweep_conditions(_cfg(**sweep))


@pytest.mark.parametrize(
    "sweep",
    [
        {"co_contraction": [1.2]},
        {"co_contraction": []},
        {"co_contraction": [0.1, 0.1]},
        {"reflex": {"delay": 0.0}},
        {"grid": {"kind": "hexagonal"}},
        {"grid": {"x": [0.4, 0.1]}},
        {"colour": "red"},
    ],
)
def test_bad_sweep_values_are_config_errors(sweep: dict) -> None:
    with pytest.raises(ConfigError, match="sweep"):
        _cfg(**sweep)


def test_sweep_section_round_trips_through_toml() -> None:
    cfg = load_config(
        overrides={
            "sweep.custom": {"mine": {"BIClong": 0.5}},
            "sweep.variants": ["mine"],
            "muscle_stiffness.model": "srs_series",
            "muscle_stiffness.gamma": 20.0,
        }
    )
    assert Config.model_validate(tomllib.loads(config_to_toml(cfg))) == cfg


def test_sweep_id_ignores_execution_keys_only() -> None:
    base = sweep_id(Config())
    assert sweep_id(load_config(overrides={"run.workers": 3, "sweep.retries": 2})) == base
    assert sweep_id(load_config(overrides={"muscle_stiffness.model": "srs_parallel"})) != base
    assert sweep_id(load_config(overrides={"muscle_stiffness.tendon_strain": 0.04})) != base
    assert sweep_id(load_config(overrides={"protocol.duration": 0.6})) != base


@pytest.mark.slow
def test_unknown_custom_muscles_are_refused_when_the_sweep_is_planned() -> None:
    cfg = _cfg(variants=["mine"], custom={"mine": {"BICEPS": 0.5}})
    with pytest.raises(ConfigError, match=r"unknown muscles \['BICEPS'\] for the mujoco"):
        check_engine(cfg, sweep_conditions(cfg))  # builds MyoArm for its muscle names


class _NoCapabilities:
    """An engine class with the four roles only (as OpenSim's plant)."""

    name = "opensim"


@pytest.mark.parametrize(
    ("sweep", "message"),
    [
        ({"variants": ["global_weakness"]}, "variant 'global_weakness': the opensim engine"),
        ({"reflex": {"enabled": True}}, "sweep.reflex: the opensim engine cannot step a"),
    ],
)
def test_options_an_engine_cannot_honour_are_refused_naming_both(sweep, message) -> None:
    def hill(**sweep: object) -> Config:  # MyoArm's calibrated springs need editing too
        return load_config(
            overrides={"muscle_stiffness.model": "hill"}
            | {f"sweep.{k}": v for k, v in sweep.items()}
        )

    cfg = hill(**sweep)
    with pytest.raises(ConfigError, match=message):
        refuse_missing(_NoCapabilities, requirements(cfg, sweep_conditions(cfg)))
    plain = hill()
    refuse_missing(
        _NoCapabilities, requirements(plain, sweep_conditions(plain))
    )  # healthy: any engine


@pytest.mark.parametrize("model", ["srs_series", "srs_parallel"])
def test_springs_on_an_engine_without_muscle_editing_are_refused_naming_both(model) -> None:
    cfg = load_config(overrides={"muscle_stiffness.model": model})
    message = f'muscle_stiffness.model = "{model}": the opensim engine cannot edit its muscles'
    with pytest.raises(ConfigError, match=message):
        refuse_missing(_NoCapabilities, requirements(cfg, sweep_conditions(cfg)))


def test_opensim_sweeps_with_muscle_options_are_refused_before_any_work() -> None:
    pytest.importorskip("opensim")
    cfg = load_config(overrides={"engine.name": "opensim", "muscle_stiffness.model": "srs_series"})
    with pytest.raises(ConfigError, match=r"srs_series\": the opensim engine cannot edit"):
        check_engine(cfg, sweep_conditions(cfg))  # by the engine's class: nothing is built
    plain = load_config(overrides={"engine.name": "opensim"})
    check_engine(plain, sweep_conditions(plain))


@pytest.mark.parametrize("address", ["tcp://127.0.0.1:8786", "head-node:8786", "tls://a.b:1"])
def test_scheduler_addresses_are_accepted(address: str) -> None:
    check_scheduler_address(address)


@pytest.mark.parametrize("address", ["nope", "tcp://head", "head:", "tcp://a b:1"])
def test_malformed_scheduler_addresses_are_config_errors(address: str) -> None:
    with pytest.raises(ConfigError, match="not a dask address"):
        check_scheduler_address(address)
