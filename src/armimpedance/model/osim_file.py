"""A user's ``.osim`` file checked without OpenSim: it exists, is a readable regular file and
holds an OpenSim model, so that a command refuses a bad ``--model`` before any work (importing
OpenSim alone takes seconds). :func:`armimpedance.model.opensim.io.load_model` checks the same
way before it loads, so both say the same thing; the file checks are those of a config file
(:func:`armimpedance.input_files.read_input_file`).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

from armimpedance.errors import ModelError
from armimpedance.input_files import read_input_file

__all__ = ["check_osim_file", "document_version", "version_text"]


def check_osim_file(path: str | Path) -> Path:
    """``path`` if it is a readable file whose XML is an ``<OpenSimDocument>`` with a
    ``<Model>``; otherwise one :class:`ModelError` (exit status 2) naming the problem."""
    p = Path(path)
    name = repr(str(p))
    data = read_input_file(p, "OpenSim model", ModelError, hint="pass the path of a .osim file")
    try:
        root = ET.fromstring(data)
    except ET.ParseError as exc:
        raise ModelError(f"OpenSim model {name} is not valid XML: {exc}") from exc
    if root.tag != "OpenSimDocument" or root.find("Model") is None:
        raise ModelError(f"{name} is XML but not an OpenSim model (no <OpenSimDocument><Model>)")
    version = root.get("Version")
    if version is not None and not version.strip().isdigit():
        raise ModelError(
            f"OpenSim model {name} declares Version={version[:40]!r}, not a version number "
            '(OpenSim 4.6 writes Version="40600")'
        )
    return p


def document_version(path: str | Path) -> int | None:
    """The ``Version`` an ``.osim`` file declares (OpenSim 4.6 writes 40600), or None."""
    try:
        root = ET.fromstring(Path(path).read_bytes())
    except (OSError, ET.ParseError):
        return None
    version = (root.get("Version") or "").strip()
    return int(version) if version.isdigit() else None


def version_text(version: int) -> str:
    """``40600`` → "4.6" (major·10000 + minor·100 + patch, as OpenSim numbers its files)."""
    major, rest = divmod(version, 10000)
    minor, patch = divmod(rest, 100)
    return f"{major}.{minor}" + (f".{patch}" if patch else "")
