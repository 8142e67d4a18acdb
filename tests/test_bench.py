import json
import subprocess
import sys

from tests.conftest import ROOT


def test_kinematics_bench_runs_quick():
    done = subprocess.run(
        [sys.executable, str(ROOT / "bench" / "kinematics.py"), "--quick"],
        capture_output=True,
        text=True,
        timeout=300,
        check=True,
    )
    figures = json.loads(done.stdout.strip().splitlines()[-1])
    for key in (
        "fk_us",
        "jacobian_us",
        "ik_cold_median_us",
        "ik_warm_median_us",
        "place_base_median_ms",
        "fk_over_bare_pinocchio",
        "numpy_mdh_over_fk",
    ):
        assert figures[key] > 0, key
    assert figures["ik_cold_success_rate"] >= 0.9 and figures["quick"] is True
