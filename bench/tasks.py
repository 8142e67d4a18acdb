"""Benchmark of pick-and-place tasks in generated rooms; the last line is one JSON object.

    python bench/tasks.py [--quick] [--n N] [--seed S] [--keep DIR]

Each room has 2-3 surfaces 1.8-3.4 m from the start, each facing it, at least 1.7 m apart:
tables (0.4-0.7 x 0.4-0.6 m, 0.45-0.85 m high), a shelf (a lower board 0.5-0.7 m high under a
board 0.28-0.35 m above it, panels at both ends, open toward the start) and a bin (its floor
0.35-0.45 m high, 0.36-0.40 m inside, walls 0.15 m high and 2 cm thick), and 1-3 cubes of 4 cm
on the tables and the shelf. The task moves each cube to another surface, in turn: ``on`` a
table or the bin (the robot chooses where on it), or, on a table a time in four, at an exact
position (the robot chooses the turn). A shelf is a source only: a place from above under its
board is out of this arm's reach at most of these heights. A room in five is made impossible
(with one cube): a board 5-10 mm above the height of a cube over its destination (it must be
refused before anything moves, exit 3, the place named).

Each runs through ``mobman launch FILE --json`` (seven processes, real Zenoh). Counted:
steps accomplished (of the feasible rooms' steps), refusals, every accomplished place checked
again by this bench from the log's last ``sim/objects`` (resting on the top asked for, or
within 1 cm of the position asked for), base and arm contacts and drops from the simulator,
robot and wall time per step. Goals: steps >= 98 %, every place within tolerance, no contact,
no drop, every impossible room refused before anything moves.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(1, str(ROOT / "bench"))

from _launch import launch  # noqa: E402
from _report import report  # noqa: E402
from _rooms import CUBE, Facing, mission_file, rounded  # noqa: E402

from agents.logs import iter_log  # noqa: E402
from agents.robot.world import WorldSpec  # noqa: E402

ON = 0.01  # [m] a cube's bottom this close to a top rests on it
EXACT = 0.01  # [m] of an exact place


@dataclass
class Surface:
    """One surface of a room: its obstacles, its name (what ``on`` names), where cubes go."""

    kind: str  # table, shelf, bin
    name: str
    obstacles: list[dict[str, Any]]
    top: float  # [m]
    spots: list[tuple[float, float]]  # where a cube may stand at the start (world [m])
    facing: Facing


class Rooms:
    """Generates rooms and their tasks from one random generator."""

    def __init__(self, rng: np.random.Generator) -> None:
        """Keep the generator."""
        self.rng = rng

    def facings(self, count: int) -> list[Facing]:
        """``count`` surface frames 1.8-3.4 m out, their centres at least 1.7 m apart."""
        while True:
            out = [
                Facing(
                    float(self.rng.uniform(-math.pi, math.pi)), float(self.rng.uniform(1.8, 3.4))
                )
                for _ in range(count)
            ]
            centres = [f.d * f.u for f in out]
            if all(
                np.linalg.norm(a - b) >= 1.7 for i, a in enumerate(centres) for b in centres[:i]
            ):
                return out

    def table(self, f: Facing, name: str) -> Surface:
        """A table facing the start."""
        top = float(self.rng.uniform(0.45, 0.85))
        ha, hl = float(self.rng.uniform(0.2, 0.3)), float(self.rng.uniform(0.2, 0.35))
        table = {
            "type": "polygon",
            "vertices": f.box(0, 0, ha, hl),
            "height": rounded(top),
            "name": name,
        }
        spots = [f.at(-0.05, left) for left in (-0.12, 0.0, 0.12)]
        return Surface("table", name, [table], top, spots, f)

    def shelf(self, f: Facing, name: str) -> Surface:
        """A shelf, open toward the start: a lower board under a board, panels at both ends."""
        top = float(self.rng.uniform(0.5, 0.7))
        board = top + float(self.rng.uniform(0.28, 0.35))
        parts = [
            {
                "type": "polygon",
                "vertices": f.box(0, 0, 0.2, 0.4),
                "height": rounded(top),
                "name": name,
            },
            {
                "type": "polygon",
                "vertices": f.box(0, 0, 0.2, 0.4),
                "z": [rounded(board), rounded(board + 0.02)],
                "name": f"{name} board",
            },
        ]
        for side in (0.41, -0.41):
            parts.append(
                {
                    "type": "polygon",
                    "vertices": f.box(0, side, 0.2, 0.01),
                    "height": rounded(board + 0.02),
                    "name": f"{name} panel",
                }
            )
        spots = [f.at(-0.1, left) for left in (-0.15, 0.0, 0.15)]
        return Surface("shelf", name, parts, top, spots, f)

    def bin(self, f: Facing, name: str) -> Surface:
        """A bin: its floor (named) and four walls 0.15 m high."""
        top = float(self.rng.uniform(0.35, 0.45))
        half = float(self.rng.uniform(0.18, 0.2)) + 0.02
        parts = [
            {
                "type": "polygon",
                "vertices": f.box(0, 0, half, half),
                "height": rounded(top),
                "name": name,
            }
        ]
        walls = ((half - 0.01, 0, 0.01, half), (-half + 0.01, 0, 0.01, half))
        walls += ((0, half - 0.01, half - 0.02, 0.01), (0, -half + 0.01, half - 0.02, 0.01))
        for along, left, ha, hl in walls:
            parts.append(
                {
                    "type": "polygon",
                    "vertices": f.box(along, left, ha, hl),
                    "z": [rounded(top), rounded(top + 0.15)],
                    "name": f"{name} wall",
                }
            )
        return Surface("bin", name, parts, top, [], f)

    def room(self, index: int, impossible: bool, objects: int | None = None) -> Room:
        """The ``index``-th room: surfaces, cubes on them, and the task moving each."""
        rng = self.rng
        kinds = ["table", str(rng.choice(["table", "bin"]))]  # two a cube can go to, at least
        if rng.random() < 0.6:
            kinds.append(str(rng.choice(["table", "shelf", "bin"])))
        surfaces = [
            getattr(self, kind)(facing, f"{kind}_{i + 1}")
            for i, (kind, facing) in enumerate(zip(kinds, self.facings(len(kinds)), strict=True))
        ]
        sources = [s for s in surfaces if s.kind != "bin"]
        count = objects if objects is not None else 1 if impossible else int(rng.integers(1, 4))
        cubes, steps = [], []
        taken: set[tuple[str, int]] = set()
        exact: dict[str, list[tuple[float, float]]] = {}  # the exact places on each table
        colours = ([220, 40, 40], [40, 180, 60], [40, 90, 220])
        for k in range(count):
            source = sources[int(rng.integers(len(sources)))]
            free = [i for i in range(len(source.spots)) if (source.name, i) not in taken]
            if not free:
                break
            spot = free[int(rng.integers(len(free)))]
            taken.add((source.name, spot))
            x, y = source.spots[spot]
            name = f"cube_{k + 1}"
            cubes.append(
                {
                    "name": name,
                    "position": [x, y, rounded(source.top + CUBE / 2)],
                    "euler": {"seq": "ZYX", "deg": [round(float(rng.uniform(-45, 45)), 1), 0, 0]},
                    "size": [CUBE] * 3,
                    "color": colours[k],
                }
            )
            targets = [s for s in surfaces if s.name != source.name and s.kind != "shelf"]
            target = targets[int(rng.integers(len(targets)))]
            place: dict[str, Any] = {"on": target.name}
            if target.kind == "table" and rng.random() < 0.25:
                x, y = target.facing.at(0.1, float(rng.uniform(-0.1, 0.1)))  # beyond the spots
                if all(math.dist((x, y), xy) >= 2 * CUBE for xy in exact.get(target.name, [])):
                    place = {"position": [x, y, rounded(target.top + CUBE / 2)]}
                    exact.setdefault(target.name, []).append((x, y))  # else: on it (no overlap)
            steps.append({"type": "pick_place", "object": name, "place": place})
        covered = None
        obstacles = [o for s in surfaces for o in s.obstacles]
        if impossible:
            last = steps[-1]["place"]
            covered = next(
                s
                for s in surfaces
                if s.name == last.get("on")
                or (s.kind == "table" and "position" in last and _near(s, last))
            )
            lid = covered.top + CUBE + float(rng.uniform(0.005, 0.01))
            for o in covered.obstacles[:1]:
                obstacles.append(
                    {
                        **o,
                        "z": [rounded(lid), rounded(lid + 0.02)],
                        "name": f"{covered.name} low board",
                    }
                )
                obstacles[-1].pop("height", None)
        return Room(f"room_{index:03d}", surfaces, obstacles, cubes, steps, impossible)


def _near(surface: Surface, place: dict[str, Any]) -> bool:
    x, y, _ = place["position"]
    return math.dist(surface.facing.at(0, 0), (x, y)) < 0.3


@dataclass
class Room:
    """A generated task."""

    name: str
    surfaces: list[Surface]
    obstacles: list[dict[str, Any]]
    objects: list[dict[str, Any]]
    steps: list[dict[str, Any]]
    impossible: bool

    def mission(self) -> dict[str, Any]:
        """As a mission file."""
        return mission_file(
            self.name,
            f"bench/tasks.py: {len(self.objects)} cubes, "
            + ", ".join(s.name for s in self.surfaces),
            self.obstacles,
            self.objects,
            {"type": "sequence", "steps": self.steps},
            timeout=600 * len(self.steps),
        )

    def world(self) -> WorldSpec:
        """Its world, validated."""
        return WorldSpec.model_validate({"obstacles": self.obstacles, "objects": self.objects})


@dataclass
class Run:
    """One room's run."""

    room: Room
    code: int
    outcome: str
    reason: str
    wall: float
    robot: float = 0.0
    steps: list[dict[str, Any]] = field(default_factory=list)
    base_contacts: int = 0
    arm_contacts: int = 0
    drops: int = 0
    moved: float = 0.0  # [m + rad] the base's travel and the arm's
    places_checked: int = 0
    places_off: list[str] = field(default_factory=list)  # this bench's truth check
    drive: list[str] = field(default_factory=list)  # a failed drive's last seconds (last_drive)


