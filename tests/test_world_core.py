"""The simulator core against brute force: motion, sensing, moving obstacles; and the contacts and metrics of
its poses, as the runner measures them (:mod:`tests.measured`)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tests.measured import Measured
from world.core import (
    DiscBody,
    WallBody,
    World,
    _by_observer,
    _Grid,
    _loop_path,
    _loop_position,
    ragged_arange,
)


def random_world(seed: int, n: int = 60, side: float = 12.0, sensor_range: float = 1.5) -> World:
    rng = np.random.default_rng(seed)
    world = World(sensor_range=sensor_range)
    world.add_robots([f"r{i}" for i in range(n)],
                     np.c_[rng.uniform(0, side, (n, 2)), rng.uniform(-math.pi, math.pi, n)],
                     rng.uniform(0.1, 0.4, n))
    for k in range(8):
        world.put_disc(DiscBody(f"d{k}", *rng.uniform(-1, side + 1, 2), float(rng.uniform(0.2, 2.0))))
    world.walls = [WallBody("w0", 0, 0, side, 0), WallBody("w1", 2, 3, 7, 9), WallBody("w2", side, side, side, -1)]
    return world


def brute(world: World):
    """Every reading and contact, by looking at every pair."""
    n = len(world.names)
    xy, r = world.pose[:, :2], world.radius
    robots, touching_robots = set(), set()
    for i in range(n):
        for j in range(n):
            if i != j:
                centre = float(np.hypot(*(xy[i] - xy[j])))
                if centre - r[j] <= world.sensor_range:
                    robots.add((i, j))
                if i < j and centre < r[i] + r[j]:
                    touching_robots.add((i, j))
    discs, touching_discs = set(), set()
    for i in range(n):
        for k, d in enumerate(world.discs.values()):
            gap = float(np.hypot(xy[i, 0] - d.x, xy[i, 1] - d.y)) - d.radius
            if gap <= world.sensor_range:
                discs.add((i, k))
            if gap < r[i]:
                touching_discs.add((i, k))
    walls = set()
    for i in range(n):
        for k, w in enumerate(world.walls):
            a, b = np.array([w.x0, w.y0]), np.array([w.x1, w.y1])
            u = np.clip(np.dot(xy[i] - a, b - a) / np.dot(b - a, b - a), 0, 1)
            if np.linalg.norm(xy[i] - (a + u * (b - a))) <= world.sensor_range:
                walls.add((i, k))
    return robots, touching_robots, discs, touching_discs, walls


def test_ragged_arange():
    owners, offsets = ragged_arange(np.array([2, 0, 3]))
    assert owners.tolist() == [0, 0, 2, 2, 2] and offsets.tolist() == [0, 1, 0, 1, 2]


def test_straight_motion_and_path_length():
    world = World()
    world.add_robot("a", 1.0, 2.0, math.pi / 2)
    m = Measured(world)
    for _ in range(10):
        m.step(0.1, [0.5], [0.0])
    assert np.allclose(world.pose[0], [1.0, 2.5, math.pi / 2])
    assert math.isclose(world.t, 1.0) and world.steps == 10
    assert math.isclose(m.path["a"], 0.5)


@pytest.mark.parametrize("seed", range(8))
def test_sensing_and_contacts_match_brute_force(seed):
    world = random_world(seed)
    s = world.sense()
    m = Measured(world)
    robots, touching_robots, discs, touching_discs, walls = brute(world)
    assert set(zip(s.robot_observer.tolist(), s.robot_other.tolist())) == robots
    assert set(zip(s.disc_observer.tolist(), s.disc_index.tolist())) == discs
    assert set(zip(s.wall_observer.tolist(), s.wall_index.tolist())) == walls
    assert np.all(s.robot_distance <= world.sensor_range)
    # Sorted by observer, nearest first, and the CSR offsets frame each observer's slice.
    n = len(world.names)
    for i in range(n):
        part = slice(s.robot_offsets[i], s.robot_offsets[i + 1])
        assert np.all(s.robot_observer[part] == i)
        assert np.all(np.diff(s.robot_distance[part]) >= 0)
    # Every contact present at the first look counts once, for each robot involved.
    names = world.names
    robot_contacts = {frozenset(c) for c in m.in_contact if all(p in m.radius for p in c)}
    assert robot_contacts == {frozenset((names[i], names[j])) for i, j in touching_robots}
    discs = list(world.discs)
    assert {(names[i], f"obstacle {discs[k]!r}") for i, k in touching_discs} <= m.in_contact  # walls may add to it
    for name in names:
        assert m.collisions[name] == sum(name in c for c in m.in_contact)


def test_a_lasting_contact_counts_once_and_metrics_accumulate():
    world = World(sensor_range=5.0)
    world.add_robot("a", 0.0, 0.0, 0.0, radius=0.5)
    world.add_robot("b", 3.0, 0.0, math.pi, radius=0.5)
    world.put_disc(DiscBody("rock", 0.0, 3.0, 1.0))
    m = Measured(world)  # metrics sample every look: this one is the initial state, as the world process takes it
    # Head on at 1 m/s each: the gap of 2 m closes after 1 s; keep pushing for 1 more second.
    for _ in range(20):
        m.step(0.1, [1.0, 1.0], [0.0, 0.0])
    assert m.collisions == {"a": 1, "b": 1}
    assert np.allclose([m.path["a"], m.path["b"]], [2.0, 2.0])
    # They passed through each other (no physics): the smallest centre distance was 0 at t = 1.5 s,
    # a gap of 0 - 0.5 - 0.5 between their discs.
    assert np.allclose([m.separation["a"], m.separation["b"]], -1.0, atol=1e-9)
    # Closest to the rock: a at its start (0, 0), gap 3 - 1 - 0.5 = 1.5; b at its end (1, 0).
    assert math.isclose(m.clearance["a"], 1.5)
    assert math.isclose(m.clearance["b"], math.hypot(1.0, 3.0) - 1.5, rel_tol=1e-9)
    for _ in range(20):
        m.step(0.1, [1.0, 1.0], [0.0, 0.0])
    assert m.collisions == {"a": 1, "b": 1}  # they separated; no new onset


def test_moving_obstacles_move():
    world = World()
    world.put_disc(DiscBody("cart", 0.0, 0.0, 0.5, vx=1.0, vy=-2.0))
    world.put_disc(DiscBody("loop", 0.0, 0.0, 0.5, waypoints=[(0, 0), (4, 0), (4, 3)], speed=2.0))
    for _ in range(10):
        world.step(0.1, [], [])
    cart, loop = world.discs["cart"], world.discs["loop"]
    assert math.isclose(cart.x, 1.0) and math.isclose(cart.y, -2.0)
    assert math.isclose(loop.x, 2.0) and math.isclose(loop.y, 0.0)
    for _ in range(20):  # 4 m more: 2 m to the corner, then 2 m up
        world.step(0.1, [], [])
    assert math.isclose(loop.x, 4.0) and math.isclose(loop.y, 2.0) and math.isclose(loop.vy, 2.0)
    for _ in range(40):  # the loop is 12 m long: at 14 m it is back on the first leg, 2 m along
        world.step(0.1, [], [])
    assert math.isclose(loop.x, 2.0, abs_tol=1e-9) and math.isclose(loop.y, 0.0, abs_tol=1e-9)


def test_a_walking_person_is_seen_walking_from_the_start():
    """Not standing until the first tick: a robot would take them for a static obstacle and say so."""
    import json

    from world.process import poses_json
    world = World()
    world.add_robot("r", 3.0, 1.0)
    world.put_disc(DiscBody("person", 0.0, 0.0, 0.3, waypoints=[(0, 0), (0, 4)], speed=0.6))
    world.put_disc(DiscBody("still", 5.0, 0.0, 0.3, waypoints=[(5, 0), (5, 4)], speed=0.0))
    person = json.loads(poses_json(world))["obstacles"]["person"]
    assert (person["vx"], person["vy"]) == (0.0, pytest.approx(0.6))
    assert world.discs["still"].vx == world.discs["still"].vy == 0.0


def test_an_obstacle_added_in_front_is_sensed_and_removed_is_not():
    world = World(sensor_range=2.0)
    world.add_robot("a", 0.0, 0.0)
    world.put_disc(DiscBody("x", 2.0, 0.0, 0.25, known=False))
    s = world.step(0.05, [0.0], [0.0])
    assert s.disc_index.tolist() == [0] and math.isclose(s.disc_distance[0], 1.75)
    world.remove_disc("x")
    assert len(world.step(0.05, [0.0], [0.0]).disc_index) == 0


def test_large_world_stays_consistent_with_brute_force_on_a_sample():
    world = random_world(42, n=2000, side=90.0)
    s = world.sense()
    xy, r = world.pose[:, :2], world.radius
    for i in np.random.default_rng(0).choice(len(xy), 25, replace=False):
        d = np.hypot(*(xy - xy[i]).T) - r
        d[i] = np.inf
        expected = set(np.flatnonzero(d <= world.sensor_range).tolist())
        assert set(s.robot_other[s.robot_offsets[i]:s.robot_offsets[i + 1]].tolist()) == expected


@pytest.mark.parametrize("spread", [False, True])
def test_grid_neighbours_are_the_3x3_box_query_dense_table_or_binary_search(spread):
    world = random_world(7, n=300, side=30.0)
    if spread:  # two clusters far apart: too many empty cells for the dense table
        world.pose[:150, :2] += 1e5
    grid = _Grid(world.pose[:, :2], world.cell_size())
    assert (grid.start is None) == spread
    qi, qj = grid.neighbours()
    bi, bj = grid.query(grid.cells - 1, grid.cells + 1)
    assert np.array_equal(qi, bi) and np.array_equal(qj, bj)
    s = world.sense()
    robots, *_ = brute(world)
    assert set(zip(s.robot_observer.tolist(), s.robot_other.tolist())) == robots


def test_cached_loop_path_is_loop_position_and_follows_edited_waypoints():
    rng = np.random.default_rng(3)
    disc = DiscBody("loop", 0.0, 0.0, 0.5, waypoints=[tuple(p) for p in rng.uniform(-5, 5, (5, 2))], speed=1.0)
    for s in rng.uniform(0, 100, 200).tolist() + [0.0]:
        assert _loop_path(disc).position(s) == _loop_position(np.asarray(disc.waypoints, float), s)
    disc.waypoints[2] = (9.0, 9.0)  # edited in place: the cache notices
    assert _loop_path(disc).position(7.0) == _loop_position(np.asarray(disc.waypoints, float), 7.0)


def test_a_lasting_wall_contact_counts_once():
    world = World(sensor_range=1.0)
    world.add_robot("a", 0.0, 0.1, 0.0, radius=0.2)
    world.walls = [WallBody("w", -5, 0, 5, 0)]
    m = Measured(world)
    for _ in range(10):
        m.step(0.1, [1.0], [0.0])
    assert m.collisions == {"a": 1}


@pytest.mark.parametrize("offset", [0, 70_000])  # observers past 16 bits take the single-sort path
def test_by_observer_is_the_stable_sort_of_observer_plus_squashed_distance(offset):
    rng = np.random.default_rng(5)
    observer = rng.integers(0, 50, 4000) + offset
    distance = rng.choice([0.0, 0.5, 1.0, 1.0 + 1e-15, 2.0, np.inf], 4000)  # many exact ties
    expected = np.argsort(observer + (0.5 + np.arctan(distance) / np.pi * 0.999), kind="stable")
    assert np.array_equal(_by_observer(observer, distance), expected)


def test_a_person_who_gives_way_waits_for_a_robot_in_the_way_then_walks_on():
    world = World()
    world.add_robot("r", 3.0, 0.0, radius=0.25)
    world.put_disc(DiscBody("person", 0, 0, 0.3, waypoints=[(0, 0), (6, 0)], speed=1.0, give_way=0.3))
    world.put_disc(DiscBody("blind", 0, 1.0, 0.3, waypoints=[(0, 1.0), (6, 1.0)], speed=1.0))
    for _ in range(60):  # 3 s: the person would be at x = 3, on the robot
        world.step(0.05, [0.0], [0.0])
    person = world.discs["person"]
    gap = 3.0 - person.x - 0.3 - 0.25
    assert 0.3 <= gap < 0.3 + 0.05 + 1e-9 and (person.vx, person.vy) == (0.0, 0.0)  # stopped a step short
    assert world.discs["blind"].x == pytest.approx(3.0)  # one that does not give way walks on
    world.add_robot("r", 3.0, 5.0, radius=0.25)  # the robot leaves
    world.step(0.05, [0.0], [0.0])
    assert person.x > 3.0 - 0.85 and person.vx == pytest.approx(1.0)


def test_poses_say_where_the_moving_obstacles_are():
    import json

    from world.process import poses_json
    world = World()
    world.add_robot("r", 3.0, 0.0)
    world.put_disc(DiscBody("person", 0, 0, 0.3, waypoints=[(0, 0), (6, 0)], speed=1.0))
    world.put_disc(DiscBody("rack", 9, 9, 0.5))
    world.step(0.5, [0.0], [0.0])
    message = json.loads(poses_json(world))
    assert message["obstacles"] == {"person": {"x": pytest.approx(0.5), "y": 0.0, "vx": 1.0, "vy": 0.0, "radius": 0.3}}
