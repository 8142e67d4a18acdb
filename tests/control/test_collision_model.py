"""The robot's collision model: shapes from the robot file, checks with a margin, exact."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from agents.control.collision_model import ArmCollision, HeldObject, robot_shapes
from agents.control.solids import box_solid, prism_solids, signed_distance
from kinematics import Circle, MDHArm, Polygon, Pose2D, Prism
from kinematics.config import MobileManipulatorConfig, load_yaml
from tests.conftest import ROOT

CONFIG = load_yaml(ROOT / "configs" / "robuter_ulm.yaml", MobileManipulatorConfig)
ARM = MDHArm.from_schema(CONFIG)


def table(x: float, y: float, half: float = 0.2, top: float = 0.645, name: str = "table") -> Prism:
    square = [
        (x - half, y - half),
        (x + half, y - half),
        (x + half, y + half),
        (x - half, y + half),
    ]
    return Prism(Polygon(square), 0.0, top, name)


def solids(*prisms: Prism) -> list:
    return [s for p in prisms for s in prism_solids(p)]


def test_the_default_shapes_follow_the_mdh_links_and_the_last_stops_at_the_palm():
    shapes = {s.name: s for s in robot_shapes(CONFIG, ARM)}
    assert set(shapes) == {
        "arm_base:d", "link1:d", "link2:a", "link2:d", "link3:d", "link5:d",
        "fingers", "palm", "camera", "base",
    }  # fmt: skip
    assert shapes["link2:a"].capsule == pytest.approx((0.04, 0.402))  # Table 1's a3 = 402 mm
    assert shapes["link3:d"].capsule == pytest.approx((0.04, 0.389))  # d5 = 389 mm
    assert shapes["link5:d"].capsule == pytest.approx((0.04, 0.220 - 0.120))  # to the palm's back
    base = shapes["base"].geometry
    assert 2 * base.halfSide == pytest.approx((1.0, 0.68, 0.64))  # the footprint, floor to deck


def test_a_link_radius_is_overridden_by_its_frame_and_zero_removes_it():
    config = CONFIG.model_copy(
        update={
            "collision": CONFIG.collision.model_copy(update={"links": {"link2": 0.06, "link3": 0}})
        }
    )
    shapes = {s.name: s for s in robot_shapes(config, ARM)}
    assert shapes["link2:a"].capsule == pytest.approx((0.06, 0.402))
    assert "link3:d" not in shapes and "link1:d" in shapes


def test_only_the_camera_beside_the_wrist_is_always_near_and_left_out():
    assert ArmCollision(CONFIG, ARM).always_near == {("link3:d", "camera")}


def test_an_arm_reaching_into_its_base_collides_and_says_which_pair():
    check = ArmCollision(CONFIG, ARM)
    samples = np.random.default_rng(3).uniform(ARM.lower, ARM.upper, size=(200, ARM.nq))
    hits = [(q, r) for q in samples if not (r := check.check(q)).free and "base" in r.pair]
    assert 5 <= len(hits) <= 100  # some of the joint space reaches down into the base
    q, result = hits[0]
    assert result.distance < check.margin and "base" in result.reason()
    assert check.distance(q).distance == pytest.approx(
        min(result.distance, check.distance(q).distance)
    )


def test_far_obstacles_are_not_paired_so_a_big_world_costs_what_its_near_part_costs():
    far = [Prism(Circle(20.0 + i, 0.0, 0.2), 0.0, 2.5, f"column {i}") for i in range(300)]
    check = ArmCollision(CONFIG, ARM, solids(table(0.6, 0.0), *far))
    check.place(Pose2D())
    active = np.array(check.geometry_data.activeCollisionPairs)
    world_pairs = active[check._first_world_pair :]
    assert world_pairs.sum() == 9  # the 9 moving shapes with the table, none with a column
    check.place(Pose2D(20.0, 1.0, 0.0))
    assert np.array(check.geometry_data.activeCollisionPairs)[check._first_world_pair :].sum() > 9


def test_a_held_object_is_checked_against_the_world_but_not_the_fingers():
    check = ArmCollision(CONFIG, ARM, solids(table(0.6, -0.7)))
    q = ARM.ik(np.linalg.inv(CONFIG.mount.homogeneous()) @ _pose((0.6, -0.7, 0.9))).q
    assert check.check(q).free
    check.hold(HeldObject("cube", (0.04, 0.04, 0.04), np.eye(4)))
    assert check.check(q).free  # the cube between the fingers is no contact
    bar = np.eye(4)
    bar[2, 3] = 0.25  # from 5 cm behind the tool point to 55 cm beyond it, down to the table
    check.hold(HeldObject("bar", (0.04, 0.04, 0.60), bar))
    result = check.check(q)
    assert not result.free and result.pair == ("held bar", "table")
    assert result.reason() == "the held bar and the table touch or overlap"


def _pose(position: tuple[float, float, float]) -> np.ndarray:
    """The tool pointing down at ``position`` (world, base at the origin)."""
    pose = np.eye(4)
    pose[:3, :3] = np.diag([1.0, -1.0, -1.0])
    pose[:3, 3] = position
    pose[2, 3] -= CONFIG.base.height  # in R_B
    return pose


def board_world(boards: list[tuple[float, float, float, float]]) -> list[Prism]:
    """Square boards 2 cm thick: centre (x, y), half side h, bottom z [m]."""
    return [
        Prism(
            Polygon([(x - h, y - h), (x + h, y - h), (x + h, y + h), (x - h, y + h)]),
            z,
            z + 0.02,
            f"b{i}",
        )
        for i, (x, y, h, z) in enumerate(boards)
    ]


boards = st.tuples(
    st.floats(0.3, 1.2), st.floats(-1.0, 1.0), st.floats(0.05, 0.4), st.floats(0.3, 1.4)
)


@settings(max_examples=60, deadline=None)
@given(st.lists(boards, min_size=1, max_size=4), st.integers(0, 2**31))
def test_a_free_check_means_every_pair_clears_the_margin_by_exact_distance(boards, seed):
    """check() (coal's margin test) against distance() and pairwise coal distances."""
    world = board_world(boards)
    check = ArmCollision(CONFIG, ARM, solids(*world))
    rng = np.random.default_rng(seed)
    for q in rng.uniform(ARM.lower, ARM.upper, size=(5, ARM.nq)):
        result, nearest = check.check(q), check.distance(q)
        assert result.free == nearest.free, (result, nearest)
        if not result.free:
            assert result.distance < check.margin + 1e-9


def test_signed_distance_is_negative_by_the_depth_of_an_overlap():
    cube = box_solid("cube", (0.04, 0.04, 0.04), _translation(0.0, 0.0, 0.63))
    top = solids(table(0.0, 0.0))[0]
    assert signed_distance(cube, top) == pytest.approx(0.63 - 0.02 - 0.645, abs=1e-9)
    concave = Prism(Polygon([(0, 0), (2, 0), (2, 2), (1, 1), (0, 2)]), 0.0, 1.0, "v")
    pieces = prism_solids(concave)
    assert len(pieces) == 3  # triangles of the V
    inside_notch = box_solid("probe", (0.1, 0.1, 0.1), _translation(1.0, 1.6, 0.5))
    assert min(signed_distance(inside_notch, p) for p in pieces) > 0  # the notch is free
    overlapping = box_solid("p", (0.1, 0.1, 0.1), _translation(0.5, 0.5, 0.5))
    assert min(signed_distance(overlapping, p) for p in pieces) < 0  # (a piece's depth, not all)


def _translation(x: float, y: float, z: float) -> np.ndarray:
    pose = np.eye(4)
    pose[:3, 3] = (x, y, z)
    return pose


@settings(max_examples=25, deadline=None)
@given(st.lists(boards, min_size=1, max_size=3), st.integers(0, 2**31))
def test_planned_arm_paths_among_boards_keep_the_margin_by_an_exact_check(boards, seed):
    """OMPL's paths (or the direct joint line), checked between their states by coal distances."""
    from agents.control.arm_planner import ArmPlanner
    from agents.errors import ArmPlanningError

    world = board_world(boards)
    check = ArmCollision(CONFIG, ARM, solids(*world))
    planner = ArmPlanner(check, CONFIG.arm.acceleration_limits(), planning_time=0.5)
    rng = np.random.default_rng(seed)
    free = [q for q in rng.uniform(ARM.lower, ARM.upper, size=(40, ARM.nq)) if check.check(q).free]
    if len(free) < 2:
        return
    try:
        path = planner.free(free[0], free[1])
    except ArmPlanningError:
        return  # no path is an honest answer; a path must be clear
    for a, b in zip(path, path[1:], strict=False):
        for q in a + np.linspace(0.0, 1.0, 60)[:, None] * (b - a):
            nearest = check.distance(q)
            assert nearest.distance >= check.margin - 0.005, (nearest, q)


def test_the_arm_beyond_the_footprint_is_measured_by_its_deepest_shape_whatever_the_base():
    collision = ArmCollision(CONFIG, ARM)
    paper = np.radians([0.0, 86.9, -1.7, 0.0, 4.8, 0.0])  # the paper's initial arm pose
    out, what = collision.beyond_footprint(paper)
    assert what == "fingers" and out == pytest.approx(0.046, abs=0.002)  # the 4.6 cm
    collision.place(Pose2D(3.0, -2.0, 1.0))
    assert collision.beyond_footprint(paper)[0] == pytest.approx(out)
    assert CONFIG.arm.travel is not None
    inside, _ = collision.beyond_footprint(CONFIG.arm.travel.radians())
    assert inside < -0.05  # folded 10 cm inside


def test_a_travel_pose_out_of_the_footprint_or_the_limits_is_refused_naming_the_field(tmp_path):
    from agents.errors import FileError
    from agents.mission.file import load_mission
    from kinematics.errors import ConfigError

    text = (ROOT / "configs" / "robuter_ulm.yaml").read_text()
    folded = "values: [0, 87, 0, 0, -70, 0]"
    assert folded in text
    mission = (ROOT / "missions" / "grasp_object.yaml").read_text()
    for bad, problem in (
        ("values: [0, 87, 0, 0, 5, 0]", "fingers reaches 0.04"),
        ("values: [0, 87, 0, 0, -80, 0]", "outside its limits [-73.0, 40.0] deg"),
    ):
        robot = tmp_path / "robot.yaml"
        robot.write_text(text.replace(folded, bad))
        line = text[: text.index(folded)].count("\n") + 1
        (tmp_path / "m.yaml").write_text(mission.replace("../configs/robuter_ulm.yaml", str(robot)))
        with pytest.raises((FileError, ConfigError)) as caught:
            load_mission(tmp_path / "m.yaml")
        assert f"robot.yaml:{line}: arm.travel.values: " in str(caught.value)
        assert "arm.travel" in str(caught.value) and problem in str(caught.value)
