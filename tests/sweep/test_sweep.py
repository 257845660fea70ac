"""Sweeps on dask: store, resume after SIGKILL, science checks, refusals.

One small sweep (3 reachable postures + 1 unreachable × 2 co-contraction levels × 2 variants,
short protocol) is run once through the Python API into a store, on the cluster the sweep tests
share (tests/sweep/conftest.py); its numbers are checked against :func:`measure` of the same
condition with the SRS springs set by hand. The kill-and-resume test runs the same
configuration through the CLI in a subprocess (its own local cluster), kills it mid-sweep and
resumes it, and must end with bit-identical numbers.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import armimpedance as ai
from armimpedance.config import load_config
from armimpedance.errors import ConfigError
from armimpedance.hold import holding_activations
from armimpedance.measurement import measure
from armimpedance.model.registry import build_engine
from armimpedance.posture import solve_posture
from armimpedance.report.atomic import TEMP_GLOB
from armimpedance.report.findings import ellipse_size
from armimpedance.sweep import Sweep

pytestmark = pytest.mark.slow

CONFIG = """
[protocol]
duration = 0.6

[sweep]
co_contraction = [0.02, 0.1]
variants = ["healthy", "deltoid_weakness"]

[muscle_stiffness]
model = "srs_parallel"
gamma = 23.5

