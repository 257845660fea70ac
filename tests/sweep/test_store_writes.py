"""Condition files written elsewhere than by the client, and combined without loading them
all (issue 24): where the files live (a local directory, an fsspec object store), what a
worker sends back, the probe that chooses who writes, the journal's batches, and the streamed
``sweep.nc`` / ``sweep.csv``. No dask cluster: the worker side runs in this process."""

from __future__ import annotations

import io
import json
import os
import uuid
from pathlib import Path
from typing import Any

import fsspec
import numpy as np
import pytest
import xarray as xr
from tests.sweep.fake_conditions import fake_task

from armimpedance.config import load_config
from armimpedance.errors import ConfigError
from armimpedance.report.store import read_sweep
from armimpedance.report.table import flat_columns, write_csv
from armimpedance.sweep import Sweep
from armimpedance.sweep import outputs as outputs_module
from armimpedance.sweep.condition_file import condition_bytes
from armimpedance.sweep.delivery import Sink, choose_mode, delivered
from armimpedance.sweep.location import ConditionFiles, condition_files
from armimpedance.sweep.manifest import relative
from armimpedance.sweep.outputs import write_streamed

POINTS = [[0.1 + 0.01 * i, 0.3] for i in range(7)]


def _cfg(points: list[list[float]] = POINTS, **sweep: Any):  # type: ignore[no-untyped-def]
    over = {"sweep.grid": {"kind": "points", "points": points}}
    over.update({f"sweep.{k}": v for k, v in sweep.items()})
    return load_config(overrides=over)


def _memory_url() -> str:
    return f"memory://armimpedance-test-{uuid.uuid4().hex[:8]}"


def _fill(plan: Sweep, sink: Sink | None = None) -> None:
    """Measure every condition of ``plan`` with the fake task, stored as ``sink`` says (the
    worker's side, here), and recorded as the client records what arrives."""
    assert plan.store is not None
    plan.store.create(plan.config)
    plan._lock()
    task = fake_task()
    with plan.store.batch():
        for cond in plan.todo:
            outcome = delivered(task, sink or Sink(plan.store.files, True), cond, plan.config)
            plan._record(outcome)


# ---------------------------------------------------------------- where the files live
@pytest.mark.parametrize(
    ("url", "needle"),
    [
        ("s3://bucket/sweeps", "no fsspec driver for 's3' is installed (Install s3fs"),
        ("gcs://bucket/sweeps", "no fsspec driver for 'gcs'"),
        ("nosuchfs://x/y", "fsspec knows no protocol 'nosuchfs'"),
    ],
)
def test_a_store_url_without_its_driver_is_refused_before_anything(
    tmp_path: Path, url: str, needle: str
) -> None:
    with pytest.raises(ConfigError, match=needle.replace("(", r"\(").replace("'", "'")):
        Sweep(_cfg(store_url=url), tmp_path / "out")
    assert not (tmp_path / "out").exists()


def test_a_store_url_needs_a_sweep_directory() -> None:
    with pytest.raises(ConfigError, match="needs a sweep directory"):
        Sweep(_cfg(store_url=_memory_url()), None)


def test_the_store_location_is_an_execution_choice() -> None:
    from armimpedance.sweep.manifest import sweep_id

    assert sweep_id(_cfg(store_url="/shared/x", store_writes="client")) == sweep_id(_cfg())


def test_files_of_another_place_are_under_the_sweep_id(tmp_path: Path) -> None:
    files = condition_files(f"file://{tmp_path}/shared", tmp_path / "out", "abc")
    assert files.local and Path(files.path) == tmp_path / "shared" / "abc"
    url = _memory_url()
    assert condition_files(url, tmp_path / "out", "abc").url == f"{url}/abc"
    assert condition_files("", tmp_path / "out", "abc").path == str(tmp_path / "out")


@pytest.mark.parametrize("where", ["local", "memory"])
def test_files_are_written_whole_and_read_back_bounded(tmp_path: Path, where: str) -> None:
    files = (
        ConditionFiles(path=str(tmp_path))
        if where == "local"
        else ConditionFiles(url=_memory_url())
    )
    files.make_dirs("conditions")
    files.write("conditions/a.nc", b"x" * 100)
    assert files.read("conditions/a.nc", 1000) == b"x" * 100
    assert files.read("conditions/a.nc", 10) == b"x" * 11  # the limit + 1 shows a larger file
    assert files.read("conditions/missing.nc", 10) is None
    files.remove("conditions/a.nc")
    assert files.read("conditions/a.nc", 10) is None
    if where == "local":
        assert not list((tmp_path / "conditions").iterdir())  # no temporary left behind


