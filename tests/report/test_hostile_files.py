"""Results files crafted to read outside themselves are refused before xarray opens them: HDF5
external storage, virtual datasets, external and soft links, unknown filters, compression bombs,
files that are not results; a sweep.nc whose names would break the figures. Each crafted file
is first shown to work as an attack when opened naively."""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np
import pytest
import xarray as xr
from typer.testing import CliRunner

from armimpedance.cli import app
from armimpedance.errors import StoreError
from armimpedance.report import read_results, write_results
from armimpedance.report.checksums import CHECKSUM_NAME, checksum_text
from armimpedance.report.store import _netcdf_ready, read_sweep
from armimpedance.report.untrusted import check_hdf5, read_netcdf4

SECRET = b"TOP-SECRET-0123456789"


@pytest.fixture
def secret(tmp_path: Path) -> Path:
    path = tmp_path / "secret.txt"
    path.write_bytes(SECRET)
    return path


@pytest.fixture
def results(tmp_path: Path, small_ds: xr.Dataset) -> Path:
    out = tmp_path / "res"
    write_results(small_ds, out)
    return out


def _add_external(nc: Path, secret: Path) -> None:
    """Give ``nc`` a variable ``leak`` (dim ``leak_n``) whose bytes are ``secret``'s, and the
    checksums of the crafted file (an attacker can write those too)."""
    n = secret.stat().st_size
    xr.Dataset({"leak": (("leak_n",), np.zeros(n, "u1"))}).to_netcdf(
        nc, mode="a", engine="h5netcdf"
    )
    with h5py.File(nc, "a") as f:
        del f["leak"]
        d = f.create_dataset("leak", shape=(n,), dtype="u1", external=[(str(secret), 0, n)])
        d.dims[0].attach_scale(f["leak_n"])
    files = {name: nc.parent / name for name in ("impedance.csv", "impedance.nc")}
    (nc.parent / CHECKSUM_NAME).write_text(checksum_text(files))


def test_external_storage_is_refused_though_xarray_would_read_it(results: Path, secret) -> None:
    nc = results / "impedance.nc"
    _add_external(nc, secret)
    naive = xr.load_dataset(nc, engine="h5netcdf")
    assert bytes(naive["leak"].values) == SECRET  # the attack works on a plain open
    with pytest.raises(StoreError, match=r"/leak uses external storage") as info:
        read_results(results)
    assert "\n" not in str(info.value)


def test_report_on_a_crafted_results_file_refuses_and_leaks_nothing(results: Path, secret) -> None:
    _add_external(results / "impedance.nc", secret)
    result = CliRunner().invoke(app, ["report", str(results)])
    assert result.exit_code == 2
    assert "Traceback" not in result.stderr and "external storage" in result.stderr
    assert not (results / "report.html").exists()
    assert not any(SECRET in p.read_bytes() for p in results.rglob("*") if p.is_file()
                   and p.suffix != ".nc")  # fmt: skip


def test_the_genuine_file_still_reads(results: Path, small_ds: xr.Dataset) -> None:
    ds = read_results(results)
    np.testing.assert_array_equal(ds["K"].values, small_ds["K"].values)


def _h5(path: Path, build) -> Path:  # type: ignore[no-untyped-def]
    with h5py.File(path, "w") as f:
        f.create_dataset("x", data=np.arange(3.0))
        build(f)
    return path


def _virtual(f: h5py.File) -> None:
    layout = h5py.VirtualLayout(shape=(3,), dtype="f8")
    layout[:] = h5py.VirtualSource("/etc/other.h5", "x", shape=(3,))
    f.create_virtual_dataset("v", layout)


def _unknown_filter(f: h5py.File) -> None:
    from h5py import h5d, h5p, h5s, h5t, h5z

    dcpl = h5p.create(h5p.DATASET_CREATE)
    dcpl.set_chunk((4,))
    dcpl.set_filter(307, h5z.FLAG_OPTIONAL)  # bzip2's id: a plugin HDF5 would load
    h5d.create(f.id, b"z", h5t.NATIVE_DOUBLE, h5s.create_simple((8,)), dcpl=dcpl)


def _bomb(f: h5py.File) -> None:  # 5 GiB of zeros in a few kB: chunks never written
    f.create_dataset("bomb", shape=(5 * 2**30,), dtype="u1", chunks=(2**20,), compression="gzip")


