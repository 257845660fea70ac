"""The seed protocol as a user runs it, side by side with an earlier commit, then by stage.

1. ``armimpedance run`` (18 postures × 8 directions, default config, 2 workers) in a new
   interpreter, alternately from this source tree and from ``--against REV`` (default ba6ab82,
   the code before issue 21), ``--pairs`` times; prints each run's wall time, the medians and
   their ratio. Both trees run in the same environment (the installed dependencies), so the
   ratio is the code's alone.
2. The same protocol in-process with 2 workers and with 1, by stage: measurements, dataset and
   files, figures, report; the speed-up of 2 workers over 1 and the peak resident memory.

Targets (issue 21): the seed protocol < 10 s wall on this 2-core machine; (issue 4) 2 workers
≥ 1.7× one, peak memory < 2 GiB.

    python benchmarks/bench_protocol.py [--quick] [--against REV] [--pairs N]
        --quick: 1 posture (this tree only, unless --against is given) and 2 by stage
                 (2 workers only), 4 directions × 0.3 s, 0.3 s settle: a smoke run, not the
                 numbers
"""

from __future__ import annotations

import os
import resource
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from io import BytesIO
from pathlib import Path

from armimpedance.config import Config, load_config
from armimpedance.report import make_figures, write_report, write_results
from armimpedance.sweep import outcome_dataset, run_postures, seed_postures

ROOT = Path(__file__).resolve().parents[1]
BASELINE = "ba6ab82"
#: ``--quick``: short trials, few directions, short settling (a smoke run, not the numbers)
QUICK_PROTOCOL = {"protocol.duration": 0.3, "protocol.n_directions": 4, "protocol.settle_time": 0.3}
QUICK_TOML = "[protocol]\nduration = 0.3\nn_directions = 4\nsettle_time = 0.3\n"
QUICK_POSTURES = "0.13,0.33"  # x03


def _arg(name: str, default: str) -> str:
    return sys.argv[sys.argv.index(name) + 1] if name in sys.argv else default


def _export(rev: str, into: Path) -> Path:
    """``src/`` of commit ``rev`` of this repository, unpacked under ``into``."""
    blob = subprocess.run(
        ["git", "-C", str(ROOT), "archive", rev, "src"], capture_output=True, check=True
    ).stdout
    with tarfile.open(fileobj=BytesIO(blob)) as tar:
        tar.extractall(into, filter="data")
    return into / "src"


def _cli_run(src: Path, out: Path, extra: list[str]) -> float:
    """Wall seconds of ``armimpedance run`` from the source tree ``src`` (a new interpreter)."""
    env = {**os.environ, "PYTHONPATH": str(src), "MPLBACKEND": "Agg"}
    cmd = [sys.executable, "-c", "from armimpedance.cli import main; main()", "run"]
    t = time.perf_counter()
    proc = subprocess.run(
        [*cmd, "--out", str(out), "--workers", "2", "--overwrite", *extra],
        env=env,
        capture_output=True,
        text=True,
        check=False,
    )
    wall = time.perf_counter() - t
    if proc.returncode != 0:
        raise SystemExit(f"`armimpedance run` from {src} failed:\n{proc.stderr[-2000:]}")
    return wall


def side_by_side(quick: bool, tmp: Path) -> float:
    """Median wall time of this tree's ``run`` (s), printed beside the baseline's."""
    rev = _arg("--against", BASELINE)
    pairs = int(_arg("--pairs", "1" if quick else "3"))
    extra: list[str] = []
    if quick:
        (tmp / "quick.toml").write_text(QUICK_TOML, encoding="utf-8")
        extra = ["--config", str(tmp / "quick.toml"), "--postures", QUICK_POSTURES]
    trees = {"this tree": ROOT / "src"}
    try:
        baseline = _export(rev, tmp / "baseline")
    except subprocess.CalledProcessError:  # e.g. a shallow clone without that commit
        print(f"commit {rev} is not in this repository: this tree alone")
    else:
        if quick and "--against" not in sys.argv:  # a smoke run: exported, not timed
            print(f"quick: {rev} exported ({baseline}), not run; --against {rev} runs it")
        else:
            trees[rev] = baseline
    walls: dict[str, list[float]] = {name: [] for name in trees}
    for i in range(pairs):
        for name, src in trees.items():
            walls[name].append(_cli_run(src, tmp / f"run-{i}", extra))
        print(f"pair {i + 1}: " + ", ".join(f"{n} {w[-1]:.1f} s" for n, w in walls.items()))
    med = {name: statistics.median(w) for name, w in walls.items()}
    line = f"`armimpedance run`, median of {pairs}: this tree {med['this tree']:.1f} s"
    if rev in med:
        line += f", {rev} {med[rev]:.1f} s: {med[rev] / med['this tree']:.2f}× faster"
    print(line)
    return med["this tree"]


def _run(workers: int, specs: list, out: Path, cfg: Config) -> dict[str, float]:
    times: dict[str, float] = {}
    t = time.perf_counter()
    outcome = run_postures(specs, cfg.measure_config(), workers=workers)
    times["measure (settle+trials+fit+refs)"] = time.perf_counter() - t
    if outcome.failed:
        print(f"  failed: {outcome.failed}")
    t = time.perf_counter()
    ds = outcome_dataset(outcome, cfg)
    write_results(ds, out, overwrite=True)
    times["dataset + csv/netcdf"] = time.perf_counter() - t
    t = time.perf_counter()
    figs = make_figures(ds, out, workers=workers)
    times["figures"] = time.perf_counter() - t
    t = time.perf_counter()
    write_report(ds, out, figures=figs)
    times["report"] = time.perf_counter() - t
    times["total"] = sum(times.values())
    return times


def _warm_up() -> None:
    """Import what the output stages use, so that neither run pays it alone (the first would)."""
    import h5netcdf  # noqa: F401
    import matplotlib.pyplot  # noqa: F401
    import scipy.io  # noqa: F401


def by_stage(quick: bool, tmp: Path) -> None:
    _warm_up()
    specs = seed_postures()
    if quick:
        specs = specs[2::9]  # x03 (0.13, 0.33) and y02 (0.23, 0.18)
    cfg = load_config(overrides=QUICK_PROTOCOL if quick else None)
    print(f"\nin-process, by stage: {len(specs)} postures × {cfg.protocol.n_directions} directions")
    results = {}
    for workers in (2,) if quick else (2, 1):
        results[workers] = _run(workers, specs, tmp / f"w{workers}", cfg)
        stages = ", ".join(f"{k} {v:.1f} s" for k, v in results[workers].items())
        print(f"workers={workers}: {stages}")
    if 1 not in results:
        return
    speedup = results[1]["total"] / results[2]["total"]
    key = "measure (settle+trials+fit+refs)"
    print(
        f"speed-up 2 workers vs 1: {speedup:.2f}× overall, "
        f"{results[1][key] / results[2][key]:.2f}× on the measurements"
    )
    own = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20
    child = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 2**20
    print(f"peak RSS: main process {own:.2f} GiB, largest worker {child:.2f} GiB")


def main() -> None:
    quick = "--quick" in sys.argv
    with tempfile.TemporaryDirectory() as tmp:
        wall = side_by_side(quick, Path(tmp))
        by_stage(quick, Path(tmp))
    verdict = "met" if wall < 10 else "NOT met"
    note = " (quick: smoke run, not the numbers)" if quick else ""
    print(f"target < 10 s wall for `armimpedance run`: {verdict} ({wall:.1f} s){note}")


if __name__ == "__main__":
    main()