# ---------------------------------------------------------------- what a worker sends back
def test_the_worker_writes_or_sends_the_same_bytes(tmp_path: Path) -> None:
    cfg = _cfg()
    plan = Sweep(cfg, tmp_path / "out")
    cond = plan.conditions[0]
    files = ConditionFiles(url=_memory_url())
    task = fake_task()
    written = delivered(task, Sink(files, True), cond, cfg)
    sent = delivered(task, Sink(files, False), cond, cfg)
    expected = condition_bytes(task(cond, cfg).dataset)
    assert written.dataset is None and written.written and written.payload is None
    assert files.read(relative(cond.label), 10**6) == expected == sent.payload
    assert written.sha256 == sent.sha256 and written.size == len(expected)
    assert not sent.written and sent.dataset is None


def test_a_worker_that_loses_the_store_fails_its_condition_with_the_reason(
    tmp_path: Path,
) -> None:
    cfg = _cfg()
    plan = Sweep(cfg, tmp_path / "out")
    lost = ConditionFiles(path=str(tmp_path / "unmounted"))  # no conditions/ directory there
    out = delivered(fake_task(), Sink(lost, True), plan.conditions[0], cfg)
    assert out.status == "failed" and out.dataset is None and not out.written
    assert f"could not write to the store {tmp_path / 'unmounted'}" in out.error
    assert "FileNotFoundError" in out.error


# ---------------------------------------------------------------- who writes: the probe
class _Client:
    """The two calls of a dask client the probe makes; each "worker" runs in this process,
    writing through ``seen`` (its own view of the store)."""

    def __init__(self, views: dict[str, ConditionFiles]) -> None:
        self.views = views

    def scheduler_info(self) -> dict[str, Any]:
        return {"workers": dict.fromkeys(self.views)}

    def run(self, fn, files, *args, workers):  # type: ignore[no-untyped-def]
        (address,) = workers
        return {address: fn(self.views[address], *args)}


def test_workers_that_see_the_store_write_it(tmp_path: Path) -> None:
    files = ConditionFiles(url=_memory_url())
    client = _Client({"tcp://w1:1": files, "tcp://w2:1": files})
    assert choose_mode(client, files, "auto") == (True, "")
    assert choose_mode(client, files, "workers") == (True, "")
    assert choose_mode(client, files, "client") == (False, "")
    assert not [p for p in fsspec.filesystem("memory").find(files.url[9:]) if "probe" in p]


def test_a_worker_that_cannot_reach_the_store_is_refused_or_leaves_it_to_the_client(
    tmp_path: Path,
) -> None:
    files = ConditionFiles(path=str(tmp_path / "out"))
    (tmp_path / "out" / "conditions").mkdir(parents=True)
    elsewhere = ConditionFiles(path=str(tmp_path / "node-local"))  # another file system
    (tmp_path / "node-local" / "conditions").mkdir(parents=True)
    client = _Client({"tcp://w1:1": files, "tcp://w2:1": elsewhere})
    with pytest.raises(ConfigError, match=r'store_writes = "workers": worker tcp://w2:1 cannot'):
        choose_mode(client, files, "workers")
    writes, note = choose_mode(client, files, "auto")
    assert not writes and "the client writes the condition files" in note
    assert not list((tmp_path / "out" / "conditions").iterdir())  # probe files removed


# ---------------------------------------------------------------- both modes, one store
@pytest.mark.parametrize("where", ["local", "memory"])
def test_workers_and_client_writes_store_the_same_bits(tmp_path: Path, where: str) -> None:
    url = "" if where == "local" else _memory_url()
    stores = []
    for writes in (True, False):
        plan = Sweep(_cfg(store_url=url), tmp_path / f"out-{writes}")
        _fill(plan, Sink(plan.store.files, writes))  # type: ignore[union-attr]
        stores.append(plan)
    a, b = (p.store for p in stores)
    for label in a.done_labels():  # type: ignore[union-attr]
        rel = relative(label)
        assert a.files.read(rel, 10**6) == b.files.read(rel, 10**6)  # type: ignore[union-attr]
        assert (
            a.manifest["conditions"][label]["sha256"] == b.manifest["conditions"][label]["sha256"]
        )  # type: ignore[union-attr]
    for plan in stores:
        plan._unlock()


