"""The base's global planner: paths clear of obstacles with the true footprint, or none."""

import itertools
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from agents.control.costmap import Costmap, CostmapSettings
from agents.control.planner import LatticePlanner, PlannedPath, pose_array
from kinematics import Circle, Polygon, Pose2D
from kinematics.geometry import footprint_clearance, rectangle
from tests.slowdown import patience

FOOTPRINT = ((-0.5, 0.5), (-0.34, 0.34))  # the RobuTER's rectangle [m]
DIFFERENTIAL = LatticePlanner(FOOTPRINT, holonomic=False)
HOLONOMIC = LatticePlanner(FOOTPRINT, holonomic=True)
PLANNERS = pytest.mark.parametrize("planner", [DIFFERENTIAL, HOLONOMIC], ids=["diff", "holo"])


def box(x0: float, y0: float, x1: float, y1: float) -> Polygon:
    return Polygon([(x0, y0), (x1, y0), (x1, y1), (x0, y1)])


DOORWAY = [box(2.8, -10, 3.0, 1.55), box(2.8, 2.55, 3.0, 10)]  # a 1.0 m door off the line
U_TRAP = [box(2.0, -2.0, 2.2, 2.0), box(0.5, 1.8, 2.2, 2.0), box(0.5, -2.0, 2.2, -1.8)]
WALLED = [box(3, -2, 7, -1.8), box(3, 1.8, 7, 2), box(3, -2, 3.2, 2), box(6.8, -2, 7, 2)]


def plan(planner: LatticePlanner, obstacles, start: Pose2D, goal: Pose2D) -> PlannedPath:
    return planner.plan(planner.prepare(obstacles, [start, goal]), start, goal)


def least_clearance(planner: LatticePlanner, obstacles, path: PlannedPath) -> float:
    """[m] the footprint rectangle's nearest approach to an obstacle along the whole path."""
    corners = rectangle(*FOOTPRINT)
    least = math.inf
    for n, (a, b) in enumerate(itertools.pairwise(path.poses)):
        join = n == 0 and a.distance(b) < 2 * planner.step  # the start's few cm to the lattice
        for x, y, theta in planner.move_poses(a, b, join):
            polygon = Pose2D(x, y, theta).transform_point(corners)
            least = min(least, footprint_clearance(polygon, obstacles))
    return least


def test_the_costmap_knows_the_distance_to_an_obstacle():
    costmap = Costmap.of([Circle(0.0, 0.0, 0.5)], [(3.0, 0.0)])
    row, col = costmap.cell(2.0, 0.0)
    assert costmap.distance[row, col] == pytest.approx(1.5, abs=costmap.resolution)
    assert costmap.blocked[costmap.cell(0.0, 0.0)]
    assert costmap.blocked[0].all() and costmap.blocked[:, -1].all()  # nothing plans off the map


@PLANNERS
@pytest.mark.parametrize(
    ("obstacles", "start", "goal"),
    [
        ([], Pose2D(0, 0, 0), Pose2D(4, 1, math.pi / 2)),
        (DOORWAY, Pose2D(0, 0, 0), Pose2D(6, 0, 0)),
        (U_TRAP, Pose2D(1.0, 0, 0), Pose2D(4.0, 0, 0)),  # the start inside the U, facing its end
    ],
    ids=["open", "doorway", "u-trap"],
)
def test_solves_the_hard_layouts_clear_of_every_obstacle(planner, obstacles, start, goal):
    path = plan(planner, obstacles, start, goal)
    assert path.success, path.reason
    assert path.poses[0] == start and path.poses[-1] == goal
    assert least_clearance(planner, obstacles, path) > 0.0
    assert path.length >= start.distance(goal) and path.planning_time < 5.0


@PLANNERS
def test_a_walled_in_goal_gives_no_path_and_says_why(planner):
    path = plan(planner, WALLED, Pose2D(0, 0, 0), Pose2D(5, 0, 0))
    assert not path.success and path.poses == ()
    assert "no way" in path.reason and "walled off" in path.reason


def test_a_goal_in_an_obstacle_gives_no_path():
    path = plan(DIFFERENTIAL, [Circle(3.0, 0.0, 0.6)], Pose2D(0, 0, 0), Pose2D(3.0, 0.2, 0))
    assert not path.success and "goal" in path.reason


def test_a_differential_base_turns_to_move_sideways_a_holonomic_one_need_not():
    start, goal = Pose2D(0, 0, 0), Pose2D(0, 2, 0)
    sideways = plan(HOLONOMIC, [], start, goal)
    assert sideways.success and all(p.theta == 0 for p in sideways.poses)
    turned = plan(DIFFERENTIAL, [], start, goal)
    assert turned.success
    moves = turned.poses
    poses = np.vstack([DIFFERENTIAL.move_poses(a, b) for a, b in itertools.pairwise(moves)])
    assert np.abs(poses[:, 2]).max() > math.radians(80)  # it faced the way it went


def test_replans_around_an_obstacle_that_appears():
    start, goal = Pose2D(0, 0, 0), Pose2D(6, 0, 0)
    before = plan(DIFFERENTIAL, [], start, goal)
    assert before.success and len(before.poses) == 2  # straight there
    seen = [(3.0 + dx, dy, 0.05) for dx in np.arange(-0.3, 0.31, 0.05) for dy in (-0.3, 0.3)]
    seen += [(3.0 + dx, dy, 0.05) for dx in (-0.3, 0.3) for dy in np.arange(-0.3, 0.31, 0.05)]
    world = DIFFERENTIAL.prepare([], [start, goal], seen)
    after = DIFFERENTIAL.plan(world, start, goal)
    assert after.success and after.length > before.length
    assert least_clearance(DIFFERENTIAL, [box(2.7, -0.33, 3.33, 0.33)], after) > 0.0


