"""Planning: collision-free with clearance (dense check on the true geometry), reaches the goal,
escapes U traps and mazes where the plain potential field reports a local minimum, clear
failures when no path exists, and a time parameterisation that respects v_max."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from bench.planner import maze, random_discs, u_trap
from control.geometry import (
    Circle,
    Polygon,
    inside_polygon,
    path_clearance,
    segment_clearance,
    signed_distance,
    wall,
)
from control.grid import astar, descend, navigation_function, occupancy_grid
from control.planning import (
    NoPath,
    plan,
    plan_astar,
    plan_navigation_function,
    plan_potential_field,
    time_parameterise,
)

R, C = 0.2, 0.1


def dense_min_distance(path: np.ndarray, obstacles, step: float = 0.01) -> float:
    """Independent check: sample every polyline segment every ``step`` m, signed distance of the samples."""
    p = np.asarray(path)[:, :2]
    pts = [p[:1]]
    for a, b in itertools.pairwise(p):
        n = max(2, int(np.ceil(np.linalg.norm(b - a) / step)) + 1)
        pts.append(a + np.linspace(0, 1, n)[:, None] * (b - a))
    return float(signed_distance(np.concatenate(pts), obstacles).min())


def assert_valid(result, start, goal, obstacles) -> None:
    assert result.ok, result.reason
    path = result.path
    np.testing.assert_allclose(path[0, :2], np.asarray(start)[:2])
    np.testing.assert_allclose(path[-1, :2], np.asarray(goal)[:2])
    assert dense_min_distance(path, obstacles) >= R + C - 1e-9


# ------------------------------------------------------------------ geometry


def test_exact_segment_clearance_matches_dense_sampling():
    rng = np.random.default_rng(3)
    obstacles = [
        Circle(2, 2, 1),
        Polygon([[5, 0], [7, 1], [6, 3]]),
        wall(0, 5, 8, 6),
        wall(1, -2, 3, -1, 0.3),
    ]
    a, b = rng.uniform(-2, 9, (200, 2)), rng.uniform(-2, 9, (200, 2))
    exact = segment_clearance(a, b, obstacles)
    u = np.linspace(0, 1, 2001)[:, None, None]
    dense = signed_distance(a + u * (b - a), obstacles).min(0)
    # Where the segment stays outside, exact is the true minimum (never above the sampled one);
    # where it touches an obstacle, exact says so (<= 0).
    outside = exact > 0
    assert np.all(exact[outside] <= dense[outside] + 1e-9)
    np.testing.assert_allclose(exact[outside], dense[outside], atol=6e-3)
    assert np.all(dense[~outside] <= 6e-3)
    assert np.all(exact[dense <= 0] <= 0)
    assert 20 < np.count_nonzero(outside) < 180  # both cases are exercised


# ------------------------------------------------------------------ plain potential field


def test_potential_field_reaches_goal_in_open_space():
    obstacles = [Circle(5, 5.3, 1.0)]
    r = plan_potential_field((1, 5, 0), (10, 5, 0), obstacles, R, C)
    assert_valid(r, (1, 5), (10, 5), obstacles)


def test_potential_field_reports_local_minimum_in_u_trap():
    _, obstacles, start, goal, _ = u_trap(np.random.default_rng(0), 12.0)
    r = plan_potential_field(start, goal, obstacles, R, C)
    assert not r.ok
    assert r.reason.startswith("local minimum")
    assert np.linalg.norm(r.path[-1, :2] - goal[:2]) > 1.0


def test_potential_field_reports_local_minimum_in_maze():
    _, obstacles, start, goal, bounds = maze(np.random.default_rng(4), 8.0)
    assert plan_navigation_function(start, goal, obstacles, R, C, bounds=bounds).ok
    r = plan_potential_field(start, goal, obstacles, R, C)
    assert not r.ok and r.reason.startswith("local minimum")


def test_potential_field_never_loops_forever():
    r = plan_potential_field((0, 0), (100, 0), [], R, C, step=0.01, max_iterations=100)
    assert not r.ok and r.reason.startswith("iteration limit") and r.iterations == 100


# ------------------------------------------------------------------ navigation function


def test_navigation_function_has_no_local_minimum():
    _, obstacles, _, goal, bounds = maze(np.random.default_rng(1), 8.0)
    grid = occupancy_grid(obstacles, bounds, 0.1, R + C)
    D = navigation_function(grid, grid.cell_of(goal))
    finite = np.isfinite(D)
    pad = np.pad(D, 1, constant_values=np.inf)
    rows, cols = D.shape
    neigh = np.stack(
        [
            pad[1 + di : 1 + di + rows, 1 + dj : 1 + dj + cols]
            for di in (-1, 0, 1)
            for dj in (-1, 0, 1)
            if di or dj
        ]
    ).min(0)
    is_min = finite & (neigh >= D)
    assert np.count_nonzero(is_min) == 1 and is_min[grid.cell_of(goal)]


@pytest.mark.parametrize("maker", [u_trap, maze, random_discs])
@pytest.mark.parametrize("seed", [0, 1])
def test_navigation_function_plans_are_clear_and_reach_goal(maker, seed):
    _, obstacles, start, goal, bounds = maker(np.random.default_rng(seed), 10.0)
    r = plan_navigation_function(start, goal, obstacles, R, C, bounds=bounds)
    assert_valid(r, start, goal, obstacles)
    # Where the thesis' planner gets trapped, this one does not.
    if maker is u_trap:
        assert plan_potential_field(start, goal, obstacles, R, C).reason.startswith(
            "local minimum"
        )


@pytest.mark.parametrize("maker", [u_trap, maze])
def test_length_close_to_astar(maker):
    _, obstacles, start, goal, bounds = maker(np.random.default_rng(2), 10.0)
    nf = plan_navigation_function(start, goal, obstacles, R, C, bounds=bounds)
    a = plan_astar(start, goal, obstacles, R, C, bounds=bounds)
    assert a.ok and nf.ok
    assert nf.length <= 1.1 * a.length
    assert (
        dense_min_distance(a.path, obstacles) >= R + C - 1e-9
    )  # the raw grid path is safe too


def test_obstacle_weight_keeps_more_clearance_and_stays_valid():
    _, obstacles, start, goal, bounds = u_trap(np.random.default_rng(0), 10.0)
    plain = plan_navigation_function(
        start, goal, obstacles, R, C, bounds=bounds, smooth=False
    )
    weighted = plan_navigation_function(
        start, goal, obstacles, R, C, bounds=bounds, smooth=False, obstacle_weight=5.0
    )
    assert_valid(weighted, start, goal, obstacles)
    mean_gap = lambda p: signed_distance(p[:, :2], obstacles).mean()
    assert mean_gap(weighted.path) > mean_gap(plain.path)


def test_poses_carry_start_and_goal_headings():
    r = plan_navigation_function((1, 1, 0.3), (6, 4, -2.0), [Circle(3.5, 2.5, 0.8)], R, C)
    assert (
        r.ok
        and r.path[0, 2] == pytest.approx(0.3)
        and r.path[-1, 2] == pytest.approx(-2.0)
    )


# ------------------------------------------------------------------ no path


def enclosed_goal():
    box = [
        wall(8, 0, 8, 10, 0.2),
        wall(8, 10, 12, 10, 0.2),
        wall(12, 10, 12, 0, 0.2),
        wall(12, 0, 8, 0, 0.2),
    ]
    return (1, 5, 0), (10, 5, 0), box


def test_no_path_is_a_clear_failure_never_a_partial_success():
    start, goal, box = enclosed_goal()
    for planner in (plan_navigation_function, plan_astar):
        r = planner(start, goal, box, R, C)
        assert not r.ok and "not reachable" in r.reason
        assert len(r.path) == 0
    with pytest.raises(NoPath, match="not reachable"):
        plan(start, goal, box, R, v_max=1.0, clearance=C)


def test_gap_narrower_than_robot_is_no_path():
    # Two walls leave a 0.4 m gap: too narrow for a 0.2 m robot keeping 0.1 m.
    walls = [
        wall(5, -10, 5, -0.2, 0.1),
        wall(5, 0.2, 5, 10, 0.1),
        wall(-1, -10, -1, 10),
        wall(11, -10, 11, 10),
    ]
    with pytest.raises(NoPath):
        plan((2, 0), (8, 0), walls, R, v_max=1.0, clearance=C, bounds=(-1, -10, 11, 10))


def test_start_or_goal_inside_clearance():
    with pytest.raises(NoPath, match="goal"):
        plan((0, 0), (5, 0), [Circle(5, 0.2, 0.1)], R, v_max=1.0, clearance=C)
    r = plan_potential_field((0, 0), (5, 0), [Circle(0, 0.25, 0.1)], R, C)
    assert not r.ok and "start" in r.reason


def test_astar_on_grid_is_optimal_in_open_space():
    grid = occupancy_grid([], (0, 0, 5, 5), 0.5, 0.0)
    cells = astar(grid, (0, 0), (3, 7))
    steps = np.linalg.norm(np.diff(cells, axis=0), axis=1)
    assert steps.sum() == pytest.approx(3 * np.sqrt(2) + 4)


# ------------------------------------------------------------------ time parameterisation


@pytest.mark.parametrize(("a_max", "omega_max"), [(None, None), (0.5, 1.0)])
def test_time_parameterisation_respects_limits(a_max, omega_max):
    _, obstacles, start, goal, bounds = u_trap(np.random.default_rng(0), 10.0)
    path = plan_navigation_function(
        start, goal, obstacles, R, C, bounds=bounds
    ).unwrap()
    v_max = 1.5
    tr = time_parameterise(path, v_max, a_max=a_max, omega_max=omega_max)
    assert np.all(np.diff(tr.t) > 0)
    assert np.all(tr.v <= v_max + 1e-12) and np.all(tr.v >= 0)
    # Actual speed between samples never exceeds v_max; the samples follow the path.
    dist = np.hypot(np.diff(tr.x), np.diff(tr.y))
    assert np.all(dist / np.diff(tr.t) <= v_max + 1e-9)
    assert dist.sum() == pytest.approx(
        np.linalg.norm(np.diff(path[:, :2], axis=0), axis=1).sum()
    )
    # Interpolated positions stay on the path, hence keep its clearance.
    pose, _, _ = tr.at(np.linspace(tr.t[0], tr.t[-1], 3000))
    assert dense_min_distance(pose, obstacles) >= R + C - 1e-9
    if a_max is not None:
        assert tr.v[0] == 0 and tr.v[-1] == 0
        dv2 = np.diff(tr.v**2) / (2 * np.diff(np.concatenate([[0], np.cumsum(dist)])))
        assert np.all(np.abs(dv2) <= a_max + 1e-9)
    else:
        assert tr.duration == pytest.approx(dist.sum() / v_max)


def test_plan_returns_trajectory_in_clearance():
    _, obstacles, start, goal, bounds = maze(np.random.default_rng(4), 8.0)
    tr = plan(start, goal, obstacles, R, v_max=2.0, clearance=C, bounds=bounds)
    assert path_clearance(tr.poses, obstacles) >= R + C - 1e-9
    np.testing.assert_allclose(tr.poses[-1, :2], goal[:2])


def test_wavefront_stopped_at_the_start_descends_like_the_full_field():
    _, obstacles, start, goal, bounds = maze(np.random.default_rng(5), 10.0)
    grid = occupancy_grid(obstacles, bounds, 0.1, R + C)
    g, s = grid.cell_of(goal), grid.cell_of(start)
    full = navigation_function(grid, g)
    stopped = navigation_function(grid, g, stop_at=[s])
    assert np.count_nonzero(np.isfinite(stopped)) <= np.count_nonzero(np.isfinite(full))
    np.testing.assert_array_equal(descend(stopped, s), descend(full, s))
    assert stopped[s] == pytest.approx(full[s])


def test_inside_polygon_is_the_even_odd_rule_and_agrees_with_the_signed_distance():
    u_shape = np.array([[0, 0], [3, 0], [3, 3], [2, 3], [2, 1], [1, 1], [1, 3], [0, 3]], dtype=float)
    assert inside_polygon((0.5, 2.0), u_shape) and inside_polygon((2.5, 2.0), u_shape)
    assert not inside_polygon((1.5, 2.0), u_shape)  # in the notch
    assert not inside_polygon((4.0, 1.0), u_shape)
    points = np.random.default_rng(3).uniform(-1, 4, (200, 2))
    inside = inside_polygon(points, u_shape)
    assert inside.shape == (200,)
    signed = signed_distance(points, [Polygon(u_shape)])
    clear = np.abs(signed) > 1e-9  # on the outline the two may disagree
    assert np.array_equal(inside[clear], signed[clear] < 0)
