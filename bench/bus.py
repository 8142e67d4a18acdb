"""Benchmark of the bus on loopback, two processes; the last line printed is one JSON object.

    python bench/bus.py [--quick]

Round trips (p50, p99 [us]): raw Zenoh get/queryable, raw pub/sub ping-pong, the framework's
``ask`` to an agent (envelopes, validation, the agent's own thread), the framework's typed
pub/sub ping-pong. One-way throughput [msg/s] of reliable (BLOCK) streams, raw bytes and
typed messages, counted by the receiver, with the messages lost. Ratios framework/raw come
from the same run. Goals: ask p50 <= 1.3x raw get p50; throughput >= 0.5x raw; 0 lost.
"""

from __future__ import annotations

import argparse
import json
import queue
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Literal

import zenoh

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(1, str(ROOT / "bench"))

from _report import report  # noqa: E402

from agents.runtime import Content, Ping  # noqa: E402
from agents.runtime.agent import Agent  # noqa: E402
from agents.runtime.bus import ZenohBus, open_router  # noqa: E402
from agents.runtime.swarm import free_port  # noqa: E402

ROBOT = "bench"


class Sample(Content):
    """A small telemetry message for the throughput run."""

    kind: Literal["BenchSample"] = "BenchSample"
    seq: int
    value: float


def peer(endpoint: str) -> zenoh.Session:
    config = zenoh.Config.from_file(str(ROOT / "configs" / "zenoh" / "local.json5"))
    config.insert_json5("connect/endpoints", json.dumps([endpoint]))
    return zenoh.open(config)


def serve(endpoint: str) -> None:
    """The far side: raw responders, an agent, typed echo and counters."""
    session = peer(endpoint)
    keep = []
    keep.append(
        session.declare_queryable(
            "bench/raw/q", lambda q: q.reply("bench/raw/q", q.payload.to_bytes())
        )
    )
    pong = session.declare_publisher(
        "bench/raw/pong", congestion_control=zenoh.CongestionControl.BLOCK
    )
    keep.append(
        session.declare_subscriber("bench/raw/ping", lambda s: pong.put(s.payload.to_bytes()))
    )
    counts = {"raw": [0, 0.0, 0.0], "typed": [0, 0.0, 0.0]}

    def count(which: str) -> None:
        entry = counts[which]
        now = time.perf_counter()
        if entry[0] == 0:
            entry[1] = now
        entry[0] += 1
        entry[2] = now

    keep.append(
        session.declare_subscriber("bench/raw/tp", lambda s: (s.payload.to_bytes(), count("raw")))
    )
    keep.append(
        session.declare_queryable(
            "bench/count", lambda q: q.reply("bench/count", json.dumps(counts).encode())
        )
    )
    keep.append(
        session.declare_queryable(
            "bench/reset",
            lambda q: (
                counts.update(raw=[0, 0.0, 0.0], typed=[0, 0.0, 0.0]),
                q.reply("bench/reset", b""),
            ),
        )
    )
    bus = ZenohBus(ROBOT, "server", session=session)
    bus.subscribe(
        bus.key("client", "ping"), Sample, lambda _k, m: bus.publish(bus.key("server", "pong"), m)
    )
    bus.subscribe(bus.key("client", "tp"), Sample, lambda _k, m: count("typed"))
    agent = Agent("server", ROBOT)
    agent.setup(bus)
    threading.Thread(target=agent.run, daemon=True).start()
    print("ready", flush=True)
    sys.stdin.readline()  # until the parent closes our stdin
    agent.stop()
    session.close()


