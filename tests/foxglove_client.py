"""Reading Foxglove's messages as a viewer does: by the schema that came with them.

:func:`decoder` builds a protobuf message class from an advertised schema (a serialized
FileDescriptorSet, as MCAP and the WebSocket protocol carry it); :class:`ViewClient` speaks the
Foxglove WebSocket protocol (subprotocol ``foxglove.sdk.v1``) to a live view: it collects the
advertised channels and services, subscribes to topics, decodes what arrives, calls services.
"""

from __future__ import annotations

import asyncio
import base64
import json
import ssl
import struct
import time
from collections import defaultdict
from typing import Any

import websockets
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory

_CLASSES: dict[tuple[str, bytes], Any] = {}


def decoder(schema_name: str, schema: bytes) -> Any:
    """The protobuf message class of ``schema_name`` described by ``schema`` (a descriptor set)."""
    key = (schema_name, schema)
    if key not in _CLASSES:
        files = descriptor_pb2.FileDescriptorSet.FromString(schema)
        pool = descriptor_pool.DescriptorPool()
        for file in files.file:
            pool.Add(file)
        _CLASSES[key] = message_factory.GetMessageClass(pool.FindMessageTypeByName(schema_name))
    return _CLASSES[key]


def decode(schema_name: str, schema: bytes, data: bytes) -> Any:
    """One message decoded with its schema."""
    return decoder(schema_name, schema).FromString(data)


class ViewClient:
    """A Foxglove WebSocket client of a live view on ``port`` (loopback)."""

    def __init__(self, port: int, tls: ssl.SSLContext | None = None) -> None:
        """``tls``: connect with ``wss://``, trusting what this context trusts."""
        self.port, self.tls = port, tls
        self.channels: dict[str, dict[str, Any]] = {}  # topic -> advertised channel
        self.services: dict[str, dict[str, Any]] = {}  # name -> advertised service
        self.messages: dict[str, list[Any]] = defaultdict(list)  # topic -> decoded messages
        self._ws: Any = None
        self._subscriptions: dict[int, str] = {}

    async def connect(self, timeout: float = 30.0) -> None:
        """Connect (retrying until the server listens) and read its advertisements."""
        deadline = time.monotonic() + timeout
        while True:
            try:
                scheme = "ws" if self.tls is None else "wss"
                self._ws = await websockets.connect(
                    f"{scheme}://127.0.0.1:{self.port}",
                    ssl=self.tls,
                    subprotocols=[websockets.Subprotocol("foxglove.sdk.v1")],
                    max_size=None,
                )
                break
            except OSError:
                if time.monotonic() > deadline:
                    raise
                await asyncio.sleep(0.2)

    async def pump(self, seconds: float) -> None:
        """Read and decode what arrives for ``seconds``."""
        deadline = time.monotonic() + seconds
        while (left := deadline - time.monotonic()) > 0:
            try:
                frame = await asyncio.wait_for(self._ws.recv(), left)
            except TimeoutError:
                return
            self._handle(frame)

    def _handle(self, frame: Any) -> None:
        if isinstance(frame, str):
            message = json.loads(frame)
            if message["op"] == "advertise":
                for channel in message["channels"]:
                    self.channels[channel["topic"]] = channel
            elif message["op"] == "advertiseServices":
                for service in message["services"]:
                    self.services[service["name"]] = service
            elif message["op"] == "serviceCallFailure":
                self.messages["(service failure)"].append(message)
            elif message["op"] == "parameterValues":
                self.messages["(parameters)"].append(message)
            return
        if frame[0] == 1:  # message data: subscription id, log time, payload
            subscription, _log_time = struct.unpack_from("<IQ", frame, 1)
            topic = self._subscriptions[subscription]
            channel = self.channels[topic]
            schema = base64.b64decode(channel["schema"])
            self.messages[topic].append(decode(channel["schemaName"], schema, frame[13:]))
        elif frame[0] == 3:  # service call response: service id, call id, encoding, payload
            _service, call, length = struct.unpack_from("<III", frame, 1)
            payload = frame[13 + length :]
            self.messages["(service reply)"].append((call, json.loads(payload)))

    async def subscribe(self, *topics: str) -> None:
        """Subscribe to these advertised topics."""
        subscriptions = []
        for topic in topics:
            sid = len(self._subscriptions) + 1
            self._subscriptions[sid] = topic
            subscriptions.append({"id": sid, "channelId": self.channels[topic]["id"]})
        await self._ws.send(json.dumps({"op": "subscribe", "subscriptions": subscriptions}))

    async def call(self, service: str, request: dict[str, Any], call_id: int = 1) -> None:
        """Call a service with a JSON request; the answer lands in ``messages``."""
        sid = self.services[service]["id"]
        encoding = b"json"
        header = bytes([2]) + struct.pack("<III", sid, call_id, len(encoding)) + encoding
        await self._ws.send(header + json.dumps(request).encode())

    async def set_parameters(self, values: dict[str, Any], request_id: str = "") -> None:
        """Set parameters {name: value}; the server's answer lands in ``messages``."""
        parameters = [{"name": name, "value": value} for name, value in values.items()]
        message: dict[str, Any] = {"op": "setParameters", "parameters": parameters}
        if request_id:
            message["id"] = request_id
        await self._ws.send(json.dumps(message))

    async def close(self) -> None:
        """Disconnect."""
        if self._ws is not None:
            await self._ws.close()
