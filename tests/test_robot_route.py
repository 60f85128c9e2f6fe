"""The route driver on a simulated unicycle: in-line vertices driven through, corners turned in place
on the legs, the route's end reached and held, extensions taken on the fly, a held-back robot waited for."""

from __future__ import annotations

import math

import pytest

from control.geometry import point_segment_distance
from control.unicycle import step
from robot.route import RouteDriver

DT = 0.05
V_MAX, OMEGA_MAX = 1.0, 2.0


def new_driver(points, origin=(0.0, 0.0), plan=1, **options) -> RouteDriver:
    d = RouteDriver(V_MAX, OMEGA_MAX, **options)
    d.start(plan, origin)
    d.extend(plan, 0, points)
    return d


def drive(d: RouteDriver, pose, seconds, *, scale=None, each=None):
    """Simulate ``seconds``; ``scale(k)`` multiplies the commanded speed at step ``k`` (a robot held
    back), ``each(k, pose, driver)`` is called before every step. Returns ``[(pose_after, v, omega)]``."""
    log = []
    pose = tuple(map(float, pose))
    for k in range(round(seconds / DT)):
        if each is not None:
            each(k, pose, d)
        v, omega = d.command(pose, DT)
        if scale is not None:
            v *= scale(k)
        pose = tuple(float(c) for c in step(pose, v, omega, DT))
        log.append((pose, v, omega))
    return log


def off_route(xy, vertices) -> float:
    """The distance from ``xy`` to the polyline through ``vertices``."""
    return min(float(point_segment_distance(xy, a, b)) for a, b in zip(vertices[:-1], vertices[1:]))


def test_in_line_vertices_are_driven_through_without_stopping():
    d = new_driver([(1.0, 0.0), (2.0, 0.0), (3.0, 0.0)])
    log = drive(d, (0.0, 0.0, 0.0), 8.0)
    near_middle = [v for (x, y, _), v, _ in log if abs(x - 2.0) < 0.2]
    assert near_middle, "never passed the middle vertex"
    assert min(near_middle) > 0.5
    near_first = [v for (x, y, _), v, _ in log if abs(x - 1.0) < 0.2]
    assert min(near_first) > 0.5
    assert d.at_end and d.done == 3


def test_a_corner_is_turned_in_place_on_the_legs():
    points = [(2.0, 0.0), (2.0, 2.0)]
    d = new_driver(points)
    controllers = []
    log = drive(d, (0.0, 0.0, 0.0), 10.0, each=lambda k, p, drv: controllers.append(drv.controller))
    vertices = [(0.0, 0.0), *points]
    worst = max(off_route(p[:2], vertices) for p, _, _ in log)
    assert worst < 0.05, f"{worst:.3f} m off the legs: it cut the corner"
    # It stood at the corner and turned there.
    at_corner = [(v, omega) for p, v, omega in log if math.dist(p[:2], (2.0, 0.0)) < 0.06]
    assert min(v for v, _ in at_corner) == 0.0
    assert max(abs(omega) for v, omega in at_corner if v == 0.0) > 0.5
    assert "turning" in controllers
    # It reached the end and stands still there.
    end, v_end, omega_end = log[-1]
    assert math.dist(end[:2], (2.0, 2.0)) < 0.05
    assert (v_end, omega_end) == (0.0, 0.0)
    assert d.at_end and d.controller == "waiting"


def test_it_ends_at_the_last_point_and_stands_still():
    d = new_driver([(1.5, 1.0)])
    log = drive(d, (0.0, 0.0, 0.0), 8.0)
    last_second = log[-round(1.0 / DT):]
    assert all((v, omega) == (0.0, 0.0) for _, v, omega in last_second)
    first, last = last_second[0][0], last_second[-1][0]
    assert first == last
    assert math.dist(last[:2], (1.5, 1.0)) < 0.05
    assert d.at_end and d.done == 1 and d.released == 1


def test_extending_on_the_last_leg_continues_without_a_stop():
    d = new_driver([(1.0, 0.0), (2.0, 0.0)])
    extended = []

    def each(k, pose, drv):
        if drv.last_leg and not extended and pose[0] > 1.7:  # braking for (2, 0) already
            drv.extend(1, 0, [(1.0, 0.0), (2.0, 0.0), (3.0, 0.0), (4.0, 0.0)])  # known ones are kept
            extended.append(pose[0])

    log = drive(d, (0.0, 0.0, 0.0), 10.0, each=each)
    assert extended, "never on its last leg"
    assert d.points == [(1.0, 0.0), (2.0, 0.0), (3.0, 0.0), (4.0, 0.0)]
    through = [v for (x, _, _), v, _ in log if extended[0] <= x <= 3.5]
    assert min(through) > 0.5, "it slowed to a stop where the first release ended"
    assert math.dist(log[-1][0][:2], (4.0, 0.0)) < 0.05
    assert d.at_end and d.done == 4


