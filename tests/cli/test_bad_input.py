"""Bad input at the command line: one line naming the problem, exit 2 (input) or 1 (a failed
computation), no traceback, checked before any work and never losing what was computed.

In-process through ``typer.testing.CliRunner`` (the app's own group maps the errors, so this is
what the console script does) and, for the same cases, in real subprocesses.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
from typer.testing import CliRunner

from armimpedance.cli import app

#: A short protocol: a posture in about a second.
TINY = "[protocol]\nn_directions = 4\nduration = 0.3\nsettle_time = 0.2\n"

USAGE_ERRORS = [
    [],
    ["bogus"],
    ["run", "--bogus"],
    ["run", "--workers", "abc"],
    ["measure", "abc", "0.33"],
    ["measure", "0.23"],
    ["measure", "0.23", "0.33", "--config"],
    ["sweep"],
    ["report"],
    ["compare-engines", "--directions", "many"],
]


def _invoke(*args: str):  # type: ignore[no-untyped-def]
    return CliRunner().invoke(app, list(args))


def _cli(*args: str, cwd: Path, env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "armimpedance", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=600,
        env={**os.environ, **(env or {})},
    )


def _one_error_line(stderr: str) -> str:
    """The single "error:" line of ``stderr`` (and no traceback)."""
    assert "Traceback" not in stderr
    lines = [line for line in stderr.splitlines() if line.startswith("error:")]
    assert len(lines) == 1, stderr
    return lines[0]


@pytest.fixture
def tiny(tmp_path: Path) -> Path:
    path = tmp_path / "tiny.toml"
    path.write_text(TINY, encoding="utf-8")
    return path


# ------------------------------------------------------------------ usage errors (class 5)
@pytest.mark.parametrize("args", USAGE_ERRORS, ids=lambda a: " ".join(a) or "no-args")
def test_usage_errors_are_one_line_and_exit_2_in_process(args: list[str]) -> None:
    result = _invoke(*args)
    assert result.exit_code == 2, result.output
    line = _one_error_line(result.stderr)
    assert "--help" in line


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        ([], "no command given"),
        (["run", "--workers", "abc"], "--workers"),
        (["measure", "abc", "0.33"], "'x'"),
        (["measure", "0.23"], "Missing argument 'y'"),
    ],
)
def test_usage_errors_in_a_real_process(tmp_path: Path, args: list[str], needle: str) -> None:
    proc = _cli(*args, cwd=tmp_path)
    assert proc.returncode == 2
    assert needle in _one_error_line(proc.stderr)
    assert not list(tmp_path.iterdir())


def test_help_still_works_and_keeps_square_brackets() -> None:
    result = _invoke("run", "--help")
    assert result.exit_code == 0
    assert "overrides [engine] name" in " ".join(result.stdout.split())


def test_error_text_keeps_square_brackets(tmp_path: Path) -> None:
    cfg = tmp_path / "c.toml"
    cfg.write_text("[sweep]\nco_contraction = [0.5, 0.5]\n", encoding="utf-8")
    result = _invoke("sweep", str(cfg), "--out", str(tmp_path / "s"))
    assert result.exit_code == 2
    assert "levels [0.5, 0.5] must be" in _one_error_line(result.stderr)
    cfg.write_text("[sweep]\nco_contraction = [nan]\n", encoding="utf-8")
    result = _invoke("sweep", str(cfg), "--out", str(tmp_path / "s"))
    assert "sweep.co_contraction.0: Input should be a finite number" in result.stderr


def test_messages_with_control_characters_are_escaped(tmp_path: Path) -> None:
    cfg = tmp_path / "c.toml"
    cfg.write_text('[protocol]\n"evil\\u001b]0;pwned\\u0007\\nline" = 1\n', encoding="utf-8")
    result = _invoke("run", "--config", str(cfg))
    assert result.exit_code == 2
    line = _one_error_line(result.stderr)
    assert "\x1b" not in result.stderr and "\\x1b" in line and "unknown key" in line


# ------------------------------------------------------------------ config (class 8)
@pytest.mark.parametrize(
    ("toml", "needle"),
    [
        ('[protocol]\namplitude = "0.002"\n', "write numbers without quotes"),
        ("[protocol]\nrest_speed = inf\n", "protocol.rest_speed: Input should be a finite"),
        ("[manipulandum]\nbase = [nan, 0.62]\n", "manipulandum.base.0: Input should be a finite"),
        ("[arm]\nhand_muscles = 1\n", "arm.hand_muscles: Input should be a valid boolean"),
        ("[protocol]\nn_directions = 4.0\n", "protocol.n_directions"),
        ('engine = "mujoco"\n', "engine"),
        ("[sweep]\nvariants = ['a$x$b']\n", "variant name"),
        (
            "[identification]\nwindow = 0.001\n",
            "identification.window = 0.001 s spans 1 samples at dt = 0.00075 s, too few for "
            "polyorder 4: need at least 5 samples (odd, > polyorder), i.e. window >= 0.00375 s",
        ),
        (
            "[identification]\nwindow = 0.4\n[protocol]\nduration = 0.3\n",
            "more than a trial's 400 (protocol.duration = 0.3 s): need window <= protocol.duration",
        ),
    ],
)
def test_quietly_wrong_config_values_are_refused(tmp_path: Path, toml: str, needle: str) -> None:
    cfg = tmp_path / "c.toml"
    cfg.write_text(toml, encoding="utf-8")
    out = str(tmp_path / "r")
    result = _invoke("run", "--config", str(cfg), "--engine", "mujoco", "--out", out)
    assert result.exit_code == 2, result.output
    assert needle in _one_error_line(result.stderr)
    assert not (tmp_path / "r").exists()


def test_a_directory_as_config_is_named_a_directory(tmp_path: Path) -> None:
    result = _invoke("run", "--config", str(tmp_path))
    assert result.exit_code == 2
    assert "is a directory" in _one_error_line(result.stderr)


def test_a_huge_config_file_is_refused_unread(tmp_path: Path) -> None:
    cfg = tmp_path / "big.toml"
    cfg.write_bytes(b"# " + b"x" * 2_000_000 + b"\n")
    result = _invoke("measure", "0.23", "0.33", "--config", str(cfg))
    assert result.exit_code == 2
    assert "larger than" in _one_error_line(result.stderr)


# ------------------------------------------------------------------ outputs (class 6)
def _read_only_dir(tmp_path: Path) -> Path:
    """A directory this process cannot write: chmod 555, or /proc for root (who ignores it)."""
    if os.geteuid() == 0:
        return Path("/proc/self")
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    return ro


@pytest.mark.parametrize("command", ["run", "sweep", "compare-engines"])
def test_unwritable_outputs_are_refused_before_any_work(
    tmp_path: Path, tiny: Path, command: str
) -> None:
    afile = tmp_path / "afile"
    afile.write_text("x")
    head = {"run": ["run", "--config", str(tiny)], "sweep": ["sweep", str(tiny)]}
    args = head.get(command, [command])
    for out, needle in (
        (afile, "is a file"),
        (afile / "below", "lies under the file"),
        (_read_only_dir(tmp_path) / "res", "cannot be written"),
    ):
        result = _invoke(*args, "--out", str(out))
        assert result.exit_code == 2, result.output
        assert needle in _one_error_line(result.stderr)
    assert afile.read_text() == "x"


def test_a_directory_where_a_result_file_goes_is_refused_up_front(
    tmp_path: Path, tiny: Path
) -> None:
    (tmp_path / "res" / "impedance.csv").mkdir(parents=True)
    result = _invoke("run", "--config", str(tiny), "--out", str(tmp_path / "res"))
    assert result.exit_code == 2
    assert "is a directory where a result file goes" in _one_error_line(result.stderr)


def test_compare_engines_does_not_overwrite_engines_csv(tmp_path: Path) -> None:
    out = tmp_path / "engines"
    out.mkdir()
    (out / "engines.csv").write_text("earlier")
    result = _invoke("compare-engines", "--out", str(out), "--postures", "0.23,0.33")
    assert result.exit_code == 2
    assert "--overwrite" in _one_error_line(result.stderr)
    assert (out / "engines.csv").read_text() == "earlier"


# ------------------------------------------------------------------ one bad posture (class 3)
@pytest.mark.slow
def test_one_posture_raising_anything_loses_nothing(
    tmp_path: Path, tiny: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """In-process (one worker): a ZeroDivisionError at one posture is that posture's failure,
    recorded with its message; the other is measured and written, exit 0."""
    import armimpedance.sweep.runner as runner

    real = runner.measure

    def flaky(x, y, cfg, **kw):  # type: ignore[no-untyped-def]
        if x == 0.13:
            raise ZeroDivisionError("float division by zero")
        return real(x, y, cfg, **kw)

    monkeypatch.setattr(runner, "measure", flaky)
    out = tmp_path / "res"
    result = _invoke(
        "run", "--config", str(tiny), "--postures", "0.23,0.33;0.13,0.33", "--workers", "1",
        "--out", str(out),
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    assert "Traceback" not in result.stderr
    assert "skipped p02: ZeroDivisionError: float division by zero" in result.stderr
    assert len(pd.read_csv(out / "impedance.csv")) == 1


@pytest.mark.slow
def test_no_posture_measured_exits_1_for_a_failed_computation(
    tmp_path: Path, tiny: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import armimpedance.sweep.runner as runner

    def broken(*args, **kw):  # type: ignore[no-untyped-def]
        raise ValueError("singular matrix")

    monkeypatch.setattr(runner, "measure", broken)
    out = tmp_path / "res"
    result = _invoke("run", "--config", str(tiny), "--postures", "0.23,0.33", "--workers", "1",
                     "--out", str(out))  # fmt: skip
    assert result.exit_code == 1
    assert "nothing was written" in _one_error_line(result.stderr)
    assert not out.exists()


@pytest.mark.slow
def test_unreachable_postures_are_skipped_like_a_sweeps(tmp_path: Path, tiny: Path) -> None:
    out = tmp_path / "res"
    proc = _cli(
        "run", "--config", str(tiny), "--postures", "0.23,0.33;2,2;0,0", "--workers", "1",
        "--out", str(out), cwd=tmp_path,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    assert "skipped p02: PostureError" in proc.stderr and "skipped p03: PostureError" in proc.stderr
    frame = pd.read_csv(out / "impedance.csv")
    assert list(frame["condition"]) == ["p01"]
    proc = _cli("run", "--config", str(tiny), "--postures", "2,2", "--out", str(tmp_path / "no"),
                cwd=tmp_path)  # fmt: skip
    assert proc.returncode == 2
    assert "out of reach" in _one_error_line(proc.stderr) or "no posture" in proc.stderr
    assert not (tmp_path / "no").exists()


@pytest.mark.slow
@pytest.mark.parametrize(
    ("args", "code", "needle"),
    [
        (["measure", "0", "0"], 2, "out of reach"),
        (["measure", "0.23", "0.33", "--model", "myoelbow"], 2, "is not a right arm"),
        (["run", "--postures", "0.23,0.33", "--model", "myoelbow"], 2, "is not a right arm"),
    ],
)
def test_measure_and_models_give_one_line(
    tmp_path: Path, tiny: Path, args: list[str], code: int, needle: str
) -> None:
    out = ["--out", str(tmp_path / "r")] if args[0] == "run" else []
    result = _invoke(*args, *out, "--config", str(tiny))
    assert result.exit_code == code, result.output
    assert needle in _one_error_line(result.stderr)
    assert not (tmp_path / "r").exists()


@pytest.mark.slow
def test_a_divergence_at_a_large_time_step_advises_a_smaller_one(tmp_path: Path) -> None:
    """A step the config accepts (1 ms) with a PD law 250× stiffer than the seed's diverges
    while settling: one line naming the posture and the step (exit 1, a computation)."""
    cfg = tmp_path / "dt.toml"
    stiff = "[controller]\nstiffness = 1e6\ndamping = 1e4\n"
    cfg.write_text(TINY + "[numerics]\ntimestep = 0.001\n" + stiff, encoding="utf-8")
    result = _invoke("measure", "0.23", "0.33", "--config", str(cfg))
    assert result.exit_code == 1  # a failed computation, not bad input
    line = _one_error_line(result.stderr)
    assert "(0.230, 0.330) m" in line and "Reduce numerics.timestep (now 0.001 s" in line


@pytest.mark.slow
def test_compare_engines_skips_a_posture_that_fails_and_compares_the_others(
    tmp_path: Path,
) -> None:
    out = tmp_path / "engines"
    result = _invoke(
        "compare-engines", "--postures", "0.23,0.33;0,0", "--directions", "4", "--duration",
        "0.3", "--settle", "0.2", "--out", str(out),
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    assert "skipped (0, 0) m: PostureError" in result.stderr and "Traceback" not in result.stderr
    assert len(pd.read_csv(out / "engines.csv")) == 1


@pytest.mark.parametrize("xy", [["nan", "0.33"], ["inf", "0"], ["1e300", "0"], ["23", "33"]])
def test_measure_refuses_a_target_that_is_not_a_position_in_metres(xy: list[str]) -> None:
    result = _invoke("measure", *xy)
    assert result.exit_code == 2
    assert "is not a hand position within 3 m" in _one_error_line(result.stderr)


@pytest.mark.parametrize(("command", "n"), [("run", "-1"), ("sweep", "100000")])
def test_worker_counts_are_bounded(tmp_path: Path, tiny: Path, command: str, n: str) -> None:
    head = ["run", "--config", str(tiny)] if command == "run" else ["sweep", str(tiny)]
    result = _invoke(*head, "--workers", n, "--out", str(tmp_path / "o"))
    assert result.exit_code == 2
    assert f"--workers {n}: must be in [0, 256]" in _one_error_line(result.stderr)
    assert not (tmp_path / "o").exists()


# ------------------------------------------------------------------ output streams (issue 23, 9)
ASCII_ONLY = {"LC_ALL": "C", "LANG": "C", "PYTHONIOENCODING": "ascii", "PYTHONUTF8": "0"}


def test_an_ascii_only_locale_escapes_what_it_cannot_print(tmp_path: Path) -> None:
    proc = _cli("config", cwd=tmp_path, env=ASCII_ONLY)
    assert proc.returncode == 0, proc.stderr
    assert "kg\\xb7m\\xb2" in proc.stdout  # "kg·m²", escaped rather than fatal
    proc = _cli("measure", "0.23", "0.33", "--config", str(tmp_path / "été.toml"), cwd=tmp_path,
                env=ASCII_ONLY)  # fmt: skip
    assert proc.returncode == 2
    assert "does not exist" in _one_error_line(proc.stderr)  # the name's bytes escaped


@pytest.mark.slow
def test_a_finished_run_in_an_ascii_only_locale_exits_0(tmp_path: Path, tiny: Path) -> None:
    out = tmp_path / "r"
    proc = _cli("run", "--config", str(tiny), "--postures", "0.23,0.33", "--workers", "1",
                "--out", str(out), cwd=tmp_path, env=ASCII_ONLY)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert "N\\xb7s/m" in proc.stdout and "\\u2192" in proc.stderr


@pytest.mark.parametrize("args", [["config"], ["measure", "0", "0"], ["--help"]])
def test_a_closed_stdout_gives_no_traceback(tmp_path: Path, args: list[str]) -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "armimpedance", *args],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=120,
        preexec_fn=lambda: os.close(1),
    )
    assert "Traceback" not in proc.stderr, proc.stderr
    assert proc.returncode == (2 if args[0] == "measure" else 0), proc.stderr


# ------------------------------------------------------------------ smaller (issue 23, item 11)
def test_workers_with_a_scheduler_are_refused(tmp_path: Path, tiny: Path) -> None:
    out = tmp_path / "s"
    result = _invoke("sweep", str(tiny), "--workers", "2", "--scheduler", "tcp://127.0.0.1:1",
                     "--out", str(out))  # fmt: skip
    assert result.exit_code == 2
    assert "--workers is for a local cluster" in _one_error_line(result.stderr)
    assert not out.exists()


def test_a_config_with_a_byte_order_mark_is_named_so(tmp_path: Path) -> None:
    cfg = tmp_path / "bom.toml"
    cfg.write_bytes(b"\xef\xbb\xbf" + TINY.encode())
    result = _invoke("run", "--config", str(cfg), "--out", str(tmp_path / "r"))
    assert result.exit_code == 2
    assert "UTF-8 byte-order mark (BOM)" in _one_error_line(result.stderr)


@pytest.mark.parametrize(
    ("toml", "args", "needle"),
    [
        ("", ["--body-map", "hand=hand_r"], "engine.body_map (--body-map) applies to OpenSim"),
        ("[arm]\nkeep_placeholders = true\n", [], "arm.keep_placeholders applies to OpenSim"),
    ],
)
def test_opensim_only_keys_are_refused_on_mujoco(
    tmp_path: Path, toml: str, args: list[str], needle: str
) -> None:
    cfg = tmp_path / "c.toml"
    cfg.write_text(toml, encoding="utf-8")
    result = _invoke("measure", "0.23", "0.33", "--config", str(cfg), *args)
    assert result.exit_code == 2
    assert needle in _one_error_line(result.stderr)


def test_fitted_muscle_paths_are_refused_on_mujoco_before_any_work(tmp_path: Path) -> None:
    cfg = tmp_path / "c.toml"
    cfg.write_text('[numerics]\nmuscle_paths = "fitted"\n', encoding="utf-8")
    out = tmp_path / "r"
    result = _invoke("run", "--config", str(cfg), "--out", str(out))
    assert result.exit_code == 2
    assert _one_error_line(result.stderr) == (
        'error: numerics.muscle_paths = "fitted": the mujoco engine keeps its own tendon '
        'paths (use [engine] name = "opensim", or "wrapped")'
    )
    assert not out.exists()


@pytest.mark.slow
def test_compare_engines_with_nothing_compared_leaves_nothing(tmp_path: Path) -> None:
    out = tmp_path / "engines"
    result = _invoke("compare-engines", "--postures", "0,0", "--directions", "4", "--duration",
                     "0.3", "--settle", "0.2", "--out", str(out))  # fmt: skip
    assert result.exit_code == 2
    assert "nothing was written" in _one_error_line(result.stderr)
    assert not out.exists()
