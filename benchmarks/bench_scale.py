"""The sweep client alone: its cost per condition, its memory, and a killed sweep's resume.

Drives the real sweep client (:class:`armimpedance.sweep.Sweep`), a real dask scheduler and
the real store with a *fake* condition task: each condition returns at once a results Dataset
of the stored size (one real condition measured once at the start, relabelled and with its K
scaled per label), so only the client, the scheduler and the store are measured. The
scheduler and two one-thread workers are separate processes on loopback (``dask scheduler``,
``dask worker``), as on a cluster; the client reaches them by address. Each measurement runs
in a fresh process, so that its peak RSS is its own.

For N conditions and each mode (``store_writes = "workers"`` and ``"client"``) it reports the
client's CPU per condition (its whole process: dask client, journal, and in the client mode
the file writes), the scheduler's, the bytes the client writes per condition, and the peak RSS
of the client and of the streamed combine (``sweep.nc``, ``sweep.csv``). It projects the cores
one client can feed at :data:`CPU_PER_CONDITION` s of worker CPU per condition. Then a sweep
is killed (SIGKILL) part-way, resumed, and checked: nothing recorded was recomputed, and the
condition files and ``sweep.nc`` are those of the uninterrupted run, bit for bit.

    python benchmarks/bench_scale.py [--sizes 1000 10000] [--per-task 1 25] [--modes workers client]
        [--kill 10000] [--no-combine] [--quick]
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import resource
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
#: Worker CPU seconds per condition today (docs/sweep.md, Performance: 1.34–1.47 s).
CPU_PER_CONDITION = 1.47
#: Seconds of idle measured before each run (the processes' background CPU rate); 1 s in
#: ``--quick`` (a smoke run: its numbers are not quoted).
IDLE_S = float(os.environ.get("BENCH_SCALE_IDLE", "10"))
_TEMPLATE: dict[str, object] = {}


# ---------------------------------------------------------------- the fake condition task
def fake_task(cond, cfg):  # type: ignore[no-untyped-def]
    """A stored-size results Dataset for ``cond`` at once (the template file, relabelled)."""
    import hashlib

    import xarray as xr

    from armimpedance.sweep.task import ConditionOutcome

    if "ds" not in _TEMPLATE:
        with xr.open_dataset(os.environ["BENCH_SCALE_TEMPLATE"], engine="scipy") as f:
            _TEMPLATE["ds"] = f.load()
    base = _TEMPLATE["ds"]
    scale = 1 + int(hashlib.sha256(cond.label.encode()).hexdigest()[:6], 16) / 2**24
    ds = base.assign(  # type: ignore[attr-defined]
        K=base["K"] * scale,  # type: ignore[index]
        posture=("condition", [cond.posture]),
        co_contraction=("condition", [cond.level]),
        x=("condition", [cond.x]),
        y=("condition", [cond.y]),
    ).assign_coords(condition=[cond.label])
    return ConditionOutcome(cond.label, "done", ds, "", 1e-3, 1e-3, os.getpid())


def _config(n: int, mode: str):  # type: ignore[no-untyped-def]
    from armimpedance.config import load_config

    points = [[0.1 + 1e-5 * i, 0.3] for i in range(n)]
    return load_config(
        overrides={
            "sweep.grid": {"kind": "points", "points": points},
            "sweep.store_writes": mode,
            "sweep.task_unit": "condition",
            "sweep.conditions_per_task": int(os.environ.get("BENCH_SCALE_PER_TASK", "1")),
        }
    )


def _cpu(p) -> float:  # type: ignore[no-untyped-def]
    t = p.cpu_times()
    return float(t.user + t.system)


def _peak_rss_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


# ---------------------------------------------------------------- one measurement per process
def run_one(address: str, n: int, mode: str, out: Path, scheduler_pid: int) -> None:
    """Run the fake sweep of ``n`` conditions into ``out``; print one JSON line."""
    import psutil

    from armimpedance.sweep import Sweep

    me, sched = psutil.Process(), psutil.Process(scheduler_pid)
    with Sweep(_config(n, mode), out) as plan:
        plan.connect(scheduler=address)
        todo = [c.label for c in plan.todo]
        # The idle rate of both processes (event loops, heartbeats), CPU s per wall s: on 2
        # shared cores the fake sweep runs slowly, and this would otherwise be counted as a
        # cost per condition.
        i0, j0, w0 = _cpu(me), _cpu(sched), time.perf_counter()
        time.sleep(IDLE_S)
        idle_wall = time.perf_counter() - w0
        idle = ((_cpu(me) - i0) / idle_wall, (_cpu(sched) - j0) / idle_wall)
        cpu0, io0, s0, t0 = me.cpu_times(), me.io_counters(), sched.cpu_times(), time.perf_counter()
        profile = os.environ.get("BENCH_SCALE_PROFILE")
        if profile:  # --profile: the client's cProfile of the run, beside the scheduler's
            import cProfile

            name = f"{n}-{os.environ['BENCH_SCALE_PER_TASK']}"
            prof, loop = cProfile.Profile(), cProfile.Profile()  # main thread, dask's IO loop
            plan._client.loop.add_callback(loop.enable)
            prof.runcall(plan.run, task=fake_task, combine=False)
            plan._client.loop.add_callback(loop.disable)
            time.sleep(0.5)
            prof.dump_stats(Path(profile) / f"client-{name}.prof")
            loop.dump_stats(Path(profile) / f"client-loop-{name}.prof")
        else:
            plan.run(task=fake_task, combine=False)
        wall = time.perf_counter() - t0
        cpu1, io1, s1 = me.cpu_times(), me.io_counters(), sched.cpu_times()
        counts = plan.store.counts() if plan.store else {}
        writes = plan.store_writes
    print(
        json.dumps(
            {
                "n": n,
                "mode": writes,
                "ran": len(todo),
                "todo": todo if len(todo) < n else [],
                "wall": wall,
                "client_cpu": (cpu1.user + cpu1.system) - (cpu0.user + cpu0.system),
                "scheduler_cpu": (s1.user + s1.system) - (s0.user + s0.system),
                "idle_client": idle[0],
                "idle_scheduler": idle[1],
                "client_write_bytes": io1.write_chars - io0.write_chars,
                "peak_rss_mib": _peak_rss_mib(),
                "counts": counts,
            }
        ),
        flush=True,
    )


def combine_one(n: int, mode: str, out: Path) -> None:
    """Stream ``out``'s conditions into sweep.nc / sweep.csv; print one JSON line."""
    from armimpedance.sweep import Sweep
    from armimpedance.sweep.outputs import write_streamed

    t0 = time.perf_counter()
    with Sweep(_config(n, mode), out) as plan:
        write_streamed(plan)
    print(json.dumps({"combine_s": time.perf_counter() - t0, "rss": _peak_rss_mib()}), flush=True)


