"""The run configuration: a TOML file validated by pydantic, turned into the stage parameters.

Every value has its unit in the field description; ``armimpedance config`` prints them all.

Names: a key is followed from the TOML to the code by its name. ``[section] key`` is
validated by ``<Section>Section.key`` here and read by the stages as
``MeasureConfig.<section>.key`` (the plant's sections as ``MeasureConfig.plant.<section>.key``),
a frozen dataclass named after the section in CamelCase: ``[controller]`` → ``Controller``,
``[identification]`` → ``Identification``, ``[cylinder]`` → ``Cylinder``,
``[muscle_stiffness]`` → ``MuscleStiffness`` (in :mod:`armimpedance.hold`). Two sections keep
another class name because the CamelCase one is taken: ``[protocol]`` →
``PerturbationProtocol`` (``typing.Protocol``) and ``[hold]`` → ``Holding`` (``Hold`` is the
hold stage's result). :data:`PLANT_SECTIONS` and :data:`MEASURE_SECTIONS` list every pair and
:meth:`Config.measure_config` builds the dataclasses from them key by key. ``[engine]`` fills
``PlantConfig.engine`` (its ``name``), ``model`` and ``body_map``; ``[postures]``, ``[run]``,
``[human]`` and ``[sweep]`` drive the CLI and the sweep and are read from :class:`Config` itself.
"""

from __future__ import annotations

import codecs
import os
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from pydantic import (
    BaseModel,
    Field,
    ValidationError,
    model_validator,
)

from armimpedance.config_cluster import ClusterSection
from armimpedance.config_sections import (  # noqa: F401 - re-exported
    CONDITIONS_CEILING,
    NAME_PATTERN,
    TARGET_LIMIT,
    ArmSection,
    BracingSection,
    ContactSection,
    ControllerSection,
    CylinderSection,
    EngineSection,
    GridSection,
    HoldSection,
    HumanSection,
    IdentificationSection,
    ManipulandumSection,
    MuscleStiffnessSection,
    NumericsSection,
    Pair,
    PosturesSection,
    ProtocolSection,
    ReflexSection,
    RunSection,
    SweepSection,
    _as_tuple,
    _check_name,
    _check_target,
    _printable,
    _Section,
)
from armimpedance.errors import ConfigError, IdentificationError, one_line
from armimpedance.hold.muscle_stiffness import MuscleStiffness
from armimpedance.identify.regressors import min_samples, window_samples
from armimpedance.input_files import read_input_file
from armimpedance.measurement import Cylinder, Holding, Identification, MeasureConfig
from armimpedance.model.calibration import calibration_for
from armimpedance.model.params import (
    HANDLE_MASS_FREE_STEP,
    MIN_HANDLE_MASS,
    Arm,
    Bracing,
    Contact,
    Controller,
    Manipulandum,
    Numerics,
    PlantConfig,
)
from armimpedance.perturb import PerturbationProtocol

#: The plant's sections → their dataclasses, the fields of ``PlantConfig`` of the same names.
PLANT_SECTIONS: dict[str, type] = {
    "manipulandum": Manipulandum,
    "controller": Controller,
    "contact": Contact,
    "bracing": Bracing,
    "numerics": Numerics,
    "arm": Arm,
}
#: The other stages' sections → their dataclasses, the fields of ``MeasureConfig``.
MEASURE_SECTIONS: dict[str, type] = {
    "hold": Holding,
    "muscle_stiffness": MuscleStiffness,
    "protocol": PerturbationProtocol,
    "identification": Identification,
    "cylinder": Cylinder,
}

#: Largest config file read, bytes (a config is a few kB; anything larger is not one).
MAX_CONFIG_BYTES = 1_000_000


