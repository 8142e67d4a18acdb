import json
import subprocess
import sys

from tests.conftest import ROOT


def test_bus_bench_runs_quick():
    done = subprocess.run(
        [sys.executable, str(ROOT / "bench" / "bus.py"), "--quick"],
        capture_output=True,
        text=True,
        timeout=300,
        check=True,
        cwd=ROOT,
    )
    figures = json.loads(done.stdout.strip().splitlines()[-1])
    for key in ("ask_p50_us", "raw_get_p50_us", "ask_ratio", "pubsub_ratio", "throughput_ratio"):
        assert figures[key] > 0, key
    assert figures["lost"] == 0 and figures["quick"] is True
