"""Workers from batch jobs (dask-jobqueue) and by address, and who writes the store on them
(issue 24): the job script a ``[cluster]`` section gives, the refusals of the command line,
and sweeps on a loopback scheduler with several worker processes (the shared cluster of
tests/sweep/conftest.py) in both store modes."""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import pytest
from tests.sweep.fake_conditions import fake_task
from typer.testing import CliRunner

from armimpedance.cli import app
from armimpedance.config import load_config
from armimpedance.config_cluster import ClusterSection
from armimpedance.errors import ConfigError
from armimpedance.sweep import Sweep
from armimpedance.sweep import cluster as cluster_module
from armimpedance.sweep.cluster import batch_cluster, job_script
from armimpedance.sweep.manifest import relative

POINTS = [[0.1 + 0.01 * i, 0.3] for i in range(12)]


def _cfg(**sweep: object):  # type: ignore[no-untyped-def]
    over: dict[str, object] = {"sweep.grid": {"kind": "points", "points": POINTS}}
    over.update({f"sweep.{k}": v for k, v in sweep.items()})
    return load_config(overrides=over)


# ---------------------------------------------------------------- the job script
def test_the_slurm_job_script_follows_the_cluster_section(tmp_path: Path) -> None:
    (tmp_path / "c.toml").write_text(
        "[cluster]\n"
        'kind = "slurm"\njobs = 3\ncores = 4\nmemory = "8GB"\nwalltime = "02:00:00"\n'
        'queue = "short"\naccount = "lab"\njob_extra_directives = ["--qos=normal"]\n'
        'job_script_prologue = ["source /home/me/venv/bin/activate"]\n'
    )
    section = load_config(tmp_path / "c.toml").cluster
    script = job_script(section)
    for line in (
        "#SBATCH -p short",
        "#SBATCH -A lab",
        "#SBATCH --cpus-per-task=4",
        "#SBATCH --mem=8G",
        "#SBATCH -t 02:00:00",
        "#SBATCH --qos=normal",
        "source /home/me/venv/bin/activate",
    ):
        assert line in script.splitlines(), (line, script)
    assert "--nthreads 1" in script and "--nworkers 4" in script  # one-thread processes


def test_the_pbs_job_script() -> None:
    script = job_script(ClusterSection(kind="pbs", cores=2, memory="4GB", queue="workq"))
    assert "#PBS -q workq" in script and "ncpus=2" in script and "--nworkers 2" in script


@pytest.mark.parametrize(
    ("key", "value", "needle"),
    [
        ("kind", "lsf", "Input should be 'none', 'slurm' or 'pbs'"),
        ("memory", "lots", "is not an amount"),
        ("walltime", "1 hour", "is not [D-]HH:MM[:SS]"),
        ("queue", "a;rm -rf", "must be letters"),
        ("job_script_prologue", ["a\nb"], "must be one printable line"),
    ],
)
def test_a_cluster_section_is_checked(key: str, value: object, needle: str) -> None:
    with pytest.raises(ConfigError, match=needle.replace("[", r"\[").replace("]", r"\]")):
        load_config(overrides={f"cluster.{key}": value})


def test_a_batch_system_that_is_not_installed_is_refused_in_one_line(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setattr(cluster_module.shutil, "which", lambda name: None)
    with pytest.raises(ConfigError, match="sbatch is not on PATH"):
        batch_cluster(ClusterSection(kind="slurm"), 1)


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--cluster", "lsf"], "--cluster 'lsf' is not one of slurm, pbs"),
        (["--cluster", "slurm", "--scheduler", "tcp://h:1"], "drop one of the two"),
        (["--jobs", "3"], "--jobs needs --cluster"),
        (["--cluster", "slurm", "--jobs", "0"], "--jobs 0 is not in"),
        (["--cluster", "pbs"], "qsub is not on PATH"),
        (["--workers", "2", "--config-cluster"], "starts the workers as batch jobs: drop"),
    ],
)
def test_the_command_line_refuses_a_cluster_it_cannot_start(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, args: list[str], needle: str
) -> None:
    monkeypatch.setenv("PATH", str(tmp_path))  # no sbatch, no qsub
    text = '[sweep.grid]\nkind = "points"\npoints = [[0.23, 0.33]]\n[engine]\nmodel = "small_arm"\n'
    if "--config-cluster" in args:  # the kind from the config, not the command line
        args = [a for a in args if a != "--config-cluster"]
        text += '[cluster]\nkind = "slurm"\n'
    (tmp_path / "c.toml").write_text(text)
    result = CliRunner().invoke(
        app, ["sweep", str(tmp_path / "c.toml"), "--out", str(tmp_path / "out"), *args]
    )
    assert result.exit_code == 2, result.output
    assert needle in result.stderr and "Traceback" not in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists()


