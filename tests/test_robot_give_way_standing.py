"""A standing robot under the thesis' scheme (:class:`robot.give_way.GiveWay`): a person walking at it
is let through, without contact, and the robot comes back to where it stood; a driving robot steps
aside only from someone who would reach it either way, and drives on from there."""

from __future__ import annotations

import math
from dataclasses import dataclass

from control.unicycle import step
from robot.give_way import GiveWay

DT = 0.05
RADIUS = 0.2


@dataclass
class Walker:
    x: float
    y: float
    vx: float
    vy: float
    radius: float = 0.25
    id: str = "person-1"


def walk_through(standing: bool, seconds: float = 14.0, statics=(), y: float = 0.05, speed: float = 0.0,
                 person: Walker | None = None):
    gw = GiveWay(RADIUS, 1.0, 2.0)
    pose = (0.0, 0.0, 0.3)
    person = person or Walker(-4.0, y, 0.8, 0.0)  # straight through where the robot stands
    gaps, states, t = [], set(), 0.0
    for _ in range(round(seconds / DT)):
        seen = [person] if math.hypot(person.x - pose[0], person.y - pose[1]) < 5.0 else []
        cmd = gw.control(t, *pose, seen, standing=standing, statics=statics, speed=speed)
        states.add(gw.state)
        if cmd is not None or speed:  # idle: its own controller drives it on at ``speed``
            v, omega = cmd if cmd is not None else (speed, 0.0)
            pose = tuple(float(c) for c in step(pose, v, omega, DT))
        person.x += person.vx * DT
        person.y += person.vy * DT
        t += DT
        gaps.append(math.hypot(person.x - pose[0], person.y - pose[1]) - person.radius - RADIUS)
        for cx, cy, r in statics:
            gaps.append(math.hypot(cx - pose[0], cy - pose[1]) - r - RADIUS)
    return pose, gaps, states, gw


def test_a_person_walking_at_a_standing_robot_passes_and_it_comes_back():
    pose, gaps, states, gw = walk_through(standing=True)
    assert {"aside", "back"} <= states, states
    assert min(gaps) > 0.0, min(gaps)
    assert gw.state == "idle" and math.hypot(pose[0], pose[1]) < 0.1, pose


def test_a_driving_robot_the_person_would_miss_is_left_alone():
    """The person walks through where it is now, 1.5 s from now; driving on at 1 m/s it is long gone."""
    crossing = Walker(0.0, -1.2, 0.0, 0.8)
    pose, gaps, states, gw = walk_through(standing=False, speed=1.0, seconds=4.0, person=crossing)
    assert states == {"idle"} and min(gaps) > 0.3
    _, _, states, _ = walk_through(standing=False, speed=0.0, seconds=1.0, person=Walker(0.0, -1.2, 0.0, 0.8))
    assert "aside" in states  # braked to a stop, the same person is one to give way to


def test_a_driving_robot_the_person_would_reach_either_way_steps_aside_and_drives_on():
    """No way back for a robot that was driving: once the person has passed it is idle where it is, and
    its controller (the timed reference, the limit cycles) takes it on from there."""
    head_on = Walker(4.0, 0.05, -0.8, 0.0)
    pose, gaps, states, gw = walk_through(standing=False, speed=0.3, seconds=10.0, person=head_on)
    assert states == {"idle", "aside"}, states
    assert min(gaps) > 0.0, min(gaps)
    assert gw.state == "idle" and math.hypot(pose[0], pose[1]) > 0.3, pose


def test_it_steps_to_the_other_side_when_its_own_is_taken():
    """A rack just below it, the person walking just above its centre: its own side (down) has no room."""
    rack = (0.0, -0.75, 0.5)
    pose, gaps, states, gw = walk_through(standing=True, statics=[rack], y=0.1)
    assert "aside" in states and min(gaps) > 0.0, min(gaps)
    assert gw.state == "idle" and math.hypot(pose[0], pose[1]) < 0.1, pose


def test_a_way_back_that_gets_no_closer_is_given_up():
    """Held where it stepped aside (its place taken, the guard pinning it): after ``patience`` seconds of no
    progress it is idle again, and its own mission goes on from there."""
    gw = GiveWay(RADIUS, 1.0, 2.0, patience=4.0)
    pose, t = (0.0, 0.0, 0.3), 0.0
    person = Walker(-4.0, 0.05, 0.8, 0.0)
    while gw.state != "back":
        seen = [person] if math.hypot(person.x - pose[0], person.y - pose[1]) < 5.0 else []
        cmd = gw.control(t, *pose, seen, standing=True)
        if cmd is not None and gw.state == "aside":
            pose = tuple(float(c) for c in step(pose, cmd[0], cmd[1], DT))
        person.x += person.vx * DT
        t += DT
        assert t < 20.0
    assert math.hypot(pose[0], pose[1]) > 0.2  # it did step aside
    started = t
    while gw.state == "back":  # every command it gives is ignored: it never gets closer
        assert gw.control(t, *pose, [], standing=True) is not None or gw.state == "idle"
        t += DT
        assert t < started + 10.0
    assert 4.0 <= t - started <= 4.5, t - started
    assert gw.control(t, *pose, [], standing=True) is None  # idle: the mission's controller drives again