def check_places(room: Room, log: Path, run: Run) -> None:
    """Each accomplished place again, from the log's last object poses (the truth)."""
    last: dict[str, np.ndarray] = {}
    for message in iter_log(log):
        if message.key.endswith("/sim/objects"):
            last = {o["name"]: np.array(o["position"]) for o in json.loads(message.data)["objects"]}
    world = room.world()
    for step in run.steps:
        if not step["step"].startswith("place") or step["outcome"] != "accomplished":
            continue
        name = step["object"]
        if name not in last:
            run.places_off.append(f"{name}: no truth")
            continue
        position = last[name]
        run.places_checked += 1
        place = next(s["place"] for s in room.steps if s["object"] == name)
        if "position" in place:
            off = float(np.linalg.norm(position - np.array(place["position"])))
            if off > EXACT:
                run.places_off.append(f"{name}: {off * 1000:.1f} mm from the position asked for")
            continue
        bottom = position[2] - CUBE / 2
        if not any(
            t.under(position[0], position[1]) and abs(t.top - bottom) <= ON
            for t in world.tops(place["on"])
        ):
            run.places_off.append(f"{name}: not on {place['on']} at {position.round(3).tolist()}")


def last_drive(log: Path, lines: int = 40) -> list[str]:
    """The last drive LMRA was asked for, from the log: a line a second of robot time.

    Each: the robot's time [s], the true pose, the wheel rates commanded and LMRA's activity
    (what a failed room's line cannot say: where the base went, and what held it).
    """
    out: list[str] = []
    activity, rates, next_at = "", [0.0, 0.0], 0
    for message in iter_log(log):
        key = message.key
        if key.endswith("/lmra/inbox/hmra") and b'"MoveTo"' in message.data:
            out, next_at = ["a MoveTo to LMRA"], 0
        elif key.endswith("/lmra/status"):
            activity = json.loads(message.data)["activity"]
        elif key.endswith("/lmra/wheel_cmd"):
            rates = json.loads(message.data)["rates"]
        elif key.endswith("/sim/truth") and out:
            truth = json.loads(message.data)
            if truth["stamp"] >= next_at:
                next_at = truth["stamp"] + 1_000_000_000
                out.append(
                    f"{truth['stamp'] * 1e-9:7.1f} s ({truth['x']:.2f}, {truth['y']:.2f}, "
                    f"{math.degrees(truth['theta']):.0f} deg) wheels "
                    f"{' '.join(f'{r:+.2f}' for r in rates)} {activity}"
                )
    return out[-lines:]


