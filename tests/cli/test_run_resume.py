"""Issue 23 item 1: ``run`` keeps each posture as it finishes and the same command resumes it;
a full disk is one line naming the file and its cause, never a crash, and leaves the last good
files; the closing line says what was kept and the command that resumes.

In-process through ``typer.testing.CliRunner`` (the small arm, a short protocol); a full disk is
simulated where every result byte is written, ``os.write`` (``report/atomic.py``
``put_bytes``), and made real in subprocesses with ``RLIMIT_FSIZE`` (the slow tier: libhdf5
crashed there, exit 139, as on a full file system).
"""

from __future__ import annotations

import errno
import os
import resource
import shlex
import signal
import subprocess
import sys
from datetime import UTC, datetime
from pathlib import Path

import pytest
from typer.testing import CliRunner

from armimpedance.cli import app
from armimpedance.report import read_results

TINY = "[protocol]\nn_directions = 4\nduration = 0.3\nsettle_time = 0.2\n"
THREE = "0.23,0.33;0.13,0.33;0.2,0.3"
RESULTS = ("impedance.nc", "impedance.csv", "impedance.sha256")


@pytest.fixture
def tiny(tmp_path: Path) -> Path:
    path = tmp_path / "tiny.toml"
    path.write_text(TINY, encoding="utf-8")
    return path


@pytest.fixture
def measured(monkeypatch: pytest.MonkeyPatch) -> list[tuple[float, float]]:
    """The targets measured, in order (the runner's ``measure``, counted)."""
    from armimpedance.sweep import runner

    calls: list[tuple[float, float]] = []
    real = runner.measure

    def counted(x, y, *args, **kwargs):  # type: ignore[no-untyped-def]
        calls.append((x, y))
        return real(x, y, *args, **kwargs)

    monkeypatch.setattr(runner, "measure", counted)
    return calls


@pytest.fixture
def steady_clock(monkeypatch: pytest.MonkeyPatch) -> None:
    """The two things of a run that are not reproducible — each posture's wall and CPU
    seconds, and the time the run began — made constant, so two runs can be compared byte
    for byte."""
    from armimpedance.sweep import runner, store

    class Still:
        t0 = 0.0

        def elapsed(self) -> tuple[float, float]:
            return 1.5, 1.25

    class Clock:
        @staticmethod
        def now(tz=None):  # type: ignore[no-untyped-def]
            return datetime(2026, 12, 19, 12, 0, tzinfo=UTC)

    monkeypatch.setattr(runner, "Stopwatch", Still)
    monkeypatch.setattr(store, "datetime", Clock)


def _args(tiny: Path, out: Path, *extra: str) -> list[str]:
    return ["run", "--config", str(tiny), "--postures", THREE, "--model", "small_arm",
            "--workers", "1", "--out", str(out), *extra]  # fmt: skip


def _run(args: list[str]):  # type: ignore[no-untyped-def]
    return CliRunner().invoke(app, args)


def _error_line(stderr: str) -> str:
    assert "Traceback" not in stderr, stderr
    lines = [ln for ln in stderr.splitlines() if ln.startswith(("error:", "interrupted"))]
    assert len(lines) == 1, stderr
    return lines[0]


def _resume_args(line: str) -> list[str]:
    """The command the closing line names (between backticks), as CLI arguments."""
    command = shlex.split(line.split("`")[1])
    assert command[:2] == ["armimpedance", "run"], line
    return command[1:]


def _interrupt_at_put(monkeypatch: pytest.MonkeyPatch, n: int) -> None:
    """Ctrl-C when the ``n``-th posture is about to be kept (``n - 1`` are)."""
    from armimpedance.sweep.run_store import PostureStore

    real = PostureStore.put
    count = [0]

    def put(self, spec, measured):  # type: ignore[no-untyped-def]
        count[0] += 1
        if count[0] == n:
            raise KeyboardInterrupt
        return real(self, spec, measured)

    monkeypatch.setattr(PostureStore, "put", put)