# ---------------------------------------------------------------- a scheduler by address
def _files(out: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted((out / "conditions").glob("*.nc"))}


@pytest.mark.slow
def test_both_store_modes_on_a_loopback_scheduler_give_the_same_bits(
    tmp_path: Path, cluster: str
) -> None:
    stored = {}
    for mode in ("workers", "client"):
        with Sweep(_cfg(store_writes=mode, task_unit="condition"), tmp_path / mode) as plan:
            plan.run(scheduler=cluster, task=fake_task(), combine=False)
            assert plan.store_writes == mode
            assert plan.store.counts() == {"done": len(POINTS)}  # type: ignore[union-attr]
        stored[mode] = _files(tmp_path / mode)
    assert stored["workers"] == stored["client"] and len(stored["workers"]) == len(POINTS)
    again = Sweep(_cfg(), tmp_path / "workers")
    assert again.todo == []  # every file verified (size, SHA-256) on resume


@pytest.mark.slow
def test_a_store_the_workers_do_not_share_is_found_before_any_condition(
    tmp_path: Path, cluster: str
) -> None:
    url = f"memory://armimpedance-{os.getpid()}-{tmp_path.name}"  # each process its own
    with pytest.raises(ConfigError, match='store_writes = "workers": worker tcp://'):
        Sweep(_cfg(store_url=url, store_writes="workers"), tmp_path / "a").run(
            scheduler=cluster, task=fake_task()
        )
    manifest = json.loads((tmp_path / "a" / "manifest.json").read_text())
    assert {c["status"] for c in manifest["conditions"].values()} == {"pending"}
    with Sweep(_cfg(store_url=url), tmp_path / "b") as plan:  # auto: the client writes
        ds = plan.run(scheduler=cluster, task=fake_task())
        assert plan.store_writes == "client" and ds is not None
        assert any("the client writes the condition files" in n for n in plan.notes)
        assert plan.store.counts() == {"done": len(POINTS)}  # type: ignore[union-attr]


@pytest.mark.slow
def test_a_worker_that_loses_the_store_fails_its_conditions_and_a_rerun_computes_them(
    tmp_path: Path, cluster: str
) -> None:
    shared = tmp_path / "shared"
    cfg = _cfg(store_url=str(shared), store_writes="workers")
    base = fake_task()
    flag = tmp_path / "lost"

    def losing(cond, config):  # type: ignore[no-untyped-def]
        if cond.posture == "g003" and not flag.exists():  # the mount goes away
            flag.touch()
            (root,) = shared.iterdir()
            shutil.move(root / "conditions", root / "conditions-gone")
        return base(cond, config)

    with Sweep(cfg, tmp_path / "out") as plan:
        plan.run(scheduler=cluster, task=losing, combine=False)
        errors = plan.errors()
    (root,) = shared.iterdir()
    assert errors and all("could not write to the store" in e for e in errors.values())
    assert all(e.startswith("failed:") for e in errors.values())
    assert not (root / "conditions").exists()  # nothing recreated it
    shutil.move(root / "conditions-gone", root / "conditions")  # mounted again
    again = Sweep(cfg, tmp_path / "out")
    assert sorted(c.label for c in again.todo) == sorted(errors)
    with again:
        again.run(scheduler=cluster, task=base, combine=False)
        assert again.store.counts() == {"done": len(POINTS)}  # type: ignore[union-attr]
        for label in again.store.done_labels():  # type: ignore[union-attr]
            assert (root / relative(label)).is_file()
