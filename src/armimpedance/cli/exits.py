"""How every command ends: normally, or with one line naming the problem and an exit status.

Exit statuses: 0 done (possibly with warnings: some postures or conditions could not be
measured and are listed); 2 bad input — a usage error (no command, unknown command or option,
a value of the wrong type, a missing argument), a configuration, a target or a file that is
not what it should be; 1 a computation that failed; 130 interrupted (Ctrl-C), 143 terminated
(SIGTERM, raised as an interrupt so every atomic write removes its temporary file). No Python
traceback reaches the user, except for an unforeseen error with ``ARMIMPEDANCE_TRACEBACK=1``
set. A closing line says "finished results are kept (…)" only when the command recorded, with
:func:`keep`, results it wrote that stay, and then says how many, where, and the command that
goes on from them.

:class:`ArmImpedanceGroup` is the command group of the app, so the mapping holds however the
app is invoked (the console script, ``python -m armimpedance``, ``typer.testing.CliRunner``).
The usage-error classes are found from typer's own ``BadParameter`` (typer ≥ 0.20 vendors its
click as ``typer._click``; older ones use ``click``), and ``click``'s are matched too. Messages
are printed as plain text, never as rich markup (``[nan]`` stays ``[nan]``), on one line with
control characters escaped (:func:`~armimpedance.errors.one_line`).
"""

from __future__ import annotations

import contextlib
import errno
import os
import signal
import sys
import threading
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import typer
from rich.console import Console
from rich.text import Text
from typer.core import TyperGroup

from armimpedance.errors import ArmImpedanceError, one_line

#: Set to 1 to see the traceback of an unforeseen error (for a bug report).
TRACEBACK_VARIABLE = "ARMIMPEDANCE_TRACEBACK"

console = Console(stderr=True, soft_wrap=True)


def stdout_is_terminal() -> bool:
    """Whether standard output is a terminal (false when it was closed: ``sys.stdout`` None)."""
    return sys.stdout is not None and sys.stdout.isatty()


def tolerant_streams() -> None:
    """Let stdout and stderr write what their encoding cannot hold as escapes (``\xb7``), so an
    ASCII-only locale (``LC_ALL=C``, ``PYTHONIOENCODING=ascii``) never fails a finished
    command on a "·" or "→"; a closed stream (None) stays closed (rich writes nowhere)."""
    for stream in (sys.stdout, sys.stderr):
        reconfigure = getattr(stream, "reconfigure", None)
        if reconfigure is not None:
            with contextlib.suppress(ValueError, OSError):  # one that cannot change: as it is
                reconfigure(errors="backslashreplace")


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where it arrives: the command unwinds as for Ctrl-C."""


class Interrupted(BaseException):
    """A signal ended the command; carried past typer, which turns a KeyboardInterrupt into a
    silent exit 130."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum


#: What the running command wrote that stays whatever ends it (:func:`keep`), by key: a
#: description, the files that must exist for it to be true, and the key it supersedes.
_kept: dict[str, tuple[str, tuple[Path, ...], str | None]] = {}
#: Whether SIGTERM arrived while the command ran: it then ends as terminated, whatever error
#: the interrupted code turned the signal into.
_terminated = False


def keep(what: str, *files: Path, key: str | None = None, supersedes: str | None = None) -> None:
    """Record that the running command has written results that stay (``what``: how many and
    where, and how to go on, for the closing line of an interrupt or an error). Given
    ``files``, it is said only if they all exist by then: called before they are written, so
    a signal between their rename and this call is not told "nothing was written". A later
    call with the same ``key`` (default ``what``) replaces the earlier one (a count that
    grows). ``supersedes``: the key of an entry not said once this one's files all exist
    (the postures of a run, once its results are written from them)."""
    _kept[what if key is None else key] = (what, files, supersedes)


def forget(key: str) -> None:
    """Drop what :func:`keep` recorded under ``key`` (it no longer stays, e.g. a store that
    was folded into the results and removed)."""
    _kept.pop(key, None)


def _kept_suffix() -> str:
    true = {k: v for k, v in _kept.items() if all(f.exists() for f in v[1])}
    dropped = {v[2] for v in true.values()}
    said = [v[0] for k, v in true.items() if k not in dropped]
    return f"finished results are kept ({'; '.join(said)})" if said else ""


def _raise_terminated(signum: int, frame: object) -> None:
    global _terminated
    del frame
    if os.getpid() != _handler_pid:  # a forked worker: die of the signal as it would have
        signal.signal(signum, signal.SIG_DFL)
        os.kill(os.getpid(), signum)
        return
    _terminated = True
    raise Terminated()


_handler_pid = os.getpid()


@contextlib.contextmanager
def _sigterm_as_interrupt():
    """SIGTERM raises :class:`Terminated` while a command runs (main thread only)."""
    global _handler_pid
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    _handler_pid = os.getpid()
    previous = signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def interrupted_line(signum: int = signal.SIGINT) -> str:
    """The one line of a command ended by ``signum``."""
    what = "terminated (SIGTERM)" if signum == signal.SIGTERM else "interrupted"
    return f"{what}; {_kept_suffix() or 'no results were written'}"


