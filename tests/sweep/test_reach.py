"""Every wait on a ``--scheduler`` is bounded and ends in one line (sweep/reach.py): an address
that is not a dask scheduler (a silent listener, an HTTP server, a peer sending garbage, a
refused port, a host that does not resolve) within ``[sweep] connect_timeout``, exit 2; a real
scheduler without workers within ``[sweep] worker_wait``, at the start or after every worker
left, exit 1, keeping what finished.

Peers are real sockets on 127.0.0.1 served by threads of the test; a name lookup is replaced
(monkeypatch) rather than sent to a DNS server. "Ends" is checked by running the wait in a
thread joined with a generous limit (several times the bound): before the fix the handshake
waited forever.
"""

from __future__ import annotations

import contextlib
import http.server
import json
import logging
import os
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

from armimpedance.config import load_config
from armimpedance.errors import ComputationError, ConfigError
from armimpedance.sweep import Sweep, reach
from armimpedance.sweep.conditions import Condition
from armimpedance.sweep.network import local_cluster_kwargs, parse_scheduler_address
from armimpedance.sweep.task import ConditionOutcome

BOUND = 2.0  # s, [sweep] connect_timeout and worker_wait in these tests
#: Longest a bounded wait may take here before the test calls it unbounded (load on a shared
#: machine included); without the bound these waits never end.
ENDS_WITHIN = 10 * BOUND + 20


# ------------------------------------------------------------------ peers that are not dask
class _Peer:
    """A TCP listener on 127.0.0.1 whose connections ``serve`` handles (one thread each)."""

    def __init__(self, serve: Callable[[socket.socket], None]) -> None:
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(16)
        self.port = int(self.sock.getsockname()[1])
        self.serve = serve
        self.conns: list[socket.socket] = []
        threading.Thread(target=self._accept, daemon=True).start()

    def _accept(self) -> None:
        while True:
            try:
                conn, _ = self.sock.accept()
            except OSError:  # closed
                return
            self.conns.append(conn)
            threading.Thread(target=self.serve, args=(conn,), daemon=True).start()

    def close(self) -> None:
        self.sock.close()
        for c in self.conns:
            c.close()


def _silent(conn: socket.socket) -> None:
    del conn  # accepts and says nothing


def _garbage(conn: socket.socket) -> None:
    try:
        for _ in range(200):
            conn.sendall(b"\xff" * 64 + b"not dask\n")
            time.sleep(0.05)
    except OSError:
        pass


class _Quiet(http.server.SimpleHTTPRequestHandler):
    def log_message(self, format: str, *args: Any) -> None:
        del format, args


@pytest.fixture
def http_port(tmp_path: Path) -> Iterator[int]:
    """An HTTP server on 127.0.0.1 (what `python -m http.server` runs)."""

    def handler(*args: Any) -> _Quiet:
        return _Quiet(*args, directory=str(tmp_path))

    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    try:
        yield int(server.server_address[1])
    finally:
        server.shutdown()
        server.server_close()


@pytest.fixture
def peer() -> Iterator[Callable[[Callable[[socket.socket], None]], int]]:
    made: list[_Peer] = []

    def make(serve: Callable[[socket.socket], None]) -> int:
        made.append(_Peer(serve))
        return made[-1].port

    yield make
    for p in made:
        p.close()


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _ends(call: Callable[[], Any]) -> BaseException | None:
    """Run ``call`` in a thread; its exception (None if it returned), failing the test if it
    has not ended within ENDS_WITHIN."""
    box: list[BaseException | None] = []

    def run() -> None:
        try:
            call()
            box.append(None)
        except BaseException as exc:
            box.append(exc)

    t = threading.Thread(target=run, daemon=True)
    t.start()
    t.join(ENDS_WITHIN)
    assert not t.is_alive(), f"still waiting after {ENDS_WITHIN} s (the bound is {BOUND} s)"
    return box[0]


def _connect(address: str) -> BaseException | None:
    return _ends(lambda: reach.connect_client(parse_scheduler_address(address), BOUND).close())


# ------------------------------------------------------------------ connect, in-process
def test_a_silent_listener_is_named_within_the_bound(peer: Any) -> None:
    port = peer(_silent)
    exc = _connect(f"tcp://127.0.0.1:{port}")
    assert isinstance(exc, ConfigError), exc
    assert f"tcp://127.0.0.1:{port} accepts connections but did not answer dask's handshake" in (
        str(exc)
    )
    assert "8786 by default" in str(exc)


def test_an_http_server_is_named_within_the_bound(http_port: int) -> None:
    exc = _connect(f"tcp://127.0.0.1:{http_port}")
    assert isinstance(exc, ConfigError), exc
    assert f"tcp://127.0.0.1:{http_port} is an HTTP server" in str(exc)


def test_a_peer_sending_garbage_is_named(peer: Any) -> None:
    port = peer(_garbage)
    exc = _connect(f"tcp://127.0.0.1:{port}")
    assert isinstance(exc, ConfigError), exc
    assert "answered with bytes that are not dask's protocol" in str(exc)


