"""The computation behind ``armimpedance compare-engines``: one arm per engine at the same
postures, each fitted against its own reference, and the files written.

Two pairs are compared. Without ``--model``, the project's small arm on MuJoCo and on OpenSim
(same physics; :func:`compare_engines`). With ``--model FILE.osim``, the user's file on
OpenSim and the default MyoArm on MuJoCo (:func:`compare_model`), each configured as
``armimpedance run`` configures it (:func:`armimpedance.cli.common._load`, so each arm's
calibrated defaults, :mod:`armimpedance.model.calibration`). The column order of the engines
is :data:`ENGINES`.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    import xarray as xr

    from armimpedance.measurement import MeasureConfig
    from armimpedance.model.engine import Engine
    from armimpedance.model.params import PlantConfig

DEFAULT_POSTURES = ((0.23, 0.33), (0.13, 0.33), (0.33, 0.33), (0.23, 0.43))
#: The engines compared, in column order.
ENGINES = ("mujoco", "opensim")
#: MuJoCo's arm when a .osim file is compared: the default MyoArm (derived from MoBL-ARMS).
MYOARM = "myoarm_r"

Failure = Callable[[tuple[float, float], Exception], None]


@dataclass(frozen=True)
class EngineComparison:
    """One posture on both engines: fitted matrices (N/m, N·s/m, kg), references, errors, s."""

    target: tuple[float, float]
    fitted: dict[str, dict[str, np.ndarray]]  # engine → {"K", "B", "M"}
    reference: dict[str, dict[str, np.ndarray]]
    error: dict[str, dict[str, float]]  # engine → relative error vs its own reference
    seconds: dict[str, float]

    def difference(self, name: str) -> float:
        """‖OpenSim − MuJoCo‖_F / ‖MuJoCo‖_F of the fitted ``name`` (K, B or M)."""
        mj, os_ = self.fitted["mujoco"][name], self.fitted["opensim"][name]
        return float(np.linalg.norm(os_ - mj) / np.linalg.norm(mj))

    def reference_difference(self, name: str) -> float:
        """‖OpenSim − MuJoCo‖_F / ‖MuJoCo‖_F of the references of ``name``: the models'
        difference, without either fit's error."""
        mj, os_ = self.reference["mujoco"][name], self.reference["opensim"][name]
        return float(np.linalg.norm(os_ - mj) / np.linalg.norm(mj))


def compare_engines(
    postures: tuple[tuple[float, float], ...] = DEFAULT_POSTURES,
    *,
    floor: float = 0.1,
    duration: float = 1.2,
    n_directions: int = 8,
    settle_time: float = 3.0,
    opensim_muscle: str = "mujoco",
    on_failure: Failure | None = None,
) -> list[EngineComparison]:
    """Measure ``postures`` (task frame, m) on the small arm in both engines.

    ``opensim_muscle``: "mujoco" gives the OpenSim arm MuJoCo's muscle curves (same physics);
    "millard" keeps Millard's default curves (shows what the muscle model alone changes).
    ``on_failure(target, exc)``: given, a posture that raises on either engine is reported to
    it and left out, and the others are compared; without it the exception propagates.
    """
    from armimpedance.measurement import Holding, MeasureConfig
    from armimpedance.model.arms.small_arm import SMALL_ARM_MODEL
    from armimpedance.model.params import PlantConfig
    from armimpedance.perturb import PerturbationProtocol

    protocol = PerturbationProtocol(
        duration=duration, n_directions=n_directions, settle_time=settle_time
    )
    plants = {
        "mujoco": PlantConfig(model=SMALL_ARM_MODEL),
        "opensim": PlantConfig(engine="opensim", model=SMALL_ARM_MODEL),
    }
    cfgs = {
        name: MeasureConfig(plant=plant, hold=Holding(floor), protocol=protocol)
        for name, plant in plants.items()
    }
    engines = {name: _build(plant, opensim_muscle) for name, plant in plants.items()}
    return measure_pairs(postures, cfgs, engines, on_failure)


