"""The ORCA baseline's plain-Python parts (bench/orca.py): reading a scenario file, people, bookkeeping, routes.

pyrvo lives in .venv-peers only; the one test that simulates is skipped where it is not importable.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from bench.orca import (
    Bookkeeping,
    Grid,
    Instance,
    Person,
    Robot,
    Walker,
    counterclockwise,
    octagon,
    parse_scenario,
    preferred_velocity,
    route,
    segment_free,
)
from scenarios.model import parse

SPECS = Path(__file__).resolve().parent.parent / "specs" / "scenarios"


def _scenario(**extra) -> dict:
    data = {"name": "t", "title": "t", "organisation": "x.xml", "mode": "prp",
            "bounds": {"x_max": 10, "y_max": 6},
            "robots": [{"name": "a", "start": {"x": 1, "y": 3}, "goal": {"x": 9, "y": 3}},
                       {"name": "b", "start": {"x": 9, "y": 1}, "goal": {"x": 1, "y": 1}, "radius": 0.3,
                        "v_max": 0.5}]}
    data.update(extra)
    return data


def _door() -> Instance:
    """A wall across x = 5 with a 1.2 m door round y = 3."""
    return parse_scenario(_scenario(walls=[{"id": "s", "x0": 5, "y0": 0, "x1": 5, "y1": 2.4},
                                           {"id": "n", "x0": 5, "y0": 3.6, "x1": 5, "y1": 6}]))


def test_parse_takes_the_model_defaults() -> None:
    inst = parse_scenario(_scenario())
    assert inst.bounds == (0.0, 0.0, 10.0, 6.0)
    a, b = inst.robots
    assert (a.radius, a.v_max, a.goal) == (0.2, 1.0, (9.0, 3.0))
    assert (b.radius, b.v_max) == (0.3, 0.5)
    assert len(inst.segments) == 4  # the borders only
    assert (inst.timeout, inst.tolerance) == (120.0, 0.3)
    assert parse_scenario(_scenario(border_walls=False, v_max=0.8)).segments == []
    assert parse_scenario(_scenario(v_max=0.8)).robots[0].v_max == 0.8


def test_parse_skips_followers_and_reads_people_and_polygons() -> None:
    data = _scenario(polygons=[{"id": "rack", "points": [[4, 4], [6, 4], [6, 5], [4, 5]]}],
                     obstacles=[{"id": "rock", "x": 2, "y": 5, "radius": 0.4}],
                     moving=[{"id": "p", "radius": 0.25, "waypoints": [[1, 5], [8, 5]], "speed": 0.5, "give_way": 0.3},
                             {"id": "q", "x": 3, "y": 2, "radius": 0.2, "vx": 0.1}],
                     timeouts={"sim": 30}, expected={"goal_tolerance": 0.2})
    data["robots"].append({"name": "c", "start": {"x": 5, "y": 1}})  # a follower: no goal
    inst = parse_scenario(data)
    assert [r.name for r in inst.robots] == ["a", "b"]
    assert len(inst.segments) == 4 + 4 and inst.discs == [(2.0, 5.0, 0.4)]
    assert inst.people[0].waypoints == ((1.0, 5.0), (8.0, 5.0)) and inst.people[1].vx == 0.1
    assert (inst.timeout, inst.tolerance) == (30.0, 0.2)


@pytest.mark.parametrize("name", ["warehouse", "prp"])
def test_parse_sees_every_wall_the_model_sees(name: str) -> None:
    path = SPECS / f"{name}.json"
    model, inst = parse(path), parse_scenario(json.loads(path.read_text()))
    assert len(inst.segments) == len(model.all_walls())
    assert len(inst.robots) == sum(r.goal is not None for r in model.robots)
    assert len(inst.people) == len(model.moving)
    # Unexpected static obstacles are static discs known from the start (ORCA has none that appear later).
    assert len(inst.discs) == len(model.obstacles) + sum(not (u.vx or u.vy) for u in model.unexpected)


def test_a_walker_loops_its_waypoints_and_gives_way() -> None:
    w = Walker(Person(id="p", x=0, y=0, radius=0.25, waypoints=((0.0, 0.0), (2.0, 0.0)), speed=1.0))
    assert (w.x, w.y) == (0.0, 0.0)
    for _ in range(30):
        w.step(0.1, [])
    assert (round(w.x, 6), round(w.y, 6), w.vx) == (1.0, 0.0, -1.0)  # 3 m along a 4 m loop: on the way back
    shy = Walker(Person(id="p", x=0, y=0, radius=0.25, vx=1.0, give_way=0.5))
    shy.step(0.1, [(1.0, 0.0, 0.2)])  # the step would bring it within 0.5 m of the robot: it waits
    assert (shy.x, shy.vx) == (0.0, 0.0)
    shy.step(0.1, [(-1.0, 0.0, 0.2)])  # stepping away is always allowed
    assert shy.x == pytest.approx(0.1)


def test_arrival_is_the_last_one_and_contacts_count_once() -> None:
    book = Bookkeeping(goals=[(0.0, 0.0), (5.0, 0.0)], radii=[0.2, 0.2], tolerance=0.3, dt=1.0, person_radii=[0.3])
    book.update(1.0, [(0.1, 0.0), (3.0, 0.0)], [(3.0, 0.4)])  # a in; b touches the person
    book.update(2.0, [(0.5, 0.0), (3.3, 0.0)], [(3.0, 0.4)])  # a pushed out; the same contact goes on
    book.update(3.0, [(0.0, 0.0), (4.9, 0.0)], [(9.0, 9.0)])  # both in
    r = book.result()
    assert book.arrived_at == [3.0, 3.0] and r["completed"] and r["makespan"] == 3.0 and r["sum_of_times"] == 6.0
    assert r["collisions"] == 1 and r["min_centre_distance"] == pytest.approx(2.8)
    book.update(4.0, [(4.7, 0.0), (4.9, 0.0)], [])  # a robot-robot contact begins; a leaves its goal
    r = book.result()
    assert r["collisions"] == 2 and not r["completed"] and r["makespan"] is None and r["reached"] == 1


def test_deadlock_is_no_robot_moving_a_centimetre_for_the_window() -> None:
    book = Bookkeeping(goals=[(9.0, 0.0)], radii=[0.2], tolerance=0.3, dt=1.0, window_s=3.0)
    for t in range(3):
        book.update(float(t), [(0.004 * t, 0.0)])
    assert not book.deadlock  # the window is not full yet
    book.update(3.0, [(0.009, 0.0)])
    assert book.deadlock and not book.result()["completed"]
    moving = Bookkeeping(goals=[(9.0, 0.0)], radii=[0.2], tolerance=0.3, dt=1.0, window_s=3.0)
    for t in range(10):
        moving.update(float(t), [(0.02 * t, 0.0)])
    assert not moving.deadlock


def test_a_wall_between_start_and_goal_gives_a_route_through_the_door() -> None:
    inst = _door()
    a = Robot("a", (1.0, 3.0), (9.0, 3.0), 0.2, 1.0)
    assert segment_free(inst, a.start, a.goal, 0.35)  # straight through the door's middle
    assert route(inst, a, 0.35, lambda: pytest.fail("no grid needed")) == [a.goal]
    b = Robot("b", (1.0, 1.0), (9.0, 1.0), 0.2, 1.0)
    assert not segment_free(inst, b.start, b.goal, 0.35)
    way = route(inst, b, 0.35, lambda: Grid(inst, 0.4))
    assert way[-1] == b.goal and len(way) >= 2
    legs = list(zip([b.start] + way, way))
    assert all(segment_free(inst, p, q, 0.35) for p, q in legs)
    assert any(2.4 < p[1] < 3.6 and 4.0 < p[0] < 6.0 for p in way[:-1])  # a waypoint at the door


def test_preferred_velocity_and_obstacle_shapes() -> None:
    assert preferred_velocity((0, 0), (3, 4), 1.0, 0.05, final=False) == pytest.approx((0.6, 0.8))
    assert preferred_velocity((0, 0), (0.01, 0), 1.0, 0.05, final=True) == pytest.approx((0.2, 0.0))
    ring = octagon(1.0, 2.0, 0.5)
    assert counterclockwise(ring) == ring and counterclockwise(ring[::-1]) == ring
    # Circumscribed: every edge's midpoint is at the disc's radius.
    mids = [((p[0] + q[0]) / 2, (p[1] + q[1]) / 2) for p, q in zip(ring, ring[1:] + ring[:1])]
    assert all(math.dist(m, (1.0, 2.0)) == pytest.approx(0.5) for m in mids)


def test_simulate_two_robots_swap() -> None:
    pytest.importorskip("pyrvo", reason="pyrvo is in .venv-peers only (bench/peers/requirements.txt)")
    from bench.orca import simulate

    inst = parse_scenario(_scenario(robots=[
        {"name": "a", "start": {"x": 1, "y": 3}, "goal": {"x": 9, "y": 3.2}},
        {"name": "b", "start": {"x": 9, "y": 3}, "goal": {"x": 1, "y": 2.8}}]))
    r = simulate(inst)
    assert r["completed"] and r["collisions"] == 0 and r["min_centre_distance"] >= 0.69
    assert 7.5 <= r["makespan"] < 12.0  # 8 m, arriving within 0.3 m
