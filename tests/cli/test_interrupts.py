"""Issue 23 items 1, 3 and 6: one run at a time in a directory, stale temporaries cleaned, and
how a command ends when it is interrupted or fails — one line, the status, and "finished
results are kept" only when something was.

In-process through ``typer.testing.CliRunner`` where a stand-in can raise at the right moment;
real signals in real subprocesses (the slow tier), with bounded waits.
"""

from __future__ import annotations

import errno
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from armimpedance.cli import app
from armimpedance.cli.exits import exit_status, keep
from armimpedance.report import read_results
from armimpedance.sweep.lock import DirectoryLock

#: A short protocol: a posture of the small arm in well under a second.
TINY = "[protocol]\nn_directions = 4\nduration = 0.3\nsettle_time = 0.2\n"
#: Bound on any wait for a subprocess (s).
WAIT = 120.0


@pytest.fixture
def tiny(tmp_path: Path) -> Path:
    path = tmp_path / "tiny.toml"
    path.write_text(TINY, encoding="utf-8")
    return path


def _run(tiny: Path, out: Path, *extra: str):  # type: ignore[no-untyped-def]
    args = ["run", "--config", str(tiny), "--postures", "0.23,0.33", "--model", "small_arm",
            "--workers", "1", "--out", str(out), *extra]  # fmt: skip
    return CliRunner().invoke(app, args)


def _only_line(stderr: str) -> str:
    assert "Traceback" not in stderr, stderr
    lines = [line for line in stderr.splitlines() if line.strip()]
    assert len(lines) == 1, stderr
    return lines[0]


def _temporaries(root: Path) -> list[Path]:
    return [p for p in root.rglob("*") if p.name.endswith(".tmp")]


