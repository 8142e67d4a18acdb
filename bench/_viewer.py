"""A Foxglove-like viewer for benchmarks, in a process of its own (as Foxglove would be).

    python bench/_viewer.py ws://127.0.0.1:PORT

Subscribes to every channel the server advertises (saying ``subscribed`` on a line once it
has the first ones) and counts the messages and bytes it receives; on SIGTERM (or when the
server closes) prints them as one JSON line.
"""

from __future__ import annotations

import asyncio
import json
import signal
import sys

import websockets


async def view(url: str, counts: dict[str, int], stop: asyncio.Event) -> None:
    """Subscribe to everything advertised; count what arrives until ``stop``."""
    protocol = websockets.Subprotocol("foxglove.sdk.v1")
    async with websockets.connect(url, subprotocols=[protocol], max_size=None) as ws:
        subscribed: set[int] = set()
        while not stop.is_set():
            try:
                frame = await asyncio.wait_for(ws.recv(), 0.2)
            except TimeoutError:
                continue
            except websockets.ConnectionClosed:
                return
            if isinstance(frame, str):
                message = json.loads(frame)
                if message["op"] == "advertise":
                    fresh = [c["id"] for c in message["channels"] if c["id"] not in subscribed]
                    subscribed |= set(fresh)
                    subscriptions = [{"id": c, "channelId": c} for c in fresh]
                    await ws.send(json.dumps({"op": "subscribe", "subscriptions": subscriptions}))
                    if subscriptions and len(subscribed) == len(fresh):
                        print("subscribed", flush=True)  # the first channels: watching
            else:
                counts["messages"] += 1
                counts["bytes"] += len(frame)


def main() -> None:
    """Run until SIGTERM; print the counts."""
    counts = {"messages": 0, "bytes": 0}

    async def run() -> None:
        stop = asyncio.Event()
        asyncio.get_running_loop().add_signal_handler(signal.SIGTERM, stop.set)
        await view(sys.argv[1], counts, stop)

    asyncio.run(run())
    print(json.dumps(counts), flush=True)


if __name__ == "__main__":
    main()
