"""The command line on a two-posture protocol: files, columns, round trip, and bad input.

The commands run in-process through :func:`armimpedance.cli.main` (the console entry point
itself: its one-line errors and exit codes), with the working directory and ``sys.argv`` set
for the call; a new interpreter per case cost ≈ 2.5 s and checked nothing more. One case runs
``python -m armimpedance`` in a subprocess, for the entry point as installed.
"""

from __future__ import annotations

import contextlib
import io
import os
import struct
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from armimpedance.cli import main
from armimpedance.report import CSV_COLUMNS, read_results

POSTURES = "0.23,0.33;0.13,0.33"


@dataclass(frozen=True)
class Ran:
    """What a command left: exit code, stdout, stderr."""

    returncode: int
    stdout: str
    stderr: str


def _cli(*args: str, cwd: Path) -> Ran:
    """``armimpedance ARGS`` in this process, from ``cwd``."""
    out, err = io.StringIO(), io.StringIO()
    before, argv = Path.cwd(), sys.argv
    code = 0
    try:
        os.chdir(cwd)
        sys.argv = ["armimpedance", *args]
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                main()
            except SystemExit as exc:
                code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    finally:
        os.chdir(before)
        sys.argv = argv
    return Ran(code, out.getvalue(), err.getvalue())


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    config = tmp_path_factory.mktemp("config") / "exports.toml"
    config.write_text('[run]\nexports = ["sto", "mat"]\n')
    root = tmp_path_factory.mktemp("run")
    out = root / "res"
    args = ("--postures", POSTURES, "--out", str(out), "--workers", "2", "--config", str(config))
    proc = _cli("run", *args, cwd=root)
    assert proc.returncode == 0, proc.stderr
    return out


@pytest.mark.slow
def test_results_follow_the_contract(run_dir: Path) -> None:
    frame = pd.read_csv(run_dir / "impedance.csv")
    assert list(frame.columns[: len(CSV_COLUMNS)]) == list(CSV_COLUMNS)
    assert len(frame) == 2
    np.testing.assert_allclose(frame[["x", "y"]].to_numpy(), [[0.23, 0.33], [0.13, 0.33]])
    assert (frame["vaf"] > 0.95).all()


@pytest.mark.slow
def test_netcdf_round_trip_equals_csv(run_dir: Path) -> None:
    ds = read_results(run_dir)
    frame = pd.read_csv(run_dir / "impedance.csv")
    for name in ("K", "B", "M", "Kref", "Mcyl"):
        flat = ds[name].transpose("condition", "row", "col").to_numpy().reshape(len(frame), 4)
        cols = [f"{name}_{c}" for c in ("xx", "xy", "yx", "yy")]
        np.testing.assert_array_equal(flat, frame[cols].to_numpy())
    assert ds["dF"].sizes["direction"] == 8
    assert "myo-sim" in ds.attrs["versions"] and "[protocol]" in ds.attrs["config"]


def _png_size(path: Path) -> tuple[int, int]:
    head = path.read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n"
    return struct.unpack(">II", head[16:24])


@pytest.mark.slow
def test_figures_are_sane_pngs_and_the_report_embeds_them(run_dir: Path) -> None:
    figs = sorted((run_dir / "figures").glob("*.png"))
    assert len(figs) >= 4
    for fig in figs:
        w, h = _png_size(fig)
        assert 400 <= w <= 5000 and 300 <= h <= 5000
        assert fig.stat().st_size > 10_000
    html = (run_dir / "report.html").read_text(encoding="utf-8")
    assert html.count("data:image/png;base64,") >= len(figs)


@pytest.mark.slow
def test_existing_results_are_not_overwritten(run_dir: Path) -> None:
    before = (run_dir / "impedance.csv").read_bytes()
    proc = _cli("run", "--postures", "0.2,0.3", "--out", str(run_dir), cwd=run_dir.parent)
    assert proc.returncode == 2
    assert "--overwrite" in proc.stderr and "Traceback" not in proc.stderr
    assert (run_dir / "impedance.csv").read_bytes() == before


