"""Message logs: every message on ``mm/<robot>/**`` into MCAP, and reading them back.

MCAP is the format ROS 2 bags, Foxglove and Rerun read. One channel per Zenoh key, JSON
messages with the pydantic model's JSON schema (the envelope's for inboxes, the content kind's
for streams), the key and its encoding in the channel's metadata, ``log_time`` the receive time
and ``publish_time`` the message's own stamp [ns]. The robot's poses go out as Foxglove
``FrameTransform``s on ``/tf`` (world -> base from the simulator's truth, base -> arm_base ->
link_k from the joints) so that a 3D panel shows the robot move. Chunked and zstd-compressed;
the reader goes record by record, so a file cut short by a crash reads up to its last
complete chunk.
"""

from __future__ import annotations

import json
import queue
import re
import threading
import time
from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

from mcap.exceptions import McapError
from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer

from agents.runtime.bus import Bus, Handle
from agents.runtime.envelope import Content, Envelope
from kinematics import MDHArm, Pose2D
from kinematics.frames import matrix_to_quaternion

_KIND = re.compile(rb'"kind":"([A-Za-z0-9_]+)"')
_CONTENT_KIND = re.compile(rb'"content":\{"kind":"([A-Za-z0-9_]+)"')
_STAMP = re.compile(rb'"stamp":(\d+)')
TF_TOPIC = "/tf"
FRAME_TRANSFORM_SCHEMA = {
    "title": "foxglove.FrameTransform",
    "type": "object",
    "properties": {
        "timestamp": {
            "type": "object",
            "properties": {"sec": {"type": "integer"}, "nsec": {"type": "integer"}},
        },
        "parent_frame_id": {"type": "string"},
        "child_frame_id": {"type": "string"},
        "translation": {
            "type": "object",
            "properties": {k: {"type": "number"} for k in "xyz"},
        },
        "rotation": {
            "type": "object",
            "properties": {k: {"type": "number"} for k in "xyzw"},
        },
    },
}


