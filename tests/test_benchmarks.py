"""Every benchmark still runs on today's API: each one's quick mode, in a new interpreter.

The benchmarks measure the speed and memory targets (the project's rule: ratios measured side
by side in one run, never timed unit tests); nothing else runs them, so an API change breaks
them silently. This runs each in its smoke mode (tiny sizes, every code path) and fails on a
non-zero exit or a traceback. Timings are not checked here. The whole list takes ≈ 1–2 min.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[1]
BENCHMARKS = ROOT / "benchmarks"
TIMEOUT_S = 300  # per benchmark; the slowest quick mode takes ≈ 30 s on a loaded machine

#: Each benchmark's quickest mode: its arguments.
QUICK = {
    "bench_calibration.py": ["--quick"],
    "bench_cmc.py": ["--quick"],
    "bench_combine.py": ["--quick"],
    "bench_convergence.py": ["--quick"],
    "bench_engine_differences.py": ["--quick"],  # MyoArm only without a MoBL-ARMS file
    "bench_engines.py": ["--quick"],
    "bench_fitted_paths.py": ["--quick"],
    "bench_hand_force.py": ["--quick"],
    "bench_identify.py": ["--quick"],
    "bench_inertia.py": ["--quick"],  # no MoBL-ARMS file needed: its columns are left out
    # its figure goes to the temporary directory, not the checkout's results/
    "bench_joint_stiffness.py": [
        "--quick",
        "--figure",
        str(Path(tempfile.gettempdir()) / "bench_joint_stiffness.png"),
    ],
    "bench_mujoco.py": ["--quick"],
    "bench_numerics.py": ["--quick"],
    "bench_opensim.py": ["--quick"],
    "bench_opensim_contact.py": ["--quick"],
    "bench_posture.py": ["--quick"],
    "bench_protocol.py": ["--quick"],
    "bench_scale.py": ["--quick"],
    "bench_store.py": ["20"],  # the sizes to record
    "bench_srs_mechanism.py": ["--quick"],  # without a MoBL-ARMS file: (a) is skipped
    "bench_sweep.py": ["--quick"],
    "bench_validation.py": ["--quick"],
    # the file-only studies of issue 22 on the 3-D test arm built in code
    "osim_inertia.py": ["--model", "small_arm_3d"],
    "osim_steps.py": [
        "--model",
        "small_arm_3d",
        "--seconds",
        "0.02",
        "--only",
        "sprung braces (before),braces held (default)",
    ],
}


def test_every_benchmark_is_listed() -> None:
    """A new benchmark joins the list (and so gets a quick mode) or this fails."""
    assert sorted(p.name for p in BENCHMARKS.glob("*.py")) == sorted(QUICK)


def _benchmark(name: str, *args: str) -> subprocess.CompletedProcess[str]:
    """``benchmarks/NAME ARGS`` in a new interpreter, the source tree first on its path (as
    the suite imports it), within :data:`TIMEOUT_S`."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(ROOT / "src"), env.get("PYTHONPATH")) if p)
    env.setdefault("MPLBACKEND", "Agg")
    return subprocess.run(
        [sys.executable, str(BENCHMARKS / name), *args],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=TIMEOUT_S,
        check=False,
    )


#: the sweep benchmarks, run by tests/test_benchmarks_sweep.py: a second file, so that CI's
#: two workers (``--dist loadfile``) share the ≈ 5 min of quick modes
SWEEP = ("bench_combine.py", "bench_scale.py", "bench_sweep.py")


def check_runs(name: str) -> None:
    """``name``'s quick mode exits 0 without a traceback."""
    proc = _benchmark(name, *QUICK[name])
    output = proc.stdout + proc.stderr
    tail = "\n".join(output.splitlines()[-30:])
    assert proc.returncode == 0, f"{name} exited {proc.returncode}:\n{tail}"
    assert "Traceback (most recent call last)" not in output, f"{name} printed a traceback:\n{tail}"


@pytest.mark.parametrize("name", [n for n in sorted(QUICK) if n not in SWEEP])
def test_benchmark_runs(name: str) -> None:
    check_runs(name)


def test_bench_opensim_refuses_a_missing_model_file(tmp_path: Path) -> None:
    """``--model`` names a file that is not there: one line naming it, no traceback."""
    missing = tmp_path / "MOBL_ARMS.osim"
    proc = _benchmark("bench_opensim.py", "--model", str(missing))
    assert proc.returncode != 0
    assert f"{missing} is not a file" in proc.stderr
    assert "Traceback" not in proc.stderr
