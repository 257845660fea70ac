"""Measurements → the results Dataset of ``armimpedance.report.schema``."""

from __future__ import annotations

import hashlib
import json
import tomllib
from collections.abc import Sequence
from datetime import UTC, datetime
from importlib import metadata
from pathlib import Path

import numpy as np
import xarray as xr

from armimpedance.measurement import Measurement, max_displacement, quality_flags
from armimpedance.perturb import PerturbationProtocol
from armimpedance.report.schema import with_metadata
from armimpedance.sweep.postures import PostureSpec

_XY = ["x", "y"]


def package_versions() -> dict[str, str]:
    """Versions of the packages that decide the numbers."""
    out = {}
    for name in ("armimpedance", "mujoco", "myo-sim", "numpy", "scipy", "xarray"):
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def _quality(meas: Measurement, amplitude: float) -> str:
    return "; ".join(quality_flags(meas, amplitude)) or "ok"


def _muscle_stiffness_attrs(results: Sequence[Measurement]) -> dict[str, object]:
    """The ``[muscle_stiffness]`` options of the measurements, as Dataset attributes."""
    options = {r.muscle_stiffness for r in results}
    if len(options) != 1:
        raise ValueError("the measurements of one Dataset must share their muscle stiffness")
    (opt,) = options
    return {
        "muscle_stiffness": opt.model,
        "muscle_stiffness_gamma": float(opt.gamma),
        "muscle_stiffness_tendon_strain": float(opt.tendon_strain),
    }


def model_file_sha256(model: str) -> str:
    """SHA-256 (hex) of the model file when ``model`` names one (a user's .osim), else ""."""
    try:
        path = Path(model)
        if not path.is_file():
            return ""
        digest = hashlib.sha256()
        with path.open("rb") as f:
            for block in iter(lambda: f.read(1 << 20), b""):
                digest.update(block)
        return digest.hexdigest()
    except (OSError, ValueError):  # unreadable now, or not a path at all
        return ""


def measurements_to_dataset(
    specs: Sequence[PostureSpec],
    results: Sequence[Measurement],
    *,
    config_toml: str,
    engine: str,
    model: str,
    extra: dict[str, Sequence[float | str]] | None = None,
) -> xr.Dataset:
    """Stack per-posture results into one labelled Dataset (SI units in attrs)."""
    if len(specs) != len(results) or not results:
        raise ValueError("need one measurement per posture, and at least one")
    labels = [s.label for s in specs]
    try:
        amplitude = float(tomllib.loads(config_toml)["protocol"]["amplitude"])
    except (tomllib.TOMLDecodeError, KeyError, TypeError, ValueError):
        amplitude = PerturbationProtocol().amplitude

    def mats(get) -> xr.DataArray:  # type: ignore[no-untyped-def]
        return xr.DataArray(
            np.stack([np.asarray(get(r), dtype=float) for r in results]),
            dims=("condition", "row", "col"),
        )

    def scal(get) -> xr.DataArray:  # type: ignore[no-untyped-def]
        return xr.DataArray(np.array([float(get(r)) for r in results]), dims=("condition",))

    first = results[0].trials
    sig = {
        name: xr.DataArray(
            np.stack([getattr(r.trials, name) for r in results]),
            dims=("condition", "direction", "time", "axis"),
        )
        for name in ("dX", "dV", "dF")
    }
    fit = {
        "K": mats(lambda r: r.fit.K),
        "B": mats(lambda r: r.fit.B),
        "M": mats(lambda r: r.fit.M),
        "K_se": mats(lambda r: r.fit.se_K),
        "B_se": mats(lambda r: r.fit.se_B),
        "M_se": mats(lambda r: r.fit.se_M),
        "K_lo": mats(lambda r: r.fit.ci_K[0]),
        "K_hi": mats(lambda r: r.fit.ci_K[1]),
        "B_lo": mats(lambda r: r.fit.ci_B[0]),
        "B_hi": mats(lambda r: r.fit.ci_B[1]),
        "M_lo": mats(lambda r: r.fit.ci_M[0]),
        "M_hi": mats(lambda r: r.fit.ci_M[1]),
        "Kref": mats(lambda r: r.reference.K),
        "Bref": mats(lambda r: r.reference.B),
        "Mref": mats(lambda r: r.reference.M),
        "Mcyl": mats(lambda r: r.M_cyl),
    }
    data = {
        "x": scal(lambda r: r.target[0]),
        "y": scal(lambda r: r.target[1]),
        "hand_x": scal(lambda r: r.trials.hand[0]),
        "hand_y": scal(lambda r: r.trials.hand[1]),
        "elbow_x": scal(lambda r: r.trials.elbow[0]),
        "elbow_y": scal(lambda r: r.trials.elbow[1]),
        "line": xr.DataArray(np.array([s.line for s in specs], dtype=object), dims=("condition",)),
        "vaf": scal(lambda r: r.fit.vaf),
        "vaf_x": scal(lambda r: r.fit.vaf_axes[0]),
        "vaf_y": scal(lambda r: r.fit.vaf_axes[1]),
        "condition_number": scal(lambda r: r.fit.condition_number),
        "activation_floor": scal(lambda r: r.hold.floor),
        "max_activation": scal(lambda r: r.hold.activations.max()),
        "rest_force": scal(lambda r: np.linalg.norm(r.trials.rest_force)),
        "hand_force_x": scal(lambda r: r.hand_force[0]),
        "hand_force_y": scal(lambda r: r.hand_force[1]),
        "joint_torque_shoulder": scal(lambda r: r.joint_torque[0]),
        "joint_torque_elbow": scal(lambda r: r.joint_torque[1]),
        "max_displacement": scal(max_displacement),
        "muscle_stiffness": xr.DataArray(
            np.array([r.muscle_stiffness.model for r in results], dtype=object),
            dims=("condition",),
        ),
        "spring_stiffness": scal(lambda r: r.springs.total if r.springs is not None else 0.0),
        "quality": xr.DataArray(
            np.array([_quality(r, amplitude) for r in results], dtype=object), dims=("condition",)
        ),
        **fit,
        **sig,
    }
    for name, values in (extra or {}).items():
        data[name] = xr.DataArray(np.asarray(values), dims=("condition",))
    ds = xr.Dataset(
        data,
        coords={
            "condition": labels,
            "row": _XY,
            "col": _XY,
            "axis": _XY,
            "direction": np.degrees(first.directions),
            "time": first.time,
        },
        attrs={
            "config": config_toml,
            "versions": json.dumps(package_versions()),
            "created": datetime.now(UTC).isoformat(timespec="seconds"),
            "engine": engine,
            "model": model,
            **({"model_sha256": sha} if (sha := model_file_sha256(model)) else {}),
            **_muscle_stiffness_attrs(results),
        },
    )
    ds["activation_floor"].attrs.update(units="1", long_name="activation floor of every muscle")
    ds["max_activation"].attrs.update(units="1", long_name="largest holding activation")
    ds["rest_force"].attrs.update(
        units="N", long_name="planar hand force at rest (≈ |hand force held|)"
    )
    ds["max_displacement"].attrs.update(units="m", long_name="largest handle displacement |dX|")
    ds["quality"].attrs.update(long_name='"ok", or why to read the condition with care')
    ds["muscle_stiffness"].attrs.update(
        long_name="muscle-stiffness model added to the Hill muscles (docs/muscle_stiffness.md)"
    )
    ds["spring_stiffness"].attrs.update(
        units="N/m", long_name="sum over the arm muscles of the muscle-stiffness springs"
    )
    return with_metadata(ds)
