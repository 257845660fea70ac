"""Whether a finished condition's stored file is still the one recorded (size, SHA-256).

Checked when a sweep resumes (:meth:`~armimpedance.sweep.store.SweepStore.todo`): a local file
by its stat and then its hash (re-hashed only when its stat changes), an object store's by
reading it whole. Nothing in the store is trusted unchecked (docs/reliability.md, class 4d).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from armimpedance.report.checksums import sha256
from armimpedance.sweep.condition_file import MAX_CONDITION_BYTES, check_condition_bytes
from armimpedance.sweep.location import ConditionFiles


@dataclass(frozen=True)
class Seen:
    """A file found sound: the stat it had (re-hashed only if that changes)."""

    size: int
    mtime_ns: int
    inode: int


def verify_file(
    files: ConditionFiles, rel: str, entry: dict[str, Any], seen: dict[str, Seen], label: str
) -> str:
    """ "" if the file ``rel`` in ``files`` is the one manifest ``entry`` recorded, else what
    is wrong; ``seen``: label → the stat of files found sound (updated here)."""
    if not files.local:  # an object store: its bytes are read and checked
        data = files.read(rel, MAX_CONDITION_BYTES)
        if data is None:
            return "its file is missing"
        return check_condition_bytes(data, entry, parse=False)
    path = files.local_path(rel)
    try:
        st = path.lstat()
    except FileNotFoundError:
        return "its file is missing"
    if not path.is_file() or path.is_symlink():
        return "its file is not a regular file (a link or a directory)"
    if entry.get("bytes") is not None and st.st_size != entry["bytes"]:
        return f"its file has {st.st_size} bytes, not the {entry['bytes']} written (truncated?)"
    stat = Seen(st.st_size, st.st_mtime_ns, st.st_ino)
    if seen.get(label) == stat:
        return ""
    digest = sha256(path)
    if entry.get("sha256") is None:  # a store from before checksums: adopted as it is
        entry["sha256"] = digest
    elif digest != entry["sha256"]:
        return "its file changed after it was written (SHA-256 differs)"
    seen[label] = stat
    return ""
