"""Giving way: who is a threat to a standing robot, and stepping aside out of a person's walk."""

from __future__ import annotations

import math
from dataclasses import dataclass

import pytest

from control.unicycle import step
from robot.give_way import step_aside, threat

DT = 0.05
RADIUS = 0.2


@dataclass
class Person:
    x: float
    y: float
    vx: float
    vy: float
    radius: float = 0.25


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


@pytest.mark.parametrize("side", [1.0, -1.0], ids=["left", "right"])
@pytest.mark.parametrize("theta", [0.0, math.pi / 2, math.pi, -math.pi / 2, 2.5, -0.7])
def test_stepping_aside_moves_out_of_the_walk_on_its_own_side(side, theta):
    start = Person(3.0, 0.0, -1.0, 0.0)  # walking along y = 0 towards -x
    x, y = 0.0, 0.1 * -side  # the walk's left is -y here (it walks towards -x)
    pose = (x, y, theta)
    d0 = line_distance(x, y, start)
    assert threat(x, y, RADIUS, [start]) is start
    person = Person(start.x, start.y, start.vx, start.vy)
    for _ in range(round(2.0 / DT)):
        v, omega = step_aside(*pose, person, 1.0, 2.0)
        assert abs(v) <= 1.0 and abs(omega) <= 2.0
        pose = tuple(float(c) for c in step(pose, v, omega, DT))
        person.x += person.vx * DT
        person.y += person.vy * DT
    d1 = line_distance(pose[0], pose[1], start)
    assert abs(d1) > abs(d0) + 0.5, f"from {d0:.2f} m to {d1:.2f} m off the walk"
    assert math.copysign(1.0, d1) == math.copysign(1.0, d0), "it crossed the person's walk"
    # It went sideways: its progress along the walk is small next to its step aside.
    assert abs(pose[0]) < abs(d1)


def test_stepping_aside_reverses_when_the_side_is_behind_it():
    person = Person(3.0, 0.0, -1.0, 0.0)
    v, _ = step_aside(0.0, 0.1, -math.pi / 2, person, 1.0, 2.0)  # facing away from its side (+y)
    assert v < -0.9
    v, omega = step_aside(0.0, 0.1, math.pi / 2, person, 1.0, 2.0)  # facing its side
    assert v > 0.9 and abs(omega) < 1e-9
