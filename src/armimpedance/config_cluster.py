"""The ``[cluster]`` section: the batch-queue jobs that run a sweep's workers (dask-jobqueue).

Execution only: it changes where the conditions are computed, never their numbers (it is left
out of the sweep id, as ``[run]`` is). docs/sweep.md ("A cluster in one command") shows the
job script these keys produce.
"""

from __future__ import annotations

import re
from typing import Literal

from pydantic import Field, field_validator

from armimpedance.config_sections import _Section

_MEMORY = re.compile(r"\d+(\.\d+)?\s*(B|kB|KB|MB|GB|TB|KiB|MiB|GiB|TiB)")
_WALLTIME = re.compile(r"(\d+-)?\d{1,3}:\d{2}(:\d{2})?")
_PLAIN = re.compile(r"[A-Za-z0-9_.:@+-]{0,128}")


class ClusterSection(_Section):
    kind: Literal["none", "slurm", "pbs"] = Field(
        "none", description="batch system that starts the workers (none: local or --scheduler)"
    )
    jobs: int = Field(1, ge=1, le=10_000, description="batch jobs started, each with `cores`")
    cores: int = Field(1, ge=1, le=1024, description="cores per job (one worker process each)")
    memory: str = Field("4GB", description="memory per job, e.g. 4GB (dask units)")
    walltime: str = Field("01:00:00", description="walltime per job, [D-]HH:MM[:SS]")
    queue: str = Field("", description="partition (SLURM) or queue (PBS); empty: the default")
    account: str = Field("", description="account charged; empty: the default")
    interface: str = Field(
        "", description="network interface the scheduler and workers use, e.g. ib0 (empty: any)"
    )
    job_extra_directives: list[str] = Field(
        default_factory=list, description="extra #SBATCH/#PBS lines, e.g. --qos=short"
    )
    job_script_prologue: list[str] = Field(
        default_factory=list,
        description="shell lines run before the worker starts, e.g. 'source venv/bin/activate'",
    )

    @field_validator("memory")
    @classmethod
    def _memory(cls, v: str) -> str:
        if not _MEMORY.fullmatch(v):
            raise ValueError(f"memory {v[:40]!r} is not an amount such as 4GB or 3500MB")
        return v

    @field_validator("walltime")
    @classmethod
    def _walltime(cls, v: str) -> str:
        if not _WALLTIME.fullmatch(v):
            raise ValueError(f"walltime {v[:40]!r} is not [D-]HH:MM[:SS], e.g. 01:00:00")
        return v

    @field_validator("queue", "account", "interface")
    @classmethod
    def _plain(cls, v: str) -> str:
        if not _PLAIN.fullmatch(v):
            raise ValueError(f"{v[:40]!r} must be letters, digits and _ . : @ + - (≤ 128)")
        return v

    @field_validator("job_extra_directives", "job_script_prologue")
    @classmethod
    def _lines(cls, v: list[str]) -> list[str]:
        for line in v:
            if "\n" in line or "\r" in line or not line.isprintable() or len(line) > 1000:
                raise ValueError(f"{line[:40]!r} must be one printable line (≤ 1000 characters)")
        return v