[sweep.grid]
kind = "points"
points = [[0.23, 0.33], [0.13, 0.33], [0.23, 0.23], [0.9, 0.9]]
"""
POSTURES = ["g000", "g001", "g002"]
UNREACHABLE = "g003"


@pytest.fixture(scope="module")
def config_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("cfg") / "sweep.toml"
    path.write_text(CONFIG, encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def swept(config_file: Path, tmp_path_factory: pytest.TempPathFactory, cluster: str):
    out = tmp_path_factory.mktemp("sweep") / "out"
    ds = ai.sweep(config_file, out=out, scheduler=cluster)
    return out, ds


def _cli(*args: str, cwd: Path, **kw) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "armimpedance", *args],
        cwd=cwd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        **kw,
    )


def test_api_returns_the_condition_axes(swept) -> None:
    _, ds = swept
    assert ds["K"].dims == ("posture", "co_contraction", "variant", "row", "col")
    assert list(ds["posture"].values) == [*POSTURES, UNREACHABLE]
    assert list(ds["co_contraction"].values) == [0.02, 0.1]
    assert list(ds["variant"].values) == ["healthy", "deltoid_weakness"]
    assert np.isfinite(ds["K"].sel(posture=POSTURES).values).all()
    assert ds["quality"].dims == ("posture", "co_contraction", "variant")
    assert (ds["quality"].sel(posture=POSTURES).values == "ok").all()
    assert (ds["quality"].sel(posture=UNREACHABLE).values == "").all()


def test_unreachable_postures_are_reported_and_skipped(swept) -> None:
    out, ds = swept
    assert np.isnan(ds["K"].sel(posture=UNREACHABLE).values).all()
    failed = json.loads(ds.attrs["failed"])
    assert sorted(failed) == sorted(
        f"{UNREACHABLE}-a{lev}-{v}"
        for lev in ("0.020", "0.100")
        for v in ("healthy", "deltoid_weakness")
    )
    assert all("out of reach" in msg for msg in failed.values())
    manifest = json.loads((out / "manifest.json").read_text())
    statuses = [c["status"] for c in manifest["conditions"].values()]
    assert statuses.count("done") == 12 and statuses.count("skipped") == 4


def test_store_report_and_fit_quality(swept) -> None:
    out, ds = swept
    assert len(list((out / "conditions").glob("*.nc"))) == 12
    assert not list(out.rglob(TEMP_GLOB))
    html = (out / "report.html").read_text(encoding="utf-8")
    for stem in (
        "field_healthy_0.02",
        "heat_healthy_0.1",
        "cocontraction_healthy",
        "impaired_deltoid_weakness_0.02",
    ):
        assert f'id="fig-{stem}"' in html
    k, kref = ds["K"].sel(posture=POSTURES).values, ds["Kref"].sel(posture=POSTURES).values
    rel = np.linalg.norm(k - kref, axis=(-2, -1)) / np.linalg.norm(kref, axis=(-2, -1))
    assert rel.max() < 0.02


def test_more_co_contraction_gives_a_larger_stiffness(swept) -> None:
    _, ds = swept
    size = ellipse_size(ds["K"].sel(variant="healthy", posture=POSTURES).values.reshape(-1, 2, 2))
    size = size.reshape(len(POSTURES), 2)
    assert (size[:, 1] > 1.5 * size[:, 0]).all()
    # The posture is still held: the co-contraction is added in the null space of the holding
    # moments, and most of each level goes in.
    assert float(ds["max_residual_moment"].max()) < 1e-6
    added = ds["co_contraction_added"].sel(posture=POSTURES)
    assert (added > 0.6 * ds["co_contraction"]).all() and (added <= ds["co_contraction"]).all()


def test_deltoid_weakness_lowers_stiffness_everywhere(swept) -> None:
    _, ds = swept
    k = ds["K"].sel(posture=POSTURES)
    weak = ellipse_size(k.sel(variant="deltoid_weakness").values.reshape(-1, 2, 2))
    healthy = ellipse_size(k.sel(variant="healthy").values.reshape(-1, 2, 2))
    assert (weak < 0.95 * healthy).all()


def test_a_changed_config_is_refused_in_an_existing_sweep(swept, config_file: Path) -> None:
    out, _ = swept
    changed = load_config(config_file, overrides={"muscle_stiffness.gamma": 20.0})
    with pytest.raises(ConfigError, match="gamma"):
        Sweep(changed, out)
    other = config_file.with_name("other.toml")
    other.write_text(CONFIG.replace('"srs_parallel"', '"hill"'), encoding="utf-8")
    proc = _cli("sweep", str(other), "--out", str(out), cwd=out.parent)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 2
    assert "another configuration" in err and "Traceback" not in err


def test_rerun_skips_what_is_done(swept, config_file: Path) -> None:
    out, ds = swept
    plan = Sweep(load_config(config_file), out)
    assert plan.todo == []
    stored = plan.result()  # read back from the store: what the run returned
    for name in ds.data_vars:
        np.testing.assert_array_equal(stored[name].values, ds[name].values, str(name))


def test_stored_numbers_are_a_measurement_of_the_condition(swept, config_file, plant) -> None:
    """g000 (0.23, 0.33) m, co-contraction 0.02, healthy, SRS: what ``measure()`` gives on the
    plant with the condition set by hand — settle ``sweep.settle_time``, co-contraction added
    in the null space, a tendon spring γ·F/L0 on every muscle resting at its held length
    (docs/sweep.md) — bit for bit (the sweep's per-trial tasks run the same rollouts)."""
    _, ds = swept
    cfg = load_config(config_file)
    base = cfg.measure_config()
    mcfg = replace(
        base,
        protocol=replace(base.protocol, settle_time=cfg.sweep.settle_time),
        hold=replace(base.hold, co_contraction=0.02),
    )
    plant = build_engine(base.plant)  # the sweep's arm: MyoArm's calibrated joint damping
    posture = solve_posture(plant, 0.23, 0.33)
    hold = holding_activations(
        plant, posture, floor=base.hold.activation_floor, co_contraction=0.02
    )
    force, length = plant.muscle_state(posture.coordinates, hold.activations)
    k = cfg.muscle_stiffness.gamma * np.maximum(force, 0.0) / plant.optimal_fibre_lengths()
    try:
        plant.set_muscle_springs(k, length)
        meas = measure(0.23, 0.33, mcfg, engine=plant)
    finally:
        plant.reset_muscles()
    stored = ds.sel(posture="g000", co_contraction=0.02, variant="healthy")
    for name, value in (("K", meas.K), ("B", meas.B), ("M", meas.M), ("vaf", meas.fit.vaf)):
        np.testing.assert_array_equal(stored[name].values, value, name)
    for name in ("K", "B", "M"):
        np.testing.assert_array_equal(stored[f"{name}ref"].values, getattr(meas.reference, name))
    assert float(stored["spring_stiffness"]) == pytest.approx(k.sum(), rel=1e-12)
    np.testing.assert_array_equal(stored["hand_x"].values, meas.trials.hand[0])  # settled


def _done(manifest: Path, statuses: tuple[str, ...] = ("done",)) -> int:
    try:
        data = json.loads(manifest.read_text())
    except (OSError, ValueError):
        return 0
    return sum(c["status"] in statuses for c in data["conditions"].values())


def test_sigkill_mid_sweep_then_resume_gives_identical_results(swept, config_file: Path) -> None:
    """A sweep of six of the reference's conditions (one co-contraction level, the unreachable
    posture left out) through the CLI, SIGKILLed once a condition is recorded and resumed: its
    numbers are the reference's, bit for bit."""
    ref_dir, _ = swept
    six = config_file.with_name("six.toml")
    six.write_text(
        CONFIG.replace("co_contraction = [0.02, 0.1]", "co_contraction = [0.1]").replace(
            ", [0.9, 0.9]]", "]"
        ),
        encoding="utf-8",
    )
    out = ref_dir.parent / "killed"
    proc = _cli("sweep", str(six), "--out", str(out), cwd=ref_dir.parent, start_new_session=True)
    deadline = time.monotonic() + 180
    while _done(out / "manifest.json") < 1:
        assert proc.poll() is None, proc.communicate()[1]
        assert time.monotonic() < deadline, "no condition finished in 180 s"
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.communicate(timeout=60)
    finished = _done(out / "manifest.json")
    assert 1 <= finished < 6, "the sweep should have been killed mid-way"
    final = _done(out / "manifest.json", ("done", "skipped"))  # what a rerun leaves alone
    resumed = _cli("sweep", str(six), "--out", str(out), cwd=ref_dir.parent)
    _, err = resumed.communicate(timeout=300)
    assert resumed.returncode == 0, err
    assert f"{final} already in" in err
    b = xr.load_dataset(out / "sweep.nc", engine="h5netcdf")
    assert b.sizes["condition"] == 6
    a = xr.load_dataset(ref_dir / "sweep.nc", engine="h5netcdf").sel(condition=b["condition"])
    for name in a.data_vars:
        np.testing.assert_array_equal(a[name].values, b[name].values, err_msg=str(name))


def test_scheduler_address_runs_the_same_tasks_on_an_existing_cluster(
    swept, config_file, cluster
) -> None:
    ref_dir, ref = swept
    one = CONFIG.replace(
        "points = [[0.23, 0.33], [0.13, 0.33], [0.23, 0.23], [0.9, 0.9]]",
        "points = [[0.23, 0.33]]",
    ).replace("co_contraction = [0.02, 0.1]", "co_contraction = [0.1]")
    cfg = config_file.with_name("one.toml")
    cfg.write_text(
        one.replace('variants = ["healthy", "deltoid_weakness"]', 'variants = ["healthy"]')
    )
    proc = _cli(
        "sweep",
        str(cfg),
        "--out",
        str(ref_dir.parent / "remote"),
        "--scheduler",
        cluster,
        cwd=ref_dir.parent,
    )
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    remote = xr.load_dataset(ref_dir.parent / "remote" / "sweep.nc", engine="h5netcdf")
    # The same condition measured by another executor in another sweep: the same numbers.
    want = ref.sel(posture="g000", co_contraction=0.1, variant="healthy")
    for name in ("K", "B", "M", "Kref"):
        np.testing.assert_array_equal(remote[name].values[0], want[name].values)


def test_in_memory_sweep_gives_the_stored_numbers(swept, cluster) -> None:
    _, ref = swept
    cfg = load_config(
        overrides={
            "protocol.duration": 0.6,
            "muscle_stiffness.model": "srs_parallel",
            "muscle_stiffness.gamma": 23.5,
            "sweep.co_contraction": [0.02],
            "sweep.variants": ["deltoid_weakness"],
            "sweep.grid": {"kind": "points", "points": [[0.13, 0.33]]},
        }
    )
    ds = ai.sweep(cfg, scheduler=cluster)  # no out: nothing written, results in memory
    want = ref.sel(posture="g001", co_contraction=0.02, variant="deltoid_weakness")
    for name in ("K", "B", "M", "Kref", "Bref", "Mref"):
        np.testing.assert_array_equal(ds[name].values[0, 0, 0], want[name].values)


def test_one_task_per_condition_gives_the_same_numbers_bit_for_bit(
    swept, config_file, cluster
) -> None:
    """The default, one task per trial (settle → 9 trials on any worker → fit), and one task
    per three conditions (``conditions_per_task``; 16 conditions: the last task holds one)
    give the same results."""
    from armimpedance.sweep.store import sweep_id

    _, ref = swept
    cfg = load_config(
        config_file, overrides={"sweep.task_unit": "condition", "sweep.conditions_per_task": 3}
    )
    assert sweep_id(cfg) == sweep_id(load_config(config_file))  # an execution choice only
    ds = ai.sweep(cfg, scheduler=cluster)
    assert json.loads(ds.attrs["failed"]).keys() == json.loads(ref.attrs["failed"]).keys()
    for name in ("K", "B", "M", "Kref", "Bref", "Mref", "vaf", "hand_x", "elbow_x", "rest_force"):
        np.testing.assert_array_equal(ds[name].values, ref[name].values, err_msg=name)


def test_report_command_regenerates_a_sweep_report(swept, tmp_path: Path) -> None:
    import shutil

    out, _ = swept
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    (copy / "report.html").unlink()
    shutil.rmtree(copy / "figures")
    proc = _cli("report", str(copy), cwd=tmp_path)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err
    html = (copy / "report.html").read_text(encoding="utf-8")
    assert 'id="fig-cocontraction_healthy"' in html and "activation added" in html
