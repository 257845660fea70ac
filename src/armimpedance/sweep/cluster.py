"""Where a sweep's workers come from: a local cluster, a running scheduler, or batch jobs.

* **local** (default): a ``LocalCluster`` of one-thread worker processes on loopback, no
  dashboard (:func:`~armimpedance.sweep.network.local_cluster_kwargs`).
* **a scheduler by address** (``--scheduler tcp://HEAD:8786``): a cluster someone runs.
* **batch jobs** (``--cluster slurm|pbs --jobs N`` or ``[cluster]``): dask-jobqueue submits
  N jobs of ``cores`` one-thread worker processes each, which join a scheduler in this
  process. :func:`job_script` is the script it submits (docs/sweep.md shows one).

In every case a worker that dies mid-task counts against the task (``allowed-failures`` =
``sweep.retries``) and each one-thread worker holds one task at a time (saturation 1.0).
"""

from __future__ import annotations

import logging
import shutil
from typing import Any

from armimpedance.config_cluster import ClusterSection
from armimpedance.errors import ConfigError
from armimpedance.sweep.network import local_cluster_kwargs

#: The batch systems, their dask-jobqueue class and the command that submits a job.
BATCH = {"slurm": ("SLURMCluster", "sbatch"), "pbs": ("PBSCluster", "qsub")}


def scheduler_settings(retries: int) -> dict[str, Any]:
    """dask settings of a sweep's own scheduler (local or batch)."""
    return {
        "distributed.scheduler.allowed-failures": retries,
        "distributed.scheduler.worker-saturation": 1.0,
    }


def local_cluster(n_workers: int, retries: int) -> Any:
    """A ``LocalCluster`` of ``n_workers`` one-thread processes on loopback, no dashboard."""
    import dask
    from dask.distributed import LocalCluster

    with dask.config.set(scheduler_settings(retries)):
        return LocalCluster(
            n_workers=n_workers,
            threads_per_worker=1,
            processes=True,
            # dask's "Compute Failed … Traceback" of a task that raised: the error is
            # recorded per condition instead.
            silence_logs=logging.CRITICAL,
            **local_cluster_kwargs(),
        )


def _jobqueue_class(kind: str) -> Any:
    if kind not in BATCH:
        raise ConfigError(
            f"--cluster {kind[:40]!r} is not a batch system the sweep starts; use one of "
            f"{', '.join(BATCH)} (or --scheduler ADDRESS for any running dask cluster)"
        )
    try:
        import dask_jobqueue
    except ImportError:
        raise ConfigError(
            f"--cluster {kind} needs dask-jobqueue (pip install 'armimpedance[cluster]')"
        ) from None
    return getattr(dask_jobqueue, BATCH[kind][0])


def batch_cluster(section: ClusterSection, retries: int, *, start: bool = True) -> Any:
    """The dask-jobqueue cluster of ``section`` (its scheduler runs in this process, on the
    cluster's network, with no dashboard), scaled to ``section.jobs`` jobs if ``start``.

    Raises :class:`ConfigError` (one line) for an unknown kind, or when ``start`` and the
    batch system's submit command (``sbatch``, ``qsub``) is not on PATH.
    """
    import dask

    cls = _jobqueue_class(section.kind)
    submit = BATCH[section.kind][1]
    if start and shutil.which(submit) is None:
        raise ConfigError(
            f"--cluster {section.kind}: {submit} is not on PATH; start the sweep on a login "
            f"node of the {section.kind.upper()} cluster (or use --scheduler ADDRESS)"
        )
    kwargs: dict[str, Any] = {
        "cores": section.cores,
        "processes": section.cores,  # one-thread worker processes, one per core
        "memory": section.memory,
        "walltime": section.walltime,
        "job_extra_directives": list(section.job_extra_directives),
        "job_script_prologue": list(section.job_script_prologue),
        # no dashboard pages, and the scheduler's HTTP server (health, metrics) on loopback
        "scheduler_options": {"dashboard": False, "dashboard_address": "127.0.0.1:0"},
        "silence_logs": "critical",
    }
    for key in ("queue", "account", "interface"):
        if getattr(section, key):
            kwargs[key] = getattr(section, key)
    with dask.config.set(scheduler_settings(retries)):
        cluster = cls(**kwargs)
    if start:
        cluster.scale(jobs=section.jobs)
    return cluster


def job_script(section: ClusterSection) -> str:
    """The job script dask-jobqueue submits for ``section`` (made without submitting it; the
    scheduler address in it is that of a scheduler started and closed for the purpose)."""
    cluster = batch_cluster(section, 0, start=False)
    try:
        return str(cluster.job_script())
    finally:
        cluster.close()
