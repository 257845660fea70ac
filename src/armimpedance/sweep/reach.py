"""Reaching a running scheduler within a bound, and waiting for its workers within another.

dask's ``Client(address, timeout=…)`` bounds the TCP connect only: its handshake
(``distributed.comm.core.connect`` reads the peer's first message with no limit, dask
2026.11) waits forever on a port that accepts TCP but never speaks dask (an HTTP server, a
silent listener). Here one deadline, ``[sweep] connect_timeout``, covers the name lookup, the
TCP connect and dask's handshake, and each way of failing ends in one line naming the address,
what was found there and the fix:

* a host that does not resolve, a refused port, a host that never answers: found by a plain
  TCP connect first (dask would retry a refused port until its timeout);
* a peer that accepts but does not answer the handshake, or answers with bytes that are not
  dask's: the client is closed before the error is raised, so nothing of it is left for the
  garbage collector to close later (dask's "Exception ignored in Client.__del__" traceback).

All of these are input errors (exit 2): the address given is not a scheduler's. A scheduler
that is reached but has no worker is not: :class:`WorkerWatch` waits ``[sweep] worker_wait``
for one, at the start and whenever every worker has left mid-sweep, then raises
:class:`~armimpedance.errors.ComputationError` (exit 1: the same command works once workers
run).
"""

from __future__ import annotations

import asyncio
import contextlib
import functools
import logging
import queue
import socket
import threading
import time
from collections.abc import Callable
from typing import Any

from armimpedance.errors import ComputationError, ConfigError
from armimpedance.sweep.network import SchedulerAddress

#: A condition's error when dask cancelled its task: it does as soon as the connection to the
#: scheduler is lost (``Client._reconnect``, dask 2026.11).
CANCELLED = "cancelled by dask: the connection to the scheduler was lost; a rerun retries it"
#: How often the scheduler is asked for its workers while none is there, s.
POLL = 1.0
#: How often a wait for workers says so, s.
TELL_EVERY = 10.0

_NOT_DASK = (
    "not a dask scheduler (e.g. an HTTP server or a dashboard port); give the port "
    "`dask scheduler` prints (8786 by default)"
)


def _not_dask(address: SchedulerAddress) -> str:
    """The fix for a peer that does not speak dask's protocol as ``address`` names it."""
    if address.protocol == "tls":
        return f"{_NOT_DASK}, or tcp:// if that scheduler does not use TLS"
    return f"{_NOT_DASK}, or tls:// with --tls-ca/--tls-cert/--tls-key if it uses TLS"


def _resolve(address: SchedulerAddress, seconds: float) -> list[Any]:
    """``getaddrinfo`` of the address, at most ``seconds`` (it has no timeout of its own: it
    runs in a daemon thread that is abandoned if it takes longer)."""
    answer: queue.Queue[Any] = queue.Queue(maxsize=1)

    def lookup() -> None:
        try:
            answer.put(socket.getaddrinfo(address.host, address.port, type=socket.SOCK_STREAM))
        except OSError as exc:
            answer.put(exc)

    threading.Thread(target=lookup, daemon=True, name="armimpedance-resolve").start()
    try:
        found = answer.get(timeout=seconds)
    except queue.Empty:
        raise ConfigError(
            f"--scheduler {address}: looking up the host {address.host!r} took longer than "
            f"{seconds:g} s; check the name and the DNS, or raise [sweep] connect_timeout"
        ) from None
    if isinstance(found, OSError):
        raise ConfigError(
            f"--scheduler {address}: the host {address.host!r} cannot be resolved "
            f"({found.strerror or found}); check the name"
        )
    return list(found)


def probe(address: SchedulerAddress, seconds: float) -> Any:
    """The socket address at which something accepts TCP connections at ``address`` within
    ``seconds``; :class:`ConfigError` in one line otherwise (unresolvable, refused, no
    answer)."""
    deadline = time.monotonic() + seconds
    infos = _resolve(address, seconds)
    refused: OSError | None = None
    other: OSError | None = None
    for family, kind, proto, _, sockaddr in infos:
        left = deadline - time.monotonic()
        if left <= 0:
            break
        with socket.socket(family, kind, proto) as sock:
            sock.settimeout(left)
            try:
                sock.connect(sockaddr)
                return family, kind, proto, sockaddr
            except ConnectionRefusedError as exc:
                refused = exc
            except TimeoutError:
                break
            except OSError as exc:
                other = exc
    if refused is not None:
        raise ConfigError(
            f"--scheduler {address}: nothing listens there (connection refused); start the "
            f"scheduler (`dask scheduler --port {address.port}`) or give its address"
        )
    if other is not None:
        raise ConfigError(
            f"--scheduler {address}: cannot connect ({other.strerror or other}); check the "
            "address and the network"
        )
    raise ConfigError(
        f"--scheduler {address}: no answer within {seconds:g} s (a host that is down, or a "
        "firewall dropping the connection); check the address, or raise [sweep] "
        "connect_timeout"
    )


@functools.cache
def _bounded_client() -> type:
    """dask's ``Client`` whose start (connect and handshake) ends within its ``timeout``,
    and which closes itself if it does not start."""
    from distributed import Client

    class BoundedClient(Client):  # type: ignore[misc]
        async def _start(self, **kwargs: Any) -> Any:
            try:
                return await asyncio.wait_for(super()._start(**kwargs), self._timeout)
            except BaseException:
                # dask closes a client only after an OSError; close it after anything, within
                # the same bound, so that nothing is left for Client.__del__
                with contextlib.suppress(Exception):  # the first error is the one to report
                    await asyncio.wait_for(self._close(fast=True), self._timeout)
                raise

        def start(self, **kwargs: Any) -> None:
            try:
                super().start(**kwargs)
            except BaseException:
                self.status = "closed"  # Client.__del__ and close() then do nothing
                self._loop_runner.stop()
                raise

    return BoundedClient