@PLANNERS
def test_the_same_map_gives_the_same_path(planner):
    first = plan(planner, DOORWAY, Pose2D(0, 0, 0), Pose2D(6, 0, 0))
    again = plan(planner, DOORWAY, Pose2D(0, 0, 0), Pose2D(6, 0, 0))
    assert first.poses == again.poses and first.cost == again.cost


def test_keeps_away_from_an_obstacle_where_there_is_room():
    path = plan(DIFFERENTIAL, [Circle(3.0, 0.0, 0.3)], Pose2D(0, 0, 0), Pose2D(6, 0, 0))
    assert path.success
    assert least_clearance(DIFFERENTIAL, [Circle(3.0, 0.0, 0.3)], path) > 0.2


def test_a_20_m_floor_plans_in_well_under_a_second():
    rng = np.random.default_rng(7)
    obstacles = [Circle(*rng.uniform(-8, 8, 2), rng.uniform(0.2, 0.5)) for _ in range(25)]
    obstacles = [
        o for o in obstacles if math.hypot(o.x, o.y) > 1.5 and math.hypot(o.x - 9, o.y - 9) > 1.5
    ]
    world = DIFFERENTIAL.prepare(obstacles, [Pose2D(-9, -9, 0), Pose2D(9, 9, 0)])
    path = DIFFERENTIAL.plan(world, Pose2D(0, 0, 0), Pose2D(9, 9, 0))
    assert path.success, path.reason
    assert world.costmap.shape[0] * world.costmap.resolution >= 20.0
    # a bound on a hang, scaled by the machine's slowdown: the benchmark measures the time
    assert path.planning_time < patience(2.0)  # (docs/navigation.md)


obstacle = st.one_of(
    st.builds(
        Circle,
        st.floats(0.8, 6.0),
        st.floats(-2.5, 2.5),
        st.floats(0.15, 0.6),
    ),
    st.builds(
        lambda x, y, w, h: box(x, y, x + w, y + h),
        st.floats(0.8, 6.0),
        st.floats(-2.5, 2.5),
        st.floats(0.1, 1.2),
        st.floats(0.1, 1.2),
    ),
)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    obstacles=st.lists(obstacle, min_size=1, max_size=6),
    goal=st.tuples(st.floats(3.0, 7.0), st.floats(-3.0, 3.0), st.floats(-math.pi, math.pi)),
    heading=st.floats(-math.pi, math.pi),
    holonomic=st.booleans(),
)
def test_a_path_never_overlaps_an_obstacle_with_the_footprint(obstacles, goal, heading, holonomic):
    planner = HOLONOMIC if holonomic else DIFFERENTIAL
    start, end = Pose2D(0.0, 0.0, heading), Pose2D(*goal)
    assume(footprint_clearance(start.transform_point(rectangle(*FOOTPRINT)), obstacles) > 0.06)
    world = planner.prepare(obstacles, [start, end])
    # a start the grid sees closer than the clearance (its 5 cm cells can add up to 7 cm) is
    # let move off by design, turning where it stands (LatticePlanner.cleared): not this claim
    # (CI found one: 6.25 cm from a column, a 60 degree turn at the start grazed it)
    assume(not planner.collides(world, pose_array([start])).any())
    path = planner.plan(world, start, end)
    if path.success:
        assert least_clearance(planner, obstacles, path) > 0.0
        assert path.poses[0] == start and path.poses[-1] == end
    else:
        assert path.reason and path.poses == ()


def test_settings_are_checked():
    with pytest.raises(ValueError, match="resolution"):
        CostmapSettings(resolution=0.0)


def test_the_way_back_retraces_the_leg_the_base_came_in_on():
    """Half a metre back along the last leg (all of a shorter one), as it was driven in."""
    from agents.control.planner import way_back

    came_from, at = Pose2D(0.0, 0.0, 0.0), Pose2D(2.0, 0.0, math.pi / 2)  # drove +x, then turned
    back = way_back(at, came_from, holonomic=False)
    assert back is not None and math.isclose(back.x, 1.5) and abs(back.y) < 1e-12
    assert abs(back.theta) < 1e-12  # facing the way it drove in: it backs out
    reversed_in = way_back(Pose2D(2.0, 0.0, math.pi), came_from, holonomic=False)
    assert reversed_in is not None and math.isclose(abs(reversed_in.theta), math.pi)  # backed in
    short = way_back(Pose2D(0.3, 0.0, 0.0), came_from, holonomic=True)
    assert short is not None and math.isclose(short.x, 0.0, abs_tol=1e-12)  # the whole leg
    turned = way_back(Pose2D(1.0, 0.0, 1.0), Pose2D(0.0, 0.0, 0.0), holonomic=True, length=0.5)
    assert turned is not None and math.isclose(turned.theta, 0.5)  # half the turn undone
    assert way_back(at, at, holonomic=False) is None


def test_a_path_that_ends_turning_in_place_has_its_last_leg_before_the_turn():
    """A clear shot to a New Position ends at the goal's position turned 0.3 deg: the leg the
    base came in on (and retraces on its way out) starts where the path started."""
    from agents.control.planner import leg_start

    start, there = Pose2D(0.0, 0.0, 0.0), Pose2D(-0.7721, -1.694, -1.9985)
    goal = Pose2D(-0.7721, -1.694, -2.0034)
    assert leg_start([start, there, goal]) == start
    assert leg_start([start, goal]) == start
    assert leg_start([goal, Pose2D(goal.x, goal.y, 0.0), goal]) is None  # only turns
    assert leg_start([]) is None
