"""How a finished condition reaches the store: written by its worker, or by the client.

``[sweep] store_writes``:

* ``"workers"``: the worker that measured a condition makes its file's bytes, writes them
  atomically to the store (:class:`~armimpedance.sweep.location.ConditionFiles`) and sends
  back only label, size, SHA-256 and times; the client journals those. The workers must reach
  the store: a shared path mounted at the same place, or an object store URL. That is checked
  before any condition runs (:func:`probe_workers`: every worker writes a probe file that the
  client reads back); a worker that cannot is refused in one line.
* ``"client"``: the worker sends the file's bytes back and the client writes them (workers
  that see no shared store).
* ``"auto"`` (default): "workers" if every worker passes the probe, else "client".

Both modes store the same bytes (:func:`~armimpedance.sweep.condition_file.condition_bytes`
on the worker), and in both nothing read from the store is trusted: the size and SHA-256
recorded are checked when a sweep resumes and when it is combined. A worker that cannot write
(the store was lost mid-sweep) marks its condition failed with that reason, so a rerun
computes it; it is never recorded done without its file.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import secrets
import socket
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

from armimpedance.errors import ConfigError
from armimpedance.sweep.condition_file import condition_bytes
from armimpedance.sweep.location import ConditionFiles
from armimpedance.sweep.manifest import CONDITIONS_DIR, relative
from armimpedance.sweep.task import ConditionOutcome

MODES = ("auto", "workers", "client")


@dataclass(frozen=True)
class Sink:
    """Where a worker puts a finished condition: ``files`` and whether it writes them itself
    (``writes``) or sends the bytes back."""

    files: ConditionFiles
    writes: bool


def delivered(fn: Callable[..., ConditionOutcome], sink: Sink, *args: Any) -> ConditionOutcome:
    """Run ``fn(*args)`` on the worker, then store its Dataset as ``sink`` says: the outcome
    keeps no Dataset, only the file's bytes (client writes) or its size and SHA-256."""
    outcome = fn(*args)
    if outcome.status != "done" or outcome.dataset is None:
        return outcome
    data = condition_bytes(outcome.dataset)
    digest = hashlib.sha256(data).hexdigest()
    if not sink.writes:
        return replace(outcome, dataset=None, payload=data, sha256=digest, size=len(data))
    try:
        sink.files.write(relative(outcome.label), data)
    except Exception as exc:  # the store is lost (unmounted, no permission, network)
        error = (
            f"the worker on {socket.gethostname()} (pid {os.getpid()}) could not write to "
            f"the store {sink.files.describe()}: {type(exc).__name__}: {exc}"
        )
        return replace(outcome, status="failed", dataset=None, error=error)
    return replace(outcome, dataset=None, sha256=digest, size=len(data), written=True)


def _probe_write(files: ConditionFiles, name: str, token: bytes) -> str:
    """Run on each worker: write the probe file; "" or why not."""
    try:
        files.write(f"{CONDITIONS_DIR}/{name}", token)
    except Exception as exc:
        return f"{type(exc).__name__}: {exc}"
    return ""


def probe_workers(client: Any, files: ConditionFiles) -> dict[str, str]:
    """Worker address → "" if it wrote a probe file into ``files`` that this process reads
    back with the same bytes, else why not. The probe files (hidden ``.probe-….tmp``) are
    removed."""
    token = secrets.token_hex(16)
    names: dict[str, str] = {}
    results: dict[str, str] = {}
    for address in client.scheduler_info()["workers"]:
        names[address] = f".probe-{secrets.token_hex(6)}.{token[:8]}.tmp"
    for address, name in names.items():
        got = client.run(_probe_write, files, name, token.encode(), workers=[address])
        results[address] = next(iter(got.values()), "the worker did not answer")
    for address, name in names.items():
        rel = f"{CONDITIONS_DIR}/{name}"
        if not results[address]:
            seen = files.read(rel, 64)
            if seen != token.encode():
                results[address] = (
                    "it wrote a probe file that this client does not see there (another "
                    "file system: mount the same store at the same path on every machine)"
                )
        with contextlib.suppress(OSError):
            files.remove(rel)
    return results


def choose_mode(client: Any, files: ConditionFiles, mode: str) -> tuple[bool, str]:
    """Whether the workers write (``mode`` "workers", "client" or "auto", checked by
    :func:`probe_workers`), and a sentence for the user when "auto" chose the client.

    Raises :class:`ConfigError` (one line, exit 2) for "workers" when a worker cannot write
    to the store, naming the worker, the place and what to mount or set.
    """
    if mode not in MODES:
        raise ConfigError(f"[sweep] store_writes {mode!r} is not one of {', '.join(MODES)}")
    if mode == "client":
        return False, ""
    if not client.scheduler_info()["workers"]:
        client.wait_for_workers(1)
    problems = {a: why for a, why in probe_workers(client, files).items() if why}
    if not problems:
        return True, ""
    address, why = next(iter(problems.items()))
    where = files.describe()
    if mode == "workers":
        raise ConfigError(
            f'[sweep] store_writes = "workers": worker {address} cannot write to the store '
            f"{where} ({why}); mount it on every worker at that path or use an object store "
            f'URL in store_url, or set store_writes = "client"'
        )
    return False, (
        f"the workers cannot write to {where} ({len(problems)} of them, e.g. {address}: {why}); "
        "the client writes the condition files"
    )
