"""``compare-engines --model FILE.osim``: bad input refused before any work, each arm
configured as ``run`` configures it, the CSV a flat view of the Dataset, and the whole command
on the 3-D test arm written to a file (the stand-in for MoBL-ARMS, which CI does not have)."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from armimpedance.cli import app
from armimpedance.cli.engine_comparison import (
    ENGINES,
    MYOARM,
    EngineComparison,
    comparison_dataset,
    model_configs,
)
from armimpedance.model.calibration import calibration_for
from armimpedance.report.table import flat_columns

needs_opensim = pytest.mark.skipif(
    importlib.util.find_spec("opensim") is None, reason="the opensim package is not installed"
)


def _invoke(*args: str):  # type: ignore[no-untyped-def]
    return CliRunner().invoke(app, ["compare-engines", *args])


def _one_error_line(stderr: str) -> str:
    assert "Traceback" not in stderr
    lines = [line for line in stderr.splitlines() if line.startswith("error:")]
    assert len(lines) == 1, stderr
    return lines[0]


def _bad_files(tmp_path: Path) -> list[tuple[Path, str]]:
    text = tmp_path / "notes.txt"
    text.write_text("not a model")
    xml = tmp_path / "other.xml"
    xml.write_text("<Model/>")
    folder = tmp_path / "folder.osim"
    folder.mkdir()
    return [
        (tmp_path / "missing.osim", "does not exist"),
        (folder, "is a directory"),
        (text, "not valid XML"),
        (xml, "not an OpenSim model"),
    ]


@needs_opensim
def test_a_bad_model_file_is_one_line_exit_2_and_nothing_is_made(tmp_path: Path) -> None:
    out = tmp_path / "out"
    for path, needle in _bad_files(tmp_path):
        result = _invoke("--model", str(path), "--out", str(out))
        assert result.exit_code == 2, result.output
        line = _one_error_line(result.stderr)
        assert needle in line and str(path) in line
        assert not out.exists()


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--body-map", "hand=paw"], "--body-map applies to a --model file"),
        (["--model", "x.osim", "--opensim-muscle", "millard"], "--opensim-muscle applies"),
        (["--model", "x.osim", "--floor", "1.5"], "--floor 1.5"),
        (["--model", "x.osim", "--directions", "1"], "--directions in [2, 72]"),
    ],
)
def test_options_that_do_not_fit_model_are_refused(
    tmp_path: Path, args: list[str], needle: str
) -> None:
    result = _invoke(*args, "--out", str(tmp_path / "out"))
    assert result.exit_code == 2, result.output
    assert needle in _one_error_line(result.stderr)
    assert not (tmp_path / "out").exists()


@needs_opensim
def test_each_arm_gets_the_configuration_run_gives_it(tmp_path: Path) -> None:
    path = tmp_path / "arm.osim"
    path.write_text("<OpenSimDocument><Model/></OpenSimDocument>")  # checked, not built
    cfgs = model_configs(path, overrides={"protocol.duration": 0.4})
    assert cfgs["mujoco"].plant.model == MYOARM and cfgs["opensim"].plant.model == str(path)
    for eng, cfg in cfgs.items():
        cal = calibration_for(eng, cfg.plant.model)
        assert cfg.hold.activation_floor == cal.activation_floor
        assert cfg.muscle_stiffness.model == cal.muscle_stiffness
        assert cfg.plant.arm.joint_damping == cal.joint_damping
        assert cfg.protocol.duration == 0.4  # the option, on both arms
    # the two arms are calibrated differently: a generic default would make them equal
    assert cfgs["mujoco"].muscle_stiffness.model != cfgs["opensim"].muscle_stiffness.model
    floor = model_configs(path, overrides={"hold.activation_floor": 0.05})
    assert {c.hold.activation_floor for c in floor.values()} == {0.05}


def _row(seed: int) -> EngineComparison:
    rng = np.random.default_rng(seed)

    def mats() -> dict[str, np.ndarray]:
        return {n: rng.uniform(1, 2, (2, 2)) for n in "KBM"}

    fitted = {e: mats() for e in ENGINES}
    reference = {e: mats() for e in ENGINES}
    error = {e: {n: float(rng.uniform()) for n in "KBM"} for e in ENGINES}
    return EngineComparison(
        (0.2, 0.3 + seed / 100), fitted, reference, error, {e: 1.0 for e in ENGINES}
    )


def test_the_csv_columns_are_the_dataset_flattened() -> None:
    rows = [_row(1), _row(2)]
    ds = comparison_dataset(rows, {"mujoco": "myoarm_r", "opensim": "arm.osim"})
    cols = flat_columns(ds)
    for eng in ENGINES:
        for n in "KBM":
            for rc in ("xx", "xy", "yx", "yy"):
                assert f"{eng}_{n}_{rc}" in cols and f"{eng}_ref_{n}_{rc}" in cols
            assert f"{eng}_err_{n}" in cols
    assert list(cols["opensim_model"]) == ["arm.osim"] * 2
    assert list(cols["mujoco_model"]) == ["myoarm_r"] * 2
    for i, r in enumerate(rows):
        for n in "KBM":
            mj, os_ = r.reference["mujoco"][n], r.reference["opensim"][n]
            want = np.linalg.norm(os_ - mj) / np.linalg.norm(mj)
            assert cols[f"ref_diff_{n}"][i] == pytest.approx(want)
            assert cols[f"diff_{n}"][i] == pytest.approx(r.difference(n))
            assert cols[f"opensim_ref_{n}_xy"][i] == r.reference["opensim"][n][0, 1]
    assert "mujoco_model" not in flat_columns(comparison_dataset(rows))  # small arm: no column


@pytest.mark.slow
@needs_opensim
def test_compare_engines_model_on_the_3d_test_arm_file(tmp_path: Path, monkeypatch) -> None:
    from armimpedance.model.opensim.small_arm_3d import build_small_arm_3d

    path = tmp_path / "arm3d.osim"
    build_small_arm_3d().printToXML(str(path))
    monkeypatch.chdir(tmp_path)
    out = tmp_path / "cmp"
    result = _invoke("--model", str(path), "--out", str(out), "--postures", "0.23,0.33",
                     "--duration", "0.3", "--directions", "3", "--settle", "0.2")  # fmt: skip
    assert result.exit_code == 0, result.output
    assert sorted(p.name for p in out.iterdir()) == [
        "engines.csv", "engines.md", "figures", "opensim.log"
    ]  # fmt: skip
    df = pd.read_csv(out / "engines.csv")
    assert list(df["opensim_model"]) == ["arm3d.osim"] and list(df["mujoco_model"]) == [MYOARM]
    for n in "KBM":  # the difference column is that of the matrices in the same file
        mats = {
            e: df[[f"{e}_{n}_{rc}" for rc in ("xx", "xy", "yx", "yy")]].to_numpy()[0]
            for e in ENGINES
        }
        want = np.linalg.norm(mats["opensim"] - mats["mujoco"]) / np.linalg.norm(mats["mujoco"])
        assert df[f"diff_{n}"][0] == pytest.approx(want, rel=1e-6)
    page = (out / "engines.md").read_text()
    assert "figures/engines.png" in page and "SHA-256" in page
    assert "Only in arm3d.osim (3): PECM, LAT, BIC." in page  # names MyoArm splits in parts
    again = _invoke("--model", str(path), "--out", str(out), "--postures", "0.23,0.33")
    assert again.exit_code == 2 and "--overwrite" in _one_error_line(again.stderr)


@pytest.mark.slow
@needs_opensim
def test_a_model_lacking_a_role_is_refused_and_leaves_nothing(tmp_path: Path) -> None:
    from armimpedance.model.opensim.small_arm_3d import build_small_arm_3d

    path = tmp_path / "arm3d.osim"
    build_small_arm_3d().printToXML(str(path))
    out = tmp_path / "cmp"
    result = _invoke("--model", str(path), "--body-map", "hand=paw", "--out", str(out))
    assert result.exit_code == 2, result.output
    line = _one_error_line(result.stderr)
    assert "lacks the hand" in line and "body_map" in line
    assert not out.exists()


@needs_opensim
def test_the_measurements_stay_when_the_properties_cannot_be_read(
    tmp_path: Path, monkeypatch
) -> None:
    import armimpedance.cli.compare as compare

    path = tmp_path / "arm.osim"
    path.write_text("<OpenSimDocument><Model/></OpenSimDocument>")  # checked, never built
    monkeypatch.setattr(compare, "compare_model", lambda cfgs, pts, on_failure: [_row(1)])

    def unreadable(cfgs, model):  # type: ignore[no-untyped-def]
        raise RuntimeError("no muscles here")

    monkeypatch.setattr(compare, "_properties", unreadable)
    out = tmp_path / "cmp"
    result = _invoke("--model", str(path), "--out", str(out), "--postures", "0.2,0.31")
    assert result.exit_code == 0, result.output
    assert "properties could not be read" in result.stderr and "no muscles here" in result.stderr
    df = pd.read_csv(out / "engines.csv")
    assert list(df["opensim_model"]) == ["arm.osim"] and len(df) == 1
    assert "Model properties" not in (out / "engines.md").read_text()