def test_a_changed_object_in_the_store_is_recomputed_and_left_out(tmp_path: Path) -> None:
    url = _memory_url()
    plan = Sweep(_cfg(store_url=url), tmp_path / "out")
    _fill(plan)
    plan._unlock()
    files = plan.store.files  # type: ignore[union-attr]
    victim = plan.conditions[2].label
    data = bytearray(files.read(relative(victim), 10**6))  # type: ignore[arg-type]
    data[-1] ^= 1
    files.write(relative(victim), bytes(data))
    again = Sweep(_cfg(store_url=url), tmp_path / "out")
    assert [c.label for c in again.todo] == [victim]
    assert "SHA-256 differs" in again.store.problems[victim]  # type: ignore[union-attr]


# ---------------------------------------------------------------- the journal's batches
def test_a_batch_of_conditions_is_journalled_with_one_fsync(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    many = [[0.1 + 1e-4 * i, 0.3] for i in range(320)]  # the manifest is rewritten every 10
    plan = Sweep(_cfg(many), tmp_path / "out")
    calls: list[int] = []
    real = os.fsync
    monkeypatch.setattr(os, "fsync", lambda fd: (calls.append(fd), real(fd)))
    plan.store.create(plan.config)  # type: ignore[union-attr]
    plan._lock()
    before = len(calls)
    with plan.store.batch():  # type: ignore[union-attr]
        for cond in plan.todo[:5]:
            plan.store.write_outcome(cond.label, "skipped", "PostureError: x")  # type: ignore[union-attr]
        assert len(calls) == before  # held until the batch ends
    journal = (tmp_path / "out" / "journal.jsonl").read_text().splitlines()
    assert len(journal) == 5 and len(calls) == before + 1
    plan._unlock()


# ---------------------------------------------------------------- the streamed combine
def test_the_streamed_sweep_nc_and_csv_are_those_of_the_in_memory_path(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    plan = Sweep(_cfg(), tmp_path / "out")
    _fill(plan)
    sizes: list[int] = []
    real = outputs_module.combine_raw

    def counting(datas, fallback):  # type: ignore[no-untyped-def]
        sizes.append(len(datas))
        return real(datas, lambda: pytest.fail("the chunk was read file by file"))

    monkeypatch.setattr(outputs_module, "combine_raw", counting)
    paths = write_streamed(plan, chunk=3)
    assert sizes == [3, 3, 1]  # never more than a chunk of conditions in memory
    monkeypatch.setattr(outputs_module, "combine_raw", real)
    flat = plan.flat()  # each file opened by xarray, then concatenated
    streamed = read_sweep(paths["netcdf"])
    assert streamed.identical(xr.open_dataset(io.BytesIO(_whole(flat)), engine="h5netcdf"))
    assert streamed.sizes["condition"] == 7
    write_csv(flat_columns(flat), tmp_path / "whole.csv")
    assert paths["csv"].read_text() == (tmp_path / "whole.csv").read_text()
    plan._unlock()


def _whole(flat: xr.Dataset) -> bytes:
    return bytes(flat.to_netcdf(engine="h5netcdf"))


def test_a_file_changed_before_combining_is_left_out_and_listed(tmp_path: Path) -> None:
    plan = Sweep(_cfg(), tmp_path / "out")
    _fill(plan)
    victim = plan.conditions[4].label
    path = tmp_path / "out" / relative(victim)
    data = bytearray(path.read_bytes())
    data[-3] ^= 1
    path.write_bytes(bytes(data))
    paths = write_streamed(plan, chunk=2)
    streamed = read_sweep(paths["netcdf"])
    assert victim not in streamed["condition"].values and streamed.sizes["condition"] == 6
    assert victim in json.loads(streamed.attrs["failed"])
    assert any(victim in note for note in plan.notes)
    assert np.isfinite(streamed["K"].values).all()
    plan._unlock()