def run_room(room: Room, directory: Path) -> Run:
    """``mobman launch`` the room's task; check its places in its log."""
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / f"{room.name}.yaml"
    path.write_text(yaml.safe_dump(room.mission(), sort_keys=False))
    launched = launch(path, directory / room.name, 600 * len(room.steps))
    summary = launched.summary
    run = Run(
        room,
        launched.code,
        launched.summary.get("outcome", "?"),
        launched.summary.get("reason", launched.stderr[-300:]),
        launched.wall,
    )
    run.robot = float(summary.get("duration_s", {}).get("sim", 0.0))
    run.steps = list(summary.get("steps", []))
    run.base_contacts = int(summary.get("collisions", 0))
    run.arm_contacts = int(summary.get("arm_collisions", 0))
    run.drops = int(summary.get("drops", 0))
    run.moved = float(summary.get("base_travel_m", 0.0)) + float(summary.get("arm_travel_rad", 0.0))
    log = directory / room.name / f"{room.name}.mcap"
    if log.exists():
        check_places(room, log, run)
        if run.outcome != "accomplished" and not room.impossible and "lmra" in run.reason:
            run.drive = last_drive(log)
    return run


def main() -> None:
    """Generate, run, check; print the figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="one feasible room, one impossible")
    parser.add_argument("--n", type=int, default=10, help="rooms (a fifth of them impossible)")
    parser.add_argument("--seed", type=int, default=25)
    parser.add_argument("--keep", type=Path, help="keep the missions and runs here")
    args = parser.parse_args()
    rooms = Rooms(np.random.default_rng(args.seed))
    if args.quick:
        plan = [rooms.room(0, False, objects=1), rooms.room(1, True, objects=1)]
    else:
        plan = [rooms.room(i, i % 5 == 4) for i in range(args.n)]
    runs: list[Run] = []
    with tempfile.TemporaryDirectory() as scratch:
        directory = args.keep or Path(scratch)
        for room in plan:
            run = run_room(room, directory)
            runs.append(run)
            done = sum(s["outcome"] == "accomplished" for s in run.steps)
            why = run.reason[:160] if run.outcome != "accomplished" else ""
            print(
                f"{room.name} {'impossible' if room.impossible else 'feasible'} {len(room.steps)} "
                f"tasks: {run.outcome} ({done}/{len(run.steps)} steps, {run.robot:.0f} s robot, "
                f"{run.wall:.0f} s wall) {why}",
                flush=True,
            )
            for line in run.drive:
                print(f"    {line}", flush=True)
    feasible = [r for r in runs if not r.room.impossible]
    impossible = [r for r in runs if r.room.impossible]
    steps = [s for r in feasible for s in r.steps]
    done = [s for s in steps if s["outcome"] == "accomplished"]
    wanted = sum(2 * len(r.room.steps) for r in feasible)  # a pick and a place each
    refused = [r for r in impossible if r.code == 3 and r.moved < 1e-6]
    named = [r for r in refused if f"step {2 * len(r.room.steps)}" in r.reason]
    ratio = [r.wall / r.robot for r in feasible if r.robot > 0]
    per_step = [s["time_s"] for s in done if s["time_s"] is not None]
    wall_ratio = statistics.median(ratio) if ratio else 0.0
    figures: dict[str, Any] = {
        "quick": args.quick,
        "rooms": len(runs),
        "feasible_rooms": len(feasible),
        "feasible_accomplished": sum(r.outcome == "accomplished" for r in feasible),
        "steps_wanted": wanted,
        "steps_accomplished": len(done),
        "steps_rate": round(len(done) / wanted, 4) if wanted else None,
        "places_checked": sum(r.places_checked for r in runs),
        "places_off": [f"{r.room.name}: {why}" for r in runs for why in r.places_off],
        "failures": {r.room.name: r.reason[:300] for r in feasible if r.outcome != "accomplished"},
        "impossible_rooms": len(impossible),
        "impossible_refused": len(refused),
        "impossible_step_named": len(named),
        "base_contacts": sum(r.base_contacts for r in runs),
        "arm_contacts": sum(r.arm_contacts for r in runs),
        "drops": sum(r.drops for r in runs),
        "step_robot_s_median": round(statistics.median(per_step), 2) if per_step else None,
        "step_wall_s_median": round(statistics.median(per_step) * wall_ratio, 2)
        if per_step
        else None,
        "wall_s_total": round(sum(r.wall for r in runs), 1),
        "goals": {
            "steps_rate": ">= 0.98",
            "places_off": "none",
            "base_contacts": 0,
            "arm_contacts": 0,
            "drops": 0,
            "impossible_refused": "all",
        },
    }
    report(figures)


if __name__ == "__main__":
    main()
