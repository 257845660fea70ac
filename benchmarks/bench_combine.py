"""The streamed combine alone (``sweep.nc``, ``sweep.csv``): its wall time, CPU and peak RSS.

Builds a sweep store of N fake conditions once, without dask (the files :mod:`bench_scale`'s
fake task makes — one real condition measured at the start, relabelled, its K scaled per
label — written by ``--jobs`` processes with the store's own atomic writes, and recorded in
the journal as the client records them), then combines it in a fresh process
(:func:`armimpedance.sweep.outputs.write_streamed`, every file's size and SHA-256 checked).
``--one-by-one`` reads each chunk file by file with xarray instead (the path before
``sweep/chunk_read.py``), for comparison. ``--store DIR`` keeps the store there and reuses it.

    python benchmarks/bench_combine.py [--sizes 10000] [--store DIR] [--jobs 2] [--one-by-one]
        [--quick]
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path[:0] = [str(HERE.parent / "src"), str(HERE)]

import bench_scale  # noqa: E402  (its fake task and configuration)


def _write(args: tuple[str, list, str]):  # type: ignore[no-untyped-def, type-arg]
    """Write the condition files of ``conds`` into ``root`` (one worker process)."""
    import hashlib

    from armimpedance.sweep.condition_file import condition_bytes
    from armimpedance.sweep.location import ConditionFiles
    from armimpedance.sweep.manifest import relative

    root, conds, _ = args
    files = ConditionFiles(path=root)
    out = []
    for cond in conds:
        data = condition_bytes(bench_scale.fake_task(cond, None).dataset)
        files.write(relative(cond.label), data)
        out.append((cond.label, hashlib.sha256(data).hexdigest(), len(data)))
    return out


def build(n: int, root: Path, jobs: int) -> float:
    """Make the store of ``n`` fake conditions at ``root`` (unless it is complete); seconds."""
    from armimpedance.sweep import Sweep

    t0 = time.perf_counter()
    with Sweep(bench_scale._config(n, "workers"), root) as plan:
        assert plan.store is not None
        todo = plan.todo
        if not todo:
            return 0.0
        if not plan.store.exists:
            plan.store.create(plan.config)
            plan._lock()
        step = 500
        parts = [(str(root), todo[i : i + step], "") for i in range(0, len(todo), step)]
        with multiprocessing.get_context("spawn").Pool(jobs) as pool:
            for records in pool.imap(_write, parts):
                with plan.store.batch():
                    for label, digest, size in records:
                        plan.store.record_file(label, digest, size, 1e-3, 1e-3)
    return time.perf_counter() - t0


def combine_one(n: int, root: Path, one_by_one: bool) -> None:
    """Combine the store at ``root``; print one JSON line (wall s, CPU s, peak RSS MiB)."""
    from armimpedance.sweep import Sweep, outputs
    from armimpedance.sweep.combine import combine

    if one_by_one:  # every chunk as the fallback reads it: xarray opens each file

        def by_file(datas, fallback):  # type: ignore[no-untyped-def]
            parts = fallback()
            return combine(parts, attrs=dict(parts[0].attrs))

        outputs.combine_raw = by_file  # type: ignore[assignment]
    t0, c0 = time.perf_counter(), time.process_time()
    with Sweep(bench_scale._config(n, "workers"), root) as plan:
        outputs.write_streamed(plan)
        notes = list(plan.notes)
    print(
        json.dumps(
            {
                "wall": time.perf_counter() - t0,
                "cpu": time.process_time() - c0,
                "rss": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
                "notes": notes[:3],
                "nc_bytes": (root / "sweep.nc").stat().st_size,
            }
        ),
        flush=True,
    )


def _same(root: Path) -> bool:
    import xarray as xr

    with (
        xr.open_dataset(root / "sweep.nc", engine="h5netcdf") as a,
        xr.open_dataset(root / "one-by-one-sweep.nc", engine="h5netcdf") as b,
    ):
        same = a.load().identical(b.load())
    csv = (root / "sweep.csv").read_bytes() == (root / "one-by-one-sweep.csv").read_bytes()
    if not (same and csv):
        raise SystemExit(f"the stacked combine differs from the one-by-one: nc {same}, csv {csv}")
    return True


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", type=int, nargs="*", default=[10000])
    ap.add_argument("--store", type=Path, default=None, help="keep the stores under DIR")
    ap.add_argument("--jobs", type=int, default=2, help="processes writing the store")
    ap.add_argument("--one-by-one", action="store_true", help="also the file-by-file path")
    ap.add_argument("--quick", action="store_true", help="smoke run: 600 conditions, both paths")
    ap.add_argument("--combine", nargs=3, metavar=("N", "DIR", "ONE_BY_ONE"))
    args = ap.parse_args()
    if args.quick:  # two chunks, so that the streamed path runs
        args.sizes, args.one_by_one = [600], True
    if args.combine:
        combine_one(int(args.combine[0]), Path(args.combine[1]), args.combine[2] == "1")
        return
    base = args.store or Path(tempfile.mkdtemp(prefix="bench_combine-"))
    try:
        _run(args, base)
    finally:
        if args.store is None:
            shutil.rmtree(base, ignore_errors=True)


def _run(args: argparse.Namespace, base: Path) -> None:
    base.mkdir(parents=True, exist_ok=True)
    template = base / "template.nc"
    if not template.exists():
        bench_scale._template(template)
    os.environ["BENCH_SCALE_TEMPLATE"] = str(template)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path[:2]))
    print(f"bench_combine {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}")
    print(f"{'N':>7} {'path':>10} {'build s':>8} {'wall s':>7} {'CPU s':>7} {'ms/c':>6} {'MiB':>6}")
    for n in args.sizes:
        root = base / f"store-{n}"
        built = build(n, root, args.jobs)
        for one in [True, False] if args.one_by_one else [False]:
            proc = subprocess.run(
                [sys.executable, __file__, "--combine", str(n), str(root), "1" if one else "0"],
                env=env, capture_output=True, text=True, check=False,
            )  # fmt: skip
            if proc.returncode != 0:
                raise SystemExit(f"combine failed:\n{proc.stderr[-3000:]}")
            r = json.loads(proc.stdout.strip().splitlines()[-1])
            if r["notes"]:
                raise SystemExit(f"files left out: {r['notes']}")
            path = "one-by-one" if one else "stacked"
            print(
                f"{n:7d} {path:>10} {built:8.0f} {r['wall']:7.1f} {r['cpu']:7.1f} "
                f"{r['cpu'] / n * 1e3:6.2f} {r['rss']:6.0f}",
                flush=True,
            )
            if one:  # kept to compare with the stacked path's
                for name in ("sweep.nc", "sweep.csv"):
                    shutil.copyfile(root / name, root / f"one-by-one-{name}")
        if args.one_by_one:
            same = _same(root)
            print(f"{n:7d} both paths: sweep.nc identical Datasets, sweep.csv equal: {same}")
    print(
        "wall/CPU s: the combine process (store opened and locked, every file checked, "
        "sweep.nc and sweep.csv written); ms/c: its CPU per condition; MiB: its peak RSS"
    )


if __name__ == "__main__":
    main()