@pytest.mark.parametrize("host", ["127.0.0.1", "[::1]"])
def test_a_refused_port_is_named_at_once(host: str) -> None:
    if host == "[::1]" and not socket.has_ipv6:
        pytest.skip("no IPv6 on this machine")
    port = _free_port()
    exc = _connect(f"tcp://{host}:{port}")
    assert isinstance(exc, ConfigError), exc
    assert f"tcp://{host}:{port}: nothing listens there (connection refused)" in str(exc)
    assert f"`dask scheduler --port {port}`" in str(exc)


def test_a_host_that_does_not_resolve_is_named(monkeypatch: pytest.MonkeyPatch) -> None:
    def no_such_host(*args: Any, **kwargs: Any) -> Any:
        raise socket.gaierror(socket.EAI_NONAME, "Name or service not known")

    monkeypatch.setattr(socket, "getaddrinfo", no_such_host)
    exc = _connect("tcp://head-node.invalid:8786")
    assert isinstance(exc, ConfigError), exc
    assert "the host 'head-node.invalid' cannot be resolved (Name or service not known)" in (
        str(exc)
    )


def test_a_name_lookup_that_hangs_is_bounded(monkeypatch: pytest.MonkeyPatch) -> None:
    release = threading.Event()

    def hangs(*args: Any, **kwargs: Any) -> Any:
        release.wait(ENDS_WITHIN * 2)
        raise socket.gaierror(socket.EAI_AGAIN, "Temporary failure in name resolution")

    monkeypatch.setattr(socket, "getaddrinfo", hangs)
    try:
        exc = _connect("tcp://head-node:8786")
    finally:
        release.set()
    assert isinstance(exc, ConfigError), exc
    assert f"looking up the host 'head-node' took longer than {BOUND:g} s" in str(exc)


@pytest.mark.parametrize(
    ("key", "value"),
    [("connect_timeout", 0.5), ("connect_timeout", 601), ("worker_wait", 0), ("worker_wait", 1e9)],
)
def test_the_bounds_are_checked_with_the_config(key: str, value: float) -> None:
    with pytest.raises(ConfigError, match=key):
        load_config(overrides={f"sweep.{key}": value})


def test_the_bounds_do_not_change_the_sweep_id() -> None:
    """They decide how long to wait, not a number: a sweep resumes with other bounds."""
    from armimpedance.sweep.store import sweep_id

    assert sweep_id(_cfg()) == sweep_id(_cfg(connect_timeout=5, worker_wait=300))


# ------------------------------------------------------------------ through the command line
def _cli(config: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "armimpedance", "sweep", str(config), *args],
        cwd=config.parent,
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, "COLUMNS": "200"},
    )


@pytest.fixture
def bounded(tmp_path: Path) -> Path:
    path = tmp_path / "bounded.toml"
    path.write_text(
        f"[sweep]\nconnect_timeout = {BOUND}\nworker_wait = {BOUND}\n"
        '[sweep.grid]\nkind = "points"\npoints = [[0.23, 0.33]]\n',
        encoding="utf-8",
    )
    return path


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["silent", "http", "garbage", "refused"])
def test_a_scheduler_that_is_not_dask_ends_the_command_in_one_line(
    tmp_path: Path, bounded: Path, peer: Any, http_port: int, kind: str
) -> None:
    """stderr is exactly the one error line: no "Exception ignored in Client.__del__"."""
    port = {
        "silent": lambda: peer(_silent),
        "http": lambda: http_port,
        "garbage": lambda: peer(_garbage),
        "refused": _free_port,
    }[kind]()
    out = tmp_path / "out"
    proc = _cli(bounded, "--out", str(out), "--scheduler", f"tcp://127.0.0.1:{port}")
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith(f"error: --scheduler tcp://127.0.0.1:{port}")
    assert not out.exists()


# ------------------------------------------------------------------ a scheduler without workers
@pytest.fixture
def empty_scheduler() -> Iterator[Any]:
    """A real dask scheduler on 127.0.0.1 with no workers (in this process)."""
    from distributed import LocalCluster

    with LocalCluster(
        n_workers=0, processes=False, protocol="tcp://", silence_logs=logging.ERROR,
        **local_cluster_kwargs(),
    ) as cluster:  # fmt: skip
        yield cluster


def _cfg(**sweep: Any) -> Any:
    overrides = {f"sweep.{k}": v for k, v in sweep.items()}
    overrides["sweep.grid"] = {"kind": "points", "points": [[0.23, 0.33], [0.13, 0.33]]}
    return load_config(overrides=overrides)


