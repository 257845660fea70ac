"""What a sweep exposes on the network and how it reaches a scheduler: the local cluster listens
on loopback only with no dashboard, addresses are checked (IPv6, port range), TLS files are
checked before connecting and a TLS scheduler is reached with them, and an unreachable
scheduler leaves no sweep directory behind."""

from __future__ import annotations

import ipaddress
import os
import shutil
import socket
import subprocess
import sys
from pathlib import Path

import psutil  # a dependency of dask.distributed
import pytest

from armimpedance.config import load_config
from armimpedance.errors import ConfigError
from armimpedance.sweep import Sweep
from armimpedance.sweep.network import (
    check_connection,
    parse_scheduler_address,
    tls_files,
    tls_security,
)


def _listening() -> set[tuple[int, str, int]]:
    """(pid, address, port) of every listening TCP socket of this process and its children."""
    me = psutil.Process()
    out = set()
    for proc in [me, *me.children(recursive=True)]:
        try:
            conns = proc.net_connections(kind="inet")
        except psutil.NoSuchProcess:  # pragma: no cover - a child that just ended
            continue
        out |= {(proc.pid, c.laddr.ip, c.laddr.port) for c in conns if c.status == "LISTEN"}
    return out


@pytest.mark.slow
def test_a_local_sweep_listens_on_loopback_only() -> None:
    points = [[0.23, 0.33], [0.13, 0.33]]
    plan = Sweep(load_config(overrides={"sweep.grid": {"kind": "points", "points": points}}))
    before = _listening()
    plan.connect(workers=2)
    try:
        plan._client.wait_for_workers(2, timeout=60)  # type: ignore[union-attr]
        opened = _listening() - before
        pids = {pid for pid, _, _ in opened}
    finally:
        plan.disconnect()
    assert len(pids) >= 3, opened  # this process (scheduler, nannies) and two workers
    assert len(opened) >= 5, opened  # scheduler, its HTTP server, nannies, workers, theirs
    for _, host, port in opened:
        assert ipaddress.ip_address(host).is_loopback, f"{host}:{port} listens beyond loopback"


@pytest.mark.parametrize(
    ("address", "want"),
    [
        ("tcp://127.0.0.1:8786", "tcp://127.0.0.1:8786"),
        ("head-node:8786", "tcp://head-node:8786"),
        ("tls://a.b:1", "tls://a.b:1"),
        ("tcp://[::1]:8786", "tcp://[::1]:8786"),
        ("[2001:db8::1]:65535", "tcp://[2001:db8::1]:65535"),
    ],
)
def test_scheduler_addresses_including_ipv6_are_accepted(address: str, want: str) -> None:
    assert str(parse_scheduler_address(address)) == want


@pytest.mark.parametrize(
    ("address", "needle"),
    [
        ("tcp://head:99999", "port 99999 is not in 1–65535"),
        ("tcp://head:0", "port 0 is not in 1–65535"),
        ("udp://head:8786", "protocol 'udp'"),
        ("tcp://[zz::1]:8786", "is not an IPv6 address"),
        ("tcp://-bad-:8786", "is not a host name"),
        ("tcp://::1:8786", "not a dask address"),
        ("tcp://head", "not a dask address"),
    ],
)
def test_malformed_scheduler_addresses_name_the_problem(address: str, needle: str) -> None:
    with pytest.raises(ConfigError, match=needle):
        parse_scheduler_address(address)


