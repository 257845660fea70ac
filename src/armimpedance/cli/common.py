"""What the commands share: the engine options, loading the config, workers, progress bars."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

from armimpedance.cli.exits import console, stdout_is_terminal
from armimpedance.errors import ConfigError

if TYPE_CHECKING:
    from armimpedance.config import Config

#: Standard output of the commands; tables stay readable when it is a file or a pipe (rich
#: would assume 80 columns).
out = Console(width=None if stdout_is_terminal() else 140)


def _progress() -> Progress:
    """A progress bar with count, the last item done and the time remaining (on stderr)."""
    return Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[last]}", markup=False),
        TimeRemainingColumn(),
        console=console,
    )


def posture_time(seconds: float, cpu_seconds: float) -> str:
    """A posture's wall and CPU time (s) as the progress lines show them."""
    return f"{seconds:.1f} s (CPU {cpu_seconds:.1f} s)"


EngineOption = Annotated[
    str | None, typer.Option("--engine", help='"mujoco" or "opensim" (overrides [engine] name)')
]
ModelOption = Annotated[
    str | None,
    typer.Option("--model", help="myo-sim model name, or a .osim path (overrides [engine] model)"),
]
BodyMapOption = Annotated[
    str | None,
    typer.Option("--body-map", help='roles → bodies of a .osim, e.g. "hand=hand_r,humerus=hum"'),
]


def _load(
    config_file: Path | None,
    engine: str | None,
    model: str | None,
    body_map: str | None,
    extra: dict[str, object] | None = None,
) -> Config:
    """The config file with the command line's engine options (and ``extra``, dotted keys
    such as ``"protocol.duration"``) applied, validated together.

    The engine and model are checked here, before any work, without building the engine
    (:func:`~armimpedance.model.registry.check_plant`: a missing ``--model`` file is refused in
    milliseconds, not after OpenSim has been imported).
    """
    from armimpedance.config import load_config
    from armimpedance.hold.muscle_stiffness import spring_needs
    from armimpedance.model.engine import refuse_missing
    from armimpedance.model.registry import check_plant, find_entry

    overrides: dict[str, object] = dict(extra or {})
    if engine is not None:
        overrides["engine.name"] = engine
    if model is not None:
        overrides["engine.model"] = model
    if body_map is not None:
        pairs = {}
        for item in (p.strip() for p in body_map.split(",")):
            role, sep, body = (t.strip() for t in item.partition("="))
            if not (sep and role and body):
                raise ConfigError(
                    f"--body-map item {item!r} is not role=body; write e.g. "
                    "--body-map hand=hand_r,humerus=humerus_r"
                )
            pairs[role] = body
        overrides["engine.body_map"] = pairs
    cfg = load_config(config_file, overrides=overrides or None)
    needs = spring_needs(cfg.measure_config().muscle_stiffness)
    if needs:  # imports the engine's module only if springs are asked for
        refuse_missing(find_entry(cfg.measure_config().plant).load(), needs)
    check_plant(cfg.measure_config().plant)
    return cfg


#: Most local worker processes a command starts (as ``[run] workers``).
MAX_WORKERS = 256


def _check_workers(n: int) -> None:
    if not 0 <= n <= MAX_WORKERS:
        raise ConfigError(
            f"--workers {n}: must be in [0, {MAX_WORKERS}] (0 = one per core; a larger cluster "
            "is reached with --scheduler)"
        )
