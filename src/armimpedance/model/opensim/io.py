"""Reading a user's ``.osim`` file, and where OpenSim's log goes.

OpenSim has one logger per process. Left alone it prints info messages and, at its first
message, opens ``opensim.log`` in the working directory, where nothing may be written (results
go under ``--out`` only). :func:`configure_logging` quiets it; every builder and the engine call
it before touching OpenSim, never an import. :func:`log_to` sends the log to a file of the
caller's choice (e.g. ``OUT/opensim.log``), and a later :func:`configure_logging` keeps it.
"""

from __future__ import annotations

import os
from pathlib import Path

import opensim as osim
from armimpedance.errors import ModelError
from armimpedance.model.osim_file import check_osim_file, document_version, version_text

__all__ = ["LOG_LEVEL", "configure_logging", "load_model", "log_to"]

#: OpenSim messages below this level (its "Loaded model …" info) are not shown
LOG_LEVEL = "error"


def configure_logging() -> None:
    """Show OpenSim's errors only, and write no ``opensim.log`` in the working directory.

    A log file chosen with :func:`log_to` stays: OpenSim refuses a second file sink (documented
    for ``Logger.addFileSink``), so the null device replaces only OpenSim's default file.
    """
    osim.Logger.setLevelString(LOG_LEVEL)
    osim.Logger.addFileSink(os.devnull)


def log_to(path: str | Path | None) -> None:
    """Send OpenSim's log to ``path`` (e.g. ``OUT/opensim.log``); None: no log file."""
    osim.Logger.removeFileSink()
    if path is not None:
        osim.Logger.addFileSink(str(path))


def load_model(path: str | Path) -> osim.Model:
    """Read a user's ``.osim`` file; a missing file or invalid XML is one clear ModelError
    (:func:`~armimpedance.model.osim_file.check_osim_file`)."""
    p = check_osim_file(path)
    try:
        return osim.Model(str(p))
    except RuntimeError as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else "unknown error"
        version = document_version(p)
        written = (
            f' (a file of OpenSim {version_text(version)}, Version="{version}": re-save it '
            "with an OpenSim 4.x)"
            if version is not None and not version_text(version).startswith("4.")
            else ""
        )
        raise ModelError(
            f"OpenSim {osim.__version__} cannot load {str(p)!r}{written}: {first}"
        ) from exc
