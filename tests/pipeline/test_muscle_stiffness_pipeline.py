"""``[muscle_stiffness]`` in every command: measure, run and sweep honour it, the fit still
matches the reference with the springs on, and what an engine cannot do is refused first."""

from __future__ import annotations

import numpy as np
import pytest
from typer.testing import CliRunner

from armimpedance.cli.main import app
from armimpedance.config import load_config
from armimpedance.measurement import measure
from armimpedance.sweep import parse_postures, run_postures
from armimpedance.sweep.conditions import sweep_conditions
from armimpedance.sweep.dataset import measurements_to_dataset
from armimpedance.sweep.task import run_condition

#: The fit's documented accuracy for K (docs/validation.md): 0.5 % relative Frobenius error.
K_TOLERANCE = 0.005


def _cli(*args: str):
    return CliRunner().invoke(app, list(args))


@pytest.mark.parametrize("command", [["measure", "0.23", "0.33"], ["run", "--out", "x"]])
def test_opensim_with_springs_is_refused_in_one_line_before_any_work(tmp_path, command) -> None:
    cfg = tmp_path / "c.toml"
    cfg.write_text('[muscle_stiffness]\nmodel = "srs_series"\n', encoding="utf-8")
    res = _cli(*command, "--engine", "opensim", "--config", str(cfg))
    assert res.exit_code == 2
    lines = [ln for ln in res.output.splitlines() if ln.strip()]
    assert lines == [
        'error: muscle_stiffness.model = "srs_series": the opensim engine cannot edit its '
        'muscles (use [engine] name = "mujoco", or leave the option out)'
    ]
    assert not (tmp_path / "x").exists()


@pytest.mark.parametrize("keys", ["srs = true", "srs_gamma = 23.5", "srs = false"])
def test_the_old_sweep_srs_keys_say_where_they_moved(tmp_path, keys) -> None:
    cfg = tmp_path / "old.toml"
    cfg.write_text(f"[sweep]\n{keys}\n", encoding="utf-8")
    for command in (["measure", "0.23", "0.33"], ["sweep", str(cfg), "--out", "s"]):
        res = _cli(*command, *(["--config", str(cfg)] if command[0] == "measure" else []))
        assert res.exit_code == 2
        (line,) = [ln for ln in res.output.splitlines() if ln.strip()]
        assert "moved to [muscle_stiffness]" in line and '"srs_parallel", gamma = 23.5' in line


@pytest.mark.slow
def test_measure_with_series_springs_still_fits_the_reference() -> None:
    """MyoArm at (0.23, 0.33) m, default protocol (measured 2026-12-16):

    * hill:           K ≈ [[69.4, 4.6], [4.6, 196.2]] N/m, K error 0.009 %;
    * srs_series:     K ≈ [[391.4, 385.0], [385.0, 1022.5]], K_ref eigenvalues 209, 1205 N/m,
                      Σk 1.53e5 N/m, K error 0.006 %, B 0.59 %, M 2.25 %, VAF 1.00000;
    * srs_parallel (γ 23.5): K ≈ [[538.5, 409.7], [409.7, 1419.8]], eigenvalues 378, 1581 N/m
                      (docs/sweep.md's SRS table), K error 0.013 %.
    """
    # the configuration of docs/muscle_stiffness.md's table, before issue 20's calibration
    base = {
        "muscle_stiffness.model": "srs_series",
        "muscle_stiffness.gamma": 23.4,
        "hold.activation_floor": 0.02,
        "arm.joint_damping": 1.0,
    }
    cfg = load_config(overrides=base).measure_config()
    meas = measure(0.23, 0.33, cfg)
    assert meas.springs is not None and meas.springs.model == "srs_series"
    assert meas.relative_errors()["K"] < K_TOLERANCE
    eig = np.linalg.eigvalsh((meas.reference.K + meas.reference.K.T) / 2)
    np.testing.assert_allclose(eig, [209.18, 1204.76], rtol=2e-3)  # N/m
    assert meas.springs.total == pytest.approx(1.531e5, rel=2e-3)  # N/m


@pytest.mark.slow
def test_run_and_sweep_record_the_springs_they_used() -> None:
    small = {"engine.model": "small_arm", "protocol.duration": 0.4, "protocol.settle_time": 0.5}
    cfg = load_config(
        overrides={**small, "muscle_stiffness.model": "srs_series", "hold.co_contraction": 0.1}
    )
    specs = parse_postures("0.23,0.33")
    out = run_postures(specs, cfg.measure_config(), workers=1)
    assert not out.failed
    (meas,) = out.results
    assert meas.hold.co_contraction == 0.1 and meas.hold.added > 0.05  # [hold] co_contraction
    ds = measurements_to_dataset(specs, out.results, config_toml="", engine="mujoco", model="s")
    assert ds.attrs["muscle_stiffness"] == "srs_series"
    assert ds.attrs["muscle_stiffness_tendon_strain"] == 0.049
    assert meas.springs is not None and meas.springs.total > 0
    assert float(ds["spring_stiffness"][0]) == meas.springs.total  # N/m
    # the sweep: the same springs per condition, recorded under the same names
    sweep_cfg = load_config(
        overrides={
            **small,
            "muscle_stiffness.model": "srs_series",
            "sweep.co_contraction": [0.1],
            "sweep.settle_time": 0.5,
            "sweep.grid": {"kind": "points", "points": [[0.23, 0.33]]},
        }
    )
    (cond,) = sweep_conditions(sweep_cfg)
    res = run_condition(cond, sweep_cfg)
    assert res.status == "done", res.error
    assert str(res.dataset["muscle_stiffness"].values[0]) == "srs_series"
    np.testing.assert_allclose(
        float(res.dataset["spring_stiffness"][0]), meas.springs.total, rtol=1e-9
    )