# ---------------------------------------------------------------- the driver
def _child(*args: str, env: dict[str, str]) -> dict[str, object]:
    proc = subprocess.run(
        [sys.executable, __file__, *args], env=env, capture_output=True, text=True, check=False
    )
    if proc.returncode != 0:
        raise SystemExit(f"bench_scale child {args} failed:\n{proc.stderr[-3000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def _template(path: Path) -> None:
    """One real condition measured with the sweep defaults, stored as the template."""
    from armimpedance.config import load_config
    from armimpedance.sweep.conditions import sweep_conditions
    from armimpedance.sweep.task import run_condition

    cfg = load_config(overrides={"sweep.grid": {"kind": "points", "points": [[0.23, 0.33]]}})
    outcome = run_condition(sweep_conditions(cfg)[0], cfg)
    assert outcome.dataset is not None, outcome.error
    outcome.dataset.to_netcdf(path, engine="scipy")


def _start_cluster(tmp: Path, env: dict[str, str], workers: int) -> tuple[list, str, int]:
    sfile = tmp / "scheduler.json"
    common = ["--no-dashboard", "--host", "127.0.0.1"]
    profile = env.get("BENCH_SCALE_PROFILE")
    prof = ["-m", "cProfile", "-o", str(Path(profile) / "scheduler.prof")] if profile else []
    sched = subprocess.Popen(
        [
            sys.executable,
            *prof,
            "-m",
            "distributed.cli.dask_scheduler",
            "--port",
            "0",
            *common,
            "--scheduler-file",
            str(sfile),
        ],
        env=env,
        stderr=subprocess.DEVNULL,
    )
    for _ in range(300):
        if sfile.exists() and sfile.stat().st_size:
            break
        time.sleep(0.1)
    work = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "distributed.cli.dask_worker",
            "--scheduler-file",
            str(sfile),
            "--nworkers",
            str(workers),
            "--nthreads",
            "1",
            *common,
        ],
        env=env,
        stderr=subprocess.DEVNULL,
    )
    address = json.loads(sfile.read_text())["address"]
    from dask.distributed import Client

    with Client(address, set_as_default=False) as c:
        c.wait_for_workers(workers, timeout=120)
    return [work, sched], address, sched.pid


