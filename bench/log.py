"""Benchmark of the message log; the last line is one JSON object.

    python bench/log.py [--quick]

Record rate: another process publishes odometry readings (about 150 B of JSON) as fast as it
can on a real Zenoh session; the recorder writes them to MCAP (zstd chunks). The rate is the
messages written per second until the last one is on disk; lost = published - written (goal:
>= 20 000 msg/s, 0 lost). Replay rate: the same log republished at ``--rate 0`` to a subscriber,
messages per second, and how many arrived.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(1, str(ROOT / "bench"))

from _report import report  # noqa: E402

from agents.logs import Recorder, log_info  # noqa: E402
from agents.logs.replay import Replayer  # noqa: E402
from agents.robot.streams import OdometryReading  # noqa: E402
from agents.runtime.bus import ZenohBus, open_router  # noqa: E402
from agents.runtime.swarm import free_port  # noqa: E402


def publish(endpoint: str, n: int) -> None:
    """The child: ``n`` readings as fast as the bus takes them."""
    bus = ZenohBus("bench", "odom", connect=[endpoint])
    time.sleep(0.5)  # the recorder's subscription is known
    key = bus.key("lmra", "odom")
    begun = time.perf_counter()
    for i in range(n):
        bus.publish(key, OdometryReading(stamp=i, x=i * 1e-3, y=0.5, theta=0.1, vx=0.2))
    print(f"published {n / (time.perf_counter() - begun):.0f}", flush=True)
    time.sleep(0.5)
    bus.close()


def main() -> None:
    """Record, then replay; print the figures."""
    parser = argparse.ArgumentParser()
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--publish", nargs=2, metavar=("ENDPOINT", "N"))
    args = parser.parse_args()
    if args.publish:
        publish(args.publish[0], int(args.publish[1]))
        return
    n = 20_000 if args.quick else 200_000
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    session = open_router([endpoint])
    bus = ZenohBus("bench", "recorder", session=session)
    with tempfile.TemporaryDirectory() as tmp:
        log = Path(tmp) / "bench.mcap"
        recorder = Recorder(bus, log).start()
        child = subprocess.Popen(
            [sys.executable, __file__, "--publish", endpoint, str(n)],
            cwd=ROOT,
            stdout=subprocess.PIPE,
            text=True,
        )
        while recorder.received == 0 and child.poll() is None:
            time.sleep(0.001)
        begun = time.perf_counter()
        deadline = time.monotonic() + 300
        while recorder.received < n and time.monotonic() < deadline and child.poll() is None:
            time.sleep(0.005)
        out, _ = child.communicate(timeout=60)
        published_per_s = float(out.split()[-1]) if out.strip() else 0.0
        recorder.stop()  # writes what is queued, finishes the file
        record_s = time.perf_counter() - begun
        written = recorder.written
        size = log.stat().st_size
        messages = log_info(log)["messages"]
        got = [0]
        bus.subscribe_raw(bus.key("lmra", "odom"), lambda _k, _p: got.__setitem__(0, got[0] + 1))
        other = ZenohBus("bench", "replay", connect=[endpoint])
        time.sleep(0.5)
        begun = time.perf_counter()
        stats = Replayer(other, log, rate=0.0).run()
        replay_s = time.perf_counter() - begun
        deadline = time.monotonic() + 10
        while got[0] < stats.published and time.monotonic() < deadline:
            time.sleep(0.01)
        other.close()
    bus.close()
    session.close()
    report(
        {
            "quick": args.quick,
            "messages": n,
            "record_per_s": round(written / record_s),
            "publisher_per_s": round(published_per_s),
            "lost": n - written,
            "in_log": messages,
            "bytes_per_message": round(size / max(1, messages), 1),
            "replay_per_s": round(stats.published / replay_s),
            "replay_received": got[0],
            "goals": {"record_per_s": ">= 20000", "lost": 0},
        }
    )


if __name__ == "__main__":
    main()
