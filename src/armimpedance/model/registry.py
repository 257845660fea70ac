"""The engine registry: which class builds the arm + manipulandum for a ``PlantConfig``.

The CLI, the measurement, the sweep and ``compare-engines`` all build engines here. An entry
names an engine (``[engine] name``), the models it builds (``[engine] model``: a name, or any
other value such as a myo-sim model name or a ``.osim`` path) and the class, imported only
when it is built, so that a missing optional engine (OpenSim) costs nothing until asked for.
"""

from __future__ import annotations

import importlib
import importlib.util
from collections.abc import Callable
from dataclasses import dataclass

from armimpedance.errors import ConfigError
from armimpedance.model.arms.small_arm import SMALL_ARM_MODEL
from armimpedance.model.arms.small_arm_3d import SMALL_ARM_3D_MODEL
from armimpedance.model.engine import Engine
from armimpedance.model.osim_file import check_osim_file
from armimpedance.model.params import PlantConfig

__all__ = [
    "ENGINES",
    "EngineCache",
    "EngineEntry",
    "build_engine",
    "check_plant",
    "engine_names",
]

#: ``model`` value of an entry that builds any model its engine can load
ANY_MODEL = "*"


@dataclass(frozen=True)
class EngineEntry:
    """One buildable (engine, model) pair: ``factory`` is "module:Class" (a callable taking a
    ``PlantConfig``); ``refuses`` is the message for a model this engine cannot build."""

    engine: str
    model: str
    factory: str
    install: str = ""  # how to get the engine's package, for the error when it is missing
    #: the top-level package the factory needs, looked up (not imported) by :func:`check_plant`
    package: str = ""
    #: models built in code; with ``files``, any other model of this entry is a .osim path
    built_in: tuple[str, ...] = ()
    files: bool = False
    #: whether the engine scales the arm joints' own damping (``[arm] joint_damping``)
    joint_damping: bool = True
    #: whether the engine can replace the muscles' paths by fitted ones (``[numerics]
    #: muscle_paths = "fitted"``)
    fitted_paths: bool = False

    def load(self) -> Callable[[PlantConfig], Engine]:
        module, _, name = self.factory.partition(":")
        try:
            return getattr(importlib.import_module(module), name)  # type: ignore[no-any-return]
        except ImportError as exc:
            raise ConfigError(
                f"the {self.engine} engine is not available ({exc}); {self.install}"
            ) from exc


_OPENSIM_INSTALL = "install it with pip install 'armimpedance[opensim]'"

#: Built-in entries, most specific first.
ENGINES: tuple[EngineEntry, ...] = (
    EngineEntry("mujoco", "small_arm", "armimpedance.model.mujoco.small_arm:SmallArmMuJoCo"),
    EngineEntry("mujoco", ANY_MODEL, "armimpedance.model.mujoco.plant:MuJoCoPlant"),
    EngineEntry(
        "opensim",
        ANY_MODEL,
        "armimpedance.model.opensim.plant:OpenSimPlant",
        _OPENSIM_INSTALL,
        package="opensim",
        built_in=(SMALL_ARM_MODEL, SMALL_ARM_3D_MODEL),
        files=True,
        joint_damping=False,  # .osim arms rarely have joint damping; none is edited
        fitted_paths=True,
    ),
)

#: Models an engine cannot build, with the fix.
_REFUSED = {
    ("mujoco", "small_arm_3d"): (
        'model "small_arm_3d" is built for the OpenSim engine only; set [engine] '
        'name = "opensim" (MuJoCo\'s 3-D arm is MyoArm, model = "myoarm_r")'
    ),
}


def engine_names() -> tuple[str, ...]:
    """The engine names ``[engine] name`` accepts."""
    return tuple(dict.fromkeys(e.engine for e in ENGINES))


def find_entry(plant: PlantConfig) -> EngineEntry:
    """The registry entry that builds ``plant`` (ConfigError naming the fix if none does)."""
    refused = _REFUSED.get((plant.engine, plant.model))
    if refused:
        raise ConfigError(refused)
    for entry in ENGINES:
        if entry.engine == plant.engine and entry.model in (plant.model, ANY_MODEL):
            _refuse_options(entry, plant)
            return entry
    raise ConfigError(
        f"engine {plant.engine!r} is unknown; use {' or '.join(map(repr, engine_names()))}"
    )


def check_plant(plant: PlantConfig) -> None:
    """Refuse, without building anything, a ``plant`` no engine can build: an unknown engine,
    a model its engine refuses, an engine package that is not installed, or a model file that
    is missing, not a readable regular file or not an OpenSim model (ConfigError or
    ModelError, exit status 2). Takes milliseconds where building takes seconds; what only
    building can find (a model without an arm, say) is found by the first worker."""
    entry = find_entry(plant)
    if entry.package and importlib.util.find_spec(entry.package) is None:
        raise ConfigError(f"the {entry.engine} engine is not available; {entry.install}")
    if entry.files and plant.model not in entry.built_in:
        check_osim_file(plant.model)


def _refuse_options(entry: EngineEntry, plant: PlantConfig) -> None:
    """ConfigError, in one line naming the engine and the option, for a plant option
    ``entry``'s engine cannot honour (checked before anything is built or imported)."""
    if not entry.joint_damping and plant.arm.joint_damping != 1.0:
        raise ConfigError(
            f"arm.joint_damping = {plant.arm.joint_damping:g}: the {entry.engine} engine does "
            'not scale joint damping (use [engine] name = "mujoco", or joint_damping = 1)'
        )
    if not entry.fitted_paths and plant.numerics.muscle_paths != "wrapped":
        raise ConfigError(
            f'numerics.muscle_paths = "{plant.numerics.muscle_paths}": the {entry.engine} engine '
            'keeps its own tendon paths (use [engine] name = "opensim", or "wrapped")'
        )


def build_engine(plant: PlantConfig | None = None) -> Engine:
    """A new arm + manipulandum system for ``plant`` (default: MyoArm on MuJoCo)."""
    plant = plant or PlantConfig()
    return find_entry(plant).load()(plant)


class EngineCache:
    """Keeps the last engine built, for a process that measures many conditions.

    Building MyoArm costs ≈ 0.5 s; a worker process holds one cache and reuses the engine while
    the plant configuration is unchanged (a changed one replaces it: one model per process).
    """

    def __init__(self) -> None:
        self._plant: PlantConfig | None = None
        self._engine: Engine | None = None

    def get(self, plant: PlantConfig | None = None) -> Engine:
        """The cached engine for ``plant``, built on first use or when ``plant`` changed."""
        plant = plant or PlantConfig()
        if self._engine is None or plant != self._plant:
            self._engine, self._plant = None, None
            self._engine, self._plant = build_engine(plant), plant
        return self._engine