def _deep(f: h5py.File) -> None:
    g = f
    for i in range(40):
        g = g.create_group(f"g{i}")


@pytest.mark.parametrize(
    ("build", "needle"),
    [
        (lambda f: f.__setitem__("e", h5py.ExternalLink("/etc/x.h5", "/x")), "external link"),
        (lambda f: f.__setitem__("s", h5py.SoftLink("/x")), "soft link"),
        (_virtual, "virtual dataset"),
        (_unknown_filter, "filter 307"),
        (_bomb, "past 4 GiB in memory"),
        (_deep, "nests groups deeper"),
    ],
)
def test_hdf5_features_that_reach_outside_or_explode_are_refused(
    tmp_path: Path, build, needle: str
) -> None:
    path = _h5(tmp_path / "crafted.nc", build)
    with pytest.raises(StoreError, match=needle):
        check_hdf5(path)
    with pytest.raises(StoreError, match=needle):
        read_netcdf4(path)


def test_hard_link_cycles_are_checked_once(tmp_path: Path) -> None:
    def cycle(f: h5py.File) -> None:
        g = f.create_group("g")
        g["back"] = g
        f["again"] = g

    check_hdf5(_h5(tmp_path / "cycle.h5", cycle))


@pytest.mark.parametrize(
    ("content", "needle"),
    [
        (b"CDF\x01" + b"\0" * 60, "is not a NetCDF-4"),
        (b"just text", "is not a NetCDF-4"),
        (b"\x89HDF\r\n\x1a\n" + b"\0" * 100, "is not a readable HDF5 file"),
    ],
)
def test_files_that_are_not_results_are_refused_in_one_line(
    tmp_path: Path, content: bytes, needle: str
) -> None:
    (tmp_path / "impedance.nc").write_bytes(content)
    with pytest.raises(StoreError, match=needle):
        read_results(tmp_path)
    result = CliRunner().invoke(app, ["report", str(tmp_path)])
    assert result.exit_code == 2 and "Traceback" not in result.stderr


def test_a_netcdf4_file_of_another_shape_is_not_results(tmp_path: Path) -> None:
    xr.Dataset({"a": ("n", np.arange(3.0))}).to_netcdf(tmp_path / "impedance.nc", engine="h5netcdf")
    with pytest.raises(StoreError, match="is not a results file of armimpedance"):
        read_results(tmp_path)


def _flat_sweep(path: Path, variant: str) -> None:
    xr.Dataset(
        {
            "posture": ("condition", ["g000"]),
            "variant": ("condition", [variant]),
            "K": (("condition", "row", "col"), np.eye(2)[None]),
        }
    ).to_netcdf(path, engine="h5netcdf")


def test_a_sweep_file_whose_names_would_break_the_figures_is_refused(
    tmp_path: Path, small_ds: xr.Dataset, as_sweep
) -> None:
    (tmp_path / "manifest.json").write_text("{}")
    _flat_sweep(tmp_path / "sweep.nc", "a$\\x$b")
    with pytest.raises(StoreError, match=r"variant 'a\$\\\\x\$b' is not a name"):
        read_sweep(tmp_path / "sweep.nc")
    result = CliRunner().invoke(app, ["report", str(tmp_path)])
    assert result.exit_code == 2 and "is not a name" in result.stderr
    assert not (tmp_path / "report.html").exists()
    n = small_ds.sizes["condition"]
    ok = _sweep_dir(
        tmp_path, as_sweep(small_ds), lambda f: f.assign(variant=("condition", ["d_w-2"] * n))
    )
    assert set(read_sweep(ok / "sweep.nc")["variant"].values) == {"d_w-2"}


# ------------------------------------------------- results of the wrong shape (issue 23, item 7)
def _sweep_dir(tmp_path: Path, flat: xr.Dataset, change) -> Path:  # type: ignore[no-untyped-def]
    """A finished sweep's directory whose sweep.nc is the genuine ``flat`` ``change``d."""
    out = tmp_path / "sweep"
    out.mkdir()
    (out / "manifest.json").write_text("{}")
    _netcdf_ready(change(flat)).to_netcdf(out / "sweep.nc", engine="h5netcdf")
    return out