def say(prefix: str, style: str, message: object) -> None:
    """Print ``prefix`` (styled) and ``message`` as plain text on one line of stderr."""
    text = Text(prefix, style=style)
    text.append(one_line(message))
    console.print(text, highlight=False)


def warn(message: object) -> None:
    """A warning line: the run goes on."""
    say("warning: ", "yellow", message)


def _classes(name: str) -> tuple[type[BaseException], ...]:
    """The exception classes called ``name`` of typer's click and of click, if installed."""
    found = [c for c in typer.BadParameter.__mro__ if c.__name__ == name]
    if name == "Abort":
        found.append(typer.Abort)
    try:
        import click.exceptions as real
    except ImportError:  # pragma: no cover - click is a dependency of dask
        real = None  # type: ignore[assignment]
    if real is not None and hasattr(real, name):
        found.append(getattr(real, name))
    if not found:  # a typer whose BadParameter does not derive from it: its module, by name
        module = sys.modules[typer.BadParameter.__module__]
        found = [getattr(module, name)] if hasattr(module, name) else []
    return tuple(dict.fromkeys(found))


_USAGE = _classes("UsageError")
_CLICK = _classes("ClickException")
_ABORT = _classes("Abort")


def exit_status(exc: BaseException) -> int:
    """Print the one line for ``exc`` and return the exit status it stands for."""
    if isinstance(exc, SystemExit):
        code = exc.code
        return code if isinstance(code, int) else (0 if code is None else 1)
    if isinstance(exc, typer.Exit):
        return int(exc.exit_code)
    if _terminated and not isinstance(exc, (Interrupted, KeyboardInterrupt)):
        # the signal, raised inside a library that turned it into its own error (the command
        # did not fail: it was stopped)
        exc = Interrupted(signal.SIGTERM)
    if isinstance(exc, ArmImpedanceError):
        say("error: ", "red", f"{exc}; {_kept_suffix()}" if _kept_suffix() else exc)
        return int(exc.exit_code)
    if isinstance(exc, _USAGE):
        say("error: ", "red", _usage_message(exc))
        return 2
    if isinstance(exc, _CLICK):
        say("error: ", "red", exc.format_message())  # type: ignore[attr-defined]
        return int(getattr(exc, "exit_code", 1)) or 1
    if isinstance(exc, (Interrupted, KeyboardInterrupt, *_ABORT)):
        signum = (
            exc.signum
            if isinstance(exc, Interrupted)
            else signal.SIGTERM
            if isinstance(exc, Terminated)
            else signal.SIGINT
        )
        say("", "red", interrupted_line(signum))
        return 128 + signum
    if isinstance(exc, FileExistsError):
        say("error: ", "red", exc)
        return 2
    if isinstance(exc, OSError) and exc.errno == errno.EPIPE:
        return 1  # the reader of our output went away (e.g. `| head`)
    if os.environ.get(TRACEBACK_VARIABLE) == "1":
        raise exc
    if isinstance(exc, OSError):
        where = f" ({exc.filename})" if exc.filename else ""
        kept = f"; {_kept_suffix()}" if _kept_suffix() else ""
        say("error: ", "red", f"{exc.strerror or exc}{where}{kept}")
        return 1
    kept = f"{_kept_suffix()}; " if _kept_suffix() else ""
    say(
        "error: ",
        "red",
        f"unexpected {type(exc).__name__}: {exc} ({kept}set "
        f"{TRACEBACK_VARIABLE}=1 for the traceback and please report it)",
    )
    return 1


def _usage_message(exc: BaseException) -> str:
    ctx = getattr(exc, "ctx", None)
    path = ctx.command_path if ctx is not None else "armimpedance"
    if type(exc).__name__ == "NoArgsIsHelpError":
        commands = ", ".join(sorted(getattr(ctx.command, "commands", {}))) if ctx else ""
        return f"no command given; use one of: {commands} (`{path} --help` describes them)"
    return f"{exc.format_message()} (see `{path} --help`)"  # type: ignore[attr-defined]


class ArmImpedanceGroup(TyperGroup):
    """The app's command group: runs a command and maps whatever ends it (module docstring)."""

    def main(  # type: ignore[override]
        self,
        args: Sequence[str] | None = None,
        prog_name: str | None = None,
        complete_var: str | None = None,
        standalone_mode: bool = True,
        **extra: Any,
    ) -> Any:
        global _terminated
        tolerant_streams()
        _kept.clear()
        _terminated = False
        try:
            with _sigterm_as_interrupt():
                rv = super().main(
                    args=args,
                    prog_name=prog_name,
                    complete_var=complete_var,
                    standalone_mode=False,
                    **extra,
                )
            code = rv if isinstance(rv, int) else 0
        except BaseException as exc:  # the one place where every ending is mapped
            code = exit_status(exc)
        if standalone_mode:
            sys.exit(code)
        return code

    def invoke(self, ctx: Any) -> Any:
        try:
            return super().invoke(ctx)
        except KeyboardInterrupt as exc:
            signum = signal.SIGTERM if isinstance(exc, Terminated) else signal.SIGINT
            raise Interrupted(signum) from exc