def model_configs(
    model: str | Path,
    *,
    body_map: str | None = None,
    overrides: Mapping[str, object] | None = None,
) -> dict[str, MeasureConfig]:
    """Each engine's measurement configuration for ``compare-engines --model``: the ``.osim``
    ``model`` on OpenSim and MyoArm on MuJoCo, each as ``armimpedance run`` would configure it
    (the arm's calibrated defaults fill what ``overrides`` leaves unset; dotted keys such as
    ``"protocol.duration"`` apply to both). The file, the body map and the engines are checked
    here without building anything (ConfigError / ModelError, exit status 2)."""
    from armimpedance.cli.common import _load

    extra = dict(overrides or {})
    return {
        # OpenSim first: a bad file is named before MuJoCo is looked at
        "opensim": _load(None, "opensim", str(model), body_map, extra).measure_config(),
        "mujoco": _load(None, "mujoco", MYOARM, None, extra).measure_config(),
    }


def compare_model(
    cfgs: Mapping[str, MeasureConfig],
    postures: tuple[tuple[float, float], ...] = DEFAULT_POSTURES,
    *,
    on_failure: Failure | None = None,
) -> list[EngineComparison]:
    """Measure ``postures`` (m) with the configurations of :func:`model_configs`: the user's
    ``.osim`` on OpenSim, MyoArm on MuJoCo. Engines are built once, OpenSim's first (a model
    lacking a role fails before any posture); ``on_failure`` as :func:`compare_engines`."""
    from armimpedance.model.registry import build_engine

    engines = {name: build_engine(cfgs[name].plant) for name in ("opensim", "mujoco")}
    return measure_pairs(postures, cfgs, engines, on_failure)


def measure_pairs(
    postures: tuple[tuple[float, float], ...],
    cfgs: Mapping[str, MeasureConfig],
    engines: Mapping[str, Engine],
    on_failure: Failure | None = None,
) -> list[EngineComparison]:
    """Each posture measured on every engine of :data:`ENGINES` with its configuration."""
    from armimpedance.measurement import measure

    out = []
    for x, y in postures:
        fitted, ref, err, secs = {}, {}, {}, {}
        try:
            for name in ENGINES:
                t0 = time.perf_counter()
                res = measure(x, y, cfgs[name], engine=engines[name])
                secs[name] = time.perf_counter() - t0
                fitted[name] = {"K": res.K, "B": res.B, "M": res.M}
                r = res.reference
                ref[name] = {"K": r.K, "B": r.B, "M": r.M}
                err[name] = res.relative_errors()
        except Exception as exc:
            if on_failure is None:
                raise
            on_failure((x, y), exc)
            continue
        out.append(EngineComparison((x, y), fitted, ref, err, secs))
    return out


def _build(plant: PlantConfig, opensim_muscle: str) -> Engine:
    """The registry's engine for ``plant``; OpenSim's small arm with ``opensim_muscle`` curves."""
    from armimpedance.model.registry import build_engine, find_entry

    if plant.engine == "opensim" and opensim_muscle != "mujoco":
        # The registry's class, given the one option PlantConfig does not carry.
        factory: Any = find_entry(plant).load()
        engine: Engine = factory(plant, small_arm_muscle=opensim_muscle)
        return engine
    return build_engine(plant)


def comparison_dataset(
    rows: list[EngineComparison], models: Mapping[str, str] | None = None
) -> xr.Dataset:
    """The comparison as a Dataset along ``condition`` (one posture each): targets (m), each
    engine's fitted matrices and references, relative errors against its own reference and
    seconds, and the engines' relative differences of the fits (``diff_*``) and of the
    references (``ref_diff_*``). ``models`` (engine → model name): given, a ``{engine}_model``
    column names each engine's arm."""
    import xarray as xr

    mats = ("condition", "row", "col")
    data: dict[str, tuple[tuple[str, ...], np.ndarray]] = {
        "x": (("condition",), np.array([r.target[0] for r in rows])),
        "y": (("condition",), np.array([r.target[1] for r in rows])),
    }
    for eng in ENGINES:
        for n in "KBM":
            data[f"{eng}_{n}"] = (mats, np.stack([r.fitted[eng][n] for r in rows]))
        for n in "KBM":
            data[f"{eng}_err_{n}"] = (("condition",), np.array([r.error[eng][n] for r in rows]))
        data[f"{eng}_seconds"] = (("condition",), np.array([r.seconds[eng] for r in rows]))
    for n in "KBM":
        data[f"diff_{n}"] = (("condition",), np.array([r.difference(n) for r in rows]))
    for eng in ENGINES:
        for n in "KBM":
            data[f"{eng}_ref_{n}"] = (mats, np.stack([r.reference[eng][n] for r in rows]))
    for n in "KBM":
        data[f"ref_diff_{n}"] = (
            ("condition",),
            np.array([r.reference_difference(n) for r in rows]),
        )
    labels = [f"p{i + 1:02d}" for i in range(len(rows))]
    coords: dict[str, Any] = {"condition": labels, "row": ["x", "y"], "col": ["x", "y"]}
    for eng, name in (models or {}).items():
        coords[f"{eng}_model"] = ("condition", np.array([name] * len(rows)))
    return xr.Dataset(data, coords=coords)


