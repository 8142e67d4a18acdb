"""The Zenoh transport: the only module of mobman that imports zenoh.

A profile (``configs/zenoh/<name>.json5``, found among the shipped files, or a path to one)
sets the mode (peer, client, router) and the scouting; endpoints given here override its own.
A :class:`~agents.runtime.security.Credential` adds user-password authentication (and a TLS
root certificate); a :class:`~agents.runtime.security.Keyring` makes a router authenticate
every session and enforce the swarm's access rules (docs/security.md).
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import zenoh

from agents import shipped
from agents.errors import UnknownNameError
from agents.runtime.security import Credential, Keyring, TlsFiles

from ._base import Bus, Handle


def zenoh_config(
    profile: str = "local",
    connect: list[str] | None = None,
    listen: list[str] | None = None,
    credential: Credential | None = None,
    downsample: dict[str, float] | None = None,
) -> zenoh.Config:
    """A Zenoh config from a shipped profile (or a .json5 file) with endpoints overridden.

    With ``credential``, the session authenticates as its identity (and trusts its TLS CA).
    ``downsample``: key expression -> the most messages per second [Hz] the session takes in
    (Zenoh drops the rest before any callback: for viewers, never for a recorder).

    Raises:
        UnknownNameError: no such profile (the message lists the shipped ones).
    """
    if profile.endswith(".json5"):
        path = Path(profile)
        if not path.is_file():
            raise UnknownNameError(
                "Zenoh profile", profile, shipped.zenoh_profiles(), " (or a .json5 file)"
            )
    else:
        path = shipped.zenoh_profile(profile)
    config = zenoh.Config.from_file(str(path))
    if connect is not None:
        config.insert_json5("connect/endpoints", json.dumps(connect))
    if listen is not None:
        config.insert_json5("listen/endpoints", json.dumps(listen))
    if downsample:
        rules = [{"key_expr": key, "freq": float(hz)} for key, hz in downsample.items()]
        config.insert_json5(
            "downsampling",
            json.dumps([{"messages": ["put"], "flows": ["ingress"], "rules": rules}]),
        )
    if credential is not None:
        config.insert_json5("transport/auth/usrpwd/user", json.dumps(credential.identity))
        config.insert_json5("transport/auth/usrpwd/password", json.dumps(credential.password))
        if credential.tls_root_ca is not None:
            config.insert_json5(
                "transport/link/tls/root_ca_certificate", json.dumps(credential.tls_root_ca)
            )
    return config


class _Undeclare:
    def __init__(self, entity: Any) -> None:
        self._entity = entity

    def close(self) -> None:
        self._entity.undeclare()


class ZenohBus(Bus):
    """A bus on a Zenoh session (peer, client or router mode, from a profile)."""

    def __init__(
        self,
        robot: str,
        name: str,
        *,
        profile: str = "local",
        connect: list[str] | None = None,
        listen: list[str] | None = None,
        now: Callable[[], int] = time.time_ns,
        session: zenoh.Session | None = None,
        credential: Credential | None = None,
        downsample: dict[str, float] | None = None,
    ) -> None:
        """Open a session (or share ``session``).

        Args:
            robot: the robot's name.
            name: this endpoint's name.
            now: the clock stamping envelopes [ns].
            profile: ``local``, ``client``, ``router`` or a path to a .json5 file.
            connect: endpoints overriding the profile's (e.g. ``tcp/127.0.0.1:7447``).
            listen: endpoints to listen on, overriding the profile's.
            session: an open session to use instead (not closed by :meth:`close`).
            credential: the identity to authenticate as (its name must be ``name``).
            downsample: key -> the most messages per second [Hz] taken in (a viewer's).
        """
        super().__init__(robot, name, now)
        if credential is not None and credential.identity != name:
            raise UnknownNameError("identity", name, [credential.identity], " of the credential")
        self._own_session = session is None
        self.session = (
            session
            if session is not None
            else zenoh.open(zenoh_config(profile, connect, listen, credential, downsample))
        )
        self._publishers: dict[str, zenoh.Publisher] = {}

    def _publisher(self, key: str) -> zenoh.Publisher:
        publisher = self._publishers.get(key)
        if publisher is None:
            publisher = self.session.declare_publisher(
                key,
                congestion_control=zenoh.CongestionControl.BLOCK,
                reliability=zenoh.Reliability.RELIABLE,
            )
            if len(self._publishers) < 1024:
                self._publishers[key] = publisher
        return publisher

    def _put(self, key: str, payload: bytes) -> None:
        self._publisher(key).put(payload)

    def _matching(self, key: str) -> bool:
        status = self._publisher(key).matching_status  # 1.10: a MatchingStatus (stubs: bool)
        return bool(getattr(status, "matching", status))

    def _subscribe(self, key_expr: str, callback: Callable[[str, bytes], None]) -> Handle:
        def on_sample(sample: zenoh.Sample) -> None:
            try:
                callback(str(sample.key_expr), sample.payload.to_bytes())
            except Exception as exc:  # noqa: BLE001 - zenoh would print and swallow it
                self.counters.bump("callback_errors")
                self.counters.last_rejection = f"callback error on {sample.key_expr}: {exc!r}"

        return _Undeclare(self.session.declare_subscriber(key_expr, on_sample))

    def _subscribe_latest(self, key_expr: str) -> tuple[Callable[[], bytes | None], Handle]:
        subscriber = self.session.declare_subscriber(key_expr, zenoh.handlers.RingChannel(1))

        def pull() -> bytes | None:
            sample = subscriber.try_recv()
            return None if sample is None else sample.payload.to_bytes()

        return pull, _Undeclare(subscriber)

    def _declare_token(self, key: str) -> Handle:
        return _Undeclare(self.session.liveliness().declare_token(key))

    def _watch_tokens(self, key_expr: str, callback: Callable[[str, bool], None]) -> Handle:
        def on_sample(sample: zenoh.Sample) -> None:
            try:
                callback(str(sample.key_expr), sample.kind == zenoh.SampleKind.PUT)
            except Exception:  # noqa: BLE001
                self.counters.bump("callback_errors")

        return _Undeclare(
            self.session.liveliness().declare_subscriber(key_expr, on_sample, history=True)
        )

    def _close_transport(self) -> None:
        for publisher in self._publishers.values():
            try:
                publisher.undeclare()
            except Exception:  # noqa: BLE001
                pass
        self._publishers.clear()
        if self._own_session:
            self.session.close()


def open_router(
    listen: list[str],
    profile: str = "router",
    keyring: Keyring | None = None,
    tls: TlsFiles | None = None,
) -> zenoh.Session:
    """A Zenoh session in router mode listening on ``listen`` (no zenohd binary needed).

    With ``keyring``: a session must authenticate as one of its identities (others are refused
    at the handshake) and may do only what the keyring's access rules grant it. With ``tls``:
    the certificate and key ``tls/`` endpoints present.
    """
    config = zenoh_config(profile, connect=[], listen=listen)
    if keyring is not None:
        config.insert_json5(
            "transport/auth/usrpwd/dictionary_file", json.dumps(str(keyring.dictionary))
        )
        config.insert_json5("access_control", json.dumps(keyring.access_control()))
    if tls is not None:
        config.insert_json5("transport/link/tls/listen_certificate", json.dumps(tls.certificate))
        config.insert_json5("transport/link/tls/listen_private_key", json.dumps(tls.private_key))
    return zenoh.open(config)
