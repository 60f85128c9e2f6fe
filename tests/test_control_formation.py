"""Formation slots (geometry, orientation with the leader) and hierarchical target allocation
(one robot per slot, one slot per robot, rank respected, equal to the serial dictatorship)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from control.formation import (
    allocate,
    allocate_serial,
    formation_error,
    offsets,
    robots_of_slots,
    slot_distances,
    slot_to_robot,
    slots,
)


@pytest.mark.parametrize("theta", [0.0, 0.7, -2.5, np.pi])
def test_triangle_is_equilateral_behind_the_leader(theta):
    leader = np.array([3.0, -1.0, theta])
    s = slots(leader, "triangle", 2, spacing=1.5)
    pts = np.vstack([leader[:2], s[:, :2]])
    sides = np.linalg.norm(pts - np.roll(pts, 1, axis=0), axis=1)
    np.testing.assert_allclose(sides, 1.5)
    np.testing.assert_allclose(s[:, 2], theta)
    heading = np.array([np.cos(theta), np.sin(theta)])
    rel = s[:, :2] - leader[:2]
    np.testing.assert_allclose(
        rel @ heading, -1.5 * np.sqrt(3) / 2
    )  # both behind, at the same depth
    left = np.array([-heading[1], heading[0]])
    np.testing.assert_allclose(np.sort(rel @ left), [-0.75, 0.75])  # one on each side


def test_larger_triangle_is_a_triangular_lattice():
    o = offsets("triangle", 9, 2.0)
    pts = np.vstack([[0, 0], o])
    d = np.linalg.norm(pts[:, None] - pts[None], axis=-1)
    np.fill_diagonal(d, np.inf)
    np.testing.assert_allclose(
        d.min(1), 2.0
    )  # every point has a neighbour at the spacing, none closer
    assert len(np.unique(np.round(pts, 9), axis=0)) == 10


@pytest.mark.parametrize("theta", [0.0, 1.2])
def test_line_and_column(theta):
    leader = np.array([0.0, 0.0, theta])
    heading = np.array([np.cos(theta), np.sin(theta)])
    line = slots(leader, "line", 4, spacing=2.0)[:, :2]
    np.testing.assert_allclose(line @ heading, 0.0, atol=1e-12)  # abreast
    np.testing.assert_allclose(
        np.sort(np.abs(line @ np.array([-heading[1], heading[0]]))), [2, 2, 4, 4]
    )
    col = slots(leader, "column", 3, spacing=2.0)[:, :2]
    np.testing.assert_allclose(col @ heading, [-2, -4, -6])  # in file behind
    np.testing.assert_allclose(
        np.abs(col @ np.array([-heading[1], heading[0]])), 0.0, atol=1e-12
    )


def test_slots_are_vectorised_over_leaders():
    leaders = np.random.default_rng(0).uniform(-5, 5, (7, 3))
    batch = slots(leaders, "triangle", 5, 1.0)
    assert batch.shape == (7, 5, 3)
    for k in range(7):
        np.testing.assert_allclose(batch[k], slots(leaders[k], "triangle", 5, 1.0))


def test_unknown_shape():
    with pytest.raises(ValueError, match="triangle"):
        offsets("star", 3, 1.0)  # type: ignore[arg-type]


def test_contested_slot_goes_to_the_higher_rank_and_the_loser_reclaims():
    # Both robots are nearest to slot 0; robot 1 has the better rank (0 = top).
    D = np.array([[1.0, 5.0, 9.0], [2.0, 3.0, 9.0]])
    slot_of = allocate(D, ranks=[1, 0])
    assert slot_of.tolist() == [1, 0]
    assert slot_to_robot(D, ranks=[1, 0]).tolist() == [1, 0, -1]


@settings(max_examples=300, deadline=None)
@given(st.integers(1, 7), st.integers(1, 7), st.integers(0, 2**31 - 1))
def test_allocation_properties(n_robots, n_slots, seed):
    rng = np.random.default_rng(seed)
    D = rng.uniform(0, 10, (n_robots, n_slots))
    ranks = rng.permutation(n_robots)
    slot_of = allocate(D, ranks)
    given_slots = slot_of[slot_of >= 0]
    assert len(np.unique(given_slots)) == len(
        given_slots
    )  # a slot to at most one robot
    assert len(given_slots) == min(
        n_robots, n_slots
    )  # nobody left out while a slot is free
    # Rank respected: a robot that prefers another robot's slot is always outranked by that robot.
    robot_of = robots_of_slots(slot_of, n_slots)
    for r in range(n_robots):
        mine = D[r, slot_of[r]] if slot_of[r] >= 0 else np.inf
        for s in np.flatnonzero(D[r] < mine):
            assert robot_of[s] >= 0 and ranks[robot_of[s]] < ranks[r]
    np.testing.assert_array_equal(slot_of, allocate_serial(D, ranks))


def test_formation_error():
    leader = np.array([0.0, 0.0, 0.0])
    s = slots(leader, "triangle", 2, 1.0)
    robots = s[::-1, :2] + np.array([[0.1, 0.0], [0.0, 0.0]])
    slot_of = allocate(slot_distances(robots, s))
    np.testing.assert_array_equal(slot_of, [1, 0])
    np.testing.assert_allclose(
        formation_error(robots, s, slot_of), [0.1, 0.0], atol=1e-12
    )
    assert np.isnan(formation_error(robots, s, np.array([-1, 0]))[0])