def test_extending_with_another_plan_raises():
    d = new_driver([(1.0, 0.0)], plan=3)
    with pytest.raises(ValueError):
        d.extend(4, 1, [(2.0, 0.0)])
    d.start(4, (1.0, 0.0))
    d.extend(4, 0, [(2.0, 0.0)])
    assert d.plan == 4 and d.points == [(2.0, 0.0)] and d.done == 0 and d.released == 1


def test_a_robot_held_back_is_waited_for():
    lead = 0.25
    d = new_driver([(5.0, 0.0)], lead=lead)
    held = range(round(0.8 / DT), round(3.0 / DT))  # from 0.8 s to 3 s it does not move
    leads, refs = [], []

    def each(k, pose, drv):
        leads.append(drv.s_ref - pose[0])  # the leg is along x from the origin: progress is x
        refs.append(drv.s_ref)

    log = drive(d, (0.0, 0.0, 0.0), 12.0, scale=lambda k: 0.0 if k in held else 1.0, each=each)
    speeds = [v for _, v, _ in log]
    leads.append(d.s_ref - log[-1][0][0])
    assert max(leads) <= lead + 1e-9, f"the reference ran {max(leads):.3f} m ahead"
    # While it is held the reference stands just ahead of it, not further.
    x_held = log[held.start][0][0]
    assert all(log[k][0][0] == x_held for k in held)
    assert max(leads[held.start + 1:held.stop]) == pytest.approx(lead)  # it waits a lead ahead
    # Released, the reference moves on from there: no jump.
    refs.append(d.s_ref)
    assert max(b - a for a, b in zip(refs[:-1], refs[1:])) <= V_MAX * DT + 1e-9
    # It goes on and arrives.
    assert max(speeds[held.stop:]) > 0.9
    assert math.dist(log[-1][0][:2], (5.0, 0.0)) < 0.05 and d.at_end


def test_a_limit_holds_it_short_of_its_vertex_until_lifted():
    d = new_driver([(1.0, 0.0), (3.0, 0.0)])
    d.extend(1, 0, [(1.0, 0.0), (3.0, 0.0)], limit=(1.8, 0.0))
    assert d.limited
    log = drive(d, (0.0, 0.0, 0.0), 4.0)
    furthest = max(x for (x, _, _), _, _ in log)
    (x, y, _), v, _ = log[-1]
    assert 1.8 - 0.05 < x and furthest < 1.8 + 0.03, (x, furthest)  # it stands at the limit, not beyond
    assert abs(v) < 1e-3 and not d.at_end and d.done == 1
    d.extend(1, 1, [(3.0, 0.0)])  # the robot ahead moved on: the whole leg
    assert not d.limited
    log = drive(d, log[-1][0], 4.0)
    assert d.at_end and d.done == 2 and math.dist(log[-1][0][:2], (3.0, 0.0)) < 0.05


def test_a_robot_off_its_end_point_is_brought_there():
    """Pushed sideways at the end of its route (Kanayama corrects sideways only while moving), it creeps in."""
    d = new_driver([(1.0, 0.0)])
    log = drive(d, (0.0, 0.0, 0.0), 3.0)
    assert d.at_end
    d.extend(1, 1, [(2.0, 0.0)])
    log = drive(d, (2.0, 0.12, 0.3), 6.0)  # beside its next vertex, heading off
    assert d.at_end and math.dist(log[-1][0][:2], (2.0, 0.0)) < 0.05, log[-1]


def test_a_robot_beside_its_route_heads_onto_it_first():
    """Back from giving way, 0.3 m beside the start of its leg and heading nearly along it: Kanayama's
    lateral and heading errors would cancel (it would drive straight on, past a door post beside it);
    it turns towards the leg's start, drives there and goes on along the leg."""
    d = new_driver([(1.5, 0.0)])
    v, omega = d.command((-0.26, 0.22, -0.18), DT)
    assert v == 0.0 and omega < -1.0, (v, omega)
    log = drive(d, (-0.26, 0.22, -0.18), 5.0)
    assert d.at_end and math.dist(log[-1][0][:2], (1.5, 0.0)) < 0.05, log[-1]
    along = [pose for pose, _, _ in log if pose[0] > 0.3]
    assert along and max(abs(y) for _, y, _ in along) < 0.1 + 1e-9, max(abs(y) for _, y, _ in along)
