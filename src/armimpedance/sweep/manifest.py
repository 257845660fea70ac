"""The sweep manifest: its file names, its expected shape, and the sweep's identity.

``DIR/manifest.json`` lists the sweep id, the configuration the numbers depend on, and every
condition with its status; ``DIR/journal.jsonl`` holds one :class:`_Record` per condition
that ended since the manifest was last written (:mod:`armimpedance.sweep.store`). Nothing read
from a sweep directory is trusted: :func:`validated_manifest` refuses, in one line, a manifest
that does not have the expected shape or names files outside ``conditions/``.
"""

from __future__ import annotations

import hashlib
import json
import re
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, ValidationError

from armimpedance.config import Config
from armimpedance.errors import StoreError
from armimpedance.input_files import read_input_file

MANIFEST = "manifest.json"
JOURNAL = "journal.jsonl"
CONFIG = "config.toml"
CONDITIONS_DIR = "conditions"
FORMAT = "armimpedance-sweep/1"

#: Statuses a condition can have in the manifest. "done" and "skipped" are final (a rerun
#: leaves them); "pending" and "failed" are (re)run.
FINAL = ("done", "skipped")
STATUSES = ("pending", "done", "skipped", "failed")
#: Largest manifest or journal read, bytes (≈ 300 B per condition: 10⁶ conditions fit).
MAX_MANIFEST_BYTES = 512 * 2**20
#: What a condition label in a manifest may be (one path component, no leading dot).
_LABEL = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,199}")

#: Keys that decide how a sweep is executed, not its numbers; they may change between runs.
#: ``[human]`` only chooses what the results are compared with (and came after sweeps were
#: stored).
_EXECUTION_KEYS: dict[str, Any] = {
    "run": True,
    "human": True,
    "sweep": {
        "retries",
        "task_unit",
        "conditions_per_task",
        "max_conditions",
        "connect_timeout",
        "worker_wait",
        "store_writes",
        "store_url",
    },
    "cluster": True,
}


#: Keys added after sweeps were stored, left out of the identity at these defaults (which change
#: no number), so that a sweep started before them still resumes.
_LATER_DEFAULTS: dict[str, dict[str, Any]] = {
    "hold": {"hand_force": [0.0, 0.0]},
    "sweep": {"hand_force": [[0.0, 0.0]]},
}


def sweep_identity(cfg: Config) -> dict[str, Any]:
    """The part of ``cfg`` the numbers depend on, as JSON-ready data."""
    ident = cfg.model_dump(mode="json", exclude=_EXECUTION_KEYS)
    for section, keys in _LATER_DEFAULTS.items():
        for key, default in keys.items():
            if ident.get(section, {}).get(key) == default:
                del ident[section][key]
    return ident


def sweep_id(cfg: Config) -> str:
    """A short hash (16 hex digits) of :func:`sweep_identity`."""
    return identity_id(sweep_identity(cfg))


def identity_id(identity: dict[str, Any]) -> str:
    """A short hash (16 hex digits) of an identity (JSON-ready data)."""
    text = json.dumps(identity, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]


def differences(a: Any, b: Any, prefix: str = "") -> list[str]:
    if isinstance(a, dict) and isinstance(b, dict):
        out = []
        for key in sorted(set(a) | set(b)):
            out += differences(a.get(key), b.get(key), f"{prefix}{key}.")
        return out
    return [] if a == b else [prefix.rstrip(".")]


# ---------------------------------------------------------------------- the manifest's shape
class _Strict(BaseModel):
    model_config = ConfigDict(extra="allow", strict=True, allow_inf_nan=False)


class _Entry(_Strict):
    label: str
    status: Literal["pending", "done", "skipped", "failed"]
    error: str = ""
    file: str | None = None
    bytes: int | None = None
    sha256: str | None = None
    seconds: float = 0.0
    cpu_seconds: float = 0.0


class _Manifest(_Strict):
    format: Literal["armimpedance-sweep/1"]
    sweep_id: str
    created: str
    config: dict[str, Any]
    order: list[str]
    conditions: dict[str, _Entry]


class _Record(_Entry):
    """One journal line: a condition's new status and fields."""


def read_json_bytes(path: Path, limit: int = MAX_MANIFEST_BYTES) -> bytes:
    """The bytes of the manifest or journal at ``path`` (a regular file of at most
    ``limit`` bytes), else :class:`StoreError`."""
    hint = "the sweep directory was altered"
    return read_input_file(
        path, f"sweep {path.stem}", StoreError, hint=hint, limit=limit, links=False
    )


def validated_manifest(path: Path, limit: int = MAX_MANIFEST_BYTES) -> dict[str, Any]:
    """The manifest at ``path`` as data, refused in one line unless it has the expected shape."""
    try:
        data = json.loads(read_json_bytes(path, limit).decode("utf-8"))
    except (OSError, ValueError, RecursionError) as exc:
        raise StoreError(f"{path} is not a readable sweep manifest: {exc}") from exc
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise StoreError(f"{path} is not an {FORMAT} manifest")
    try:
        _Manifest.model_validate(data)
    except ValidationError as exc:
        first = exc.errors()[0]
        where = ".".join(str(p) for p in first["loc"])
        raise StoreError(
            f"{path} is not an {FORMAT} manifest of the expected shape ({where}: {first['msg']}); "
            "restore it, or start the sweep in a new --out directory"
        ) from None
    conditions = data["conditions"]
    for label, entry in conditions.items():
        if not _LABEL.fullmatch(label) or entry["label"] != label:
            raise StoreError(
                f"{path}: condition label {label[:80]!r} is not a label the sweep makes"
            )
        if entry.get("file") is not None and entry["file"] != relative(label):
            raise StoreError(
                f"{path}: the file of {label} is {entry['file'][:120]!r}, not "
                f"{relative(label)!r} (a manifest never names files outside {CONDITIONS_DIR}/); "
                "restore the manifest or start the sweep in a new --out directory"
            )
    if set(data["order"]) != set(conditions) or len(data["order"]) != len(conditions):
        raise StoreError(f"{path}: 'order' does not list each condition once")
    return data


def manifest_text(manifest: dict[str, Any], cache: dict[str, tuple[dict[str, Any], str]]) -> str:
    """The manifest's JSON text: one line per key and per condition. Written by hand because
    json's C encoder serves no indent (the pure-Python one made the rewrites most of the
    client's CPU per condition); a condition's line is taken from ``cache`` (label → (entry,
    line), updated here) unless its entry changed since."""

    def line(key: str, value: Any) -> str:
        return f"{json.dumps(key)}: {json.dumps(value, separators=(',', ':'))}"

    rows = []
    for label, entry in manifest["conditions"].items():
        cached = cache.get(label)
        if cached is None or cached[0] != entry:
            cached = cache[label] = (dict(entry), line(label, entry))
        rows.append(cached[1])
    head = [line(k, v) for k, v in manifest.items() if k != "conditions"]
    return "{\n" + ",\n".join(head) + ',\n"conditions": {\n' + ",\n".join(rows) + "\n}\n}\n"


def relative(label: str) -> str:
    """The path of condition ``label``'s file, relative to the sweep directory."""
    return f"{CONDITIONS_DIR}/{label}.nc"
