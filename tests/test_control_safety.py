"""Properties of the collision guard: it only slows, keeps the gaps, and always lets a robot move away."""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from control.safety import admissible_speed
from control.unicycle import step

R = 0.25


def test_free_space_keeps_the_command():
    assert admissible_speed([0, 0, 0], 1.0, radius=R) == 1.0
    assert admissible_speed([0, 0, 0], 0.7, radius=R, discs=[[5, 0, 0.3]], walls=[[0, 4]]) == 0.7
    assert admissible_speed([0, 0, 0], 0.0, radius=R, walls=[[0.26, 0]]) == 0.0


def test_a_wall_ahead_stops_it_but_not_away_or_along():
    wall = [[0.32, 0.0]]  # gap 0.07 m ahead
    assert admissible_speed([0, 0, 0], 1.0, radius=R, walls=wall) < 0.3
    assert admissible_speed([0, 0, math.pi], 1.0, radius=R, walls=wall) == 1.0  # away
    assert admissible_speed([0, 0, math.pi / 2], 1.0, radius=R, walls=wall) == 1.0  # along
    assert admissible_speed([0, 0, 0], -1.0, radius=R, walls=wall) == -1.0  # backwards is away


def test_too_close_already_may_still_leave():
    disc = [[0.5, 0.0, 0.3]]  # overlapping by 0.05 m
    assert admissible_speed([0, 0, 0], 1.0, radius=R, discs=disc) == 0.0
    assert admissible_speed([0, 0, 3.0], 1.0, radius=R, discs=disc) == 1.0


def test_a_person_walking_at_a_robot_lets_it_step_aside_not_towards():
    person, walking = [[1.0, 0.0, 0.3]], [[-1.0, 0.0]]
    towards = admissible_speed([0.3, 0, 0], 1.0, radius=R, discs=person, disc_velocities=walking, horizon=0.2)
    aside = admissible_speed([0.3, 0, math.pi / 2], 1.0, radius=R, discs=person, disc_velocities=walking,
                             horizon=0.2)
    assert towards == 0.0 and aside == 1.0


@settings(max_examples=200, deadline=None)
@given(x=st.floats(-2, 2), y=st.floats(-2, 2), theta=st.floats(-math.pi, math.pi), v=st.floats(-1, 1),
       cx=st.floats(-2, 2), cy=st.floats(-2, 2), r=st.floats(0.05, 0.6), wx=st.floats(-2, 2), wy=st.floats(-2, 2))
def test_the_answer_is_admissible_and_never_faster(x, y, theta, v, cx, cy, r, wx, wy):
    h, gap = 0.1, 0.05
    out = admissible_speed([x, y, theta], v, radius=R, discs=[[cx, cy, r]], walls=[[wx, wy]], horizon=h, min_gap=gap)
    assert abs(out) <= abs(v) + 1e-12 and out * v >= 0
    end = np.array([x, y]) + out * h * np.array([math.cos(theta), math.sin(theta)])
    disc_now, disc_then = math.hypot(x - cx, y - cy) - r - R, math.hypot(end[0] - cx, end[1] - cy) - r - R
    assert disc_then >= gap - 1e-9 or disc_then >= disc_now - 1e-9
    n = np.array([wx - x, wy - y]) / max(math.hypot(wx - x, wy - y), 1e-9)
    wall_now = math.hypot(wx - x, wy - y) - R
    wall_then = wall_now - (end - [x, y]) @ n
    assert wall_then >= gap - 1e-9 or wall_then >= wall_now - 1e-9


def test_two_guarded_robots_driving_at_each_other_never_touch():
    """Head on and at an angle, both at full speed, each guarding against where the other is now."""
    dt = 0.05
    for angle in (0.0, 0.3, 1.2, math.pi / 2):
        a = np.array([-2.0, 0.0, 0.0])  # both reach the origin at once
        b = np.array([2.0 * math.cos(angle), 2.0 * math.sin(angle), angle + math.pi])
        closest = math.inf
        for _ in range(200):
            va = admissible_speed(a, 1.0, radius=R, discs=[[b[0], b[1], R]], min_gap=0.06, horizon=dt)
            vb = admissible_speed(b, 1.0, radius=R, discs=[[a[0], a[1], R]], min_gap=0.06, horizon=dt)
            a, b = step(a, va, 0.0, dt), step(b, vb, 0.0, dt)
            closest = min(closest, math.hypot(*(a[:2] - b[:2])) - 2 * R)
        assert 0.0 < closest < 0.2, (angle, closest)  # they came close and stopped before touching
