"""Properties of limit-cycle avoidance: orbit convergence, direction, safety, ties, U-shape."""

import numpy as np

from control.limit_cycle import (
    LimitCycleAvoider,
    LimitCycleParams,
    avoidance_direction,
    limit_cycle_field,
    merge_overlapping,
    nearest_obstacle,
)
from control.unicycle import UnicycleLimits, step

LIM = UnicycleLimits(v_max=0.5, omega_max=2.0)


def _simulate_field(xy, rc, s, dt=5e-3, n=4000):
    """RK4 on the limit-cycle ODE, vectorised over starting points."""
    f = lambda q: np.stack(limit_cycle_field(q[:, 0], q[:, 1], rc, s), -1)  # noqa: E731
    traj = [xy]
    for _ in range(n):
        k1 = f(xy); k2 = f(xy + dt / 2 * k1); k3 = f(xy + dt / 2 * k2); k4 = f(xy + dt * k3)  # noqa: E702
        xy = xy + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        traj.append(xy)
    return np.array(traj)


def test_orbit_converges_to_rc_from_inside_and_outside_and_keeps_direction():
    rc = 1.2
    ang = np.linspace(0, 2 * np.pi, 8, endpoint=False)
    r0 = np.r_[np.full(8, 0.3), np.full(8, 2.5)]
    xy0 = np.c_[r0 * np.cos(np.r_[ang, ang]), r0 * np.sin(np.r_[ang, ang])]
    for s in (1.0, -1.0):
        traj = _simulate_field(xy0, rc, s)
        r = np.linalg.norm(traj, axis=-1)
        assert np.allclose(r[-1], rc, atol=1e-3)
        ang_mom = traj[:-1, :, 0] * np.diff(traj[:, :, 1], axis=0) - traj[:-1, :, 1] * np.diff(traj[:, :, 0], axis=0)
        assert np.all(np.sign(ang_mom) == -s)  # s=+1: clockwise


def test_direction_rule():
    assert list(avoidance_direction([0.0, 0.3, -0.3])) == [1.0, 1.0, -1.0]


def _drive(start, goal, centres, radii, params=LimitCycleParams(), dt=0.02, t_max=120.0):
    av = LimitCycleAvoider(params)
    pose = np.asarray(start, float)
    clearance, directions = np.inf, set()
    for _ in range(int(t_max / dt)):
        v, w = av.command(pose, goal, centres, radii, LIM)
        if av.active:
            directions.add(av.direction)
        pose = step(pose, v, w, dt)
        clearance = min(clearance, np.min(np.linalg.norm(centres - pose[:2], axis=1) - radii))
        if np.hypot(*(pose[:2] - goal)) < 0.06:
            return True, clearance, directions, pose
    return False, clearance, directions, pose


def test_avoids_disc_obstacle_and_reaches_goal():
    prm = LimitCycleParams(robot_radius=0.2, margin=0.3, xi=0.05)
    centres, radii = np.array([[3.0, 0.0]]), np.array([0.5])
    for y0, expected in ((0.1, 1.0), (-0.1, -1.0)):
        ok, clearance, directions, _ = _drive([0.0, y0, 0.0], np.array([6.0, 0.0]), centres, radii, prm)
        assert ok
        assert clearance >= prm.robot_radius + prm.margin - 2 * prm.xi
        assert directions == {expected}  # one direction, chosen from the side of the robot


def test_tie_between_equidistant_obstacles_is_deterministic():
    robot, target = np.array([0.0, 0.0]), np.array([5.0, 0.0])
    centres = np.array([[2.0, 1.0], [2.0, -1.0], [2.0, 0.0]])
    r = np.array([0.5, 0.5, 0.5 + np.sqrt(5.0) - 2.0])  # all three at the same boundary distance
    assert nearest_obstacle(robot, target, centres, r) == 2  # straight ahead: smallest angle
    assert nearest_obstacle(robot, target, centres[:2], r[:2]) == 0  # symmetric: lowest index
    assert nearest_obstacle(robot, target, centres[::-1][1:], r[:2]) == 0
    # driving is deterministic too: two runs give the same final pose
    a = _drive([0.0, 0.0, 0.0], target, centres[:2], np.array([0.3, 0.3]), t_max=30)
    b = _drive([0.0, 0.0, 0.0], target, centres[:2], np.array([0.3, 0.3]), t_max=30)
    assert a[0] and np.array_equal(a[3], b[3])


def _u_shape():
    # a U of small discs opening toward the robot (which comes from -x), target behind it
    side = np.linspace(2.0, 4.0, 6)
    back = np.linspace(-1.2, 1.2, 7)
    pts = np.r_[np.c_[side, np.full(6, 1.2)], np.c_[side, np.full(6, -1.2)], np.c_[np.full(7, 4.0), back]]
    return pts, np.full(len(pts), 0.2)


def test_u_shaped_obstacle_is_merged_and_goal_reached():
    centres, radii = _u_shape()
    prm = LimitCycleParams()
    merged_c, merged_r = merge_overlapping(centres, radii + prm.robot_radius + prm.margin)
    assert len(merged_c) == 1
    ok, clearance, directions, _ = _drive([0.0, 0.0, 0.0], np.array([7.0, 0.0]), centres, radii, prm)
    assert ok and clearance > prm.robot_radius and len(directions) == 1
    # the documented fallback (no merging) also gets out thanks to the kept direction, with a longer path
    ok_plain, clearance_plain, *_ = _drive([0.0, 0.0, 0.0], np.array([7.0, 0.0]), centres, radii,
                                         LimitCycleParams(merge_clusters=False))
    assert ok_plain and clearance_plain > prm.robot_radius
