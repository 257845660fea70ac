"""The OpenSim backend on the shared small arm: one posture end to end, errors, a clean cwd."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

osim = pytest.importorskip("opensim", reason="the opensim package cannot be imported here")

from armimpedance.errors import ModelError  # noqa: E402
from armimpedance.measurement import Holding, MeasureConfig, measure  # noqa: E402
from armimpedance.model.arms.small_arm import SMALL_ARM_MODEL  # noqa: E402
from armimpedance.model.mujoco.small_arm import SmallArmMuJoCo  # noqa: E402
from armimpedance.model.opensim.plant import OpenSimPlant  # noqa: E402
from armimpedance.model.opensim.small_arm import build_small_arm  # noqa: E402
from armimpedance.model.osim_file import check_osim_file  # noqa: E402
from armimpedance.model.params import PlantConfig  # noqa: E402
from armimpedance.perturb import PerturbationProtocol  # noqa: E402

# Shortened protocol (≈ 0.25 s of CPU time per simulated second on OpenSim): 4 directions of
# 0.6 s after a 0.3 s settle. The regression stays meaningful: the handle reaches ≈ 77 % of the
# 2 mm within 0.6 s, and the full protocol's errors (docs/opensim.md) are of the same size.
SHORT = PerturbationProtocol(duration=0.6, n_directions=4, settle_time=0.3)
OPENSIM = PlantConfig(engine="opensim", model=SMALL_ARM_MODEL)


@pytest.fixture(scope="module")
def central():
    cfg = MeasureConfig(plant=OPENSIM, protocol=SHORT, hold=Holding(0.1))
    return measure(0.23, 0.33, cfg)  # through build_engine, as `armimpedance measure` does


def test_small_arm_regression_matches_its_own_reference(central):
    err = central.relative_errors()
    # measured 2026-12-15 (integrated trials): K 0.27 %, B 0.99 %, M 0.81 %; K at the
    # documented 0.5 %, B and M at about 2× the measured value
    assert err["K"] < 0.005 and err["B"] < 0.02 and err["M"] < 0.02, err
    assert central.fit.vaf > 0.99
    assert np.linalg.norm(central.posture.hand[:2] - [0.23, 0.33]) < 1e-6
    # the handle follows the set-point: 4 directions, each ≥ 70 % of 2 mm along it
    for k, ang in enumerate(central.trials.directions):
        end = central.trials.dX[k, -1]
        assert end @ [np.cos(ang), np.sin(ang)] > 0.7 * 0.002


def test_reference_and_inertia_agree_with_mujoco(central):
    mj = SmallArmMuJoCo()
    res = measure(0.23, 0.33, MeasureConfig(protocol=SHORT, hold=Holding(0.1)), engine=mj)
    # same skeleton: inertia references equal to < 1 % (MuJoCo adds the 1 g elbow carriage)
    m_os, m_mj = central.reference.M, res.reference.M
    assert np.linalg.norm(m_os - m_mj) / np.linalg.norm(m_mj) < 0.01
    # same muscle curves (MuJoCo's, in a RigidTendonMuscle): the fitted K, B, M of the two
    # engines agree; measured 2026-12-15 on this short protocol: K 0.021 %, B 0.082 %,
    # M 0.49 %; tested at ≈ 3–5× that (K within the documented 0.5 % with room to spare)
    for name, tol in (("K", 0.001), ("B", 0.004), ("M", 0.015)):
        a, b = getattr(central, name), getattr(res, name)
        assert np.linalg.norm(a - b) / np.linalg.norm(b) < tol, name


def test_the_plant_is_an_engine(central):
    from armimpedance.model.engine import Engine
    from armimpedance.model.opensim.layout import PlanarLayout
    from armimpedance.model.registry import build_engine

    plant = build_engine(OPENSIM)
    assert isinstance(plant, Engine) and isinstance(plant.layout, PlanarLayout)
    assert plant.n_solved == 2 and plant.describe()["coupling"].startswith("PointOnLine")


def test_importing_the_engine_leaves_the_opensim_logger_alone():
    code = (
        "import opensim, armimpedance.model.opensim.plant; print(opensim.Logger.getLevelString())"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "Info"


def test_missing_file_is_a_model_error(tmp_path):
    with pytest.raises(ModelError, match="does not exist"):
        OpenSimPlant(PlantConfig(engine="opensim", model=str(tmp_path / "nope.osim")))


def test_invalid_xml_is_a_model_error(tmp_path):
    bad = tmp_path / "bad.osim"
    bad.write_text("<OpenSimDocument><Model name='x'>", encoding="utf-8")
    with pytest.raises(ModelError, match="not valid XML"):
        OpenSimPlant(PlantConfig(engine="opensim", model=str(bad)))
    other = tmp_path / "other.osim"
    other.write_text("<html><body/></html>", encoding="utf-8")
    with pytest.raises(ModelError, match="not an OpenSim model"):
        OpenSimPlant(PlantConfig(engine="opensim", model=str(other)))


def test_a_file_opensim_cannot_read_names_its_version(tmp_path):
    """Issue 22: a file OpenSim cannot load names the version it declares; a Version that is
    not a number is refused by the file check, before OpenSim is touched."""
    path = tmp_path / "arm.osim"
    build_small_arm().printToXML(str(path))
    text = path.read_text(encoding="utf-8")
    assert 'Version="40600"' in text
    old = tmp_path / "old.osim"
    old.write_text(text.replace('Version="40600"', 'Version="30000"', 1), encoding="utf-8")
    with pytest.raises(ModelError) as err:
        OpenSimPlant(PlantConfig(engine="opensim", model=str(old)))
    assert f"OpenSim 4.6 cannot load {str(old)!r} (a file of OpenSim 3.0, " in str(err.value)
    assert 'Version="30000": re-save it with an OpenSim 4.x)' in str(err.value)
    bad = tmp_path / "bad.osim"
    bad.write_text(text.replace('Version="40600"', 'Version="4.6"', 1), encoding="utf-8")
    with pytest.raises(ModelError, match=r"declares Version='4.6', not a version number"):
        check_osim_file(bad)


@pytest.fixture(scope="module")
def paw_file(tmp_path_factory) -> Path:
    """The small arm written to .osim with its hand body renamed "paw"."""
    d = tmp_path_factory.mktemp("osim")
    path = d / "small_arm.osim"
    build_small_arm().printToXML(str(path))
    paw = d / "paw.osim"
    paw.write_text(path.read_text(encoding="utf-8").replace("hand", "paw"), encoding="utf-8")
    return paw


def test_model_without_hand_lists_the_bodies(paw_file):
    with pytest.raises(
        ModelError, match=r"lacks the hand .*bodies are humerus, forearm, paw"
    ) as err:
        OpenSimPlant(PlantConfig(engine="opensim", model=str(paw_file)))
    assert "Name them with --body-map role=body or [engine] body_map" in str(err.value)


def test_body_map_names_the_hand_of_a_file_model(paw_file):
    plant = OpenSimPlant(
        PlantConfig(engine="opensim", model=str(paw_file), body_map=(("hand", "paw"),))
    )
    assert plant.roles["hand"] == "paw"
    plant.set_arm(np.array([0.0, np.pi / 2, 0.0]))
    assert np.allclose(plant.grip_position(), [0.30, 0.33, 0.0], atol=1e-9)
    with pytest.raises(ModelError, match=r"roles .*unknown"):
        OpenSimPlant(PlantConfig(engine="opensim", model=str(paw_file), body_map=(("paw", "x"),)))


def test_cli_measure_writes_nothing_to_the_working_directory(tmp_path):
    cfg = tmp_path / "cfg" / "os.toml"
    cfg.parent.mkdir()
    cfg.write_text(
        "[protocol]\nduration = 0.6\nn_directions = 4\nsettle_time = 0.3\n"
        "[hold]\nactivation_floor = 0.1\n",
        encoding="utf-8",
    )
    work = tmp_path / "work"
    work.mkdir()
    # the engine from the command line, as issue 6 spells it: --engine opensim --model PATH
    args = ["measure", "0.23", "0.33", "--config", str(cfg), "--engine", "opensim"]
    proc = subprocess.run(
        [sys.executable, "-m", "armimpedance", *args, "--model", "small_arm"],
        cwd=work,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    assert "K (N/m)" in proc.stdout
    assert list(work.iterdir()) == []


def test_compare_engines_writes_only_under_out(tmp_path, monkeypatch):
    from armimpedance.cli.compare import compare_engines, write_comparison
    from armimpedance.model.opensim.io import log_to

    monkeypatch.chdir(tmp_path)
    out = tmp_path / "out"
    out.mkdir()
    log_to(out / "opensim.log")
    try:
        rows = compare_engines(((0.23, 0.33),), duration=0.6, n_directions=4, settle_time=0.3)
    finally:
        log_to(None)
    paths = write_comparison(rows, out)
    assert {p.name for p in paths} == {"engines.csv", "engines.png"}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]
    assert (out / "opensim.log").exists()
    assert rows[0].seconds["opensim"] > rows[0].seconds["mujoco"] > 0
    assert rows[0].difference("M") < 0.05


def test_compare_engines_command(tmp_path, monkeypatch):
    import typer
    from typer.testing import CliRunner

    from armimpedance.cli.compare import register

    app = typer.Typer()
    register(app)

    @app.command()
    def _other() -> None:  # a second command, so that typer keeps the command names
        pass

    monkeypatch.chdir(tmp_path)
    out = tmp_path / "cmp"
    args = ["compare-engines", "--out", str(out), "--postures", "0.23,0.33"]
    args += ["--duration", "0.6", "--directions", "4", "--settle", "0.3"]
    res = CliRunner().invoke(app, args)
    assert res.exit_code == 0, res.output
    assert "OpenSim − MuJoCo" in res.output
    assert (out / "engines.csv").is_file() and (out / "figures" / "engines.png").is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cmp"]
    bad = CliRunner().invoke(app, ["compare-engines", "--out", str(out), "--postures", "x"])
    said = bad.output + str(bad.exception)
    assert bad.exit_code != 0 and "is not 'x,y' in metres" in said


def test_a_sweep_runs_on_opensim_one_task_per_trial():
    """The sweep is engine-agnostic: co-contraction on the OpenSim small arm, on 2 workers."""
    from armimpedance.config import load_config
    from armimpedance.report.findings import ellipse_size
    from armimpedance.sweep import Sweep

    cfg = load_config(
        overrides={
            "engine.name": "opensim",
            "engine.model": "small_arm",
            "protocol.duration": 0.6,
            "protocol.n_directions": 4,
            "sweep.settle_time": 0.3,
            "sweep.co_contraction": [0.0, 0.1],
            "sweep.grid": {"kind": "points", "points": [[0.23, 0.33]]},
        }
    )
    ds = Sweep(cfg).run(workers=2)
    k = ds["K"].values.reshape(-1, 2, 2)
    kref = ds["Kref"].values.reshape(-1, 2, 2)
    assert np.allclose(k, kref, rtol=0.05, atol=1.0)
    # muscles on the ascending limb: co-contraction stiffens this arm
    size = ellipse_size(k)
    assert size[1] > 2 * size[0]
    assert (ds["quality"].values == "ok").all()
