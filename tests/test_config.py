"""Config sections and stage dataclasses share their names, key for key (config docstring)."""

from __future__ import annotations

import dataclasses

import pytest

from armimpedance.config import (
    MEASURE_SECTIONS,
    PLANT_SECTIONS,
    Config,
    config_to_toml,
    load_config,
)
from armimpedance.errors import ConfigError
from armimpedance.measurement import MeasureConfig
from armimpedance.model.calibration import GENERIC, MYOARM
from armimpedance.model.params import PlantConfig

#: The sections whose dataclass is not the section's name in CamelCase, and why.
RENAMED = {"protocol": "PerturbationProtocol", "hold": "Holding"}


def _fields(cls: type) -> set[str]:
    return {f.name for f in dataclasses.fields(cls)}


@pytest.mark.parametrize("section", [*PLANT_SECTIONS, *MEASURE_SECTIONS])
def test_every_key_of_a_section_is_a_field_of_its_dataclass(section: str) -> None:
    cls = {**PLANT_SECTIONS, **MEASURE_SECTIONS}[section]
    keys = set(type(getattr(Config(), section)).model_fields)
    assert keys <= _fields(cls), keys - _fields(cls)
    camel = "".join(part.capitalize() for part in section.split("_"))
    assert cls.__name__ == RENAMED.get(section, camel)


def test_each_section_is_the_field_of_the_same_name() -> None:
    assert set(PLANT_SECTIONS) <= _fields(PlantConfig)
    assert _fields(MeasureConfig) == {"plant", *MEASURE_SECTIONS}
    sections = set(Config.model_fields)
    assert sections == {
        *PLANT_SECTIONS,
        *MEASURE_SECTIONS,
        "engine",
        "postures",
        "run",
        "human",
        "sweep",
        "cluster",
    }


def test_a_key_is_read_where_its_name_says() -> None:
    cfg = load_config(
        overrides={
            "hold.activation_floor": 0.05,
            "protocol.amplitude": 0.003,
            "identification.confidence": 0.9,
            "cylinder.forearm_radius": 0.03,
            "controller.damping": 100.0,
            "contact.time_constant": 0.0,
            "contact.damping_ratio": 0.5,
            "engine.name": "opensim",
        }
    ).measure_config()
    assert cfg.hold.activation_floor == 0.05 and cfg.hold.co_contraction == 0.0
    assert cfg.protocol.amplitude == 0.003
    assert cfg.identification.confidence == 0.9
    assert cfg.cylinder.forearm_radius == 0.03
    assert cfg.plant.controller.damping == 100.0
    assert cfg.plant.contact.time_constant is None  # 0: the default multiple of the timestep
    assert cfg.plant.contact.damping_ratio == 0.5
    assert cfg.plant.engine == "opensim"


def test_the_default_config_is_the_default_measurement() -> None:
    """Everything but the keys MyoArm calibrates (model/calibration.py) is MeasureConfig's."""
    cfg = Config().measure_config()
    base = MeasureConfig()
    assert cfg.plant == dataclasses.replace(
        PlantConfig(), arm=dataclasses.replace(base.plant.arm, joint_damping=MYOARM.joint_damping)
    )
    assert cfg.hold == dataclasses.replace(base.hold, activation_floor=MYOARM.activation_floor)
    assert (cfg.muscle_stiffness.model, cfg.muscle_stiffness.gamma) == (
        MYOARM.muscle_stiffness,
        MYOARM.gamma,
    )
    assert cfg.protocol == base.protocol and cfg.cylinder == base.cylinder


def test_keys_a_config_sets_stand_over_the_calibration() -> None:
    cfg = load_config(overrides={"hold.activation_floor": 0.02, "muscle_stiffness.model": "hill"})
    assert (cfg.hold.activation_floor, cfg.muscle_stiffness.model) == (0.02, "hill")
    assert cfg.arm.joint_damping == MYOARM.joint_damping  # the unset one is still calibrated


def test_an_arm_nobody_calibrated_gets_the_generic_defaults() -> None:
    for engine in ({"model": "small_arm"}, {"name": "opensim", "model": "small_arm"}):
        cfg = Config.model_validate({"engine": engine})
        assert cfg.muscle_stiffness.model == GENERIC.muscle_stiffness == "hill"
        assert (cfg.hold.activation_floor, cfg.arm.joint_damping) == (0.02, 1.0)


def test_the_stored_config_names_the_calibrated_values() -> None:
    """A run's stored config reads back to the same values on any later default."""
    text = config_to_toml(load_config())
    assert 'model = "srs_series"' in text and "joint_damping = 0.15" in text


@pytest.mark.parametrize("dt", [1e-9, 0.0002, 0.0011, 0.002])
def test_a_timestep_outside_the_measured_range_is_refused_naming_the_range(dt: float) -> None:
    """docs/numerics.md: the formulation was measured at 0.25–1 ms; 1e-9 s once tried to
    allocate 127 GiB (issue 23)."""
    with pytest.raises(ConfigError, match=r"numerics\.timestep: .* outside 0\.00025–0\.001 s"):
        load_config(overrides={"numerics.timestep": dt})


def test_a_step_above_half_a_millisecond_needs_the_handle_mass() -> None:
    """docs/numerics.md: without ≥ 0.05 kg at the handle the coupling diverges at dt > 0.5 ms
    (tests/pipeline/test_numerics.py); OpenSim keeps its own step and is not refused."""
    light = {"numerics.timestep": 0.00075, "manipulandum.handle_mass": 0.01}
    with pytest.raises(ConfigError, match=r"needs manipulandum\.handle_mass ≥ 0\.05 kg"):
        load_config(overrides=light)
    assert load_config(overrides={**light, "numerics.timestep": 0.0005})
    assert load_config(overrides={**light, "engine.name": "opensim"})
