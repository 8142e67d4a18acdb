"""Who may do what on a robot's keys: identities, their credentials, and the router's rules.

Every swarm gets a :class:`Keyring` at launch: one password per identity (each agent of the
swarm, and the tools: ``launcher``, ``repl``, ``view``, ``recorder``, ``replay``), written
``0600`` in the run directory, one :class:`Credential` file per identity, and the rendezvous's
password dictionary. The rendezvous is a Zenoh router that authenticates every session by
user and password (a session without them is refused at the handshake) and enforces
:func:`access_control`, generated from the swarm's agents:

- an agent puts on its own streams (``mm/<robot>/<agent>/**``), *as itself* on the inboxes of
  the agents it may address or that may address it (``mm/<robot>/<peer>/inbox/<agent>``: the
  swarm's :class:`~agents.runtime.permissions.PermissionTable`), declares its own liveliness
  token and nothing else; only the clock owner (the simulator, or a physical driver) puts on
  ``mm/<robot>/clock``;
- ``launcher``, ``repl`` and ``view`` (operators) put on the inboxes their grants reach, as
  themselves, never on a stream;
- ``recorder`` only listens; ``replay`` puts on nothing of a live swarm (a log is not played
  into a robot);
- everyone with an identity may listen to every key of the robot (every message recordable).

The sender of an envelope is bound to the identity by its key: an inbox key ends in the
sender's name, the router lets an identity put only on keys ending in its own, and a bus drops
an envelope whose ``sender`` is not its key's (docs/security.md says why this rather than
signatures). Nothing here imports zenoh: ``bus/_zenoh.py`` turns these into its config.
"""

from __future__ import annotations

import enum
import os
import re
import secrets
import stat
import tempfile
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from agents.errors import CredentialError, InvalidValueError

from .keys import PREFIX, check_name


class Role(enum.StrEnum):
    """What an identity may put on a robot's keys."""

    AGENT = "agent"  # its own streams, inboxes as itself, its liveliness
    CLOCK = "clock"  # an agent that also owns the robot's clock
    OPERATOR = "operator"  # inboxes as itself (a REPL, a view)
    OBSERVER = "observer"  # nothing: it listens (a recorder)
    LAUNCHER = "launcher"  # inboxes as itself, its liveliness (a launcher joining a router)


TOOLS: dict[str, Role] = {
    "launcher": Role.LAUNCHER,
    "repl": Role.OPERATOR,
    "view": Role.OPERATOR,
    "recorder": Role.OBSERVER,
    "replay": Role.OBSERVER,  # into a live swarm: nothing (a log is not played into a robot)
}


class Credential(BaseModel):
    """One identity's credential file: who it is, its password, where the rendezvous is."""

    model_config = ConfigDict(extra="forbid")
    robot: str
    identity: str
    password: str = Field(min_length=16)
    endpoints: list[str] = Field(default_factory=list)
    tls_root_ca: str | None = None  # a CA certificate (PEM path) for tls/ endpoints
    launcher_pid: int | None = None  # the process that holds the rendezvous, when local

    def write(self, path: Path) -> Path:
        """Write it ``0600`` (created so: never readable by others, even for an instant)."""
        return write_private(path, self.model_dump_json(indent=2))

    @classmethod
    def read(cls, path: str | Path) -> Credential:
        """Read a credential file; CredentialError if it is missing, malformed or too open."""
        path = Path(path)
        try:
            mode = path.stat().st_mode
            text = path.read_text(encoding="utf-8")
        except OSError as exc:
            raise CredentialError(f"{path}: cannot read the credentials: {exc.strerror}") from None
        if mode & (stat.S_IRWXG | stat.S_IRWXO):
            raise CredentialError(
                f"{path}: readable by others (mode {stat.S_IMODE(mode):o}); chmod 600 it"
            )
        try:
            return cls.model_validate_json(text)
        except ValidationError as exc:
            raise CredentialError(
                f"{path}: not a credential file ({exc.error_count()} errors)"
            ) from None

    def live(self) -> bool:
        """The launcher that issued it still runs (always true for a remote rendezvous)."""
        if self.launcher_pid is None:
            return True
        try:
            os.kill(self.launcher_pid, 0)
        except ProcessLookupError:
            return False
        except PermissionError:
            return True
        return True