# ------------------------------------------------------------------ the lock (item 3)
def test_a_run_into_a_locked_directory_is_refused_before_any_work(
    tmp_path: Path, tiny: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Another process computing into --out (its lock held): one line naming it, exit 2,
    nothing built or written."""
    from armimpedance.model.registry import EngineEntry

    def load(self):  # type: ignore[no-untyped-def]
        raise AssertionError(f"the {self.engine} engine was built")

    monkeypatch.setattr(EngineEntry, "load", load)
    out = tmp_path / "res"
    out.mkdir()
    holder = DirectoryLock(out, "run").acquire()  # another open file: flock refuses it too
    try:
        result = _run(tiny, out)
    finally:
        holder.release()
    assert result.exit_code == 2, result.output
    line = _only_line(result.stderr)
    assert f"in use by another run (pid {os.getpid()})" in line and "--out" in line, line
    assert sorted(p.name for p in out.iterdir()) == [".lock"]


def test_stale_temporaries_are_removed_and_nothing_else(
    tmp_path: Path, tiny: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Under the lock, the hidden ``.NAME.RANDOM.tmp`` files a killed run left in --out,
    figures/ and exports/ are removed and counted; a user's ``.notes.tmp``, a link of that
    name (its target outside) and other files stay. The run is then interrupted in-process
    before anything was written: exit 130, and the line does not claim anything was kept."""
    from armimpedance import sweep

    out = tmp_path / "res"
    (out / "figures").mkdir(parents=True)
    (out / "exports").mkdir()
    stale = [
        out / ".impedance.nc.k3j2h1g0.tmp",
        out / ".report.html.a_b0c1d2.tmp",
        out / "figures" / ".ellipses.png.zz99yy88.tmp",
        out / "exports" / ".p01.sto.x.tmp",
    ]
    for p in stale:
        p.write_bytes(b"stale")
    outside = tmp_path / "outside.txt"
    outside.write_text("mine")
    kept = [out / ".notes.tmp", out / "notes.txt", out / "figures" / "old.png"]
    for p in kept:
        p.write_text("mine")
    (out / ".link.abcdefgh.tmp").symlink_to(outside)

    def interrupted(*args, **kwargs):  # type: ignore[no-untyped-def]
        raise KeyboardInterrupt

    monkeypatch.setattr(sweep, "run_postures", interrupted)
    result = _run(tiny, out)
    assert result.exit_code == 130, result.output
    assert f"removed {len(stale)} temporary files left by a killed run" in result.stderr
    assert "interrupted; no results were written" in result.stderr
    assert "kept" not in result.stderr and "Traceback" not in result.stderr
    assert not any(p.exists() for p in stale)
    assert all(p.read_text() == "mine" for p in kept)
    assert (out / ".link.abcdefgh.tmp").is_symlink() and outside.read_text() == "mine"


# ------------------------------------------------------------------ the wording (item 1)
def test_kept_is_said_only_after_a_command_kept_something(
    capsys: pytest.CaptureFixture[str],
) -> None:
    """The OSError, package-error and unexpected-error lines carry "finished results are
    kept" only after :func:`keep`, and then name where; a later :func:`keep` of the same key
    replaces the count, :func:`forget` takes it back."""
    from armimpedance.cli import exits
    from armimpedance.errors import ComputationError

    exits._kept.clear()
    full = OSError(errno.ENOSPC, "No space left on device", "/tmp/x/impedance.nc")
    engine = ComputationError("the mujoco engine cannot be built: broken")
    assert exit_status(full) == 1
    assert exit_status(ZeroDivisionError("division by zero")) == 1
    assert exit_status(KeyboardInterrupt()) == 130
    assert exit_status(engine) == 1
    before = capsys.readouterr().err
    assert "No space left on device (/tmp/x/impedance.nc)" in before
    assert "unexpected ZeroDivisionError" in before and "interrupted" in before
    assert "kept" not in before
    keep("/tmp/x/impedance.nc, impedance.csv")
    keep("1 of 3 postures", key="postures")
    keep("2 of 3 postures", key="postures")
    keep("gone", key="other")
    exits.forget("other")
    try:
        exit_status(full)
        exit_status(ZeroDivisionError("division by zero"))
        exit_status(KeyboardInterrupt())
        exit_status(engine)
    finally:
        exits._kept.clear()
    after = capsys.readouterr().err.splitlines()
    assert len(after) == 4
    assert all("finished results are kept (/tmp/x/impedance.nc, impedance.csv; 2 of 3 postures)"
               in line for line in after), after  # fmt: skip
    assert after[-1].startswith("error: the mujoco engine cannot be built: broken; finished")


def test_a_full_disk_before_anything_was_kept_does_not_say_kept(
    tmp_path: Path, tiny: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """No space for the first posture's file (ENOSPC where the package writes every byte,
    ``os.write``): one line naming the cause and the file, exit 1, no "kept" — nothing was —
    and no store or directory left behind."""
    real = os.write

    def write(fd: int, data) -> int:  # type: ignore[no-untyped-def]
        if os.path.basename(os.readlink(f"/proc/self/fd/{fd}")).startswith(".p01.nc."):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(fd, data)

    monkeypatch.setattr(os, "write", write)
    out = tmp_path / "res"
    result = _run(tiny, out)
    assert result.exit_code == 1, result.output
    line = [ln for ln in result.stderr.splitlines() if ln.startswith("error:")]
    assert len(line) == 1 and "No space left on device" in line[0], result.stderr
    assert f"{out}/postures/conditions/p01.nc" in line[0] and "kept" not in result.stderr
    assert not out.exists()


def test_an_interrupt_after_the_results_were_written_says_kept(
    tmp_path: Path, tiny: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Ctrl-C while the figures are drawn: exit 130, the line names the results kept, and
    they read back (checksums verified)."""
    import armimpedance.report as report

    def interrupted(*args, **kwargs):  # type: ignore[no-untyped-def]
        raise KeyboardInterrupt

    monkeypatch.setattr(report, "make_figures", interrupted)
    out = tmp_path / "res"
    result = _run(tiny, out)
    assert result.exit_code == 130, result.output
    assert f"interrupted; finished results are kept ({out}/impedance.nc" in result.stderr
    assert read_results(out).sizes["condition"] == 1
    assert not _temporaries(out)


def _terminated(result) -> str:  # type: ignore[no-untyped-def]
    """The closing line of a command that SIGTERM ended (exit 143, no traceback)."""
    assert result.exit_code == 128 + signal.SIGTERM, result.output
    assert "Traceback" not in result.stderr
    return str(result.stderr.strip().splitlines()[-1])  # after the progress lines


def test_sigterm_that_a_library_turned_into_its_own_error_ends_as_terminated(
    tmp_path: Path, tiny: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """SIGTERM while the figures are drawn, inside code that catches the interrupt and raises
    its own error (a C extension's callback may): exit 143 and the terminated line naming the
    results, not exit 1 and "the figures or report failed" (CI saw exit 1, 2026-12-20)."""
    import armimpedance.report as report

    def drawn(*args, **kwargs):  # type: ignore[no-untyped-def]
        try:
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(5)  # the handler raises at the next bytecode
        except KeyboardInterrupt as exc:
            raise RuntimeError("Agg: rendering interrupted") from exc
        raise AssertionError("the SIGTERM handler did not run")

    monkeypatch.setattr(report, "make_figures", drawn)
    out = tmp_path / "res"
    line = _terminated(_run(tiny, out))
    assert line.startswith(f"terminated (SIGTERM); finished results are kept ({out}/impedance.nc")
    assert "postures" not in line and "figures or report failed" not in line
    assert read_results(out).sizes["condition"] == 1


def test_sigterm_between_the_results_and_the_stores_removal_names_only_the_results(
    tmp_path: Path, tiny: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """SIGTERM just after impedance.csv is renamed, before the postures' store is removed:
    the line names the results, not also "N of M postures … resumes" (the store they were
    written from; the real-process test below saw both, 2026-12-20)."""
    import armimpedance.report as report

    real = report.write_results

    def written(*args, **kwargs):  # type: ignore[no-untyped-def]
        real(*args, **kwargs)
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(5)

    monkeypatch.setattr(report, "write_results", written)
    out = tmp_path / "res"
    line = _terminated(_run(tiny, out))
    assert (
        line
        == f"terminated (SIGTERM); finished results are kept ({out}/impedance.nc, impedance.csv)"
    )
    assert read_results(out).sizes["condition"] == 1


# ------------------------------------------------------------------ real processes
def _start(out: Path, tiny: Path, postures: str = "seed") -> subprocess.Popen[str]:
    """``python -m armimpedance run`` in a new process; SIGINT at its default (a shell's
    background job would have it ignored, and then Python never raises KeyboardInterrupt)."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    args = [sys.executable, "-m", "armimpedance", "run", "--config", str(tiny), "--postures",
            postures, "--model", "small_arm", "--workers", "1", "--out", str(out)]  # fmt: skip
    return subprocess.Popen(
        args,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )


class _Lines:
    """The lines a process writes to stderr, read as they come."""

    def __init__(self, proc: subprocess.Popen[str]) -> None:
        self.lines: list[str] = []
        assert proc.stderr is not None
        stream = proc.stderr
        self._thread = threading.Thread(target=lambda: self.lines.extend(stream), daemon=True)
        self._thread.start()

    def text(self) -> str:
        self._thread.join(WAIT)
        return "".join(self.lines)


def _until(condition, what: str) -> None:  # type: ignore[no-untyped-def]
    deadline = time.monotonic() + WAIT
    while not condition():
        assert time.monotonic() < deadline, f"waited {WAIT} s for {what}"
        time.sleep(0.01)


def _ended(proc: subprocess.Popen[str]) -> int:
    try:
        return proc.wait(WAIT)
    finally:
        if proc.poll() is None:
            proc.kill()


@pytest.mark.slow  # a new interpreter
def test_ctrl_c_while_starting_is_one_line(tmp_path: Path, tiny: Path) -> None:
    """SIGINT while the commands are imported (numpy mapped, the run not begun): one line,
    exit 130, no traceback (it was 32 lines), nothing written."""
    out = tmp_path / "res"
    proc = _start(out, tiny)
    lines = _Lines(proc)
    maps = Path(f"/proc/{proc.pid}/maps")
    _until(lambda: proc.poll() is not None or "numpy" in maps.read_text(), "numpy's import")
    proc.send_signal(signal.SIGINT)
    assert _ended(proc) == 130, lines.text()
    assert _only_line(lines.text()).startswith("interrupted")
    assert "kept" not in lines.text() and not out.exists()


@pytest.mark.slow  # a run of the small arm in a new interpreter
def test_ctrl_c_while_measuring_keeps_the_postures_measured(tmp_path: Path, tiny: Path) -> None:
    """SIGINT after the first posture was measured: exit 130 and one line (it used to be
    missing, and every posture lost) naming how many postures are kept in --out/postures and
    the command that resumes; their files are there, no temporary file is."""
    out = tmp_path / "res"
    proc = _start(out, tiny)
    lines = _Lines(proc)
    _until(lambda: proc.poll() is not None or any("measured in" in ln for ln in lines.lines),
           "the first posture")  # fmt: skip
    proc.send_signal(signal.SIGINT)
    code = _ended(proc)
    text = lines.text()
    assert code == 130, text
    assert "Traceback" not in text
    (line,) = [ln for ln in text.splitlines() if "measured in" not in ln and "━" not in ln]
    kept = len(list((out / "postures" / "conditions").glob("*.nc")))
    assert kept >= 1
    assert line.startswith(
        f"interrupted; finished results are kept ({kept} of 18 postures in {out}/postures; "
        f"`armimpedance run --config {tiny} --out {out} --postures seed --model small_arm "
        f"--workers 1` resumes, measuring only the other {18 - kept})"
    ), line
    assert not _temporaries(out)


@pytest.mark.slow  # a run of the small arm in a new interpreter
def test_sigterm_after_the_results_leaves_no_temporary_files(tmp_path: Path, tiny: Path) -> None:
    """SIGTERM once the results are written (the figures and report still to come): one line
    naming what is kept, exit 143 (128 + 15), no hidden temporary file anywhere (it left
    1.9 MB), and the results read back."""
    out = tmp_path / "res"
    proc = _start(out, tiny)
    lines = _Lines(proc)
    # impedance.csv is renamed into place last of the three (report/store.py write_results)
    _until(lambda: proc.poll() is not None or (out / "impedance.csv").exists(), "results")
    proc.send_signal(signal.SIGTERM)
    code = _ended(proc)
    text = lines.text()
    assert code == 128 + signal.SIGTERM, text
    assert "Traceback" not in text
    assert f"terminated (SIGTERM); finished results are kept ({out}/impedance.nc" in text, text
    assert not _temporaries(out), _temporaries(out)
    assert read_results(out).sizes["condition"] > 0


@pytest.mark.slow  # two runs of the small arm, side by side
def test_two_runs_started_together_into_one_directory(tmp_path: Path, tiny: Path) -> None:
    """Only one computes and writes; the other is refused in one line, exit 2 (both used to
    exit 0, the first's results silently replaced)."""
    out = tmp_path / "res"
    procs = [_start(out, tiny, "0.23,0.33;0.13,0.33;0.2,0.3") for _ in range(2)]
    readers = [_Lines(p) for p in procs]
    codes = [_ended(p) for p in procs]
    assert sorted(codes) == [0, 2], [r.text() for r in readers]
    refused = readers[codes.index(2)].text()
    assert "Traceback" not in refused
    errors = [ln for ln in refused.splitlines() if ln.startswith("error:")]
    assert len(errors) == 1, refused
    assert "in use by another run" in errors[0] or "already holds results" in errors[0]
    assert read_results(out).sizes["condition"] == 3


@pytest.mark.parametrize("finished", [0, 1])
def test_an_interrupted_sweep_says_kept_only_after_a_condition_finished(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, finished: int
) -> None:
    """The sweep command's line: "no results were written" when Ctrl-C came before any
    condition ended, "finished results are kept (DIR/conditions: …)" once one had (the
    cluster and the measuring replaced by a stand-in that reports ``finished`` conditions)."""
    from armimpedance.sweep.distributed import Sweep

    def run(self, progress=None, **kwargs):  # type: ignore[no-untyped-def]
        import numpy as np
        import xarray as xr

        self.store.create(self.config)
        for cond in self.todo[:finished]:  # recorded, then reported, as the sweep does
            ds = xr.Dataset({"K": (("condition", "row"), np.ones((1, 2)))})
            self.store.write_done(cond.label, ds, 1.0)
            progress(cond.label, "done")
        raise KeyboardInterrupt

    monkeypatch.setattr(Sweep, "connect", lambda self, **kwargs: None)
    monkeypatch.setattr(Sweep, "run", run)
    cfg = tmp_path / "sweep.toml"
    grid = '[sweep.grid]\nkind = "points"\npoints = [[0.23, 0.33], [0.13, 0.33]]\n'
    cfg.write_text(f'[sweep]\nco_contraction = [0.02]\nvariants = ["healthy"]\n{grid}')
    out = tmp_path / "s"
    result = CliRunner().invoke(app, ["sweep", str(cfg), "--out", str(out), "--model", "small_arm"])
    assert result.exit_code == 130, result.output
    assert "Traceback" not in result.stderr
    if finished:
        assert f"interrupted; finished results are kept (1 of 2 conditions in {out}/conditions; " \
               f"`armimpedance sweep {cfg} --out {out} --model small_arm` resumes, measuring " \
               "only the other 1)" in result.stderr  # fmt: skip
    else:
        assert "interrupted; no results were written" in result.stderr
        assert "kept" not in result.stderr