def _full_disk_at(monkeypatch: pytest.MonkeyPatch, name: str, cause: int = errno.ENOSPC):
    """``os.write`` fails with ``cause`` for the temporary files of ``name`` (the hidden
    ``.NAME.RANDOM.tmp`` every result is written to), as a full file system fails it."""
    real = os.write

    def write(fd: int, data) -> int:  # type: ignore[no-untyped-def]
        target = os.readlink(f"/proc/self/fd/{fd}") if os.path.exists("/proc/self/fd") else ""
        if os.path.basename(target).startswith(f".{name}."):
            raise OSError(cause, os.strerror(cause))
        return real(fd, data)

    monkeypatch.setattr(os, "write", write)


# ------------------------------------------------------------------ resume
def test_an_interrupted_run_resumes_to_the_same_bytes(
    tmp_path: Path, tiny: Path, monkeypatch: pytest.MonkeyPatch, measured, steady_clock
) -> None:
    """Ctrl-C when the third posture ends: exit 130, the line names the 2 of 3 postures kept
    and the command that resumes; that command measures only the third, and its
    impedance.nc, .csv and .sha256 are byte for byte those of a run never interrupted."""
    whole = tmp_path / "whole"
    assert _run(_args(tiny, whole)).exit_code == 0
    assert len(measured) == 3 and not (whole / "postures").exists()  # folded and removed
    measured.clear()

    out = tmp_path / "res"
    with monkeypatch.context() as m:
        _interrupt_at_put(m, 3)
        first = _run(_args(tiny, out))
    assert first.exit_code == 130, first.output
    line = _error_line(first.stderr)
    assert line.startswith(f"interrupted; finished results are kept (2 of 3 postures in {out}"), (
        line
    )
    assert "resumes, measuring only the other 1)" in line
    assert not any((out / f).exists() for f in RESULTS)
    assert sorted(p.name for p in (out / "postures" / "conditions").iterdir()) == [
        "p01.nc",
        "p02.nc",
    ]
    measured.clear()

    second = _run(_resume_args(line))
    assert second.exit_code == 0, second.output
    assert "2 of 3 postures already measured" in second.stderr
    assert measured == [(0.2, 0.3)]
    for name in RESULTS:
        assert (out / name).read_bytes() == (whole / name).read_bytes(), name
    assert not (out / "postures").exists()
    assert read_results(out).sizes["condition"] == 3


@pytest.mark.parametrize(
    ("change", "named"),
    [
        (["--config", "longer"], "protocol.duration"),
        (["--postures", "0.23,0.33;0.13,0.33"], "postures"),
    ],
)
def test_a_changed_run_is_refused_and_overwrite_starts_again(
    tmp_path: Path,
    tiny: Path,
    monkeypatch: pytest.MonkeyPatch,
    measured,
    change: list[str],
    named: str,
) -> None:
    """Stored postures of another configuration (or of other postures) are never mixed in:
    one line naming what differs and --overwrite, exit 2, nothing measured, the store left;
    with --overwrite they are discarded and every posture is measured."""
    out = tmp_path / "res"
    with monkeypatch.context() as m:
        _interrupt_at_put(m, 2)
        assert _run(_args(tiny, out)).exit_code == 130
    stored = (out / "postures" / "conditions" / "p01.nc").read_bytes()
    measured.clear()
    args = _args(tiny, out)
    if change[0] == "--config":
        longer = tmp_path / "longer.toml"
        longer.write_text(TINY.replace("duration = 0.3", "duration = 0.35"), encoding="utf-8")
        change = ["--config", str(longer)]
    for option, value in zip(change[::2], change[1::2], strict=True):
        args[args.index(option) + 1] = value
    refused = _run(args)
    assert refused.exit_code == 2, refused.output
    line = _error_line(refused.stderr)
    assert f"{out / 'postures'} holds postures of another run" in line and named in line, line
    assert "--overwrite" in line and "kept" not in line
    assert measured == []
    assert (out / "postures" / "conditions" / "p01.nc").read_bytes() == stored
    again = _run([*args, "--overwrite"])
    assert again.exit_code == 0, again.output
    assert len(measured) == len(args[args.index("--postures") + 1].split(";"))
    assert not (out / "postures").exists()