def _files_identical(a: Path, b: Path) -> bool:
    names = sorted(p.name for p in (a / "conditions").glob("*.nc"))
    if names != sorted(p.name for p in (b / "conditions").glob("*.nc")):
        return False
    return all(
        (a / "conditions" / n).read_bytes() == (b / "conditions" / n).read_bytes() for n in names
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", type=int, nargs="*", default=[1000, 10000])
    ap.add_argument("--kill", type=int, default=10000, help="conditions of the killed sweep")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--modes", nargs="*", default=["workers", "client"], help="store_writes")
    ap.add_argument(
        "--no-combine", action="store_true", help="leave sweep.nc out (≈ 20 ms per condition)"
    )
    ap.add_argument(
        "--per-task", type=int, nargs="*", default=[1, 25], help="conditions per task to compare"
    )
    ap.add_argument("--quick", action="store_true", help="smoke run: 40 conditions")
    ap.add_argument(
        "--profile", type=Path, default=None, help="write cProfile stats of the client and "
        "the scheduler into DIR (their CPU times are then not the design's)",
    )  # fmt: skip
    ap.add_argument("--one", nargs=4, metavar=("ADDRESS", "N", "MODE", "OUT"))
    ap.add_argument("--scheduler-pid", type=int, default=0)
    ap.add_argument("--combine", nargs=3, metavar=("N", "MODE", "OUT"))
    args = ap.parse_args()
    if args.one:
        run_one(args.one[0], int(args.one[1]), args.one[2], Path(args.one[3]), args.scheduler_pid)
        return
    if args.combine:
        combine_one(int(args.combine[0]), args.combine[1], Path(args.combine[2]))
        return
    sizes, kill = ([40], 40) if args.quick else (args.sizes, args.kill)
    per_tasks = [8] if args.quick else args.per_task  # one per task: the tests cover it
    tmp = Path(tempfile.mkdtemp(prefix="bench_scale-"))
    env = dict(os.environ)
    src = str(HERE.parent / "src")
    env["PYTHONPATH"] = os.pathsep.join(p for p in (src, str(HERE), env.get("PYTHONPATH")) if p)
    env["BENCH_SCALE_TEMPLATE"] = str(tmp / "template.nc")
    env["BENCH_SCALE_IDLE"] = "1" if args.quick else str(IDLE_S)
    env["DASK_DISTRIBUTED__SCHEDULER__WORKER_SATURATION"] = "1.0"
    if args.profile:
        args.profile.mkdir(parents=True, exist_ok=True)
        env["BENCH_SCALE_PROFILE"] = str(args.profile.absolute())
    os.environ.update(env)
    procs: list = []
    try:
        _template(tmp / "template.nc")
        size = (tmp / "template.nc").stat().st_size
        procs, address, spid = _start_cluster(tmp, env, args.workers)
        print(
            f"bench_scale {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}: fake task, "
            f"{size} B per condition file, {args.workers} loopback workers"
        )
        head = (
            f"{'N':>6} {'per':>4} {'mode':>7} {'wall s':>6} {'client ms/c':>11} {'net':>6} "
            f"{'sched ms/c':>10} {'net':>6} {'client B/c':>10} {'client MiB':>10} "
            f"{'comb s':>6} {'comb MiB':>8} {'cores fed':>9}"
        )
        # The scheduler unpickles each graph, so it imports armimpedance (and NumPy, SciPy,
        # xarray) with the first: a cost once per scheduler, not per condition, paid here.
        env["BENCH_SCALE_PER_TASK"] = "1"
        warm = ["--one", address, "20", "workers", str(tmp / "warm"), "--scheduler-pid", str(spid)]
        w = _child(*warm, env=env)
        print(f"warm-up (20 conditions; the scheduler imports armimpedance): scheduler "
              f"{float(w['scheduler_cpu']):.2f} s CPU")  # type: ignore[arg-type]  # fmt: skip
        print(head)
        runs: dict[tuple[int, str, int], Path] = {}
        for n, k, mode in itertools.product(sizes, per_tasks, args.modes):
            env["BENCH_SCALE_PER_TASK"] = str(k)
            out = tmp / f"{mode}-{n}-{k}"
            one = ["--one", address, str(n), mode, str(out), "--scheduler-pid", str(spid)]
            r = _child(*one, env=env)
            c = (
                {"combine_s": float("nan"), "rss": float("nan")}
                if args.no_combine
                else _child("--combine", str(n), mode, str(out), env=env)
            )
            runs[(n, mode, k)] = out
            wall = float(r["wall"])  # type: ignore[arg-type]
            per = float(r["client_cpu"]) / n  # type: ignore[arg-type]
            sched = float(r["scheduler_cpu"]) / n  # type: ignore[arg-type]
            net = per - float(r["idle_client"]) * wall / n  # type: ignore[arg-type]
            snet = sched - float(r["idle_scheduler"]) * wall / n  # type: ignore[arg-type]
            fed = CPU_PER_CONDITION / max(net, snet, 1e-9)
            written = int(r["client_write_bytes"]) / n  # type: ignore[call-overload]
            print(
                f"{n:6d} {k:4d} {r['mode']:>7} {wall:6.0f} {per * 1e3:11.2f} {net * 1e3:6.2f} "
                f"{sched * 1e3:10.2f} {snet * 1e3:6.2f} {written:10.0f} "
                f"{r['peak_rss_mib']:10.0f} {c['combine_s']:6.0f} {c['rss']:8.0f} {fed:9.0f}",
                flush=True,
            )
            if r["counts"] != {"done": n}:
                raise SystemExit(f"not every condition was done: {r['counts']}")
        print(
            "per: conditions per task ([sweep] conditions_per_task); "
            "ms/c: CPU per condition of the client process and of the scheduler; net: less "
            f"their idle rate (measured {env['BENCH_SCALE_IDLE']} s before each run) times the "
            "wall time; cores fed: 1.47 s of worker CPU per condition / the larger net cost"
        )
        if kill:
            # the uninterrupted run to compare with ran as the killed one does (its config,
            # conditions_per_task included, is in sweep.nc)
            env["BENCH_SCALE_PER_TASK"] = str(max(per_tasks))
            whole = runs.get((kill, "workers", max(per_tasks)))
            _kill_and_resume(kill, address, spid, tmp, env, whole)
    finally:
        for p in procs:
            p.send_signal(signal.SIGTERM)
        for p in procs:
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                p.kill()
        shutil.rmtree(tmp, ignore_errors=True)


def _kill_and_resume(
    n: int, address: str, spid: int, tmp: Path, env: dict[str, str], whole: Path | None
) -> None:
    from armimpedance.sweep.conditions import sweep_conditions
    from armimpedance.sweep.store import SweepStore

    out = tmp / f"killed-{n}"
    cmd = [
        sys.executable,
        __file__,
        "--one",
        address,
        str(n),
        "workers",
        str(out),
        "--scheduler-pid",
        str(spid),
    ]
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    while proc.poll() is None and _recorded(out) < 0.4 * n:  # kill at about 40 %
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    cfg = _config(n, "workers")
    conds = sweep_conditions(cfg)
    store = SweepStore.open(out, cfg, conds)
    recorded = {c.label for c in conds} - {c.label for c in store.todo(conds)}
    r = _child("--one", address, str(n), "workers", str(out), "--scheduler-pid", str(spid), env=env)
    rerun = set(r["todo"]) if r["todo"] else {c.label for c in conds}  # type: ignore[arg-type]
    _child("--combine", str(n), "workers", str(out), env=env)
    print(
        f"killed {n}-condition sweep: {len(recorded)} recorded before SIGKILL, "
        f"{r['ran']} run on resume, recorded ones rerun: {len(recorded & rerun)}"
    )
    if whole is None:
        whole = tmp / f"whole-{n}"
        _child(
            "--one", address, str(n), "workers", str(whole), "--scheduler-pid", str(spid), env=env
        )
        _child("--combine", str(n), "workers", str(whole), env=env)
    same_files = _files_identical(out, whole)
    import xarray as xr

    with (
        xr.open_dataset(out / "sweep.nc", engine="h5netcdf") as a,
        xr.open_dataset(whole / "sweep.nc", engine="h5netcdf") as b,
    ):
        same_nc = a.load().identical(b.load())
    same_bytes = (out / "sweep.nc").read_bytes() == (whole / "sweep.nc").read_bytes()
    print(
        f"resumed vs uninterrupted: condition files bit-identical {same_files}, sweep.nc "
        f"identical Dataset {same_nc}, sweep.nc bytes identical {same_bytes}"
    )
    if recorded & rerun or not (same_files and same_nc):
        raise SystemExit("the resumed sweep is not the uninterrupted one")


def _recorded(out: Path) -> int:
    """Conditions recorded done so far (manifest + journal; read while the sweep writes)."""
    try:
        manifest = json.loads((out / "manifest.json").read_text())
        journal = (out / "journal.jsonl").read_text() if (out / "journal.jsonl").exists() else ""
    except (OSError, ValueError):
        return 0
    done = sum(c["status"] == "done" for c in manifest["conditions"].values())
    return done + journal.count('"status":"done"')


if __name__ == "__main__":
    main()