def pace_past(settled: bool, seconds: float = 40.0):
    """Two people pacing to and fro past where a standing robot stood, out of step, one on each side (a
    doorway's approach). Returns (when it first set off back, when it was idle again, its pose, the gaps,
    the GiveWay, its state at each step)."""
    gw = GiveWay(RADIUS, 1.0, 2.0)
    pose, t = (0.0, 0.0, 0.3), 0.0
    people = [Walker(-2.0, 0.45, 0.6, 0.0, id="person-1"), Walker(1.0, -0.45, -0.6, 0.0, id="person-2")]
    gaps, set_off, idle, states = [], None, None, []
    while t < seconds and idle is None:
        seen = [o for o in people if math.hypot(o.x - pose[0], o.y - pose[1]) < 5.0]
        cmd = gw.control(t, *pose, seen, standing=True, settled=settled)
        states.append((t, gw.state))
        if set_off is None and gw.state == "back":
            set_off = t
        if cmd is None and set_off is not None:
            idle = t
        if cmd is not None:
            pose = tuple(float(c) for c in step(pose, cmd[0], cmd[1], DT))
        for o in people:
            if abs(o.x + o.vx * DT) > 2.0:
                o.vx = -o.vx  # each paces between x = -2 and 2
            o.x += o.vx * DT
            gaps.append(math.hypot(o.x - pose[0], o.y - pose[1]) - o.radius - RADIUS)
        t += DT
    return set_off, idle, pose, gaps, gw, states


def test_a_place_people_keep_walking_through_is_given_up():
    """It steps aside each time and never gets back. ``away_patience`` seconds after it first set off back,
    it gives its place up (idle where it is) the first time it would set off back again, though it was
    mostly waiting on purpose; never in contact."""
    set_off, gave_up, pose, gaps, gw, states = pace_past(settled=False)
    assert set_off is not None and gave_up is not None, (set_off, gave_up)
    deadline = set_off + gw.side.away_patience
    assert deadline <= gave_up <= deadline + 5.0, (set_off, gave_up)
    assert all(state == "aside" for t, state in states if deadline + 0.1 < t < gave_up), states  # not back
    assert gw.state == "idle" and math.hypot(pose[0], pose[1]) > 0.2, pose  # not back where it stood
    assert min(gaps) > 0.0, min(gaps)


def test_a_robot_at_its_goal_keeps_going_back_there():
    """The same walks past a robot parked at its goal: it never gives that place up."""
    set_off, idle, pose, gaps, gw, _ = pace_past(settled=True)
    assert set_off is not None and (idle is None or math.hypot(pose[0], pose[1]) < 0.1), (idle, pose)
    assert min(gaps) > 0.0, min(gaps)


def _nearest(p: tuple[float, float], a: tuple[float, float], b: tuple[float, float]) -> tuple[float, float]:
    ax, ay, bx, by = *a, *b
    f = max(0.0, min(1.0, ((p[0] - ax) * (bx - ax) + (p[1] - ay) * (by - ay)) / ((bx - ax) ** 2 + (by - ay) ** 2)))
    return ax + f * (bx - ax), ay + f * (by - ay)


def test_a_way_aside_that_runs_into_a_wall_is_changed_for_one_that_keeps_clear():
    """A door's approach: the wall x = 4.5 with a door at 2.4 < y < 3.6, robots queued east of the robot
    and in the door. A person walks diagonally at the wall, where the gap left is narrower than the
    robot. Its own side of the walk is west, into the wall: chosen once and kept, it ends pressed there
    (the wall's nearest point only stops it there) and is hit; re-judged as it goes, it leaves along the
    wall."""
    walls = [((4.5, 0.0), (4.5, 2.4)), ((4.5, 3.6), (4.5, 6.0)), ((0.0, 6.0), (9.0, 6.0))]
    robots = [(6.39, 3.88, RADIUS), (6.3, 3.35, RADIUS), (4.5, 3.05, RADIUS), (4.73, 2.58, RADIUS)]
    gw = GiveWay(RADIUS, 1.0, 2.0)
    pose, t = (5.414, 3.881, -0.86), 0.0
    person = Walker(5.746, 2.254, -0.176, 0.574, radius=0.3)
    gaps, walls_gap, states = [], [], set()
    for _ in range(round(5.0 / DT)):
        near = [_nearest(pose[:2], a, b) for a, b in walls]
        cmd = gw.control(t, *pose, [person], standing=True, statics=[(*p, 0.0) for p in near] + robots)
        states.add(gw.state)
        if cmd is not None:
            pose = tuple(float(c) for c in step(pose, cmd[0], cmd[1], DT))
        person.x += person.vx * DT
        person.y += person.vy * DT
        t += DT
        gaps.append(math.hypot(person.x - pose[0], person.y - pose[1]) - person.radius - RADIUS)
        walls_gap.append(min(math.dist(pose[:2], _nearest(pose[:2], a, b)) for a, b in walls) - RADIUS)
        walls_gap += [math.hypot(x - pose[0], y - pose[1]) - r - RADIUS for x, y, r in robots]
    assert "aside" in states
    assert min(gaps) > 0.0, min(gaps)
    assert min(walls_gap) > -0.02, min(walls_gap)  # a wall's nearest point as a disc: the guard keeps the last cm