# ------------------------------------------------------------------ a full disk
def test_a_full_disk_at_the_results_keeps_the_postures_and_resumes(
    tmp_path: Path, tiny: Path, monkeypatch: pytest.MonkeyPatch, measured
) -> None:
    """No space for impedance.nc: one line naming the file and the cause, then the postures
    kept and the command that resumes (it used to say "kept" of nothing, or crash with
    exit 139); no result file or temporary is left. With space again, that command writes
    the results without measuring anything."""
    out = tmp_path / "res"
    with monkeypatch.context() as m:
        _full_disk_at(m, "impedance.nc")
        result = _run(_args(tiny, out))
    assert result.exit_code == 1, result.output
    line = _error_line(result.stderr)
    assert line.startswith(f"error: No space left on device ({out}/impedance.nc); "), line
    assert "finished results are kept (3 of 3 postures in" in line
    assert "resumes, writing the results without measuring again)" in line
    assert not any((out / f).exists() for f in RESULTS)
    assert not [p for p in out.rglob("*") if p.name.endswith(".tmp")]
    measured.clear()
    again = _run(_resume_args(line))
    assert again.exit_code == 0, again.output
    assert "3 of 3 postures already measured" in again.stderr
    assert measured == [] and read_results(out).sizes["condition"] == 3