# ------------------------------------------------------------------ TLS
@pytest.fixture(scope="module")
def certs(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A CA and one certificate it signed for 127.0.0.1 (openssl), for both ends."""
    if shutil.which("openssl") is None:
        pytest.skip("the openssl command is needed to make test certificates")
    d = tmp_path_factory.mktemp("tls")

    def ssl(*args: str) -> None:
        subprocess.run(["openssl", *args], cwd=d, check=True, capture_output=True)

    ssl("req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout", "ca.key", "-out", "ca.pem",
        "-days", "2", "-subj", "/CN=armimpedance-test-ca")  # fmt: skip
    ssl("req", "-newkey", "rsa:2048", "-nodes", "-keyout", "node.key", "-out", "node.csr",
        "-subj", "/CN=localhost")  # fmt: skip
    (d / "san.cnf").write_text("subjectAltName=IP:127.0.0.1,DNS:localhost\n")
    ssl("x509", "-req", "-in", "node.csr", "-CA", "ca.pem", "-CAkey", "ca.key",
        "-CAcreateserial", "-out", "node.pem", "-days", "2", "-extfile", "san.cnf")  # fmt: skip
    ssl("req", "-newkey", "rsa:2048", "-nodes", "-keyout", "other.key", "-out", "other.csr",
        "-subj", "/CN=other")  # fmt: skip
    return d


def test_tls_files_are_checked_before_connecting(certs: Path, tmp_path: Path) -> None:
    ca, cert, key = certs / "ca.pem", certs / "node.pem", certs / "node.key"
    assert tls_files(None, None, None) is None
    files = tls_files(ca, cert, key)
    assert files is not None and tls_security(files).require_encryption
    with pytest.raises(ConfigError, match="missing --tls-key"):
        tls_files(ca, cert, None)
    with pytest.raises(ConfigError, match=r"--tls-ca '.*nope.pem' is not a file"):
        tls_files(tmp_path / "nope.pem", cert, key)
    junk = tmp_path / "junk.pem"
    junk.write_text("-----BEGIN CERTIFICATE-----\nnot base64\n-----END CERTIFICATE-----\n")
    with pytest.raises(ConfigError, match="is not a PEM CA certificate"):
        tls_files(junk, cert, key)
    with pytest.raises(ConfigError, match="are not a PEM certificate and its unencrypted key"):
        tls_files(ca, cert, certs / "other.key")
    with pytest.raises(ConfigError, match="uses TLS: give --tls-ca"):
        check_connection("tls://127.0.0.1:8786", None)
    with pytest.raises(ConfigError, match=r"not a tls:// address; write tls://127\.0\.0\.1:8786"):
        check_connection("tcp://127.0.0.1:8786", files)


def test_a_tls_scheduler_is_reached_with_the_client_certificate(certs: Path) -> None:
    from distributed import LocalCluster
    from distributed.security import Security

    ca, cert, key = (str(certs / n) for n in ("ca.pem", "node.pem", "node.key"))
    server = Security(
        tls_ca_file=ca, tls_scheduler_cert=cert, tls_scheduler_key=key,
        tls_worker_cert=cert, tls_worker_key=key, tls_client_cert=cert, tls_client_key=key,
        require_encryption=True,
    )  # fmt: skip
    cfg = load_config(overrides={"sweep.grid": {"kind": "points", "points": [[0.23, 0.33]]}})
    with LocalCluster(
        n_workers=0, processes=False, protocol="tls://", host="127.0.0.1", security=server,
        dashboard_address=None, scheduler_kwargs={"dashboard": False},
    ) as cluster:  # fmt: skip
        address = cluster.scheduler_address
        assert address.startswith("tls://127.0.0.1:")
        plan = Sweep(cfg)
        files = tls_files(Path(ca), Path(cert), Path(key))
        check_connection(address, files)
        plan.connect(scheduler=address, security=tls_security(files))
        try:
            assert plan._client.scheduler_info()["address"] == address  # type: ignore[union-attr]
        finally:
            plan.disconnect()


# ------------------------------------------------------------------ through the command line
def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _cli(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "armimpedance", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=300,
        env=dict(os.environ),
    )


@pytest.fixture
def tiny(tmp_path: Path) -> Path:
    path = tmp_path / "tiny.toml"
    path.write_text('[sweep.grid]\nkind = "points"\npoints = [[0.23, 0.33]]\n', encoding="utf-8")
    return path


@pytest.mark.parametrize("host", ["127.0.0.1", "[::1]"])
def test_an_unreachable_scheduler_leaves_no_sweep_directory(
    tmp_path: Path, tiny: Path, host: str
) -> None:
    out = tmp_path / "out"
    proc = _cli("sweep", str(tiny), "--out", str(out), "--scheduler",
                f"tcp://{host}:{_free_port()}", cwd=tmp_path)  # fmt: skip
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    assert proc.stderr.startswith("error: --scheduler tcp://")
    assert "nothing listens there (connection refused)" in proc.stderr
    assert not out.exists()


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--scheduler", "tcp://head:99999"], "port 99999 is not in 1–65535"),
        (["--scheduler", "tls://head:8786"], "uses TLS: give --tls-ca, --tls-cert and --tls-key"),
        (["--tls-ca", "x.pem"], "--tls-ca, --tls-cert and --tls-key together"),
    ],
)
def test_scheduler_options_are_checked_before_anything(
    tmp_path: Path, tiny: Path, args: list[str], needle: str
) -> None:
    from typer.testing import CliRunner

    from armimpedance.cli import app

    out = tmp_path / "out"
    result = CliRunner().invoke(app, ["sweep", str(tiny), "--out", str(out), *args])
    assert result.exit_code == 2
    assert needle in result.stderr
    assert not out.exists()