@pytest.mark.slow
def test_report_regenerates_from_stored_results(run_dir: Path) -> None:
    (run_dir / "report.html").unlink()
    proc = _cli("report", str(run_dir), cwd=run_dir.parent)
    assert proc.returncode == 0, proc.stderr
    assert (run_dir / "report.html").stat().st_size > 10_000


@pytest.mark.parametrize(
    ("toml", "needle"),
    [
        ("[protocol]\namplitude = -1\n", "protocol.amplitude"),
        ("[protocol]\nbogus = 1\n", "protocol.bogus: unknown key"),
        ("[numerics]\ntimestep = 'fast'\n", "numerics.timestep"),
        ("[hold]\nactivation_floor = 2\n", "hold.activation_floor"),
        ('[run]\nexports = ["xlsx"]\n', "run.exports"),
        ("not toml at all [", "not valid TOML"),
    ],
)
def test_bad_config_exits_2_with_one_line_and_writes_nothing(
    tmp_path: Path, toml: str, needle: str
) -> None:
    cfg = tmp_path / "bad.toml"
    cfg.write_text(toml)
    out = tmp_path / "res"
    proc = _cli("run", "--config", str(cfg), "--out", str(out), cwd=tmp_path)
    assert proc.returncode == 2
    assert needle in proc.stderr and "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    assert not out.exists()


@pytest.mark.parametrize("postures", ["0.2;0.3", "a,b", "", "5,5"])
def test_bad_postures_exit_2(tmp_path: Path, postures: str) -> None:
    out = tmp_path / "res"
    proc = _cli("run", "--postures", postures, "--out", str(out), cwd=tmp_path)
    assert proc.returncode == 2
    assert "--postures" in proc.stderr and "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    assert not out.exists()


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--engine", "bullet"], "engine.name"),
        (["--engine", "opensim", "--model", "missing.osim"], "missing.osim' does not exist"),
        (["--body-map", "hand"], "--body-map item 'hand' is not role=body"),
    ],
)
def test_bad_engine_options_exit_2(tmp_path: Path, args: list[str], needle: str) -> None:
    out = tmp_path / "res"
    proc = _cli("run", *args, "--postures", POSTURES, "--out", str(out), cwd=tmp_path)
    assert proc.returncode == 2
    assert needle in proc.stderr and "Traceback" not in proc.stderr
    # refused before any work (a missing .osim too: check_plant, nothing built)
    assert len(proc.stderr.strip().splitlines()) == 1
    assert not out.exists()


