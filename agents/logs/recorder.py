"""Message logs: every message on ``mm/<robot>/**`` into MCAP, as it arrives.

MCAP is the format ROS 2 bags, Foxglove and Rerun read. One channel per Zenoh key, JSON
messages with the pydantic model's JSON schema (the envelope's for inboxes, the content kind's
for streams), the key and its encoding in the channel's metadata, ``log_time`` the receive time
and ``publish_time`` the message's own stamp [ns]. Beside them, the Foxglove channels a
translator gives (``/tf``, ``/scene``, ``/laser``, ...: :mod:`agents.logs.foxglove`), with
foxglove-sdk's protobuf schemas, and what describes the run (the robot, its world) as MCAP
metadata. Chunked and zstd-compressed; :mod:`agents.logs.reader` reads it.
"""

from __future__ import annotations

import json
import queue
import threading
import time
from collections import Counter
from pathlib import Path
from typing import IO

from mcap.writer import CompressionType, Writer

from agents.runtime import (
    Bus,
    Content,
    Envelope,
    EnvelopeHeader,
    Handle,
    StreamHeader,
    is_inbox,
)

from .foxglove import FOXGLOVE_ENCODING, Translator


def _kind_of(payload: bytes, inbox: bool) -> str | None:
    """The content kind of an envelope or a stream message, if it says."""
    if inbox:
        header = EnvelopeHeader.read(payload)
        return None if header is None else header.kind
    return StreamHeader.read(payload).kind


def _schema_of(inbox: bool, kind: str | None) -> tuple[str, bytes]:
    """The schema name and JSON schema of a channel: an inbox's envelopes, or a stream's kind."""
    if inbox:
        return "mobman.Envelope", json.dumps(Envelope.model_json_schema()).encode()
    model = Content.registry.get(kind or "")
    if model is None:
        return "", b""
    return f"mobman.{kind}", json.dumps(model.model_json_schema()).encode()


class Recorder:
    """Subscribes to every key of a robot and writes MCAP, on a writer thread of its own.

    ``counts`` per key; ``received`` and ``written`` in total (equal once stopped: no loss);
    ``translated`` Foxglove messages and ``untranslatable`` inputs the translator refused.
    """

    def __init__(
        self,
        bus: Bus,
        path: str | Path,
        *,
        translator: Translator | None = None,
        metadata: dict[str, dict[str, str]] | None = None,
        chunk_size: int = 1 << 20,
        compression: str = "zstd",
    ) -> None:
        """Configure; :meth:`start` opens the file and subscribes."""
        self.bus, self.path, self.translator = bus, Path(path), translator
        self.metadata = metadata or {}
        self.chunk_size = chunk_size
        self.compression = CompressionType.ZSTD if compression == "zstd" else CompressionType.NONE
        self.received = 0
        self.written = 0
        self.translated = 0
        self.untranslatable = 0
        self.counts: Counter[str] = Counter()
        self._queue: queue.SimpleQueue[tuple[int, str, bytes] | None] = queue.SimpleQueue()
        self._channels: dict[str, int] = {}
        self._schemas: dict[str, int] = {}
        self._file: IO[bytes] | None = None
        self._writer: Writer | None = None
        self._thread: threading.Thread | None = None
        self._handle: Handle | None = None
        self._lock = threading.Lock()

    def start(self) -> Recorder:
        """Open the file, start the writer thread, subscribe to ``mm/<robot>/**``."""
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file = open(self.path, "wb")  # noqa: SIM115 - closed by stop()
        self._writer = Writer(self._file, chunk_size=self.chunk_size, compression=self.compression)
        self._writer.start(profile="", library="mobman")
        for name, data in self.metadata.items():
            self._writer.add_metadata(name, data)
        self._thread = threading.Thread(target=self._write_loop, name="recorder", daemon=True)
        self._thread.start()
        self._handle = self.bus.subscribe_raw(self.bus.all_keys, self._receive)
        return self

    def _receive(self, key: str, payload: bytes) -> None:
        with self._lock:
            self.received += 1
        self._queue.put((time.time_ns(), key, payload))

    def _channel(self, key: str, payload: bytes) -> int:
        channel = self._channels.get(key)
        if channel is not None:
            return channel
        assert self._writer is not None
        inbox = is_inbox(key)
        kind = _kind_of(payload, inbox)
        name, data = _schema_of(inbox, kind)
        schema = self._schemas.get(name) if name else 0
        if schema is None:
            schema = self._writer.register_schema(name, "jsonschema", data)
            self._schemas[name] = schema
        channel = self._writer.register_channel(
            key,
            "json",
            schema or 0,
            # an inbox carries many kinds: its channel's kind stays empty (the envelope's schema)
            {
                "zenoh_key": key,
                "zenoh_encoding": "application/json",
                "kind": "" if inbox else kind or "",
            },
        )
        self._channels[key] = channel
        return channel

    def _write(self, log_time: int, key: str, payload: bytes) -> None:
        assert self._writer is not None
        stamp = StreamHeader.read(payload).stamp  # an envelope's stamp is read the same way
        publish = stamp if stamp is not None else log_time
        channel = self._channel(key, payload)
        self._writer.add_message(channel, log_time, payload, publish, self.counts[key])
        self.counts[key] += 1
        self.written += 1
        if self.translator is not None:
            self._translate(log_time, key, payload)

    def _translate(self, log_time: int, key: str, payload: bytes) -> None:
        """The Foxglove messages of one input, each on its topic's channel."""
        assert self._writer is not None and self.translator is not None
        try:
            messages = self.translator.of(key, payload)
        except Exception:  # noqa: BLE001 - a bad input (or a translator's bug) costs no raw message
            self.untranslatable += 1
            return
        for topic, message, stamp in messages:
            channel = self._channels.get(topic)
            if channel is None:
                schema = message.get_schema()
                schema_id = self._schemas.get(schema.name)
                if schema_id is None:
                    schema_id = self._writer.register_schema(
                        schema.name, schema.encoding, schema.data
                    )
                    self._schemas[schema.name] = schema_id
                kind = schema.name.removeprefix("foxglove.")
                channel = self._writer.register_channel(
                    topic, FOXGLOVE_ENCODING, schema_id, {"kind": kind}
                )
                self._channels[topic] = channel
            self._writer.add_message(channel, log_time, message.encode(), stamp, self.counts[topic])
            self.counts[topic] += 1
            self.translated += 1

    def _write_loop(self) -> None:
        while (item := self._queue.get()) is not None:
            try:
                self._write(*item)
            except (ValueError, KeyError, TypeError):
                self.counts["(unwritable)"] += 1

    def stop(self) -> None:
        """Unsubscribe, write what is queued, finish the file (summary and index)."""
        if self._handle is not None:
            self._handle.close()
            self._handle = None
        self._queue.put(None)
        if self._thread is not None:
            self._thread.join()
        if self._writer is not None:
            self._writer.finish()
            self._writer = None
        if self._file is not None:
            self._file.close()
            self._file = None


__all__ = ["Recorder"]
