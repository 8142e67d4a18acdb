"""Bad files as a careless user (or an adversary) writes them: exit 2, one line, nothing started.

Each case is the paper's near grasp with one thing wrong; before the strict reader, each of
these crashed with a traceback, hung, was accepted, or wrote outside ``runs/``.
"""

from __future__ import annotations

import subprocess
import sys

import pytest

from tests.conftest import ROOT
from tests.slowdown import patience

BASE = (
    (ROOT / "missions" / "grasp_near.yaml")
    .read_text()
    .replace("../configs/robuter_ulm.yaml", str(ROOT / "configs" / "robuter_ulm.yaml"))
)
DESCRIPTION = "description: grasp a cube in front of the robot without moving the base"


GRASP = BASE[BASE.index("mission:\n") : BASE.index("speed:")]


def task(mission: str) -> bytes:
    """The near grasp's file with another mission, on one line (line 21)."""
    return BASE.replace(GRASP, f"mission: {mission}\n").encode()


def obstacles(n: int) -> bytes:
    rows = "".join(
        f"    - {{type: circle, center: [{10 + i * 0.01:.2f}, 5], radius: 0.01}}\n"
        for i in range(n)
    )
    return BASE.replace("  obstacles:\n", "  obstacles:\n" + rows).encode()  # and the table


CASES = {  # name: (file content, what the one line says, its line number or None)
    "not_utf8": (
        BASE.encode().replace(b"a cube in front", b"a cube \xff\xfe in front"),
        "not UTF-8: byte 0xff",
        6,
    ),
    "nul": (BASE.replace("a cube in front", "a cube \x00 in front").encode(), "U+0000", 6),
    "5000_digits": (
        BASE.replace("timeout: 300", "timeout: " + "9" * 5000).encode(),
        "an integer of 5000 digits",
        28,
    ),
    "20000_obstacles": (obstacles(20_000), "bytes; at most 1048576", None),
    "1001_obstacles": (obstacles(1000), "world.obstacles: List should have at most 1000", 10),
    "negative_size": (
        BASE.replace("size: [0.04, 0.04, 0.04]", "size: [-0.04, 0.04, 0.04]").encode(),
        "world.objects[0].size[0]: Input should be greater than 0",
        13,
    ),
    "name_escapes_runs": (
        BASE.replace("name: grasp_near", "name: ../../x").encode(),
        "name: String should match pattern '^[a-z0-9_-]{1,64}$'",
        5,
    ),
    "50_MB_description": (
        BASE.replace(DESCRIPTION, "description: " + "x" * 50_000_000).encode(),
        "bytes; at most 1048576",
        None,
    ),
    "cube_above_a_lower_table": (
        BASE.replace("height: 0.645", "height: 0.5").encode(),
        "world.objects[0].position: cube does not rest on anything: its bottom is 0.645 m above "
        "the floor; under it: table (top 0.5 m)",
        13,
    ),
    "cube_inside_a_column": (
        BASE.replace(", height: 0.645", "").encode(),
        "world.objects[0].position: cube overlaps table by",
        13,
    ),
    "height_and_z": (
        BASE.replace("height: 0.645", "height: 0.645, z: [0, 0.645]").encode(),
        "world.obstacles[0].polygon: give height or z, not both",
        11,
    ),
    "z_upside_down": (
        BASE.replace("height: 0.645", "z: [0.7, 0.6]").encode(),
        "z must be [bottom, top] with 0 <= bottom < top, got (0.7, 0.6)",
        11,
    ),
    "place_on_an_unknown_top": (
        task("{type: pick_place, object: cube, place: {on: shelf}}"),
        "mission.place.on: no obstacle named 'shelf'; named: ['table']",
        21,
    ),
    "place_in_the_air": (
        task("{type: pick_place, object: cube, place: {position: [0.4, -0.7, 0.9]}}"),
        "mission.place.position: cube does not rest on anything: its bottom is 0.880 m above the "
        "floor; under it: table (top 0.645 m)",
        21,
    ),
    "place_inside_the_table": (
        task("{type: pick_place, object: cube, place: {position: [0.4, -0.7, 0.6]}}"),
        "mission.place.position: cube overlaps table by",
        21,
    ),
    "place_with_an_empty_hand": (
        task("{type: place, on: table}"),
        "mission: the hand holds nothing here: a place comes after a pick",
        21,
    ),
    "pick_with_a_full_hand": (
        task("{type: sequence, steps: [{type: pick, object: cube}, {type: pick, object: cube}]}"),
        "mission.steps[1].object: the hand holds cube here: place it before a pick",
        21,
    ),
    "pick_an_unknown_object": (
        task("{type: sequence, steps: [{type: goto, x: 1, y: 0}, {type: pick, object: ball}]}"),
        "mission.steps[1].object: no object 'ball' in world.objects ['cube']",
        21,
    ),
    "duplicate_key": (
        BASE.replace("speed: 5\n", "speed: 5\nspeed: 0\n").encode(),
        "duplicate key 'speed' (first at line 27)",
        28,
    ),
}


def mobman(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "agents.tools.cli", *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=patience(60),
    )


@pytest.mark.parametrize("case", sorted(CASES))
def test_a_bad_mission_file_is_one_line_naming_file_and_line_and_nothing_starts(tmp_path, case):
    data, says, line = CASES[case]
    path = tmp_path / f"{case}.yaml"
    path.write_bytes(data)
    where = f"{path}:{line}: " if line is not None else f"{path}: "
    checked = mobman("validate", str(path))
    assert checked.returncode == 2, checked.stdout + checked.stderr
    assert checked.stdout.strip().splitlines() == [checked.stdout.strip()]  # one line
    assert checked.stdout.startswith(f"error: {where}") and says in checked.stdout, checked.stdout
    run_dir = tmp_path / "run"
    launched = mobman("launch", str(path), "--run-dir", str(run_dir))
    assert launched.returncode == 2 and says in launched.stdout, launched.stdout + launched.stderr
    assert "Traceback" not in launched.stdout + launched.stderr
    assert not run_dir.exists() and not (ROOT / "x").exists()  # nothing started


def test_a_file_that_is_not_mcap_is_exit_2_for_log_info_and_echo(tmp_path):
    for name, data in {"empty": b"", "text": b"hello\n", "json": b'{"a": 1}'}.items():
        path = tmp_path / f"{name}.mcap"
        path.write_bytes(data)
        for verb in ("info", "echo"):
            done = mobman("log", verb, str(path))
            assert done.returncode == 2 and "not an MCAP log" in done.stdout, (name, done.stdout)


def test_every_json_output_is_json_even_for_a_target_at_infinity():
    import json

    for args in (
        ["arm", "ik", "1e300", "0", "0", "--json"],
        ["arm", "ik", "5", "5", "5", "--json"],
    ):
        done = mobman(*args)
        last = done.stdout.strip().splitlines()[-1]

        def refuse(constant: str, line: str = last) -> None:
            pytest.fail(f"{constant} in {line}")

        if done.returncode in (0, 1):  # solved, or not: a JSON summary either way
            json.loads(last, parse_constant=refuse)
        else:
            assert done.returncode == 2 and "translation of 1e+300 m" in last
