"""``armimpedance compare-engines``: one arm on MuJoCo and one on OpenSim, the same postures.

Without ``--model``: the small arm on both engines, same holding floor and protocol. With
``--model FILE.osim``: that file on OpenSim and the default MyoArm on MuJoCo, each configured
as ``armimpedance run`` would (calibrated defaults per arm). Reports each engine's fitted K, B,
M against its own reference, the relative differences between the engines (of the fits and
of the references), and the wall time of each (table, CSV and a figure under ``--out``). The
computation is :mod:`armimpedance.cli.engine_comparison`; what in the two models explains the
differences is :mod:`armimpedance.model.properties` (docs/opensim.md).
"""

from __future__ import annotations

import contextlib
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from armimpedance.cli.engine_comparison import (  # noqa: F401 - the command's public API
    DEFAULT_POSTURES,
    ENGINES,
    EngineComparison,
    compare_engines,
    compare_model,
    comparison_dataset,
    model_configs,
    write_comparison,
    write_page,
)
from armimpedance.errors import ConfigError

if TYPE_CHECKING:
    from armimpedance.measurement import MeasureConfig


def _parse(postures: str) -> tuple[tuple[float, float], ...]:
    """``"x,y;x,y"`` (m) → targets, validated as ``run --postures`` is."""
    from armimpedance.sweep.postures import parse_postures

    return tuple((spec.x, spec.y) for spec in parse_postures(postures))


def _check_options(
    floor: float | None, duration: float | None, directions: int | None, settle: float | None
) -> None:
    if floor is not None and not 0.0 <= floor < 1.0:
        raise ConfigError(f"--floor {floor}: must be in [0, 1)")
    if not (
        (duration is None or 0.1 < duration <= 10)
        and (directions is None or 2 <= directions <= 72)
        and (settle is None or 0 < settle <= 30)
    ):
        raise ConfigError(
            "--duration must be in (0.1, 10] s, --directions in [2, 72], --settle in (0, 30] s"
        )


def _overrides(
    floor: float | None, duration: float | None, directions: int | None, settle: float | None
) -> dict[str, object]:
    """The options given, as the configuration keys they set for both arms (--model)."""
    keys = {
        "hold.activation_floor": floor,
        "protocol.duration": duration,
        "protocol.n_directions": directions,
        "protocol.settle_time": settle,
    }
    return {k: v for k, v in keys.items() if v is not None}


def _properties(cfgs: dict[str, MeasureConfig], model: str) -> str:
    """The two models' properties as Markdown, headed by the file's SHA-256 (printed too)."""
    from rich.console import Console

    from armimpedance.model.properties import mujoco_properties, opensim_properties
    from armimpedance.report.checksums import sha256
    from armimpedance.report.model_table import properties_markdown

    digest = sha256(Path(model))
    Console(stderr=True).print(
        f"{model}: SHA-256 {digest}", markup=False, highlight=False, soft_wrap=True
    )
    first = opensim_properties(model, cfgs["opensim"].plant.body_map)
    second = mujoco_properties(cfgs["mujoco"].plant)
    head = f"OpenSim model `{Path(model).name}`, SHA-256 `{digest}`.\n\n"
    return head + properties_markdown(first, second)


def _table(rows: list[EngineComparison], title: str) -> None:
    from rich.console import Console
    from rich.table import Table

    table = Table(title=title)
    for col in (
        "x, y (m)",
        "K_xx K_yy MuJoCo | OpenSim (N/m)",
        "err vs own ref K/B/M (%) MuJoCo | OpenSim",
        "OpenSim − MuJoCo K/B/M (%)",
        "references OpenSim − MuJoCo K/B/M (%)",
        "time MuJoCo | OpenSim (s)",
    ):
        table.add_column(col)
    for r in rows:
        km, ko = r.fitted["mujoco"]["K"], r.fitted["opensim"]["K"]
        em, eo = r.error["mujoco"], r.error["opensim"]
        table.add_row(
            f"{r.target[0]:.2f}, {r.target[1]:.2f}",
            f"{km[0, 0]:.1f} {km[1, 1]:.1f} | {ko[0, 0]:.1f} {ko[1, 1]:.1f}",
            "/".join(f"{100 * em[n]:.1f}" for n in "KBM")
            + " | "
            + "/".join(f"{100 * eo[n]:.1f}" for n in "KBM"),
            "/".join(f"{100 * r.difference(n):.1f}" for n in "KBM"),
            "/".join(f"{100 * r.reference_difference(n):.1f}" for n in "KBM"),
            f"{r.seconds['mujoco']:.2f} | {r.seconds['opensim']:.2f} "
            f"(×{r.seconds['opensim'] / r.seconds['mujoco']:.0f})",
        )
    Console(width=180).print(table)


