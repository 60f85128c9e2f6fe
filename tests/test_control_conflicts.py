"""Supervisor conflict resolution: the first request keeps v_max, later ones are slowed, delayed
or refused, and the granted trajectories have no remaining conflict (independent brute-force
check at a finer time step); the spatial-hash neighbour search equals brute force."""

from __future__ import annotations

import numpy as np
import pytest

from control.conflicts import (
    SAFETY_RADIUS,
    authorise,
    brute_force_pairs,
    detect_conflicts,
    neighbour_pairs,
    parked_on,
    resolve,
)
from control.planning import time_parameterise
from control.tracking import Trajectory

LIMIT = 2 * SAFETY_RADIUS  # two safety discs of 0.7 m intersect below 1.4 m


def min_separation(a: Trajectory, b: Trajectory, dt: float = 1e-3) -> float:
    """Independent check: both robots sampled with Trajectory.at every ``dt`` until both have stopped."""
    t = np.arange(0.0, max(a.t[-1], b.t[-1]) + dt, dt)
    pa, pb = a.at(t)[0][:, :2], b.at(t)[0][:, :2]
    return float(np.linalg.norm(pa - pb, axis=1).min())


def thesis_paths() -> list[np.ndarray]:
    """Three robots (red, blue, green) whose paths cross where they would meet at 20 m/s."""
    red = np.array([[0.0, 0.0], [30.0, 0.0], [60.0, 10.0]])
    blue = np.array([[25.0, -30.0], [30.0, 0.0], [28.0, 25.0]])
    green = np.array([[5.0, 25.0], [45.0, 5.0], [52.0, -20.0]])
    return [red, blue, green]


def test_thesis_example_first_keeps_vmax_the_others_are_slowed():
    res = resolve(thesis_paths(), v_max=20.0)
    speeds = res.speeds
    assert speeds[0] == 20.0 and res.grants[0].status == "granted"
    assert all(g.status == "slowed" for g in res.grants[1:])
    assert np.all((0 < speeds[1:]) & (speeds[1:] < 20.0))
    assert speeds[1] != pytest.approx(speeds[2], abs=0.1)
    # Both later paths conflicted at v_max (the thesis' yellow zones) ...
    assert all(len(g.conflicts) > 0 for g in res.grants[1:])
    # ... and none is left.
    trs = [g.trajectory for g in res.grants]
    for i in range(3):
        for j in range(i + 1, 3):
            assert min_separation(trs[i], trs[j]) >= LIMIT - 1e-9
    assert detect_conflicts(trs) == []


def test_conflict_free_requests_all_keep_their_speed():
    paths = [np.array([[0.0, 3.0 * k], [10.0, 3.0 * k]]) for k in range(4)]
    res = resolve(paths, v_max=[1.0, 2.0, 3.0, 4.0])
    np.testing.assert_allclose(res.speeds, [1, 2, 3, 4])
    assert res.conflicts == []


def test_parked_robot_on_the_path_gets_the_later_request_refused():
    a = np.array([[5.0, -5.0], [5.0, 0.0]])  # parks on b's path
    b = np.array([[0.0, 0.0], [10.0, 0.0]])
    res = resolve([a, b], v_max=1.0)
    assert res.grants[1].status == "refused" and res.grants[1].speed == 0.0
    np.testing.assert_allclose(
        res.grants[1].trajectory.poses[:, :2], [[0.0, 0.0]]
    )  # stays at its start


def test_head_on_until_the_other_turns_away_is_a_delay():
    a = np.array(
        [[10.0, 0.0], [2.0, 0.0], [2.0, 10.0]]
    )  # comes head-on, turns away 2 m before b's start
    b = np.array([[0.0, 0.0], [10.0, 0.0]])
    res = resolve([a, b], v_max=[1.0, 20.0])
    g = res.grants[1]
    assert g.status == "delayed" and g.delay > 8.0 and g.speed > 0
    assert min_separation(res.grants[0].trajectory, g.trajectory) >= LIMIT - 1e-9