def _answers_http(found: Any, seconds: float) -> bool:
    """Whether the peer at ``found`` (from :func:`probe`) answers an HTTP request within
    ``seconds``: named in the message of a handshake left unanswered."""
    family, kind, proto, sockaddr = found
    try:
        with socket.socket(family, kind, proto) as sock:
            sock.settimeout(seconds)
            sock.connect(sockaddr)
            sock.sendall(b"HEAD / HTTP/1.0\r\n\r\n")
            return sock.recv(5) == b"HTTP/"
    except OSError:
        return False


def connect_client(address: SchedulerAddress, seconds: float, security: Any = None) -> Any:
    """A ``distributed.Client`` connected to the scheduler at ``address``, the TCP check, the
    connect and dask's handshake all within ``seconds``; :class:`ConfigError` in one line
    naming the address, what answered there and the fix otherwise."""
    deadline = time.monotonic() + seconds
    found = probe(address, seconds)
    left = deadline - time.monotonic()
    sniff = min(2.0, left / 5)  # kept for naming what did not answer the handshake
    where = f"--scheduler {address}"
    try:
        return _bounded_client()(
            str(address), timeout=max(left - sniff, 0.5), set_as_default=False, security=security
        )
    except TimeoutError:
        if _answers_http(found, max(deadline - time.monotonic(), 0.1)):
            raise ConfigError(
                f"{where} is an HTTP server (it answered HTTP, not dask's handshake): {_NOT_DASK}"
            ) from None
        raise ConfigError(
            f"{where} accepts connections but did not answer dask's handshake within "
            f"{seconds:g} s: {_NOT_DASK} (or raise [sweep] connect_timeout for a slow one)"
        ) from None
    except ImportError as exc:  # the scheduler's refusal of this client (dask's own signal)
        raise ConfigError(f"{where} refused this client: {exc}") from None
    except OSError as exc:
        raise ConfigError(
            f"{where} accepts connections, then dask's handshake failed "
            f"({type(exc).__name__}: {exc}): {_not_dask(address)}"
        ) from None
    except Exception as exc:  # the peer's bytes are not dask's messages
        raise ConfigError(
            f"{where} answered with bytes that are not dask's protocol "
            f"({type(exc).__name__}: {exc}): {_not_dask(address)}"
        ) from None


def close_client(client: Any) -> None:
    """Close ``client`` without dask's ERROR log (a traceback) of the reconnection to a lost
    scheduler that closing cancels: that loss is recorded per condition (:data:`CANCELLED`)."""
    log = logging.getLogger("distributed.client")
    level = log.level
    log.setLevel(logging.CRITICAL)
    try:
        client.close()
    finally:
        log.setLevel(level)


def worker_count(client: Any) -> int:
    """How many workers the scheduler of ``client`` has now."""
    info = client.scheduler_info(n_workers=0)
    n = info.get("n_workers")
    return int(n) if n is not None else len(client.scheduler_info()["workers"])


class WorkerWatch:
    """Bounds the time a sweep waits on a scheduler without workers.

    :meth:`wait_first` blocks until a worker is there (at most ``seconds``); :meth:`idle`,
    called while no result arrives, raises once the scheduler has had no worker for
    ``seconds`` in a row. ``tell(message)`` hears about a wait every :data:`TELL_EVERY` s.
    """

    def __init__(
        self,
        client: Any,
        address: str,
        seconds: float,
        tell: Callable[[str], None] | None = None,
        kept: str = "",
    ) -> None:
        self.client, self.address, self.seconds, self.tell = client, address, seconds, tell
        self.kept = kept
        self._empty_since: float | None = None
        self._checked = -float("inf")
        self._told = 0.0

    def _fix(self) -> str:
        return f"start workers with `dask worker {self.address}`"

    def _empty_for(self) -> float:
        """Seconds the scheduler has had no worker (0 if it has one); asks it at most every
        :data:`POLL` s."""
        now = time.monotonic()
        if now - self._checked >= POLL:
            self._checked = now
            if worker_count(self.client) > 0:
                self._empty_since = None
            elif self._empty_since is None:
                self._empty_since, self._told = now, 0.0
        return 0.0 if self._empty_since is None else now - self._empty_since

    def _say(self, waited: float, what: str) -> None:
        if self.tell is not None and waited - self._told >= TELL_EVERY:
            self._told = waited
            self.tell(f"{what} ({waited:.0f} of {self.seconds:g} s); {self._fix()}")

    def wait_first(self) -> None:
        """Return once the scheduler has a worker; :class:`ComputationError` after
        ``seconds`` without one."""
        while True:
            waited = self._empty_for()
            if self._empty_since is None:
                return
            if waited >= self.seconds:
                raise ComputationError(
                    f"no workers joined the scheduler at {self.address} after "
                    f"{self.seconds:g} s; {self._fix()}"
                )
            self._say(waited, f"waiting for a worker to join the scheduler at {self.address}")
            time.sleep(max(min(POLL, self.seconds - waited), 0.01))

    def idle(self) -> None:
        """Called while no result arrives: :class:`ComputationError` once every worker has
        been gone for ``seconds`` (naming where the finished conditions are: ``kept``)."""
        waited = self._empty_for()
        if waited >= self.seconds:
            raise ComputationError(
                f"every worker left the scheduler at {self.address} and none joined for "
                f"{self.seconds:g} s; the conditions finished are kept {self.kept}; "
                f"{self._fix()}"
            )
        if waited > 0:
            self._say(waited, f"no worker is left on the scheduler at {self.address}")