@pytest.mark.parametrize(
    ("change", "needle"),
    [
        (lambda f: f, None),
        (lambda f: f.drop_vars("K"), "variable 'K' is missing"),
        (lambda f: f.drop_vars("x"), "variable 'x' is missing"),
        (lambda f: f.rename_dims(row="r"), "dimension 'row'"),
        (lambda f: f.assign(K=f["K"].astype(str)), "variable 'K': expected numbers"),
        (lambda f: f.assign(variant=("condition", np.arange(f.sizes["condition"]))), "variant"),
    ],
    ids=["genuine", "no-K", "no-x", "renamed-dim", "text-K", "numeric-variant"],
)
def test_a_sweep_file_of_the_wrong_shape_is_refused_before_any_figure(
    tmp_path: Path, small_ds: xr.Dataset, as_sweep, change, needle: str | None
) -> None:
    out = _sweep_dir(tmp_path, as_sweep(small_ds), change)
    result = CliRunner().invoke(app, ["report", str(out)])
    if needle is None:
        assert result.exit_code == 0, result.output
        return
    assert result.exit_code == 2, result.output
    lines = [line for line in result.stderr.splitlines() if line.startswith("error:")]
    assert len(lines) == 1 and needle in lines[0] and "Traceback" not in result.stderr
    assert not (out / "figures").exists() and not (out / "report.html").exists()


def _crafted_results(tmp_path: Path, ds: xr.Dataset) -> Path:
    out = tmp_path / "crafted"
    out.mkdir()
    _netcdf_ready(ds).to_netcdf(out / "impedance.nc", engine="h5netcdf")
    return out


@pytest.mark.parametrize(
    ("attrs", "needle"),
    [
        ({"config": "this is [ not toml"}, "'config' attribute is not valid TOML"),
        ({"config": "[manipulandum]\nl1 = -0.3\n"}, "l1"),
        ({"versions": "x" * 50_000_000}, "holds 50000000 characters, more than"),
    ],
    ids=["config-not-toml", "config-impossible-manipulandum", "50-MB-attribute"],
)
def test_results_attributes_are_checked_before_any_figure(
    tmp_path: Path, small_ds: xr.Dataset, attrs: dict[str, str], needle: str
) -> None:
    out = _crafted_results(tmp_path, small_ds.assign_attrs(attrs))
    result = CliRunner().invoke(app, ["report", str(out)])
    assert result.exit_code == 2, result.output
    assert needle in result.stderr and "Traceback" not in result.stderr
    assert sorted(p.name for p in out.iterdir()) == ["impedance.nc"]


def test_a_stiffness_of_1e308_is_flagged_not_a_crash(tmp_path: Path, small_ds: xr.Dataset) -> None:
    big = small_ds.copy(deep=True)
    big["K"][0, 0, 0] = 1e308  # finite, but K + Kᵀ overflows
    out = _crafted_results(tmp_path, big)
    result = CliRunner().invoke(app, ["report", str(out)])
    assert result.exit_code == 0, result.output
    assert "Traceback" not in result.stderr
    html = (out / "report.html").read_text(encoding="utf-8")
    assert "K too large: its ellipse overflows" in html
    assert (out / "figures" / "ellipses_line_x.png").stat().st_size > 10_000


def test_a_model_file_is_named_by_its_sha256_in_the_results_and_the_report(tmp_path) -> None:
    """Issue 22: the report says which .osim file it was and its SHA-256; a built-in model
    name has none."""
    import hashlib

    from armimpedance.report.html import configuration_block
    from armimpedance.sweep.dataset import model_file_sha256

    f = tmp_path / "arm.osim"
    f.write_bytes(b"<OpenSimDocument/>")
    digest = hashlib.sha256(b"<OpenSimDocument/>").hexdigest()
    assert model_file_sha256(str(f)) == digest
    assert model_file_sha256("myoarm_r") == "" and model_file_sha256(str(tmp_path)) == ""
    ds = xr.Dataset(attrs={"engine": "opensim 4.6", "model": str(f), "model_sha256": digest})
    block = configuration_block(ds)
    assert "model_sha256" in block and digest in block
    assert "model_sha256" not in configuration_block(xr.Dataset(attrs={"model": "myoarm_r"}))