def test_random_requests_leave_no_conflict():
    rng = np.random.default_rng(7)
    n = 25
    starts = rng.uniform(0, 40, (n, 2))
    paths = [
        np.vstack([s, s + rng.uniform(-8, 8, 2), s + rng.uniform(-12, 12, 2)])
        for s in starts
    ]
    v_max = rng.uniform(1.0, 3.0, n)
    res = resolve(paths, v_max)
    assert res.grants[0].speed == v_max[0]
    trs = [g.trajectory for g in res.grants]
    refused = {g.robot for g in res.grants if g.status == "refused"}
    assert len(refused) < n // 3
    for i in range(n):
        for j in range(i + 1, n):
            if j in refused:
                continue  # a refused robot stays at its start: earlier grants were not planned around it
            assert min_separation(trs[i], trs[j], dt=5e-3) >= LIMIT - 1e-9, (i, j)
    for g in res.grants:
        if g.status != "refused":
            assert 0 < g.speed <= v_max[g.robot]


def test_time_parameterisation_is_at_the_granted_speed():
    res = resolve(thesis_paths(), v_max=20.0)
    for g, p in zip(res.grants, thesis_paths()):
        tr = g.trajectory
        length = np.linalg.norm(np.diff(p, axis=0), axis=1).sum()
        assert tr.t[0] == pytest.approx(g.delay)
        assert tr.duration == pytest.approx(length / g.speed, rel=1e-9)


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("radius", [0.3, 1.4, 4.0])
def test_neighbour_search_equals_brute_force(seed, radius):
    rng = np.random.default_rng(seed)
    n, T = 60, 40
    # Random walks, some of them crowded around the same place.
    P = np.cumsum(rng.normal(0, 0.5, (n, T, 2)), axis=1) + rng.uniform(
        -15, 15, (n, 1, 2)
    ) * (rng.random((n, 1, 1)) < 0.7)
    np.testing.assert_array_equal(
        neighbour_pairs(P, radius), brute_force_pairs(P, radius)
    )


def test_detect_conflicts_finds_the_brute_force_pairs():
    rng = np.random.default_rng(3)
    trs = [
        time_parameterise(rng.uniform(0, 12, (3, 2)), rng.uniform(0.5, 2.0))
        for _ in range(30)
    ]
    found = {(c.i, c.j) for c in detect_conflicts(trs)}
    expected = {
        (i, j)
        for i in range(30)
        for j in range(i + 1, 30)
        if min_separation(trs[i], trs[j], dt=0.01) < LIMIT - 0.02
    }
    assert expected <= found
    for c in detect_conflicts(trs):
        assert c.min_distance < LIMIT and c.t_start <= c.t_min <= c.t_end


def test_hundreds_of_robots_are_all_answered():
    # How fast is bench/supervision.py's business (a timed assertion fails on a loaded machine, not a slow one).
    rng = np.random.default_rng(0)
    n = 300
    starts = rng.uniform(0, 300, (n, 2))
    paths = [np.vstack([s, s + rng.uniform(-15, 15, 2)]) for s in starts]
    res = resolve(paths, v_max=2.0)
    assert [g.robot for g in res.grants] == list(range(n))
    assert all(g.status in {"granted", "slowed", "delayed", "refused"} for g in res.grants)


def _shifted(tr: Trajectory, by: float) -> Trajectory:
    return Trajectory(tr.t + by, tr.x, tr.y, tr.theta, tr.v, tr.omega)


def test_authorise_on_line_gives_fifo_s_answer_for_the_last_request():
    paths = thesis_paths()
    batch = resolve(paths, 20.0)
    granted = [g.trajectory for g in batch.grants[:2]]
    last = authorise(paths[2], 20.0, granted, dt=0.05 * SAFETY_RADIUS / 20.0)
    assert last.status == batch.grants[2].status
    assert last.speed == pytest.approx(batch.grants[2].speed, rel=1e-6)
    assert all(min_separation(last.trajectory, g) >= LIMIT for g in granted)


def test_authorise_later_in_time_sees_where_the_granted_robots_are_now():
    # Red was granted 1 s ago (its trajectory began at t = -1 in the frame of the new request):
    # it is 20 m down its path, past the crossing, so blue is free to go at full speed now...
    red, blue, _ = thesis_paths()
    red_then = _shifted(time_parameterise(red, 20.0), -1.0)
    now = authorise(blue, 20.0, [red_then])
    assert now.status == "granted" and now.speed == 20.0
    # ... whereas had it been granted at the same instant, blue would have to slow down.
    assert authorise(blue, 20.0, [time_parameterise(red, 20.0)]).status in {"slowed", "delayed"}


def test_authorise_against_robots_that_arrived_long_ago_treats_them_as_parked():
    parked = _shifted(time_parameterise(np.array([[0.0, 0.0], [10.0, 0.0]]), 1.0), -100.0)  # at (10, 0)
    through = np.array([[5.0, -5.0], [10.0, 0.0], [15.0, 5.0]])
    assert authorise(through, 1.0, [parked]).status == "refused"
    clear = np.array([[5.0, -5.0], [15.0, -5.0]])
    assert authorise(clear, 1.0, [parked]).status == "granted"