def frame_transform(stamp: int, parent: str, child: str, pose: Any) -> bytes:
    """A Foxglove FrameTransform (JSON) of ``pose`` (4, 4): ``child`` in ``parent``."""
    x, y, z, w = (float(v) for v in matrix_to_quaternion(pose[:3, :3]))
    return json.dumps(
        {
            "timestamp": {"sec": stamp // 1_000_000_000, "nsec": stamp % 1_000_000_000},
            "parent_frame_id": parent,
            "child_frame_id": child,
            "translation": dict(zip("xyz", (float(v) for v in pose[:3, 3]), strict=True)),
            "rotation": {"x": x, "y": y, "z": z, "w": w},
        },
        separators=(",", ":"),
    ).encode()


class Transforms:
    """Foxglove transforms of a mobile manipulator from the truth and joint streams."""

    def __init__(self, arm: MDHArm | None, base_M_arm: Any, base_height: float) -> None:
        """``arm`` None: only world -> base."""
        self.arm, self.base_M_arm, self.base_height = arm, base_M_arm, base_height

    def of(self, key: str, payload: bytes) -> list[tuple[int, bytes]]:
        """The transforms a message on ``key`` gives, as (stamp, JSON)."""
        if key.endswith("/sim/truth"):
            truth = json.loads(payload)
            pose = Pose2D(truth["x"], truth["y"], truth["theta"]).homogeneous(self.base_height)
            out = [(truth["stamp"], frame_transform(truth["stamp"], "world", "base", pose))]
            if self.arm is not None:
                out.append(
                    (
                        truth["stamp"],
                        frame_transform(truth["stamp"], "base", "arm_base", self.base_M_arm),
                    )
                )
            return out
        if key.endswith("/sim/joints") and self.arm is not None:
            joints = json.loads(payload)
            frames = self.arm.link_poses(joints["q"])
            return [
                (joints["stamp"], frame_transform(joints["stamp"], "arm_base", f"link{k}", pose))
                for k, pose in enumerate(frames, start=1)
            ]
        return []


def _schema_of(key: str, kind: str | None) -> tuple[str, bytes]:
    """The schema name and JSON schema for a key (inbox: the envelope) and kind."""
    if key.endswith("/inbox"):
        return "mobman.Envelope", json.dumps(Envelope.model_json_schema()).encode()
    model = Content.registry.get(kind or "")
    if model is None:
        return "", b""
    return f"mobman.{kind}", json.dumps(model.model_json_schema()).encode()


class Recorder:
    """Subscribes to every key of a robot and writes MCAP, on a writer thread of its own.

    ``counts`` per key; ``received`` and ``written`` in total (equal once stopped: no loss).
    """

    def __init__(
        self,
        bus: Bus,
        path: str | Path,
        *,
        transforms: Transforms | None = None,
        chunk_size: int = 1 << 20,
        compression: str = "zstd",
    ) -> None:
        """Configure; :meth:`start` opens the file and subscribes."""
        self.bus, self.path, self.transforms = bus, Path(path), transforms
        self.chunk_size = chunk_size
        self.compression = CompressionType.ZSTD if compression == "zstd" else CompressionType.NONE
        self.received = 0
        self.written = 0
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
        self._thread = threading.Thread(target=self._write_loop, name="recorder", daemon=True)
        self._thread.start()
        self._handle = self.bus.subscribe_raw(self.bus.key("**"), self._receive)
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
        match = _KIND.search(payload)
        kind = match.group(1).decode() if match else None
        name, data = _schema_of(key, kind)
        schema = self._schemas.get(name) if name else 0
        if schema is None:
            schema = self._writer.register_schema(name, "jsonschema", data)
            self._schemas[name] = schema
        channel = self._writer.register_channel(
            key,
            "json",
            schema or 0,
            {"zenoh_key": key, "zenoh_encoding": "application/json", "kind": kind or ""},
        )
        self._channels[key] = channel
        return channel

    def _write(self, log_time: int, key: str, payload: bytes) -> None:
        assert self._writer is not None
        stamp = _STAMP.search(payload)
        publish = int(stamp.group(1)) if stamp else log_time
        channel = self._channel(key, payload)
        self._writer.add_message(channel, log_time, payload, publish, self.counts[key])
        self.counts[key] += 1
        self.written += 1
        if self.transforms is not None:
            for stamp_ns, data in self.transforms.of(key, payload):
                tf = self._channels.get(TF_TOPIC)
                if tf is None:
                    schema = self._writer.register_schema(
                        "foxglove.FrameTransform",
                        "jsonschema",
                        json.dumps(FRAME_TRANSFORM_SCHEMA).encode(),
                    )
                    tf = self._writer.register_channel(
                        TF_TOPIC, "json", schema, {"kind": "FrameTransform"}
                    )
                    self._channels[TF_TOPIC] = tf
                self._writer.add_message(tf, log_time, data, stamp_ns, 0)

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


@dataclass
class LogMessage:
    """One recorded message."""

    key: str
    kind: str
    log_time: int  # [ns] when it was received
    publish_time: int  # [ns] its own stamp
    data: bytes


@dataclass
class LogReading:
    """What a log holds; ``truncated`` names the problem if the file ended early."""

    messages: list[LogMessage] = field(default_factory=list)
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    truncated: str = ""


def iter_log(path: str | Path, reading: LogReading | None = None) -> Iterator[LogMessage]:
    """The messages of an MCAP log in file order; a cut-short file ends at its last whole chunk.

    ``reading`` (optional) collects the schemas and channels and, for a file cut short, the
    reason it stopped.
    """
    reading = reading if reading is not None else LogReading()
    with open(path, "rb") as f:
        records = StreamReader(f, validate_crcs=True).records
        try:
            for record in records:
                if isinstance(record, Schema):
                    reading.schemas[record.id] = record
                elif isinstance(record, Channel):
                    reading.channels[record.id] = record
                elif isinstance(record, Message):
                    channel = reading.channels[record.channel_id]
                    yield LogMessage(
                        channel.topic,
                        channel.metadata.get("kind", ""),
                        record.log_time,
                        record.publish_time,
                        record.data,
                    )
        except (McapError, EOFError, ValueError, KeyError) as exc:
            reading.truncated = f"{type(exc).__name__}: {exc}"


def read_log(path: str | Path) -> LogReading:
    """Every message of a log (see :func:`iter_log`)."""
    reading = LogReading()
    reading.messages = list(iter_log(path, reading))
    return reading


def log_info(path: str | Path) -> dict[str, Any]:
    """Channels, kinds, counts and time span of a log (read as a stream, not held)."""
    reading = LogReading()
    per_key: Counter[str] = Counter()
    kinds: Counter[str] = Counter()
    start: int | None = None
    end: int | None = None
    for m in iter_log(path, reading):
        per_key[m.key] += 1
        if m.key.endswith("/inbox"):
            match = _CONTENT_KIND.search(m.data)
            kinds[match.group(1).decode() if match else "?"] += 1
        else:
            kinds[m.kind or "?"] += 1
        start = m.log_time if start is None else min(start, m.log_time)
        end = m.log_time if end is None else max(end, m.log_time)
    return {
        "path": str(path),
        "messages": sum(per_key.values()),
        "channels": {
            c.topic: {
                "count": per_key[c.topic],
                "schema": reading.schemas[c.schema_id].name
                if c.schema_id in reading.schemas
                else "",
            }
            for c in reading.channels.values()
        },
        "kinds": dict(sorted(kinds.items())),
        "start_ns": start,
        "end_ns": end,
        "duration_s": (end - start) * 1e-9 if start is not None and end is not None else 0.0,
        "truncated": reading.truncated,
    }