def write_comparison(
    rows: list[EngineComparison],
    out: Path,
    *,
    title: str = "small arm: MuJoCo vs OpenSim",
    models: Mapping[str, str] | None = None,
) -> list[Path]:
    """``engines.csv`` (the flat view of :func:`comparison_dataset` with ``models``) and
    ``figures/engines.png`` under ``out``, each written atomically; returns the paths."""
    from matplotlib.figure import Figure

    from armimpedance.report.atomic import staged
    from armimpedance.report.table import flat_columns, write_csv
    from armimpedance.report.writable import output_subdir

    out.mkdir(parents=True, exist_ok=True)
    csv_path = out / "engines.csv"
    with staged(csv_path) as tmp:
        write_csv(flat_columns(comparison_dataset(rows, models)), tmp)
    fig_dir = output_subdir(out, "figures")
    fig = Figure(figsize=(12, 3.6), layout="constrained")
    axes = fig.subplots(1, 3)
    labels = [f"({x:.2f}, {y:.2f})" for x, y in (r.target for r in rows)]
    xs = np.arange(len(rows))
    for ax, name, unit in zip(axes, "KBM", ("N/m", "N·s/m", "kg"), strict=True):
        for k, (eng, shift) in enumerate(zip(ENGINES, (-0.2, 0.2), strict=True)):
            vals = [np.trace(r.fitted[eng][name]) / 2 for r in rows]
            refs = [np.trace(r.reference[eng][name]) / 2 for r in rows]
            ax.bar(xs + shift, vals, width=0.38, label=f"{eng} fitted", color=f"C{k}")
            ax.plot(xs + shift, refs, "k_", markersize=14, label="own reference" if k else None)
        ax.set_xticks(xs, labels, rotation=30, fontsize=7)
        ax.set_title(f"mean diagonal of {name} ({unit})")
    axes[0].legend(fontsize=7)
    fig.suptitle(title)
    fig_path = fig_dir / "engines.png"
    with staged(fig_path) as tmp:
        fig.savefig(tmp, format="png", dpi=120)
    return [csv_path, fig_path]


def write_page(
    rows: list[EngineComparison], out: Path, *, title: str, properties: str = ""
) -> Path:
    """``engines.md`` under ``out``: the figure, the per-posture table (each engine's fitted
    K, B, M against its own reference, the engines' differences) and ``properties`` (Markdown,
    :func:`armimpedance.report.model_table.properties_markdown`), written atomically."""
    from armimpedance.report.atomic import staged

    lines = [f"# {title}", "", "![K, B, M on both engines](figures/engines.png)", ""]
    lines += [
        "| x, y (m) | err vs own reference K/B/M, MuJoCo (%) | same, OpenSim (%) "
        "| fits OpenSim − MuJoCo K/B/M (%) | references OpenSim − MuJoCo K/B/M (%) "
        "| wall MuJoCo / OpenSim (s) |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:

        def pct(vals: list[float]) -> str:
            return " / ".join(f"{100 * v:.1f}" for v in vals)

        lines.append(
            f"| {r.target[0]:.2f}, {r.target[1]:.2f} "
            f"| {pct([r.error['mujoco'][n] for n in 'KBM'])} "
            f"| {pct([r.error['opensim'][n] for n in 'KBM'])} "
            f"| {pct([r.difference(n) for n in 'KBM'])} "
            f"| {pct([r.reference_difference(n) for n in 'KBM'])} "
            f"| {r.seconds['mujoco']:.1f} / {r.seconds['opensim']:.1f} |"
        )
    lines += [
        "",
        "Differences are ‖OpenSim − MuJoCo‖_F / ‖MuJoCo‖_F; every matrix is in engines.csv.",
        "",
    ]
    path = out / "engines.md"
    with staged(path) as tmp:
        tmp.write_text("\n".join(lines) + ("\n" + properties if properties else ""))
    return path