def write_private(path: Path, text: str) -> Path:
    """Write ``text`` to ``path``, mode ``0600`` from its creation on (a directory made: 0700)."""
    path.parent.mkdir(parents=True, exist_ok=True, mode=0o700)
    descriptor = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    with os.fdopen(descriptor, "w", encoding="utf-8") as out:
        out.write(text)
    os.chmod(path, 0o600)  # an existing file keeps its mode through O_CREAT
    return path


def roles_of(agents: dict[str, bool]) -> dict[str, Role]:
    """Every identity of a swarm: ``agents`` {name: owns the clock} and the tools."""
    roles = {name: Role.CLOCK if clock else Role.AGENT for name, clock in agents.items()}
    clash = sorted(set(roles) & set(TOOLS))
    if clash:
        raise InvalidValueError(f"agent names {clash} are the tools' identities; rename them")
    return {**roles, **TOOLS}


def access_control(
    robot: str, roles: dict[str, Role], inboxes: Mapping[str, frozenset[str]] | None = None
) -> dict[str, Any]:
    """Zenoh's ``access_control`` block for a robot's identities (deny what is not granted).

    ``inboxes``: identity -> the agents whose inboxes it may put on (as itself); None: every
    agent's.
    """
    base = f"{PREFIX}/{robot}"
    rules: list[dict[str, Any]] = [
        _rule(
            "listen",
            ["declare_subscriber", "declare_liveliness_subscriber", "liveliness_query", "query"],
            ["ingress"],
            [f"{base}/**"],
        ),
        # egress: what was put, the tokens, and the subscriptions (a client's publisher sends
        # only where it was told a subscriber listens: without these it sends once, then stops)
        _rule(
            "hear",
            ["put", "liveliness_token", "reply", "declare_subscriber"],
            ["egress"],
            [f"{base}/**"],
        ),
    ]
    subjects, policies = [], []
    for name, role in sorted(roles.items()):
        check_name(name, "identity")
        to = None if inboxes is None else sorted(inboxes.get(name, ()))
        puts = _puts(base, name, role, to)
        own = []  # this identity's own rules: what it may put, its token
        if puts:
            own.append(f"put {name}")
            rules.append(_rule(own[-1], ["put"], ["ingress"], puts))
        if role is not Role.OBSERVER:
            own.append(f"token {name}")
            rules.append(
                _rule(own[-1], ["liveliness_token"], ["ingress"], [f"{base}/alive/{name}"])
            )
        subjects.append({"id": name, "usernames": [name]})
        policies.append({"id": name, "rules": ["listen", "hear", *own], "subjects": [name]})
    return {
        "enabled": True,
        "default_permission": "deny",
        "rules": rules,
        "subjects": subjects,
        "policies": policies,
    }


def _puts(base: str, name: str, role: Role, to: list[str] | None) -> list[str]:
    """The keys ``name`` may put on: ``to``'s inboxes (None: every agent's), its streams."""
    inboxes = (
        [f"{base}/{r}/inbox/{name}" for r in to] if to is not None else [f"{base}/*/inbox/{name}"]
    )
    if role is Role.AGENT:
        return [f"{base}/{name}/**", *inboxes]
    if role is Role.CLOCK:
        return [f"{base}/{name}/**", f"{base}/clock", *inboxes]
    if role in (Role.OPERATOR, Role.LAUNCHER):
        return inboxes
    return []


def _rule(ident: str, messages: list[str], flows: list[str], keys: list[str]) -> dict[str, Any]:
    return {
        "id": ident,
        "permission": "allow",
        "messages": messages,
        "flows": flows,
        "key_exprs": keys,
    }


@dataclass(frozen=True)
class TlsFiles:
    """A router's TLS certificate and private key (PEM paths) for its ``tls/`` endpoints."""

    certificate: str
    private_key: str