def test_a_failed_write_leaves_the_last_good_results(
    tmp_path: Path, tiny: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """--overwrite onto finished results and the disk full at the CSV (the last of the three
    written): every one of the old files is still there, unchanged, and still verifies."""
    out = tmp_path / "res"
    assert _run(_args(tiny, out)).exit_code == 0
    before = {f: (out / f).read_bytes() for f in RESULTS}
    with monkeypatch.context() as m:
        _full_disk_at(m, "impedance.csv")
        result = _run(_args(tiny, out, "--overwrite"))
    assert result.exit_code == 1, result.output
    assert f"No space left on device ({out}/impedance.csv)" in _error_line(result.stderr)
    assert {f: (out / f).read_bytes() for f in RESULTS} == before
    assert read_results(out).sizes["condition"] == 3


def test_a_full_disk_while_keeping_a_posture_keeps_the_ones_before(
    tmp_path: Path, tiny: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """No space for the second posture's file: the run stops there with one line naming that
    file, and says the one posture kept."""
    from armimpedance.sweep import run_store

    real = run_store.PostureStore.put
    count = [0]

    def put(self, spec, res):  # type: ignore[no-untyped-def]
        count[0] += 1
        if count[0] == 2:
            _full_disk_at(monkeypatch, f"{spec.label}.nc")
        return real(self, spec, res)

    monkeypatch.setattr(run_store.PostureStore, "put", put)
    out = tmp_path / "res"
    result = _run(_args(tiny, out))
    assert result.exit_code == 1, result.output
    line = _error_line(result.stderr)
    assert f"No space left on device ({out}/postures/conditions/p02.nc)" in line, line
    assert "finished results are kept (1 of 3 postures in" in line
    assert count[0] == 2  # the third was not measured


def test_a_full_disk_at_sweep_nc_is_one_line(tmp_path: Path, monkeypatch) -> None:
    """Combining a sweep: no space for sweep.nc is an OSError naming it, the sweep.nc and
    sweep.csv written before left as they were."""
    import numpy as np
    import xarray as xr

    from armimpedance.sweep.outputs import write_sweep_outputs

    flat = xr.Dataset(
        {"K": (("condition", "row"), np.ones((2, 2)))}, coords={"condition": ["a", "b"]}
    )
    paths = write_sweep_outputs(flat, tmp_path)
    before = {k: p.read_bytes() for k, p in paths.items()}
    _full_disk_at(monkeypatch, "sweep.nc")
    with pytest.raises(OSError, match="No space left on device") as info:
        write_sweep_outputs(flat * 2, tmp_path)
    assert info.value.filename == str(tmp_path / "sweep.nc")
    assert {k: p.read_bytes() for k, p in paths.items()} == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sweep.csv", "sweep.nc"]


# ------------------------------------------------------------------ the wording
def test_a_command_that_kept_nothing_says_nothing_kept(
    tmp_path: Path, tiny: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """An unexpected error before any posture was kept: no "kept" in the line, and the run
    leaves no store behind."""
    from armimpedance import sweep

    def broken(*args, **kwargs):  # type: ignore[no-untyped-def]
        raise ZeroDivisionError("division by zero")

    monkeypatch.setattr(sweep, "run_postures", broken)
    out = tmp_path / "res"
    result = _run(_args(tiny, out))
    assert result.exit_code == 1, result.output
    line = _error_line(result.stderr)
    assert "unexpected ZeroDivisionError" in line and "kept" not in line, line
    assert not out.exists()


# ------------------------------------------------------------------ real processes
def _limited(limit: int):  # type: ignore[no-untyped-def]
    """A preexec_fn: files of at most ``limit`` bytes, a longer write failing with EFBIG
    (SIGXFSZ ignored), as a full disk fails it."""

    def setup() -> None:
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    return setup


def _cli(args: list[str], limit: int | None = None) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    return subprocess.run(
        [sys.executable, "-m", "armimpedance", *args],
        capture_output=True,
        text=True,
        env=env,
        timeout=600,
        preexec_fn=_limited(limit) if limit else None,
    )


@pytest.mark.slow  # runs of the small arm in new interpreters
def test_a_file_too_large_for_the_disk_is_one_line_not_a_crash(tmp_path: Path, tiny: Path):
    """Files limited to 200 kB (each posture's ≈ 94 kB fits, impedance.nc's ≈ 340 kB does
    not): libhdf5 used to crash (exit 139, an empty directory); now exit 1, one line naming
    impedance.nc and "File too large", the 3 postures kept; the same command, without the
    limit, writes the results without measuring again."""
    out = tmp_path / "res"
    args = _args(tiny, out)
    first = _cli(args, limit=200_000)
    assert first.returncode == 1, first.stderr
    line = _error_line(first.stderr)
    assert line.startswith(f"error: File too large ({out}/impedance.nc); finished results are "
                           "kept (3 of 3 postures"), line  # fmt: skip
    second = _cli(_resume_args(line))
    assert second.returncode == 0, second.stderr
    assert "3 of 3 postures already measured" in second.stderr
    assert " m measured in " not in second.stderr
    assert read_results(out).sizes["condition"] == 3


SWEEP = """
[protocol]
n_directions = 4
duration = 0.3

[sweep]
settle_time = 0.2

[sweep.grid]
kind = "points"
points = [[0.23, 0.33], [0.13, 0.33]]
"""


@pytest.mark.slow  # a sweep on a local dask cluster
def test_a_sweep_nc_too_large_for_the_disk_keeps_the_last_one(tmp_path: Path) -> None:
    """A finished sweep combined again with files limited to 30 kB (sweep.nc ≈ 54 kB, each
    condition ≈ 14 kB): exit 1 (was 139), one line naming sweep.nc and the conditions kept,
    and the sweep.nc written before is still there, unchanged."""
    cfg = tmp_path / "sweep.toml"
    cfg.write_text(SWEEP, encoding="utf-8")
    out = tmp_path / "s"
    args = ["sweep", str(cfg), "--out", str(out), "--workers", "1"]
    assert _cli(args).returncode == 0
    before = (out / "sweep.nc").read_bytes()
    again = _cli(args, limit=30_000)
    assert again.returncode == 1, again.stderr
    line = _error_line(again.stderr)
    assert line.startswith(f"error: File too large ({out}/sweep.nc); finished results are kept "
                           f"(2 of 2 conditions in {out}/conditions"), line  # fmt: skip
    assert (out / "sweep.nc").read_bytes() == before


@pytest.mark.parametrize("overwrite", [False, True])
def test_a_run_into_a_sweeps_directory_is_refused_before_any_work(tmp_path, overwrite) -> None:
    """Issue 23's loose end: `run --overwrite` into a sweep's directory mixed the two kinds of
    output. Refused in one line (exit 2), the sweep's files untouched, nothing measured."""
    out = tmp_path / "sw"
    out.mkdir()
    (out / "manifest.json").write_text("{}", encoding="utf-8")
    (out / "sweep.nc").write_bytes(b"sweep results")
    args = ["run", "--postures", "0.23,0.33", "--out", str(out)]
    res = CliRunner().invoke(app, args + (["--overwrite"] if overwrite else []))
    assert res.exit_code == 2, res.output
    (line,) = [ln for ln in res.output.splitlines() if ln.strip()]
    assert "holds a sweep (manifest.json, sweep.nc)" in line and "another --out" in line
    assert sorted(p.name for p in out.iterdir()) == ["manifest.json", "sweep.nc"]
    assert (out / "sweep.nc").read_bytes() == b"sweep results"
