"""The view's key: who may call its services, per call or per connection, and TLS off loopback."""

from __future__ import annotations

import asyncio
import json
import re
import signal
import ssl
import subprocess
import sys
from dataclasses import dataclass

import pytest

from agents.errors import ReplError, UsageError
from agents.runtime import free_port
from agents.tools.view import view_tls
from agents.tools.view_access import PARAMETER, ViewGate, ViewKey
from tests.conftest import ROOT
from tests.foxglove_client import ViewClient
from tests.procs import make_certificates
from tests.slowdown import patience

CLI = [sys.executable, "-m", "agents.tools.cli"]


@dataclass
class Client:
    id: int


@dataclass
class Param:
    name: str
    value: object

    def get_value(self) -> object:
        return self.value


def test_the_key_is_private_and_gone_when_the_view_stops(tmp_path):
    key = ViewKey(tmp_path / "run" / "view.key")
    assert key.path.read_text().strip() == key.secret and len(key.secret) >= 32
    assert key.path.stat().st_mode & 0o777 == 0o600
    assert key.admits(key.secret) and not key.admits(key.secret[:-1]) and not key.admits(None)
    assert ViewKey(tmp_path / "other.key").secret != key.secret
    key.remove()
    assert not key.path.exists()


def test_a_call_passes_with_the_key_in_it_or_from_a_connection_that_set_it(tmp_path):
    key = ViewKey(tmp_path / "view.key")
    gate = ViewGate(key)
    payload = json.dumps({"x": 2, "y": 0, "key": key.secret}).encode()
    assert json.loads(gate.admit("goto", 1, payload)) == {"x": 2, "y": 0}  # the key taken out
    for bad in (b'{"x": 2}', b'{"x": 2, "key": "guess"}', b"not json", b"[1, 2]", b""):
        with pytest.raises(
            ReplError, match=rf"goto: not authorized: set the parameter {PARAMETER}"
        ):
            gate.admit("goto", 1, bad)
    assert gate.on_set_parameters(Client(7), [Param(PARAMETER, "guess")])[0].get_value() == ""
    with pytest.raises(ReplError):
        gate.admit("goto", 7, b'{"x": 2}')
    shown = gate.on_set_parameters(Client(7), [Param(PARAMETER, key.secret)])
    assert shown[0].get_value() == "(set)"  # never the key itself
    assert gate.admit("goto", 7, b'{"x": 2}') == b'{"x": 2}'
    with pytest.raises(ReplError):
        gate.admit("goto", 8, b'{"x": 2}')  # another connection
    with pytest.raises(ReplError):  # a wrong key in the call is refused, logged in or not
        gate.admit("goto", 7, b'{"x": 2, "key": "guess"}')
    assert [p.get_value() for p in gate.on_get_parameters(Client(7), [])] == ["(set)"]
    assert [p.get_value() for p in gate.on_get_parameters(Client(8), [PARAMETER])] == [""]
    gate.on_set_parameters(Client(7), [Param(PARAMETER, "")])  # a wrong key logs it out
    with pytest.raises(ReplError):
        gate.admit("goto", 7, b'{"x": 2}')
    assert (gate.admitted, gate.refused, gate.failed_logins) == (2, 9, 2)


@pytest.mark.parametrize(
    ("host", "certificate", "key", "message"),
    [
        ("0.0.0.0", None, None, "refusing to serve the view on 0.0.0.0 without TLS"),
        ("192.168.1.5", None, None, "without TLS"),
        ("127.0.0.1", "cert.pem", None, "needs both --tls-certificate and --tls-key"),
        ("127.0.0.1", "missing.pem", "missing.key", "cannot read the view's TLS files"),
    ],
)
def test_the_view_needs_tls_off_loopback(tmp_path, host, certificate, key, message):
    paths = [None if name is None else tmp_path / name for name in (certificate, key)]
    with pytest.raises(UsageError, match=message):
        view_tls(host, *paths)
    assert view_tls("127.0.0.1", None, None) is None


def test_a_view_off_loopback_without_tls_does_not_start():
    done = subprocess.run(
        [*CLI, "view", "--swarm", "configs/swarms/robuter.yaml", "--host", "0.0.0.0"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=patience(60),
    )
    assert done.returncode == 2
    assert "refusing to serve the view on 0.0.0.0 without TLS" in done.stdout + done.stderr


async def _over_tls(port: int, context: ssl.SSLContext, key: str) -> ViewClient:
    client = ViewClient(port, tls=context)
    await client.connect()
    await client.pump(1.0)
    await client.call("status", {}, 1)  # without the key
    await client.call("status", {"key": key}, 2)
    await client.pump(2.0)
    await client.close()
    return client


def test_a_view_with_commands_serves_wss_with_a_certificate(tmp_path):
    ca, certificate, private_key = make_certificates(tmp_path, "127.0.0.1")
    key_file = tmp_path / "view.key"
    view = subprocess.Popen(
        [
            *CLI,
            "view",
            "--swarm",
            "configs/swarms/robuter.yaml",
            "--port",
            "0",
            "--connect",
            f"tcp/127.0.0.1:{free_port()}",
            "--commands",
            "--key-file",
            str(key_file),
            "--tls-certificate",
            str(certificate),
            "--tls-key",
            str(private_key),
        ],  # fmt: skip
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    assert view.stdout is not None
    try:
        said, line = "", "-"
        while line and not line.startswith("view: "):  # the key comes first, then the URL
            line = view.stdout.readline()
            said += line
        found = re.search(r"view key: (\S+) .*\nview: wss://127\.0\.0\.1:(\d+)", said)
        assert found is not None, said
        context = ssl.create_default_context(cafile=str(ca))
        client = asyncio.run(_over_tls(int(found.group(2)), context, found.group(1)))
    finally:
        view.send_signal(signal.SIGINT)
        rest, _ = view.communicate(timeout=patience(30))
    failures = client.messages["(service failure)"]
    assert [f["callId"] for f in failures] == [1] and "not authorized" in failures[0]["message"]
    replies = dict(client.messages["(service reply)"])
    assert "agents" in replies[2]
    assert "(1 refused without the key)" in rest and not key_file.exists()
