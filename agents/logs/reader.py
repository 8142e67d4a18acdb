"""Reading message logs back: record by record, so a file cut short reads up to its last chunk."""

from __future__ import annotations

import struct
from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from mcap.exceptions import McapError
from mcap.records import Channel, Message, Metadata, Schema
from mcap.stream_reader import StreamReader

from agents.errors import LogError
from agents.runtime import EnvelopeHeader, is_inbox

MCAP_MAGIC = b"\x89MCAP0\r\n"  # the first 8 bytes of every MCAP file (the spec's)


@dataclass
class LogMessage:
    """One recorded message."""

    key: str
    kind: str  # the channel's: the content kind of a stream (empty for an inbox)
    log_time: int  # [ns] when it was received
    publish_time: int  # [ns] its own stamp
    data: bytes
    encoding: str = "json"  # the channel's message encoding: protobuf for Foxglove's channels

    @property
    def inbox(self) -> bool:
        """The message is an envelope put into an agent's inbox."""
        return is_inbox(self.key)

    def header(self) -> EnvelopeHeader | None:
        """The envelope's header, for a message into an inbox (None otherwise or unreadable)."""
        return EnvelopeHeader.read(self.data) if self.inbox else None

    def content_kind(self) -> str:
        """The message's kind: its content's for an envelope, the channel's for a stream."""
        if not self.inbox:
            return self.kind
        header = self.header()
        return (header.kind if header is not None else None) or ""


@dataclass
class LogReading:
    """What a log holds; ``truncated`` names the problem if the file ended early."""

    messages: list[LogMessage] = field(default_factory=list)
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)  # what describes the run
    truncated: str = ""


def iter_log(path: str | Path, reading: LogReading | None = None) -> Iterator[LogMessage]:
    """The messages of an MCAP log in file order; a cut-short file ends at its last whole chunk.

    ``reading`` (optional) collects the schemas, channels and metadata and, for a file cut
    short, the reason it stopped.

    Raises:
        LogError: the file cannot be opened.
    """
    reading = reading if reading is not None else LogReading()
    try:
        f = open(path, "rb")  # noqa: SIM115 - closed below, after the last record
    except OSError as exc:
        raise LogError(f"{path}: cannot read the log: {exc.strerror or exc}") from None
    with f:
        head = f.read(len(MCAP_MAGIC))
        if head != MCAP_MAGIC:
            what = "an empty file" if not head else "no MCAP magic at its start"
            raise LogError(f"{path}: not an MCAP log ({what})")
        f.seek(0)
        records = StreamReader(f, validate_crcs=True).records
        try:
            for record in records:
                if isinstance(record, Schema):
                    reading.schemas[record.id] = record
                elif isinstance(record, Channel):
                    reading.channels[record.id] = record
                elif isinstance(record, Metadata):
                    reading.metadata[record.name] = dict(record.metadata)
                elif isinstance(record, Message):
                    channel = reading.channels[record.channel_id]
                    yield LogMessage(
                        channel.topic,
                        channel.metadata.get("kind", ""),
                        record.log_time,
                        record.publish_time,
                        record.data,
                        channel.message_encoding,
                    )
        except (McapError, EOFError, ValueError, KeyError, struct.error) as exc:
            reading.truncated = f"{type(exc).__name__}: {exc}"


def read_log(path: str | Path) -> LogReading:
    """Every message of a log (see :func:`iter_log`)."""
    reading = LogReading()
    reading.messages = list(iter_log(path, reading))
    return reading


def log_metadata(path: str | Path) -> dict[str, dict[str, str]]:
    """The metadata records of a log (the recorder writes them before the first message).

    Raises:
        LogError: the file cannot be opened or is not MCAP.
    """
    reading = LogReading()
    for _ in iter_log(path, reading):
        break
    return reading.metadata


def log_info(path: str | Path) -> dict[str, Any]:
    """Channels, kinds, counts and time span of a log (read as a stream, not held)."""
    reading = LogReading()
    per_key: Counter[str] = Counter()
    kinds: Counter[str] = Counter()
    start: int | None = None
    end: int | None = None
    for m in iter_log(path, reading):
        per_key[m.key] += 1
        kinds[m.content_kind() or "?"] += 1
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


__all__ = ["LogMessage", "LogReading", "iter_log", "log_info", "log_metadata", "read_log"]
