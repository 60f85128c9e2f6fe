"""Properties of Kanayama tracking: V non-increasing, errors converge, Trajectory sampling."""

import numpy as np
import pytest

from control.tracking import KanayamaGains, Trajectory, kanayama, lyapunov, track, tracking_errors
from control.unicycle import step, wrap_angle

GAINS = KanayamaGains(k_x=1.0, k_y=4.0, k_theta=2.0)


def _circle_trajectory(radius=2.0, v_r=0.5, duration=60.0, n=6001):
    t = np.linspace(0.0, duration, n)
    w = v_r / radius
    th = w * t + np.pi / 2
    return Trajectory(t=t, x=radius * np.cos(w * t), y=radius * np.sin(w * t), theta=th,
                      v=np.full(n, v_r), omega=np.full(n, w))


def test_errors_in_robot_frame():
    e = tracking_errors([1.0, 1.0, np.pi / 2], [1.0, 3.0, np.pi])
    assert np.allclose(e, [2.0, 0.0, np.pi / 2])


def test_lyapunov_non_increasing_and_errors_converge():
    # several initial errors at once (vectorised), curved reference (constant v_r, omega_r > 0)
    v_r, omega_r, dt = 0.5, 0.25, 5e-3
    ref = np.zeros((1, 3))
    rng = np.random.default_rng(1)
    e0 = np.c_[rng.uniform(-1, 1, 12), rng.uniform(-1, 1, 12), rng.uniform(-2.5, 2.5, 12)]
    # place robots so that their errors w.r.t. the reference are e0
    th = -e0[:, 2]
    c, s = np.cos(th), np.sin(th)
    pose = np.c_[-(c * e0[:, 0] - s * e0[:, 1]), -(s * e0[:, 0] + c * e0[:, 1]), th]
    assert np.allclose(tracking_errors(pose, ref), e0)
    V = [lyapunov(tracking_errors(pose, ref), GAINS.k_y)]
    for _ in range(int(60 / dt)):
        v, w = kanayama(pose, ref, v_r, omega_r, GAINS)
        pose = step(pose, v, w, dt)
        ref = step(ref, v_r, omega_r, dt)  # the reference is itself an exact unicycle
        V.append(lyapunov(tracking_errors(pose, ref), GAINS.k_y))
    V = np.array(V)
    assert np.all(np.diff(V, axis=0) <= 1e-7)  # O(dt^2) zero-order-hold slack
    assert np.all(V[-1] < 1e-3 * V[0] + 1e-9)
    assert np.all(np.abs(tracking_errors(pose, ref)) < 2e-2)


def test_tracking_a_sampled_trajectory_with_limits():
    traj = _circle_trajectory()
    pose = np.array([2.5, -0.5, 0.0])
    dt = 0.01
    from control.unicycle import UnicycleLimits

    lim = UnicycleLimits(v_max=1.0, omega_max=1.5)
    for k in range(int(40 / dt)):
        v, w = track(traj, k * dt, pose, GAINS, lim)
        assert abs(v) <= lim.v_max and abs(w) <= lim.omega_max
        pose = step(pose, v, w, dt)
    pose_r, _, _ = traj.at(40.0)
    assert np.hypot(*(pose[:2] - pose_r[:2])) < 0.02
    assert abs(wrap_angle(pose[2] - pose_r[2])) < 0.02


def test_trajectory_interpolation_and_ends():
    t = np.array([0.0, 1.0, 2.0])
    traj = Trajectory(t=t, x=[0, 1, 2], y=[0, 0, 0], theta=[3.0, -3.0, -2.9], v=[1, 1, 1], omega=[0, 0, 0])
    pose, v, w = traj.at([-1.0, 0.5, 2.0, 5.0])
    assert np.allclose(pose[:, 0], [0.0, 0.5, 2.0, 2.0])
    assert np.allclose(v, [0.0, 1.0, 1.0, 0.0]) and np.allclose(w, 0.0)
    # heading interpolated the short way round pi, not through 0
    assert np.cos(pose[1, 2]) < -0.98
    assert traj.duration == 2.0 and traj.poses.shape == (3, 3)
    with pytest.raises(ValueError):
        Trajectory(t=[0, 0], x=[0, 0], y=[0, 0], theta=[0, 0], v=[0, 0], omega=[0, 0])


def test_knots_keep_a_piecewise_linear_reference_as_it_is():
    """Turn in place, wait, drive: from its 401 samples the knots are a handful, and the reference is the same
    between them and between the samples."""
    t = np.arange(401) * 0.1
    theta = np.clip(t, 0, 1.0) * 1.5  # turns at 1.5 rad/s for 1 s
    s = np.clip(t - 2.0, 0, None) * 0.8  # waits 1 s, then drives at 0.8 m/s
    x, y = 1.0 + s * np.cos(1.5), 2.0 + s * np.sin(1.5)
    v = np.where(t >= 2.0, 0.8, 0.0)
    omega = np.where(t < 1.0, 1.5, 0.0)
    reference = Trajectory(t, x, y, theta, v, omega)
    knots = reference.knots()
    assert len(knots.t) <= 8 and knots.t[0] == t[0] and knots.t[-1] == t[-1]
    q = np.linspace(-1.0, 41.0, 2001)
    for a, b in zip(reference.at(q), knots.at(q)):
        np.testing.assert_allclose(a, b, atol=1e-9)