class Config(_Section):
    """The whole run configuration (``armimpedance config`` prints it with units)."""

    engine: EngineSection = Field(default_factory=EngineSection)
    postures: PosturesSection = Field(default_factory=PosturesSection)
    manipulandum: ManipulandumSection = Field(default_factory=ManipulandumSection)
    controller: ControllerSection = Field(default_factory=ControllerSection)
    contact: ContactSection = Field(default_factory=ContactSection)
    bracing: BracingSection = Field(default_factory=BracingSection)
    numerics: NumericsSection = Field(default_factory=NumericsSection)
    arm: ArmSection = Field(default_factory=ArmSection)
    hold: HoldSection = Field(default_factory=HoldSection)
    muscle_stiffness: MuscleStiffnessSection = Field(default_factory=MuscleStiffnessSection)
    protocol: ProtocolSection = Field(default_factory=ProtocolSection)
    identification: IdentificationSection = Field(default_factory=IdentificationSection)
    cylinder: CylinderSection = Field(default_factory=CylinderSection)
    run: RunSection = Field(default_factory=RunSection)
    human: HumanSection = Field(default_factory=HumanSection)
    sweep: SweepSection = Field(default_factory=SweepSection)
    cluster: ClusterSection = Field(default_factory=ClusterSection)

    @model_validator(mode="before")
    @classmethod
    def _calibrated_defaults(cls, data: Any) -> Any:
        """Keys the arm model calibrates (:mod:`armimpedance.model.calibration`) take the
        model's values where the configuration leaves them unset; set ones stand."""
        if not isinstance(data, dict):
            return data
        engine = data.get("engine", {})
        if isinstance(engine, EngineSection):
            name, model = engine.name, engine.model
        elif isinstance(engine, dict):
            default = EngineSection()
            name, model = engine.get("name", default.name), engine.get("model", default.model)
        else:
            return data  # not a section: validation names it
        out = dict(data)
        for (section, key), value in calibration_for(str(name), str(model)).keys().items():
            sec = out.get(section, {})
            if isinstance(sec, BaseModel):
                if key not in sec.model_fields_set:
                    out[section] = sec.model_copy(update={key: value})
            elif isinstance(sec, dict) and key not in sec:
                out[section] = {**sec, key: value}
        return out

    @model_validator(mode="after")
    def _stable_step(self) -> Config:
        dt, mass = self.numerics.timestep, self.manipulandum.handle_mass
        if self.engine.name == "mujoco" and dt > HANDLE_MASS_FREE_STEP and mass < MIN_HANDLE_MASS:
            raise ValueError(
                f"numerics.timestep {dt:g} s needs manipulandum.handle_mass ≥ "
                f"{MIN_HANDLE_MASS:g} kg (now {mass:g}): lighter, the hand–handle coupling "
                f"diverges (docs/numerics.md); raise the mass or use a timestep ≤ "
                f"{HANDLE_MASS_FREE_STEP:g} s"
            )
        return self

    @model_validator(mode="after")
    def _opensim_keys_need_opensim(self) -> Config:
        """Keys only the OpenSim engine reads are refused on another, not silently ignored."""
        if self.engine.name != "opensim":
            for key, value in (
                ("engine.body_map (--body-map)", self.engine.body_map),
                ("arm.keep_placeholders", self.arm.keep_placeholders),
            ):
                if value:
                    raise ValueError(
                        f"{key} applies to OpenSim models only and the engine is "
                        f"{self.engine.name!r}: remove it or use --engine opensim"
                    )
        return self

    @model_validator(mode="after")
    def _window_fits_the_trials(self) -> Config:
        """The derivative window spans enough samples at the trials' sampling interval (the
        simulation step) for its polynomial, and fits in a trial: checked here, not after a
        posture has been held and perturbed."""
        ident, dt = self.identification, self.numerics.timestep
        if ident.derivative != "savgol":
            return self
        try:
            samples = window_samples(ident.window, dt, ident.polyorder)
        except IdentificationError as exc:
            raise ValueError(f"identification.{exc}") from None
        trial = max(1, round(self.protocol.duration / dt))
        if trial < min_samples(ident.derivative, samples):
            raise ValueError(
                f"identification.window = {ident.window:g} s spans {samples} samples, more than "
                f"a trial's {trial} (protocol.duration = {self.protocol.duration:g} s): need "
                f"window <= protocol.duration"
            )
        return self

    def measure_config(self) -> MeasureConfig:
        """The stage parameters this configuration stands for (module docstring: names)."""
        plant = PlantConfig(
            **{name: self._stage(name, cls) for name, cls in PLANT_SECTIONS.items()},
            engine=self.engine.name,
            model=self.engine.model,
            body_map=tuple(sorted(self.engine.body_map.items())),
        )
        stages = {name: self._stage(name, cls) for name, cls in MEASURE_SECTIONS.items()}
        return MeasureConfig(plant=plant, **stages)

    def _stage(self, name: str, cls: type) -> Any:
        """The dataclass ``cls`` of section ``name``, key for key."""
        values = getattr(self, name).model_dump()
        if name == "contact":  # 0 s stands for the default multiple of the timestep (None)
            values = {
                k: (v or None) if k.endswith("time_constant") else v for k, v in values.items()
            }
        return cls(**values)


def _explain(exc: ValidationError, shown: int = 5) -> str:
    """The first ``shown`` problems, one clause each: the dotted key and what was expected."""
    parts = []
    errors = exc.errors()
    for err in errors[:shown]:
        key = one_line(".".join(str(p) for p in err["loc"]), 80)
        msg = err["msg"]
        if err["type"] == "extra_forbidden":
            msg = "unknown key (see `armimpedance config` for the valid ones)"
        elif isinstance(err.get("input"), str) and err["type"] in _NUMBER_TYPES:
            msg += f" (got the text {err['input'][:40]!r}: write numbers without quotes)"
        if err["type"] == "value_error":  # our own validators' sentences name their keys
            msg = msg.removeprefix("Value error, ")
        parts.append(f"{key}: {msg}" if key else msg)
    if len(errors) > shown:
        parts.append(f"and {len(errors) - shown} more")
    return one_line("; ".join(parts))


