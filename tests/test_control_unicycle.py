"""Properties of the unicycle model: exact step vs fine Euler, limits, wrapping."""

import math

import numpy as np

from control.unicycle import UnicycleLimits, bearing, clip_inputs, step, wrap_angle


def _euler(pose, v, omega, dt, n=20000):
    p = np.array(pose, dtype=float)
    h = dt / n
    for _ in range(n):
        p = p + h * np.stack([v * np.cos(p[..., 2]), v * np.sin(p[..., 2]), omega * np.ones_like(p[..., 2])], -1)
    p[..., 2] = wrap_angle(p[..., 2])
    return p


def test_exact_step_matches_fine_euler():
    rng = np.random.default_rng(0)
    pose = rng.uniform(-3, 3, (16, 3))
    v = rng.uniform(-2, 2, 16)
    omega = rng.uniform(-3, 3, 16)
    exact = step(pose, v, omega, 0.7)
    approx = _euler(pose, v, omega, 0.7)
    assert np.allclose(exact[:, :2], approx[:, :2], atol=1e-3)
    assert np.allclose(wrap_angle(exact[:, 2] - approx[:, 2]), 0.0, atol=1e-9)


def test_straight_line_limit_has_no_blow_up():
    pose = np.array([[1.0, 2.0, 0.3]] * 4)
    omega = np.array([0.0, 1e-12, -1e-9, 1e-7])
    out = step(pose, 1.5, omega, 2.0)
    assert np.all(np.isfinite(out))
    line = pose[:, :2] + 3.0 * np.array([np.cos(0.3), np.sin(0.3)])
    assert np.allclose(out[:, :2], line, atol=1e-6)


def test_continuity_across_small_angle_threshold():
    omegas = np.array([0.9e-6, 1.1e-6]) * 2.0  # omega dt / 2 on both sides of the threshold
    out = step(np.zeros((2, 3)), 1.0, omegas, 1.0)
    arc = np.stack([np.sin(omegas) / omegas, (1 - np.cos(omegas)) / omegas], -1)
    assert np.allclose(out[:, :2], arc, atol=1e-9)


def test_inputs_are_clipped_to_bounds():
    lim = UnicycleLimits(v_max=0.5, omega_max=1.0)
    v, w = lim.clip([2.0, -3.0, 0.1], [-5.0, 0.5, 9.0])
    assert np.all(np.abs(v) <= 0.5) and np.all(np.abs(w) <= 1.0)
    out = step(np.zeros(3), 10.0, 10.0, 1.0, v_max=0.5, omega_max=1.0)
    assert np.allclose(out, step(np.zeros(3), 0.5, 1.0, 1.0))
    # distance travelled never exceeds v_max dt
    assert np.hypot(out[0], out[1]) <= 0.5 + 1e-12
    v2, w2 = clip_inputs(3.0, -4.0)
    assert v2 == 3.0 and w2 == -4.0


def test_wrap_angle_range_and_broadcasting():
    a = np.linspace(-20, 20, 1001)
    w = wrap_angle(a)
    assert np.all(w > -np.pi) and np.all(w <= np.pi)
    assert np.allclose(np.sin(w), np.sin(a)) and np.allclose(np.cos(w), np.cos(a))
    assert wrap_angle(-np.pi) == np.pi
    out = step(np.zeros((2, 5, 3)), np.ones(5), 0.2, 0.1)
    assert out.shape == (2, 5, 3)


def test_wrap_angle_of_a_float_is_a_float_equal_to_the_array_form():
    a = np.concatenate((np.linspace(-20, 20, 1001), [-np.pi, np.pi, 0.0, 3 * np.pi, -3 * np.pi]))
    scalar = [wrap_angle(float(x)) for x in a]
    assert all(type(s) is float for s in scalar)
    assert scalar == wrap_angle(a).tolist()


def test_bearing_is_in_the_robot_frame_and_wrapped():
    assert bearing(0.0, 0.0, 0.0, 1.0, 0.0) == 0.0  # straight ahead
    assert math.isclose(bearing(0.0, 0.0, 0.0, 0.0, 1.0), math.pi / 2)  # to the left
    assert math.isclose(bearing(1.0, 1.0, math.pi / 2, 2.0, 1.0), -math.pi / 2)  # facing +y: +x is to the right
    b = bearing(0.0, 0.0, 3.0, -1.0, -0.2)  # behind and a little to the right: wraps, stays in (-pi, pi]
    assert -math.pi < b <= math.pi and math.isclose(b, wrap_angle(math.atan2(-0.2, -1.0) - 3.0))