def test_parked_on_finds_the_robots_that_will_stand_on_the_path_for_good():
    goal_on_path = time_parameterise(np.array([[0.0, 5.0], [10.0, 1.0]]), 1.0)  # ends 1 m from the path
    goal_aside = time_parameterise(np.array([[0.0, 9.0], [10.0, 9.0]]), 1.0)  # ends 9 m away
    passing = time_parameterise(np.array([[5.0, -5.0], [5.0, 5.0], [5.0, 9.0]]), 1.0)  # crosses, ends 4 m away
    path = np.array([[0.0, 0.0], [20.0, 0.0]])
    assert parked_on(path, [goal_on_path, goal_aside, passing]) == [0]
    assert parked_on(path, []) == []
    # Exact distance to the segments, not to the vertices: the end (10, 1) is 1 m from (10, 0), mid-segment.
    assert parked_on(path, [goal_on_path], safety_radius=0.45) == []


def test_parked_on_covers_the_certification_margin_of_authorise():
    # Parked 1.42 m from the path: beyond 2r = 1.4, but inside the margin authorise certifies with, so
    # every timing would fail; parked_on must say so (else the request is refused with no reason).
    parked = time_parameterise(np.array([[0.0, 9.0], [10.0, 1.42]]), 1.0)
    path = np.array([[0.0, 0.0], [20.0, 0.0]])
    assert parked_on(path, [parked]) == [0]
    assert authorise(path, 1.0, [_shifted(parked, -100.0)]).status == "refused"


def test_a_robot_already_too_close_to_a_parked_one_may_move_away_but_not_closer():
    # Parked at (10, 0) for good; the requester ends its avoidance 1 m from it (inside 2r = 1.4 m).
    parked = _shifted(time_parameterise(np.array([[0.0, 0.0], [10.0, 0.0]]), 1.0), -100.0)
    away = np.array([[11.0, 0.0], [13.0, 0.0], [16.0, 3.0]])
    closer = np.array([[11.0, 0.0], [10.5, -0.6], [8.0, -5.0]])  # brushes past it at 0.6 m
    grant = authorise(away, 1.0, [parked])
    assert grant.status == "granted" and grant.speed == 1.0
    assert authorise(closer, 1.0, [parked]).status == "refused"
    assert parked_on(away, [parked]) == [] and parked_on(closer, [parked]) == [0]
    # Only against parked robots: one still on its way to a place near the start is avoided by 2r.
    coming = time_parameterise(np.array([[20.0, 0.0], [12.0, 0.0]]), 1.0)  # arrives at t = 8, 1 m from the start
    early = authorise(np.array([[11.0, 0.0], [11.0, 10.0]]), 1.0, [coming])
    assert early.status in {"granted", "slowed"}  # it leaves before the other comes
    assert min_separation(early.trajectory, coming) >= LIMIT - 1e-9


def test_the_on_line_supervisor_never_grants_a_crawl():
    from control.conflicts import _largest_free_speed

    class OnlyACrawlIsFree:  # the situation seen in a crowd: at every start only a few cm/s get through
        length = 36.0

        def free(self, speed, delay, threshold):
            return speed <= 0.06

    crawl = _largest_free_speed(OnlyACrawlIsFree(), 1.0, [0.0, 13.5, 27.0], 20, 1e-3, 1.4)
    assert crawl is not None and crawl[0] < 0.07  # the thesis' rule alone: a ten-minute trajectory
    assert _largest_free_speed(OnlyACrawlIsFree(), 1.0, [0.0, 13.5, 27.0], 20, 1e-3, 1.4, min_speed=0.25) is None


def test_a_robot_leaving_a_parked_one_may_wiggle_a_little_closer_first():
    from control.conflicts import LEAVING_SLACK

    parked = _shifted(time_parameterise(np.array([[0.0, 0.0], [10.0, 0.0]]), 1.0), -100.0)  # at (10, 0)
    wiggle = np.array([[11.0, 0.0], [10.95, -0.2], [11.0, -3.0]])  # 0.98 m at its nearest, then away
    assert 1.0 - LEAVING_SLACK < 0.98
    assert authorise(wiggle, 1.0, [parked]).status == "granted" and parked_on(wiggle, [parked]) == []