_NUMBER_TYPES = ("float_type", "int_type", "bool_type", "finite_number")


def load_config(path: str | Path | None = None, overrides: dict[str, Any] | None = None) -> Config:
    """Read and validate a TOML config (defaults when ``path`` is None).

    Raises :class:`ConfigError` with one line naming each offending key and its allowed range.
    """
    data: dict[str, Any] = _read_toml(Path(path)) if path is not None else {}
    for dotted, value in (overrides or {}).items():
        section, key = dotted.split(".", 1)
        table = data.setdefault(section, {})
        if not isinstance(table, dict):
            raise ConfigError(
                f"invalid config: {section}: must be a table ([{section}]), not a value"
            )
        table[key] = value
    return _validated(data)


def as_config(
    config: Config | str | os.PathLike[str] | Mapping[str, Any] | None,
    argument: str = "config",
) -> Config:
    """A validated :class:`Config` from a Config, a TOML file's path, a mapping of sections
    (``{"protocol": {"n_directions": 4}}``, as the TOML would read) or None (the defaults).

    Raises :class:`ConfigError` naming ``argument`` for anything else, and as
    :func:`load_config` for an invalid file or mapping.
    """
    if isinstance(config, Config):
        return config
    if config is None or isinstance(config, str | os.PathLike):
        return load_config(config)
    if isinstance(config, Mapping):
        return _validated(_plain(config))
    raise ConfigError(
        f"{argument}: expected a Config, the path of a TOML file or a mapping of sections, "
        f"got {one_line(repr(config), 40)} ({type(config).__name__})"
    )


def _plain(value: Any) -> Any:
    """Nested mappings as dicts (the shape TOML gives), the rest as it is."""
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    return value


def _validated(data: dict[str, Any]) -> Config:
    _refuse_moved_keys(data)
    try:
        return Config.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(f"invalid config: {_explain(exc)}") from exc


#: Keys that moved elsewhere (issue 11: muscle stiffness in every command).
MOVED_KEYS = (("sweep", "srs"), ("sweep", "srs_gamma"))
_MOVED = (
    'moved to [muscle_stiffness]: write model = "srs_parallel", gamma = 23.5 for the '
    'sweeps\' SRS so far, model = "hill" for none (docs/muscle_stiffness.md)'
)


def _refuse_moved_keys(data: dict[str, Any]) -> None:
    """One :class:`ConfigError` line if ``data`` has a key that moved, saying where to."""
    found = [
        f"{section}.{key}"
        for section, key in MOVED_KEYS
        if isinstance(data.get(section), dict) and key in data[section]
    ]
    if found:
        raise ConfigError(f"{' and '.join(found)} {_MOVED}")


def _read_toml(p: Path) -> dict[str, Any]:
    """The TOML file ``p`` as data; :class:`ConfigError` naming the problem if it is none."""
    name = repr(str(p))
    raw = read_input_file(
        p, "config file", ConfigError, hint="give a TOML file", limit=MAX_CONFIG_BYTES
    )
    if raw.startswith(codecs.BOM_UTF8):
        raise ConfigError(
            f"config file {name} starts with a UTF-8 byte-order mark (BOM), which TOML does not "
            "allow; save it as UTF-8 without a BOM"
        )
    try:
        return tomllib.loads(raw.decode("utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ConfigError(f"config file {name} is not valid TOML: {exc}") from exc
    except RecursionError:
        raise ConfigError(f"config file {name} nests arrays or tables too deeply") from None


def config_to_toml(cfg: Config | None = None) -> str:
    """The configuration as TOML text, every value with its unit as a comment."""
    cfg = cfg or Config()
    lines = ["# armimpedance configuration (SI units). Generated by `armimpedance config`.", ""]
    for section, _field in type(cfg).model_fields.items():
        _section_lines(section, getattr(cfg, section), lines)
    return "\n".join(lines)


def _section_lines(name: str, sub: BaseModel, lines: list[str]) -> None:
    """``[name]`` with its values, then its nested sections as ``[name.child]``."""
    lines.append(f"[{name}]")
    nested = []
    for key, info in type(sub).model_fields.items():
        value = getattr(sub, key)
        if isinstance(value, BaseModel):
            nested.append((f"{name}.{key}", value))
        else:
            lines.append(f"{key} = {_toml_value(value)}  # {info.description}")
    lines.append("")
    for child, value in nested:
        _section_lines(child, value, lines)


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return (
            "{" + ", ".join(f"{_toml_value(str(k))} = {_toml_value(x)}" for k, x in v.items()) + "}"
        )
    raise TypeError(f"cannot write {type(v).__name__} to TOML")
