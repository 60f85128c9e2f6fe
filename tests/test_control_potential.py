"""Properties of the potential fields: force = -grad U, avoidance, pursuit of a moving target."""

import numpy as np

from control.potential import (
    PotentialParams,
    attractive_force,
    field_command,
    potential,
    pursuit_command,
    repulsive_force,
)
from control.unicycle import UnicycleLimits, step

LIM = UnicycleLimits(v_max=1.0, omega_max=3.0)


def test_force_is_minus_gradient_of_potential():
    prm = PotentialParams(k_att=0.7, eta=0.3, rho_0=1.5)
    goal, centres, radii = np.array([4.0, 1.0]), np.array([[1.0, 0.5], [2.0, -1.0]]), np.array([0.4, 0.3])
    rng = np.random.default_rng(2)
    p = rng.uniform(-1, 4, (50, 2))
    p = p[np.all(np.linalg.norm(p[:, None] - centres, axis=-1) - radii > 0.2, axis=1)]
    f = attractive_force(p, goal, prm.k_att) + repulsive_force(p, centres, radii, prm.eta, prm.rho_0)
    h = 1e-6

    def u(q):
        return potential(q, goal, centres, radii, prm)

    grad = np.stack([(u(p + h * e) - u(p - h * e)) / (2 * h)
                     for e in np.eye(2)], -1)
    assert np.allclose(f, -grad, atol=1e-4)
    assert np.all(repulsive_force(np.array([[9.0, 9.0]]), centres, radii, prm.eta, prm.rho_0) == 0.0)


def test_field_avoids_offset_disc_and_reaches_goal():
    centres, radii = np.array([[2.5, 0.3]]), np.array([0.5])
    pose, goal = np.array([0.0, 0.0, 0.0]), np.array([5.0, 0.0])
    clearance = np.inf
    for _ in range(3000):
        v, w = field_command(pose, goal, centres, radii, LIM)
        assert abs(v) <= LIM.v_max and abs(w) <= LIM.omega_max
        pose = step(pose, v, w, 0.01)
        clearance = min(clearance, np.hypot(*(pose[:2] - centres[0])) - radii[0])
    assert clearance > 0.1 and np.hypot(*(pose[:2] - goal)) < 0.05


def test_pursuit_reaches_moving_target():
    dt, pose = 0.01, np.array([0.0, -2.0, np.pi])
    for k in range(3000):
        t = k * dt
        target = np.array([3.0 * np.cos(0.1 * t), 3.0 * np.sin(0.1 * t)])  # 0.3 m/s on a circle
        velocity = 0.3 * np.array([-np.sin(0.1 * t), np.cos(0.1 * t)])
        v, w = pursuit_command(pose, target, velocity, LIM)
        pose = step(pose, v, w, dt)
    assert np.hypot(*(pose[:2] - target)) < 0.05
