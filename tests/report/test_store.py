"""Results storage: CSV contract, NetCDF round-trip, refusal to overwrite, atomic writes."""

from __future__ import annotations

import csv
import errno
import os
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from armimpedance.report import (
    CSV_COLUMNS,
    dataset_to_frame,
    read_results,
    write_results,
)
from armimpedance.report.schema import CSV_STANDARD_EXTRA


def _read_csv(path: Path) -> tuple[list[str], list[list[str]]]:
    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def _listing(directory: Path) -> dict[str, tuple[bytes, int]]:
    return {p.name: (p.read_bytes(), p.stat().st_mtime_ns) for p in directory.iterdir()}


def test_csv_starts_with_the_contract_columns(small_ds: xr.Dataset, tmp_path: Path) -> None:
    paths = write_results(small_ds, tmp_path)
    header, rows = _read_csv(paths["csv"])
    assert header[: len(CSV_COLUMNS)] == list(CSV_COLUMNS)
    assert header[len(CSV_COLUMNS) : len(CSV_COLUMNS) + 4] == [
        "line",
        "vaf_x",
        "vaf_y",
        "condition_number",
    ]
    assert header[len(CSV_COLUMNS) + 4 : len(CSV_COLUMNS) + 8] == [
        "K_se_xx",
        "K_se_xy",
        "K_se_yx",
        "K_se_yy",
    ]
    assert header == [*CSV_COLUMNS, *CSV_STANDARD_EXTRA]
    assert [r[0] for r in rows] == list(small_ds["condition"].values)


def test_extra_per_condition_variables_become_columns(small_ds: xr.Dataset) -> None:
    n = small_ds.sizes["condition"]
    ds = small_ds.assign(cocontraction=("condition", np.linspace(0.02, 0.2, n)))
    ds = ds.assign_coords(variant=("condition", ["default"] * n))
    ds = ds.assign(Kalt=ds["K"] * 2)  # a further matrix flattens like the others
    columns = list(dataset_to_frame(ds).columns)
    tail = columns[len(CSV_COLUMNS) + len(CSV_STANDARD_EXTRA) :]
    assert tail == ["cocontraction", "Kalt_xx", "Kalt_xy", "Kalt_yx", "Kalt_yy", "variant"]


def test_netcdf_round_trip_is_identical(small_ds: xr.Dataset, tmp_path: Path) -> None:
    write_results(small_ds, tmp_path)
    back = read_results(tmp_path)
    xr.testing.assert_identical(back, small_ds)
    assert back["line"].values.tolist() == small_ds["line"].values.tolist()
    assert back["condition"].values.tolist() == small_ds["condition"].values.tolist()
    assert back.attrs["config"] == small_ds.attrs["config"]


def test_object_strings_round_trip(small_ds: xr.Dataset, tmp_path: Path) -> None:
    ds = small_ds.assign(line=small_ds["line"].astype(object))
    ds = ds.assign_coords(condition=ds["condition"].values.astype(object))
    write_results(ds, tmp_path)
    back = read_results(tmp_path / "impedance.nc")
    assert back["line"].values.tolist() == ["x"] * 4 + ["y"] * 3
    assert back["condition"].values.tolist() == ds["condition"].values.tolist()


def test_csv_equals_netcdf_to_full_precision(small_ds: xr.Dataset, tmp_path: Path) -> None:
    paths = write_results(small_ds, tmp_path)
    header, rows = _read_csv(paths["csv"])
    frame = dataset_to_frame(read_results(tmp_path))
    assert header == list(frame.columns)
    for j, name in enumerate(header):
        column = [r[j] for r in rows]
        if frame[name].dtype.kind == "f":
            # Exact equality: the CSV must carry every bit of the doubles.
            assert [float(v) for v in column] == frame[name].tolist(), name
        else:
            assert column == [str(v) for v in frame[name]], name
    assert float(rows[2][header.index("K_xy")]) == float(
        small_ds["K"].isel(condition=2).sel(row="x", col="y")
    )