def test_a_scheduler_without_workers_ends_after_worker_wait(
    tmp_path: Path, empty_scheduler: Any, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(reach, "TELL_EVERY", BOUND / 4)
    address = empty_scheduler.scheduler_address
    told: list[str] = []
    plan = Sweep(_cfg(worker_wait=BOUND, connect_timeout=BOUND), tmp_path / "out")

    def run() -> None:
        plan.connect(scheduler=address, tell=told.append)
        plan.run()

    exc = _ends(run)
    plan.disconnect()
    assert isinstance(exc, ComputationError), exc
    assert str(exc) == (
        f"no workers joined the scheduler at {address} after {BOUND:g} s; start workers with "
        f"`dask worker {address}`"
    )
    assert exc.exit_code == 1
    assert told and all(f"waiting for a worker to join the scheduler at {address}" in t
                        for t in told)  # fmt: skip
    assert not (tmp_path / "out").exists()  # nothing computed, nothing written


@pytest.mark.slow
def test_the_command_on_a_scheduler_without_workers_exits_1_in_one_line(
    tmp_path: Path, bounded: Path, empty_scheduler: Any
) -> None:
    address = empty_scheduler.scheduler_address
    out = tmp_path / "out"
    proc = _cli(bounded, "--out", str(out), "--scheduler", address)
    assert proc.returncode == 1, proc.stderr
    assert proc.stderr.splitlines() == [
        f"error: no workers joined the scheduler at {address} after {BOUND:g} s; start "
        f"workers with `dask worker {address}`"
    ]
    assert not out.exists()


_RELEASE = threading.Event()


def _quick(cond: Condition, config: Any) -> ConditionOutcome:
    """Done at once for the first posture; the others wait long enough for the workers to be
    taken away."""
    import xarray as xr

    if cond.posture != "g000":
        _RELEASE.wait(ENDS_WITHIN)
    ds = xr.Dataset(
        {
            "K": (("condition", "row", "col"), [[[1.0, 0.0], [0.0, 1.0]]]),
            "posture": ("condition", [cond.posture]),
            "co_contraction": ("condition", [cond.level]),
            "variant": ("condition", [cond.variant]),
        }
    )
    return ConditionOutcome(cond.label, "done", ds, "", 0.0, 0.0, os.getpid())


@pytest.mark.slow
def test_workers_that_all_leave_mid_sweep_end_it_after_worker_wait(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A scheduler with one worker: the first condition is stored, then the worker is closed;
    the sweep ends after worker_wait with one line, and the stored condition stays."""
    from distributed import LocalCluster

    monkeypatch.setattr(reach, "TELL_EVERY", BOUND / 4)
    out = tmp_path / "out"
    with LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, protocol="tcp://",
        silence_logs=logging.CRITICAL, **local_cluster_kwargs(),
    ) as cluster:  # fmt: skip
        address = cluster.scheduler_address
        plan = Sweep(_cfg(worker_wait=BOUND, task_unit="condition"), out)
        told: list[str] = []

        def leave(label: str, status: str) -> None:
            assert (label.startswith("g000"), status) == (True, "done")
            for worker in list(cluster.workers.values()):  # every worker leaves, now
                cluster.sync(worker.close, executor_wait=False)

        def run() -> None:
            plan.connect(scheduler=address, tell=told.append)
            plan.run(progress=leave, task=_quick)

        _RELEASE.clear()
        try:
            exc = _ends(run)
        finally:
            _RELEASE.set()
        plan.disconnect()
    assert isinstance(exc, ComputationError), exc
    assert f"every worker left the scheduler at {address} and none joined for {BOUND:g} s" in (
        str(exc)
    )
    assert f"the conditions finished are kept in {out}" in str(exc)
    assert told and "no worker is left on the scheduler" in told[0]
    manifest = json.loads((out / "manifest.json").read_text())
    status = {c["posture"]: c["status"] for c in manifest["conditions"].values()}
    assert status == {"g000": "done", "g001": "pending"}


@pytest.mark.slow
def test_a_scheduler_lost_mid_sweep_fails_the_rest_by_name(tmp_path: Path) -> None:
    """The scheduler closes after the first condition: dask cancels the other task at once,
    recorded as failed with the reason (it was "NoneType: None"); the first stays done."""
    from distributed import LocalCluster

    from armimpedance.sweep.reach import CANCELLED

    cluster = LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, protocol="tcp://",
        silence_logs=logging.CRITICAL, **local_cluster_kwargs(),
    )  # fmt: skip
    plan = Sweep(_cfg(connect_timeout=BOUND, task_unit="condition"), tmp_path / "out")
    box: list[Any] = []

    def lose(label: str, status: str) -> None:
        if label.startswith("g000"):
            cluster.sync(cluster.scheduler.close)

    def run() -> None:
        plan.connect(scheduler=cluster.scheduler_address)
        box.append(plan.run(progress=lose, task=_quick))

    _RELEASE.clear()
    try:
        exc = _ends(run)
    finally:
        _RELEASE.set()
        plan.disconnect()
        with contextlib.suppress(Exception):  # its scheduler is gone: dask's close would wait
            cluster.close(timeout=BOUND)
    assert exc is None, exc
    assert plan.errors() == {"g001-a0.000-healthy": f"failed: {CANCELLED}"}
    assert box[0]["K"].sel(posture="g000").notnull().all()
