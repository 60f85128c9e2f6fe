"""The robot's collision guard: on an authorised path it keeps the safety radius between centres to
other robots (one behind its schedule is waited for); elsewhere the guard's small gap."""

import math

import numpy as np
import pytest

from control.conflicts import SAFETY_RADIUS
from control.unicycle import step
from robot.guard import GUARD_ROBOT_GAP, guarded_speed
from world.models import Perception, SeenObstacle, SeenRobot, SeenWall

R, DT = 0.25, 0.05


def seen(pose, others, t=0.0, obstacles=(), walls=()) -> Perception:
    robots = [SeenRobot(name=f"r{i}", x=o[0], y=o[1], radius=R, v=0.0,
                        distance=math.hypot(o[0] - pose[0], o[1] - pose[1]) - R) for i, o in enumerate(others)]
    return Perception(t=t, step=0, robot="me", x=pose[0], y=pose[1], theta=pose[2], range=5.0, robots=robots,
                      obstacles=list(obstacles), walls=list(walls))


def drive_at_standing(supervised: bool) -> float:
    """A robot at full speed at one standing 2 m ahead: the closest their centres came."""
    me, other = np.array([0.0, 0.0, 0.0]), (2.0, 0.0)
    closest = math.inf
    for k in range(100):
        v = guarded_speed(seen(me, [other], t=k * DT), 1.0, radius=R, supervised=supervised)
        me = step(me, v, 0.0, DT)
        closest = min(closest, math.hypot(other[0] - me[0], other[1] - me[1]))
    return closest


def test_on_an_authorised_path_it_waits_a_safety_radius_from_a_robot_in_its_way():
    assert SAFETY_RADIUS <= drive_at_standing(supervised=True) < SAFETY_RADIUS + 0.15
    # off an authorised path (avoiding, following) only the small gap: it passes close by
    assert drive_at_standing(supervised=False) < 2 * R + GUARD_ROBOT_GAP + 0.01 < SAFETY_RADIUS


@pytest.mark.parametrize("angle", [0.0, 0.4, 1.2, math.pi / 2, 2.5])
def test_two_supervised_robots_driving_at_each_other_keep_the_safety_radius(angle):
    """Both late and on collision course (the case the schedule did not foresee), each guarding against
    where the other is now: their centres stay the safety radius apart."""
    a = np.array([-2.0, 0.0, 0.0])
    b = np.array([2.0 * math.cos(angle), 2.0 * math.sin(angle), angle + math.pi])
    closest = math.inf
    for k in range(200):
        va = guarded_speed(seen(a, [b[:2]], t=k * DT), 1.0, radius=R, supervised=True)
        vb = guarded_speed(seen(b, [a[:2]], t=k * DT), 1.0, radius=R, supervised=True)
        a, b = step(a, va, 0.0, DT), step(b, vb, 0.0, DT)
        closest = min(closest, math.hypot(*(a[:2] - b[:2])))
    assert SAFETY_RADIUS <= closest < SAFETY_RADIUS + 0.15, closest


def test_closer_already_it_may_still_leave_or_pass_alongside():
    other = [(0.55, 0.0)]  # centres 0.55 m apart, less than the safety radius
    assert guarded_speed(seen((0, 0, 0.0), other), 1.0, radius=R, supervised=True) == 0.0
    assert guarded_speed(seen((0, 0, math.pi), other), 1.0, radius=R, supervised=True) == 1.0
    assert guarded_speed(seen((0, 0, math.pi / 2), other), 1.0, radius=R, supervised=True) == pytest.approx(1.0)


def test_obstacles_and_walls_keep_the_small_gap_on_an_authorised_path_too():
    person = SeenObstacle(id="p", x=0.8, y=0.0, radius=0.3, vx=0.0, vy=0.0, distance=0.5, known=False)
    wall = SeenWall(id="w", x=0.0, y=0.4, distance=0.4)
    p = seen((0, 0, 0.0), [], obstacles=[person])
    assert guarded_speed(p, 1.0, radius=R, supervised=True) == guarded_speed(p, 1.0, radius=R) == 1.0
    p = seen((0, 0, 0.0), [(0.8, 0.0)])  # a robot there instead: braked on an authorised path only
    assert guarded_speed(p, 1.0, radius=R, supervised=True) < guarded_speed(p, 1.0, radius=R) == 1.0
    p = seen((0, 0, math.pi / 2), [], walls=[wall])
    assert guarded_speed(p, 1.0, radius=R, supervised=True) == guarded_speed(p, 1.0, radius=R) == 1.0
    assert guarded_speed(seen((0, 0, 0.0), []), 0.8, radius=R, supervised=True) == 0.8