@dataclass(frozen=True)
class Keyring:
    """A swarm's credentials on disk: the router's dictionary and one file per identity."""

    directory: Path
    robot: str
    roles: dict[str, Role]
    inboxes: Mapping[str, frozenset[str]] | None = None  # identity -> whose inboxes (None: all)

    @property
    def dictionary(self) -> Path:
        """The router's ``user:password`` file (``0600``)."""
        return self.directory / "router.dictionary"

    def credential_path(self, identity: str) -> Path:
        """Where ``identity``'s credential file is."""
        return self.directory / f"{identity}.json"

    def credential(self, identity: str) -> Credential:
        """``identity``'s credential."""
        return Credential.read(self.credential_path(identity))

    def access_control(self) -> dict[str, Any]:
        """The router's rules for these identities."""
        return access_control(self.robot, self.roles, self.inboxes)

    @classmethod
    def issue(
        cls,
        directory: Path,
        robot: str,
        agents: dict[str, bool],
        endpoints: list[str],
        *,
        tls_root_ca: str | None = None,
        launcher_pid: int | None = None,
        inboxes: Mapping[str, frozenset[str]] | None = None,
    ) -> Keyring:
        """New passwords for every identity of a swarm, written ``0600`` under ``directory``.

        Args:
            directory: where the files go (created ``0700``).
            robot: the robot's name.
            agents: {agent name: owns the clock}.
            endpoints: where the rendezvous listens (written into each credential).
            tls_root_ca: the CA certificate (PEM path) clients verify a ``tls/`` router with.
            launcher_pid: the process holding the rendezvous (a stale keyring is skipped).
            inboxes: identity -> the agents whose inboxes it may put on (the swarm's
                ``PermissionTable.inboxes()``); None lets each put on every inbox as itself.
        """
        keyring = cls(directory, robot, roles_of(agents), inboxes)
        lines = []
        for identity in keyring.roles:
            password = secrets.token_urlsafe(24)
            lines.append(f"{identity}:{password}")
            Credential(
                robot=robot,
                identity=identity,
                password=password,
                endpoints=endpoints,
                tls_root_ca=tls_root_ca,
                launcher_pid=launcher_pid,
            ).write(keyring.credential_path(identity))
        write_private(keyring.dictionary, "\n".join(lines) + "\n")
        os.chmod(directory, 0o700)
        return keyring


def runtime_dir() -> Path:
    """This user's directory of live swarms (``$XDG_RUNTIME_DIR/mobman``, or under /tmp), 0700."""
    base = os.environ.get("XDG_RUNTIME_DIR") or tempfile.gettempdir()
    path = Path(base) / (f"mobman-{os.getuid()}" if base == tempfile.gettempdir() else "mobman")
    path.mkdir(mode=0o700, parents=True, exist_ok=True)
    return path


def _pointer(endpoint: str) -> Path:
    return runtime_dir() / (re.sub(r"[^A-Za-z0-9_.-]", "_", endpoint) + ".keyring")


def advertise(keyring: Keyring, endpoints: list[str]) -> list[Path]:
    """Tell this user's tools where the keyring of the swarm on ``endpoints`` is.

    Returns the pointer files (remove them with :func:`withdraw` when the swarm stops).
    """
    return [write_private(_pointer(e), str(keyring.directory.resolve())) for e in endpoints]


def withdraw(pointers: list[Path]) -> None:
    """Remove the pointers :func:`advertise` wrote."""
    for pointer in pointers:
        pointer.unlink(missing_ok=True)


def advertised_keyring(endpoint: str) -> Path | None:
    """The keyring directory a launcher on this machine advertised for ``endpoint``, if any."""
    pointer = _pointer(endpoint)
    if not pointer.is_file():
        return None
    return Path(pointer.read_text(encoding="utf-8").strip())


def find_credential(identity: str, endpoint: str, given: Path | None = None) -> Credential | None:
    """``identity``'s credential for the swarm on ``endpoint``, or None where there is none.

    Looked for in ``given`` (a credential file or a keyring directory), then
    ``$MOBMAN_CREDENTIALS`` (the same), then the keyring a launcher on this machine advertised
    for ``endpoint``. A file named but unreadable, or too open, raises CredentialError.
    """
    for place in (given, os.environ.get("MOBMAN_CREDENTIALS")):
        if place:
            path = Path(place)
            return Credential.read(path / f"{identity}.json" if path.is_dir() else path)
    keyring = advertised_keyring(endpoint)
    if keyring is None:
        return None
    path = keyring / f"{identity}.json"
    try:
        credential = Credential.read(path)
    except CredentialError:
        return None  # a stale pointer: its swarm has gone
    return credential if credential.live() else None


__all__ = [
    "TOOLS",
    "Credential",
    "Keyring",
    "Role",
    "TlsFiles",
    "access_control",
    "advertise",
    "advertised_keyring",
    "find_credential",
    "roles_of",
    "runtime_dir",
    "withdraw",
    "write_private",
]