def percentiles(samples: list[float]) -> tuple[float, float]:
    ordered = sorted(samples)
    return ordered[len(ordered) // 2], ordered[min(len(ordered) - 1, int(0.99 * len(ordered)))]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--serve", metavar="ENDPOINT")
    options = parser.parse_args()
    if options.serve:
        serve(options.serve)
        return
    rounds, messages = (200, 20_000) if options.quick else (3000, 200_000)
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    session = open_router([endpoint])
    child = subprocess.Popen(
        [sys.executable, __file__, "--serve", endpoint],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    assert child.stdout is not None and child.stdout.readline().strip() == "ready"
    bus = ZenohBus(ROBOT, "client", session=session)
    time.sleep(0.5)  # let the routes settle

    def timed(call, n: int) -> list[float]:
        for _ in range(min(100, n)):
            call()
        out = []
        for _ in range(n):
            start = time.perf_counter()
            call()
            out.append((time.perf_counter() - start) * 1e6)
        return out

    payload = b"x" * 64

    def raw_get() -> None:
        for reply in session.get("bench/raw/q", payload=payload):
            reply.ok.payload.to_bytes()

    pongs: queue.SimpleQueue[bytes] = queue.SimpleQueue()
    raw_sub = session.declare_subscriber(
        "bench/raw/pong", lambda s: pongs.put(s.payload.to_bytes())
    )
    raw_pub = session.declare_publisher(
        "bench/raw/ping", congestion_control=zenoh.CongestionControl.BLOCK
    )

    def raw_pingpong() -> None:
        raw_pub.put(payload)
        pongs.get(timeout=2)

    typed_pongs: queue.SimpleQueue[Sample] = queue.SimpleQueue()
    bus.subscribe(bus.key("server", "pong"), Sample, lambda _k, m: typed_pongs.put(m))
    ping_key = bus.key("client", "ping")

    def typed_pingpong() -> None:
        bus.publish(ping_key, Sample(seq=1, value=0.5))
        typed_pongs.get(timeout=2)

    def ask() -> None:
        bus.ask("server", Ping(payload="x" * 16), timeout=2.0)

    raw_get_us = timed(raw_get, rounds)
    raw_pubsub_us = timed(raw_pingpong, rounds)
    ask_us = timed(ask, rounds)
    pubsub_us = timed(typed_pingpong, rounds)

    def count() -> dict[str, list[float]]:
        for reply in session.get("bench/count"):
            return json.loads(reply.ok.payload.to_bytes())
        raise RuntimeError("no count")

    def throughput(which: str, send) -> tuple[float, int]:
        for _ in session.get("bench/reset"):
            pass
        for i in range(messages):
            send(i)
        deadline = time.monotonic() + 60
        while (got := count()[which])[0] < messages and time.monotonic() < deadline:
            time.sleep(0.05)
        received, first, last = got
        return (received - 1) / max(last - first, 1e-9), messages - int(received)

    raw_tp_pub = session.declare_publisher(
        "bench/raw/tp", congestion_control=zenoh.CongestionControl.BLOCK
    )
    raw_rate, raw_lost = throughput("raw", lambda i: raw_tp_pub.put(payload))
    tp_key = bus.key("client", "tp")
    typed_rate, typed_lost = throughput(
        "typed", lambda i: bus.publish(tp_key, Sample(seq=i, value=0.25))
    )

    raw_sub.undeclare()
    child.stdin.close()  # type: ignore[union-attr]
    child.wait(10)
    bus.close()
    session.close()

    figures = {}
    for name, samples in (
        ("raw_get", raw_get_us),
        ("raw_pubsub", raw_pubsub_us),
        ("ask", ask_us),
        ("pubsub", pubsub_us),
    ):
        p50, p99 = percentiles(samples)
        figures[f"{name}_p50_us"], figures[f"{name}_p99_us"] = round(p50, 1), round(p99, 1)
    figures.update(
        {
            "raw_throughput_msg_s": round(raw_rate),
            "throughput_msg_s": round(typed_rate),
            "ask_ratio": round(figures["ask_p50_us"] / figures["raw_get_p50_us"], 2),
            "pubsub_ratio": round(figures["pubsub_p50_us"] / figures["raw_pubsub_p50_us"], 2),
            "throughput_ratio": round(typed_rate / raw_rate, 2),
            "lost": raw_lost + typed_lost,
            "rounds": rounds,
            "messages": messages,
            "goals": {"ask_ratio_max": 1.3, "throughput_ratio_min": 0.5, "lost": 0},
            "quick": options.quick,
        }
    )
    report(figures)


if __name__ == "__main__":
    main()
