"""Giving way: who is a threat to a robot, and stepping aside out of people's walks (:class:`SideStep`)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest

from control.unicycle import step
from robot.give_way import SideStep, driving_threat, escape, threat

DT = 0.05
RADIUS = 0.2


@dataclass
class Person:
    x: float
    y: float
    vx: float
    vy: float
    radius: float = 0.25
    id: str = "person-1"


def test_a_person_walking_straight_at_a_standing_robot_is_a_threat():
    person = Person(3.0, 0.0, -1.0, 0.0)
    assert threat(0.0, 0.0, RADIUS, [person]) is person


def test_a_person_already_close_and_coming_nearer_is_a_threat():
    person = Person(0.6, 0.3, -0.2, 0.0)
    assert threat(0.0, 0.0, RADIUS, [person]) is person


@pytest.mark.parametrize("person", [
    Person(1.0, 0.0, 1.0, 0.0),  # walking away
    Person(-1.0, 0.5, -1.0, 0.2),  # walking away, behind it
    Person(3.0, 3.0, -1.0, 0.0),  # passing far
    Person(3.0, 1.5, -1.0, 0.0),  # passing at 1.5 m (beyond 0.2 + 0.25 + 0.35)
    Person(10.0, 0.0, -1.0, 0.0),  # straight at it, but not within the horizon
    Person(0.5, 0.0, 0.0, 0.0),  # standing still (a static obstacle, not a person walking)
], ids=["away", "away-behind", "far", "passing", "beyond-horizon", "standing"])
def test_no_threat(person):
    assert threat(0.0, 0.0, RADIUS, [person]) is None


def test_the_soonest_threat_comes_first():
    late, soon = Person(4.0, 0.1, -1.0, 0.0), Person(0.0, -2.0, 0.0, 1.0)
    far = Person(3.0, 3.0, -1.0, 0.0)
    assert threat(0.0, 0.0, RADIUS, [far, late, soon]) is soon
    assert threat(0.0, 0.0, RADIUS, [soon, late]) is soon
    assert threat(0.0, 0.0, RADIUS, []) is None


def line_distance(x, y, person: Person) -> float:
    """Signed distance from ``(x, y)`` to the person's line of walk (positive to the walk's left)."""
    speed = math.hypot(person.vx, person.vy)
    return (person.vx * (y - person.y) - person.vy * (x - person.x)) / speed


def walk(pose, people, seconds, statics=()):
    """Drive :meth:`SideStep.away` for ``seconds`` with the people walking on; the least gap to any of them."""
    side = SideStep(RADIUS, 1.0, 2.0)
    least = math.inf
    for _ in range(round(seconds / DT)):
        cmd = side.away(*pose, people, statics)
        if cmd is not None:
            v, omega = cmd
            assert abs(v) <= 1.0 + 1e-9 and abs(omega) <= 2.0 + 1e-9
            pose = tuple(float(c) for c in step(pose, v, omega, DT))
        for person in people:
            person.x += person.vx * DT
            person.y += person.vy * DT
            least = min(least, math.hypot(person.x - pose[0], person.y - pose[1]) - person.radius - RADIUS)
        for cx, cy, r in statics:
            assert math.hypot(cx - pose[0], cy - pose[1]) - r - RADIUS > 0.0, "it stepped into a static disc"
    return pose, least


@pytest.mark.parametrize("side", [1.0, -1.0], ids=["left", "right"])
@pytest.mark.parametrize("theta", [0.0, math.pi / 2, math.pi, -math.pi / 2, 2.5, -0.7])
def test_stepping_aside_moves_out_of_the_walk_on_its_own_side(side, theta):
    start = Person(3.0, 0.0, -1.0, 0.0)  # walking along y = 0 towards -x
    x, y = 0.0, 0.1 * -side  # the walk's left is -y here (it walks towards -x)
    d0 = line_distance(x, y, start)
    assert threat(x, y, RADIUS, [start]) is start
    pose, least = walk((x, y, theta), [Person(start.x, start.y, start.vx, start.vy)], 2.0)
    d1 = line_distance(pose[0], pose[1], start)
    assert abs(d1) > abs(d0) + 0.5, f"from {d0:.2f} m to {d1:.2f} m off the walk"
    assert math.copysign(1.0, d1) == math.copysign(1.0, d0), "it crossed the person's walk"
    # It went sideways: its progress along the walk is small next to its step aside.
    assert abs(pose[0]) < abs(d1)
    assert least > 0.0


def test_stepping_aside_reverses_when_the_side_is_behind_it():
    person = Person(3.0, 0.0, -1.0, 0.0)
    v, _ = SideStep(RADIUS, 1.0, 2.0).away(0.0, 0.1, -math.pi / 2, [person])  # facing away from its side (+y)
    assert v < -0.9
    v, omega = SideStep(RADIUS, 1.0, 2.0).away(0.0, 0.1, math.pi / 2, [person])  # facing its side
    assert v > 0.9 and abs(omega) < 1e-9


def test_with_too_little_room_on_its_own_side_it_does_not_cross_in_front_of_the_person():
    """A disc 0.58 m beyond it on its own side, plenty of room on the far side of the walk: crossing the
    person's walk to get there would meet the person. It steps the little it can on its own side, or
    along the walk, and is never touched (a FIFO crossing run had this contact)."""
    person = Person(3.5, 5.15, -0.58, 0.12, radius=0.3)
    disc = (3.41, 7.35, 0.8)
    pose, least = walk((2.74, 5.94, -1.07), [person], 4.0, statics=[disc])
    assert least > 0.05, least


def test_between_two_people_it_keeps_clear_of_both():
    """Two people converging on it from either side: stepping perpendicular to one walks into the other."""
    people = [Person(-2.5, 0.0, 0.8, 0.0), Person(0.5, -2.5, 0.0, 0.8)]
    _, least = walk((0.0, 0.0, 0.0), people, 5.0)
    assert least > 0.05, least


def test_escape_keeps_its_own_side_unless_the_other_is_better():
    person = Person(3.0, 0.0, -1.0, 0.0)  # walking along y = 0 towards -x; the robot is just below
    sides = (-math.pi / 2, math.pi / 2)
    assert escape(0.0, -0.1, 0.0, RADIUS, [person], [], 1.0, 2.0, sides, prefer=-math.pi / 2) == -math.pi / 2
    # A wall point right below it: no room on its own side, and the person is 3 m away: it crosses.
    wall = [(0.0, -0.35, 0.0)]
    assert escape(0.0, -0.1, 0.0, RADIUS, [person], wall, 1.0, 2.0, sides, prefer=-math.pi / 2) == math.pi / 2
    # The person 0.6 m away: crossing in front of them is worse than the little room below.
    near = Person(0.6, 0.0, -1.0, 0.0)
    assert escape(0.0, -0.1, 0.0, RADIUS, [near], wall, 1.0, 2.0, sides, prefer=-math.pi / 2) == -math.pi / 2


def test_a_driving_robot_gives_way_only_to_who_would_reach_it_either_way():
    head_on = Person(1.2, 0.0, -0.6, 0.0)
    assert driving_threat(0.0, 0.0, 0.0, 1.0, RADIUS, [head_on]) is head_on  # stopping does not help either
    crossing_behind = Person(0.3, -1.2, 0.0, 0.8)  # where it stands now, but it will have driven on
    assert threat(0.0, 0.0, RADIUS, [crossing_behind], horizon=1.5, margin=0.15) is crossing_behind
    assert driving_threat(0.0, 0.0, 0.0, 1.0, RADIUS, [crossing_behind]) is None
    standing = Person(1.0, 0.0, 0.0, 0.0)  # an obstacle, the guard's and the planner's business
    assert driving_threat(0.0, 0.0, 0.0, 1.0, RADIUS, [standing]) is None


def test_pressed_between_a_disc_and_a_wall_it_steps_another_way():
    """A disc just below it and a wall just above (0.1 m of room or less either side of the walk), the
    person walking straight at it: neither perpendicular step gets it out, so it steps along one of the
    other directions, one that keeps clear of the person."""
    from robot.give_way import FALLBACK_ROOM, STATIC_GAP, clearances, room

    statics = [(0.0, -0.45, 0.2), (0.0, 0.45, 0.0)]  # the disc, the wall's nearest point
    person = Person(-1.5, 0.0, 0.8, 0.0)
    side = SideStep(RADIUS, 1.0, 2.0)
    assert side.away(0.0, 0.0, 0.0, [person], statics) is not None
    chosen = side._along[1]
    across = np.array([[0.0, 1.0], [0.0, -1.0]])
    assert (room(0.0, 0.0, RADIUS, across, statics) - STATIC_GAP < FALLBACK_ROOM).all()
    assert min(abs(math.remainder(chosen - a, 2 * math.pi)) for a in (math.pi / 2, -math.pi / 2)) > 0.1, chosen
    clear, up, down = clearances(0.0, 0.0, 0.0, RADIUS, [person], statics, 1.0, 2.0,
                                 [chosen, math.pi / 2, -math.pi / 2])
    assert clear > 0.0 > max(up, down), (clear, up, down)


def _nearest_point(x: float, y: float, wall: tuple[float, float, float, float]) -> tuple[float, float]:
    x0, y0, x1, y1 = wall
    dx, dy = x1 - x0, y1 - y0
    s = min(max(((x - x0) * dx + (y - y0) * dy) / (dx * dx + dy * dy), 0.0), 1.0)
    return x0 + s * dx, y0 + s * dy


def guarded_step_aside(theta: float, walker: list[float], u: tuple[float, float], robots=(), walls=(),
                       steps: int = 100) -> float:
    """A robot at the origin stepping aside (:meth:`SideStep.away`, with :func:`statics_of` its perception
    and ``walls``, its map's) from a person walking at 0.6 m/s along ``u``, every command through the
    collision guard as on the robot; the least gap to the person."""
    from robot.give_way import statics_of
    from robot.guard import guarded_speed
    from world.models import Perception, SeenObstacle, SeenRobot, SeenWall

    side, pose, least = SideStep(RADIUS, 1.0, 2.0), (0.0, 0.0, theta), math.inf
    for k in range(steps):
        near = [_nearest_point(pose[0], pose[1], w) for w in walls]
        seen = Perception(t=k * DT, step=k, robot="robot-1", x=pose[0], y=pose[1], theta=pose[2], range=5.0,
                          robots=[SeenRobot(name=f"robot-{i + 2}", x=x, y=y, radius=RADIUS,
                                            distance=math.dist((x, y), pose[:2]) - RADIUS)
                                  for i, (x, y) in enumerate(robots)],
                          walls=[SeenWall(id=f"wall-{i}", x=q[0], y=q[1], distance=math.dist(q, pose[:2]))
                                 for i, q in enumerate(near)],
                          obstacles=[SeenObstacle(id="person-1", x=walker[0], y=walker[1], radius=0.3, vx=0.6 * u[0],
                                                  vy=0.6 * u[1], known=False, distance=1.0)])
        cmd = side.away(pose[0], pose[1], pose[2], seen.obstacles, statics_of(seen, walls))
        if cmd is not None:
            v, omega = cmd
            if v >= 0:
                v = guarded_speed(seen, v, radius=RADIUS)
            else:  # backing up: the guard looks behind it
                v = -guarded_speed(seen.model_copy(update={"theta": pose[2] + math.pi}), -v, radius=RADIUS)
            pose = tuple(float(c) for c in step(pose, v, omega, DT))
        walker = [walker[0] + 0.6 * u[0] * DT, walker[1] + 0.6 * u[1] * DT]
        least = min(least, math.hypot(walker[0] - pose[0], walker[1] - pose[1]) - 0.3 - RADIUS)
    return least


@pytest.mark.parametrize("theta", [0.0, 1.0, 2.0, 3.0, -1.0, -2.0])
def test_a_way_aside_the_guard_would_not_let_it_drive_is_no_way(theta):
    """Another robot stands 0.53 m away, the person walks by 0.5 m from it (swap-8-s6 with people). Its own
    side grazes the other robot 0.49 m apart: room beyond both radii and the guard's gap to discs, but
    closer than the guard keeps from robots, so the guard pinned it there while the person walked into
    it. With that room counted as none, it steps another way and keeps clear."""
    u = (0.830, 0.557)
    walker = [0.5 * u[1] - 2.5 * u[0], -0.5 * u[0] - 2.5 * u[1]]
    assert guarded_step_aside(theta, walker, u, robots=[(-0.52, -0.10)], steps=120) > 0.2


@pytest.mark.parametrize("theta", [-math.pi / 2, 0.0, math.pi / 2, math.pi, -2.5])
def test_a_way_aside_along_a_wall_beyond_its_nearest_point_is_no_way(theta):
    """Beside a door's post, a person walking down past it 0.34 m away (swap-8-s9 with people). Its own side
    is the wall, so it looks for another way; a perception shows only the wall's nearest point, and the way
    along the wall, ahead of the person, looked free: the guard then stopped it in the pocket between the
    wall and the walk, and the person walked into it. With its map's walls, it steps out the other way."""
    walls = [(0.37, -3.0, 0.37, 0.11), (0.37, 1.31, 0.37, 4.0)]  # the door between y = 0.11 and 1.31
    u = (0.195, -0.981)
    assert guarded_step_aside(theta, [-0.334 - 1.4 * u[0], -0.066 - 1.4 * u[1]], u, walls=walls) > 0.2
