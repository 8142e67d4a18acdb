"""Who may call a live view's services: the view's key, given per call or once per connection.

A view serves commands only when asked to (``mobman view --commands``). It then makes a key
(192 random bits), writes it ``0600`` beside its run (:class:`ViewKey`) and prints it once.
A Foxglove client proves it holds the key in one of two ways, both of which the Foxglove app
and foxglove-sdk support as they are (the WebSocket protocol carries no credential of its own,
and the server sees neither the URL nor the headers of a connection):

- **per connection**: set the parameter ``mobman.key`` to the key (the app's Parameters panel,
  or the protocol's ``setParameters``): that client's calls are admitted until it disconnects;
- **per call**: a ``"key"`` field in the request's JSON (a script, a Service Call panel).

Any other call is refused with an error that says so, counted, and reaches no agent. The key
is never sent back: the parameter reads as ``(set)`` or empty.
"""

from __future__ import annotations

import hmac
import json
import secrets
import threading
from pathlib import Path
from typing import Any

from agents.errors import ReplError
from agents.runtime.security import write_private

PARAMETER = "mobman.key"  # the parameter a client sets to the key, once per connection


class ViewKey:
    """The secret a view's service calls need, kept ``0600`` at ``path`` while the view runs."""

    def __init__(self, path: Path) -> None:
        """Make the key and write it (``path``'s directory is made ``0700`` if it is new)."""
        self.path = path
        self._secret = secrets.token_urlsafe(24)
        write_private(path, self._secret + "\n")

    @property
    def secret(self) -> str:
        """The key (to print once to whoever started the view)."""
        return self._secret

    def admits(self, given: object) -> bool:
        """Whether ``given`` is the key (compared in constant time)."""
        return isinstance(given, str) and hmac.compare_digest(given.encode(), self._secret.encode())

    def remove(self) -> None:
        """Delete the key's file (the view stops: the key is worth nothing any more)."""
        self.path.unlink(missing_ok=True)


class ViewGate:
    """Admits a service call that carries the key, or comes from a client that set it.

    It is the server's listener (foxglove-sdk's ``ServerListener``): ``on_set_parameters``
    logs a client in (or out), ``on_get_parameters`` shows the parameter without its value.
    Counts ``admitted``, ``refused`` calls and ``failed_logins``.
    """

    def __init__(self, key: ViewKey) -> None:
        self.key = key
        self.admitted = self.refused = self.failed_logins = 0
        self._clients: set[int] = set()  # ids of the connections that set the key
        self._lock = threading.Lock()  # the server calls in from its own threads

    def admit(self, service: str, client_id: int, payload: bytes) -> bytes:
        """``payload`` without its ``key`` field, if the call may go on.

        Raises:
            ReplError: neither the call nor its connection gave the key (counted).
        """
        try:
            request = json.loads(payload or b"{}")
        except ValueError:
            request = None
        given = request.pop("key", None) if isinstance(request, dict) else None
        with self._lock:
            if self.key.admits(given) or (given is None and client_id in self._clients):
                self.admitted += 1
                return json.dumps(request).encode()
            self.refused += 1
        raise ReplError(
            f"{service}: not authorized: set the parameter {PARAMETER} to the view's key, or "
            f'give it as "key" in the request (printed by `mobman view --commands`, and in '
            f"{self.key.path.name} beside the run, 0600)"
        )

    # -- foxglove-sdk's ServerListener -------------------------------------------------------

    def on_get_parameters(
        self, client: Any, param_names: list[str], request_id: str | None = None
    ) -> list[Any]:
        """The key's parameter, empty or ``(set)`` for this client: never the key itself."""
        from foxglove.websocket import Parameter

        if param_names and PARAMETER not in param_names:
            return []
        with self._lock:
            value = "(set)" if client.id in self._clients else ""
        return [Parameter(PARAMETER, value=value)]

    def on_set_parameters(
        self, client: Any, parameters: list[Any], request_id: str | None = None
    ) -> list[Any]:
        """A client sets the key: logged in if it is right, out (and counted) if not."""
        from foxglove.websocket import Parameter

        out = []
        for parameter in parameters:
            if parameter.name != PARAMETER:
                continue
            value = parameter.get_value()
            with self._lock:
                if self.key.admits(value):
                    self._clients.add(client.id)
                else:
                    self._clients.discard(client.id)
                    self.failed_logins += 1
                shown = "(set)" if client.id in self._clients else ""
            out.append(Parameter(PARAMETER, value=shown))
        return out


__all__ = ["PARAMETER", "ViewGate", "ViewKey"]
