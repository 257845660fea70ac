"""The run sentence says what was added to the Hill-muscle hold (report/summary.py)."""

from __future__ import annotations

import xarray as xr

from armimpedance.config import config_to_toml, load_config
from armimpedance.report.summary import floor_phrase, run_sentence


def _with(ds: xr.Dataset, overrides: dict[str, object], **attrs: object) -> xr.Dataset:
    out = ds.copy()
    out.attrs.update(config=config_to_toml(load_config(overrides=overrides)), **attrs)
    return out


#: the defaults of an arm nobody calibrated (model/calibration.py GENERIC)
GENERIC = {"hold.activation_floor": 0.02, "arm.joint_damping": 1.0}


def test_the_defaults_add_nothing(small_ds: xr.Dataset) -> None:
    assert floor_phrase(_with(small_ds, GENERIC)) == (
        "held by the muscles, every arm muscle at least 2 % active"
    )


def test_myoarms_calibrated_defaults_are_named(small_ds: xr.Dataset) -> None:
    """No floor reads as the least activation, not "at least 0 % active"; the springs and the
    scaled damping of the calibration are named."""
    ds = _with(
        small_ds,
        {},
        muscle_stiffness="srs_series",
        muscle_stiffness_gamma=21.0,
        muscle_stiffness_tendon_strain=0.049,
    )
    assert floor_phrase(ds) == (
        "held by the muscles with the least activation that balances the arm, with short-range "
        "stiffness γ·F_active/L0 (γ = 21) in series with each tendon (strain 0.049 at F0), the "
        "arm joints' own damping × 0.15"
    )


def test_co_contraction_springs_and_damping_are_named(small_ds: xr.Dataset) -> None:
    ds = _with(
        small_ds,
        GENERIC | {"hold.co_contraction": 0.1, "arm.joint_damping": 0.0},
        muscle_stiffness="srs_series",
        muscle_stiffness_gamma=23.4,
        muscle_stiffness_tendon_strain=0.049,
    )
    assert floor_phrase(ds) == (
        "held by the muscles, every arm muscle at least 2 % active, with 10 % co-contraction "
        "added, with short-range stiffness γ·F_active/L0 (γ = 23.4) in series with each tendon "
        "(strain 0.049 at F0), the arm joints' own damping × 0"
    )


def test_the_parallel_springs_are_named(small_ds: xr.Dataset) -> None:
    ds = _with(small_ds, GENERIC, muscle_stiffness="srs_parallel", muscle_stiffness_gamma=23.5)
    assert floor_phrase(ds).endswith(", with short-range stiffness γ·F/L0 (γ = 23.5), no tendon")


def test_fitted_muscle_paths_are_named_in_the_run_sentence(small_ds: xr.Dataset) -> None:
    plain = run_sentence(_with(small_ds, {}), "held")
    fitted = run_sentence(
        _with(small_ds, {"engine.name": "opensim", "numerics.muscle_paths": "fitted"}), "held"
    )
    assert "muscle paths" not in plain
    assert " (its muscle paths fitted about each posture): held; " in fitted