def test_refuses_to_overwrite_and_changes_nothing(small_ds: xr.Dataset, tmp_path: Path) -> None:
    write_results(small_ds, tmp_path)
    before = _listing(tmp_path)
    changed = small_ds.assign(K=small_ds["K"] + 1.0)
    with pytest.raises(FileExistsError, match="--overwrite") as err:
        write_results(changed, tmp_path)
    assert "--out" in str(err.value)
    assert _listing(tmp_path) == before


def test_refuses_when_only_one_result_file_exists(small_ds: xr.Dataset, tmp_path: Path) -> None:
    (tmp_path / "impedance.nc").write_bytes(b"someone else's")
    with pytest.raises(FileExistsError):
        write_results(small_ds, tmp_path)
    assert sorted(os.listdir(tmp_path)) == ["impedance.nc"]


def test_overwrite_replaces_both(small_ds: xr.Dataset, tmp_path: Path) -> None:
    write_results(small_ds, tmp_path)
    changed = small_ds.assign(K=small_ds["K"] + 1.0)
    write_results(changed, tmp_path, overwrite=True)
    xr.testing.assert_identical(read_results(tmp_path), changed)
    assert sorted(os.listdir(tmp_path)) == ["impedance.csv", "impedance.nc", "impedance.sha256"]


def _partial_then_fail(monkeypatch, name: str, exc: BaseException) -> None:  # type: ignore[no-untyped-def]
    """``os.write`` — where every byte of the results is written — writes half of what it is
    given for the temporary file of ``name``, then raises ``exc`` (a full disk, an interrupt)."""
    real = os.write

    def write(fd: int, data) -> int:  # type: ignore[no-untyped-def]
        if os.path.basename(os.readlink(f"/proc/self/fd/{fd}")).startswith(f".{name}."):
            real(fd, bytes(data)[: len(data) // 2])
            raise exc
        return real(fd, data)

    monkeypatch.setattr(os, "write", write)


def test_failed_write_leaves_no_file(small_ds, tmp_path, monkeypatch) -> None:
    """A full disk at impedance.nc: an OSError naming it, and neither a final name nor any
    temporary file left."""
    out = tmp_path / "run"
    _partial_then_fail(monkeypatch, "impedance.nc", OSError(errno.ENOSPC, "disk full"))
    with pytest.raises(OSError, match="disk full") as info:
        write_results(small_ds, out)
    assert info.value.filename == str(out / "impedance.nc")
    assert os.listdir(out) == []


def test_failed_overwrite_keeps_previous_files(small_ds, tmp_path, monkeypatch) -> None:
    write_results(small_ds, tmp_path)
    before = _listing(tmp_path)
    _partial_then_fail(monkeypatch, "impedance.nc", OSError(errno.ENOSPC, "disk full"))
    with pytest.raises(OSError):
        write_results(small_ds.assign(K=small_ds["K"] * 2), tmp_path, overwrite=True)
    assert _listing(tmp_path) == before


def test_failed_csv_write_leaves_no_file(small_ds, tmp_path, monkeypatch) -> None:
    _partial_then_fail(monkeypatch, "impedance.csv", KeyboardInterrupt())  # an interrupted run
    with pytest.raises(KeyboardInterrupt):
        write_results(small_ds, tmp_path)
    assert os.listdir(tmp_path) == []


def test_invalid_dataset_is_rejected_before_writing(small_ds, tmp_path) -> None:
    with pytest.raises(ValueError, match="'Mcyl'"):
        write_results(small_ds.drop_vars("Mcyl"), tmp_path / "out")
    assert not (tmp_path / "out").exists()


def test_read_results_reports_a_missing_file(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match=r"impedance\.nc"):
        read_results(tmp_path)


def test_written_files_follow_the_umask(small_ds: xr.Dataset, tmp_path: Path) -> None:
    # Temporary files start private (0600); the final files get the usual permissions.
    umask = os.umask(0)
    os.umask(umask)
    paths = write_results(small_ds, tmp_path)
    assert all(p.stat().st_mode & 0o777 == 0o666 & ~umask for p in paths.values())