def test_the_installed_entry_point_exits_2_with_one_line(tmp_path: Path) -> None:
    """``python -m armimpedance``: the same one line and exit code 2, from a new interpreter."""
    proc = subprocess.run(
        [sys.executable, "-m", "armimpedance", "run", "--postures", "5,5", "--out", "res"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 2
    assert "--postures" in proc.stderr and "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "res").exists()


def test_config_prints_valid_toml_with_units(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Valid TOML at any console width: the console wrapped a long description into a line
    that is not TOML (CI, 2026-12-20, at 140 columns; tested at 40)."""
    from armimpedance.cli.common import out

    monkeypatch.setattr(out, "width", 40)
    proc = _cli("config", cwd=tmp_path)
    assert proc.returncode == 0
    assert "# PD stiffness Km, N/m" in proc.stdout
    path = tmp_path / "c.toml"
    path.write_text(proc.stdout)
    from armimpedance.config import Config, load_config

    assert load_config(path) == Config()


@pytest.mark.slow
def test_nothing_is_written_to_the_working_directory(run_dir: Path) -> None:
    assert sorted(p.name for p in run_dir.parent.iterdir()) == ["res"]


@pytest.mark.slow
def test_run_writes_the_configured_exports(run_dir: Path) -> None:
    import scipy.io

    names = sorted(p.name for p in (run_dir / "exports").iterdir())
    assert names == ["impedance.mat", "trials_p01.sto", "trials_p02.sto"]
    mat = scipy.io.loadmat(run_dir / "exports" / "impedance.mat", simplify_cells=True)
    np.testing.assert_array_equal(mat["K"], read_results(run_dir)["K"].values)
    header = (run_dir / "exports" / "trials_p01.sto").read_text().split("endheader")[0]
    assert "version=1" in header and "nRows=1600" in header


@pytest.mark.slow
def test_export_command_writes_refuses_and_overwrites(run_dir: Path, tmp_path: Path) -> None:
    out = tmp_path / "e"
    args = ("export", str(run_dir), "--format", "csv", "--format", "mot", "--out", str(out))
    proc = _cli(*args, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert sorted(p.name for p in out.iterdir()) == [
        "impedance.csv",
        "trials_p01.mot",
        "trials_p02.mot",
    ]
    # One CSV writer: the export is the run's own table, byte for byte.
    assert (out / "impedance.csv").read_bytes() == (run_dir / "impedance.csv").read_bytes()
    again = _cli(*args, cwd=tmp_path)
    assert again.returncode == 2 and "Traceback" not in again.stderr
    assert "already exist" in again.stderr and len(again.stderr.strip().splitlines()) == 1
    assert _cli(*args, "--overwrite", cwd=tmp_path).returncode == 0


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--format", "xlsx"], "expected some of sto, mot, mat, csv"),
        (["--out", "x"], "holds no impedance.nc"),
    ],
)
def test_export_bad_input_exits_2(tmp_path: Path, args: list[str], needle: str) -> None:
    proc = _cli("export", str(tmp_path), *args, cwd=tmp_path)
    assert proc.returncode == 2
    assert needle in proc.stderr and "Traceback" not in proc.stderr
    assert sorted(tmp_path.iterdir()) == []


def _view(tmp_path: Path, display: str | None) -> subprocess.CompletedProcess[str]:
    """``armimpedance view 0.23 0.33`` in a new interpreter with ``DISPLAY`` set to ``display``
    (None: unset) and no Wayland display."""
    import os

    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    if display is not None:
        env["DISPLAY"] = display
    return subprocess.run(
        [sys.executable, "-m", "armimpedance", "view", "0.23", "0.33"],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )


def test_view_without_a_display_says_so_in_one_line(tmp_path: Path) -> None:
    proc = _view(tmp_path, None)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "needs a display" in lines[0], proc.stderr
    assert proc.stdout == "" and sorted(tmp_path.iterdir()) == []


@pytest.mark.slow  # a new interpreter
def test_view_on_a_display_that_is_not_there_says_so_in_one_line(tmp_path: Path) -> None:
    """Issue 23 item 11: DISPLAY set to a display nobody serves gave GLFW's raw warning and
    "ERROR: could not initialize GLFW" (exit 1); now one line naming the display, exit 2,
    before anything is built."""
    proc = _view(tmp_path, ":97")  # no X server answers there
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "cannot open a window on display ':97'" in lines[0], proc.stderr
    assert "GLFWError" not in proc.stderr and proc.stdout == ""


def test_has_display() -> None:
    from armimpedance.cli.view import has_display

    assert not has_display({}, "linux")
    assert not has_display({"DISPLAY": ""}, "linux")
    assert has_display({"DISPLAY": ":0"}, "linux")
    assert has_display({"WAYLAND_DISPLAY": "wayland-0"}, "linux")
    assert has_display({}, "darwin")


@pytest.mark.slow
def test_view_hands_the_held_posture_to_the_viewer(monkeypatch: pytest.MonkeyPatch) -> None:
    """Everything up to the window (which cannot open here): the model and data handed to
    ``mujoco.viewer.launch`` hold the hand at the target with the holding controls."""
    import mujoco
    import mujoco.viewer
    from rich.console import Console

    from armimpedance.cli.view import view_posture

    seen = {}
    monkeypatch.setattr(mujoco.viewer, "launch", lambda m, d: seen.update(model=m, data=d))
    view_posture(0.23, 0.33, None, None, Console(stderr=True))
    model, data = seen["model"], seen["data"]
    grip = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "grip")
    start = data.site_xpos[grip].copy()
    assert np.abs(data.ctrl).max() > 0  # the activations and the set point are held
    for _ in range(400):  # 0.2 s of the viewer's own stepping
        mujoco.mj_step(model, data)
    assert np.linalg.norm(data.site_xpos[grip] - start) < 1e-4