def register(app: typer.Typer) -> None:
    """Add the ``compare-engines`` command to ``app``."""

    @app.command("compare-engines")
    def compare_engines_cmd(
        out_dir: Annotated[Path, typer.Option("--out", help="output directory")] = Path("engines"),
        postures: Annotated[str, typer.Option(help='"x,y;x,y" in m')] = ";".join(
            f"{x},{y}" for x, y in DEFAULT_POSTURES
        ),
        model: Annotated[
            str | None,
            typer.Option(
                "--model",
                help="a .osim file: measured on OpenSim against MyoArm on MuJoCo "
                "(default: the small arm on both engines)",
            ),
        ] = None,
        body_map: Annotated[
            str | None,
            typer.Option("--body-map", help='roles → bodies of the --model file, "hand=hand_r"'),
        ] = None,
        floor: Annotated[
            float | None,
            typer.Option(help="activation floor, 1 (default 0.1; with --model each arm's own)"),
        ] = None,
        opensim_muscle: Annotated[
            str | None,
            typer.Option(help="small arm's OpenSim muscle curves: 'mujoco' (default) or 'millard'"),
        ] = None,
        duration: Annotated[
            float | None, typer.Option(help="trial length, s (default 1.2)")
        ] = None,
        directions: Annotated[
            int | None, typer.Option(help="perturbation directions (default 8)")
        ] = None,
        settle: Annotated[
            float | None,
            typer.Option(help="settling time, s (default 3; with --model the configuration's)"),
        ] = None,
        overwrite: Annotated[bool, typer.Option(help="replace an earlier engines.csv")] = False,
    ) -> None:
        """Measure an arm on MuJoCo and one on OpenSim; K, B, M differences and timings.

        A posture that fails on either engine is reported and left out; exit 0 if any posture
        was compared.
        """
        from rich.console import Console

        from armimpedance.cli.exits import warn
        from armimpedance.errors import ArmImpedanceError, ComputationError
        from armimpedance.model.opensim import log_to
        from armimpedance.report.writable import check_output_dir

        _check_options(floor, duration, directions, settle)
        if model is None and body_map is not None:
            raise ConfigError("--body-map applies to a --model file; give --model FILE.osim")
        if model is not None and opensim_muscle is not None:
            raise ConfigError(
                "--opensim-muscle applies to the small arm; a --model file keeps its own muscles"
            )
        if opensim_muscle not in (None, "mujoco", "millard"):
            raise ConfigError(f"--opensim-muscle {opensim_muscle!r}: use 'mujoco' or 'millard'")
        pts = _parse(postures)
        cfgs = None
        if model is not None:  # the file and the body map, checked before any work
            cfgs = model_configs(
                model, body_map=body_map, overrides=_overrides(floor, duration, directions, settle)
            )
        check_output_dir(
            out_dir, files=("engines.csv", "engines.md", "opensim.log"), dirs=("figures",)
        )
        if (out_dir / "engines.csv").exists() and not overwrite:
            raise ConfigError(
                f"{out_dir / 'engines.csv'} exists; pass --overwrite to replace it or choose "
                "another --out"
            )
        codes: list[int] = []

        def failed(target: tuple[float, float], exc: Exception) -> None:
            codes.append(exc.exit_code if isinstance(exc, ArmImpedanceError) else 1)
            warn(f"skipped ({target[0]:g}, {target[1]:g}) m: {type(exc).__name__}: {exc}")

        made = not out_dir.exists()
        log = out_dir / "opensim.log"
        earlier_log = log.exists()

        def discard() -> None:  # "nothing was written": the log this run began goes too
            if not earlier_log:
                log.unlink(missing_ok=True)
            if made:
                with contextlib.suppress(OSError):  # not empty: someone else's files stay
                    out_dir.rmdir()

        out_dir.mkdir(parents=True, exist_ok=True)
        log_to(log)
        try:
            if cfgs is None:
                rows = compare_engines(
                    pts,
                    floor=0.1 if floor is None else floor,
                    opensim_muscle=opensim_muscle or "mujoco",
                    duration=1.2 if duration is None else duration,
                    n_directions=8 if directions is None else directions,
                    settle_time=3.0 if settle is None else settle,
                    on_failure=failed,
                )
            else:
                rows = compare_model(cfgs, pts, on_failure=failed)
        except Exception:  # an engine that cannot be built: nothing was measured
            discard()
            raise
        finally:
            log_to(None)
        if not rows:
            discard()
            error = ConfigError if codes and all(c == 2 for c in codes) else ComputationError
            raise error("no posture could be compared; nothing was written")
        properties = ""
        if cfgs is None:
            title, models = "small arm: fitted K, B, M on both engines", None
        else:
            name = Path(str(model)).name
            title = f"{name} on OpenSim vs MyoArm on MuJoCo: fitted K, B, M"
            models = {eng: Path(cfgs[eng].plant.model).name for eng in ENGINES}
        paths = write_comparison(rows, out_dir, title=title, models=models)
        if cfgs is not None:  # after the measurements are on disk: a failure here loses none
            try:
                properties = _properties(cfgs, str(model))
            except Exception as exc:
                warn(f"the models' properties could not be read ({type(exc).__name__}: {exc})")
        paths.append(write_page(rows, out_dir, title=title, properties=properties))
        _table(rows, title)
        Console(stderr=True).print(
            f"wrote {', '.join(str(p) for p in paths)}", markup=False, soft_wrap=True
        )
