"""Timed paths on the roadmap: clear of people and of each other at every tick, drivable, tracked by Kanayama."""

from __future__ import annotations

import math

import numpy as np
import pytest

from control.tracking import KanayamaGains, track
from control.unicycle import UnicycleLimits, step
from coordination.roadmap import build_roadmap
from coordination.timed import NoTimedPath, plan

DOOR_WALLS = np.array([[5.0, 0.0, 5.0, 4.4], [5.0, 5.6, 5.0, 10.0]])  # a 1.2 m door in a wall at x = 5
TICK, HORIZON, V, W, SEP = 0.1, 60.0, 1.0, 2.0, 0.7
TAU = np.arange(int(round(HORIZON / TICK)) + 1) * TICK


def pacing(a, b, speed, tau=TAU):
    """Someone walking to and fro between ``a`` and ``b`` from ``a`` at ``speed``: centres ``(T + 1, 2)``."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    leg = float(np.hypot(*(b - a)))
    s = (speed * tau) % (2 * leg)
    f = np.where(s <= leg, s, 2 * leg - s) / leg
    return a[None] + f[:, None] * (b - a)[None]


def door_swap(people=None, reach=(), horizon=HORIZON):
    """Two robots each side of the door, each going to the other side's mirror place."""
    starts = np.array([[3.0, 4.5], [3.0, 5.5], [7.0, 4.5], [7.0, 5.5]])
    goals = starts[[2, 3, 0, 1]]
    road, ids = build_roadmap((0, 0, 10, 10), np.zeros((0, 3)), DOOR_WALLS, 0.2, clearance=0.05,
                              separation=SEP + 0.1, terminals=np.vstack([starts, goals]))
    headings = [0.0, 0.0, math.pi, math.pi]
    paths = plan(road, ids[:4].tolist(), ids[4:].tolist(), headings, v_max=V, omega_max=W, separation=SEP,
                 people=people, reach=reach, tick=TICK, horizon=horizon, t0=2.0)
    return paths, starts, goals, headings


def centres(paths):
    """Every robot's centre at every tick of the horizon (at its goal after it arrives): ``(N, T + 1, 2)``."""
    return np.stack([p.poses[np.minimum(np.arange(len(TAU)), len(p.t) - 1), :2] for p in paths])


def test_robots_swap_through_a_door_past_a_person_pacing_before_it_clear_of_her_and_of_each_other():
    walker = pacing((4.0, 3.0), (4.0, 7.0), 0.6)  # to and fro across the door's west side
    paths, starts, goals, _ = door_swap(people=walker[None], reach=[0.85])
    c = centres(paths)
    np.testing.assert_allclose(c[:, 0], starts)
    np.testing.assert_allclose(c[:, -1], goals)
    # At the ticks (what the search checks) and half-way between them (what a robot drives through).
    mid = (c[:, 1:] + c[:, :-1]) / 2
    person_mid = (walker[1:] + walker[:-1]) / 2
    arrivals = [len(p.t) - 1 for p in paths]
    for k in range(len(TAU)):
        moving = [i for i, a in enumerate(arrivals) if k <= a]  # at its goal once there: its give-way's job
        assert np.hypot(*(c[moving, k] - walker[k]).T).min(initial=math.inf) >= 0.85 - 1e-9, k
        gaps = np.hypot(*(c[:, None, k] - c[None, :, k]).transpose(2, 0, 1))
        assert gaps[np.triu_indices(4, 1)].min() >= SEP - 1e-9, k
    for k in range(len(TAU) - 1):
        moving = [i for i, a in enumerate(arrivals) if k < a]
        assert np.hypot(*(mid[moving, k] - person_mid[k]).T).min(initial=math.inf) >= 0.85 - 0.1, k
    assert all(p.t[0] == 2.0 for p in paths)
    # It waited for her: slower than the same swap with nobody walking.
    alone, *_ = door_swap()
    assert max(p.t[-1] for p in paths) > max(p.t[-1] for p in alone)


def test_each_path_is_drivable_and_kanayama_tracks_it_closely():
    paths, starts, _, headings = door_swap(people=pacing((4.0, 3.0), (4.0, 7.0), 0.6)[None], reach=[0.85])
    limits = UnicycleLimits(v_max=V, omega_max=W)
    for path, start, heading in zip(paths, starts, headings):
        assert np.all(path.v <= V + 1e-6) and np.all(np.abs(path.omega) <= W + 1e-6)
        pose = np.array([*start, heading])
        worst = 0.0
        dt = 0.01
        for t in np.arange(path.t[0], path.t[-1] + 1.0, dt):
            v, omega = track(path, t, pose, KanayamaGains(k_x=2.0, k_y=6.0, k_theta=3.0), limits)
            pose = step(pose, v, omega, dt, v_max=V, omega_max=W)
            ref, _, _ = path.at(t + dt)
            worst = max(worst, float(np.hypot(*(pose[:2] - ref[:2]))))
        assert worst < 0.15, worst
        assert np.hypot(*(pose[:2] - path.poses[-1, :2])) < 0.05


def test_without_people_a_lone_robot_turns_then_drives_straight_at_full_speed():
    road, ids = build_roadmap((0, 0, 10, 10), np.zeros((0, 3)), np.zeros((0, 4)), 0.2, separation=0.8,
                              terminals=np.array([[2.0, 2.0], [2.0, 8.0]]))
    (path,) = plan(road, [int(ids[0])], [int(ids[1])], [0.0], v_max=V, omega_max=W, separation=SEP, tick=TICK,
                   horizon=HORIZON)
    turn = (math.pi / 2) / W
    # The roadmap's way from one terminal to the other is not quite straight: a few turns more.
    assert turn + 6.0 <= path.t[-1] <= turn + 6.0 + 0.6
    assert np.all(path.v <= V + 1e-6) and np.isclose(path.v, V).sum() >= 50
    assert path.theta[-1] % (2 * math.pi) == pytest.approx(math.pi / 2, abs=0.3)


def test_a_door_someone_stands_in_for_good_has_no_timed_path_and_says_whose():
    standing = np.broadcast_to([5.0, 5.0], (101, 2))[None]
    with pytest.raises(NoTimedPath) as caught:
        door_swap(people=standing, reach=[0.85], horizon=10.0)
    assert caught.value.index == 0 and "robot 0" in str(caught.value)


def test_people_predicted_for_the_wrong_horizon_are_refused_with_the_shape_expected():
    with pytest.raises(ValueError, match=r"people: expected shape \(P, 601, 2\)"):
        door_swap(people=np.zeros((1, 10, 2)), reach=[0.85])
    with pytest.raises(ValueError, match="reach: one per person"):
        door_swap(people=np.zeros((1, len(TAU), 2)), reach=[])


def test_the_same_input_gives_the_same_paths():
    walker = pacing((4.0, 3.0), (4.0, 7.0), 0.6)[None]
    one, *_ = door_swap(people=walker, reach=[0.85])
    two, *_ = door_swap(people=walker, reach=[0.85])
    assert all(np.array_equal(a.poses, b.poses) and np.array_equal(a.t, b.t) for a, b in zip(one, two))


def test_a_robot_boxed_in_where_another_goes_is_planned_first_on_a_restart():
    """Robot 1 stands in a niche, robot 0 goes there: planned in index order robot 1 cannot get out before robot
    0 drives in; planned again with robot 1 first, it leaves and robot 0 waits for it."""
    walls = np.array([[5.4, 4.4, 7.0, 4.4], [5.4, 5.6, 7.0, 5.6], [7.0, 4.4, 7.0, 5.6]])  # open to the west
    starts, goals = np.array([[4.2, 5.0], [6.4, 5.0]]), np.array([[6.4, 5.0], [2.0, 8.0]])
    road, ids = build_roadmap((0, 0, 10, 10), np.zeros((0, 3)), walls, 0.2, clearance=0.05, separation=0.8,
                              terminals=np.vstack([starts, goals]))
    args = (road, ids[:2].tolist(), ids[2:].tolist(), [0.0, math.pi])
    with pytest.raises(NoTimedPath) as caught:
        plan(*args, v_max=V, omega_max=W, separation=SEP, horizon=HORIZON, restarts=0)
    assert caught.value.index == 1
    paths = plan(*args, v_max=V, omega_max=W, separation=SEP, horizon=HORIZON)
    c = centres(paths)
    assert np.hypot(*(c[0] - c[1]).T).min() >= SEP - 1e-9
    np.testing.assert_allclose(c[:, -1], goals)


def test_with_a_hold_the_robots_planned_first_keep_off_where_the_others_stand_for_that_long():
    """Robot 1 stands on robot 0's straight way: planned first, robot 0 drives through there at once, unless
    ``hold`` keeps it clear of the robots not planned yet for the first seconds."""
    starts, goals = np.array([[2.0, 5.0], [4.0, 5.0]]), np.array([[8.0, 5.0], [4.0, 8.0]])
    road, ids = build_roadmap((0, 0, 10, 10), np.zeros((0, 3)), np.zeros((0, 4)), 0.2, clearance=0.05,
                              separation=0.8, terminals=np.vstack([starts, goals]))
    args = (road, ids[:2].tolist(), ids[2:].tolist(), [0.0, 0.0])

    def closest_to_robot_1s_start(paths, until):
        c = centres(paths)
        return float(np.hypot(*(c[0, :round(until / TICK) + 1] - starts[1]).T).min())

    rushed = plan(*args, v_max=V, omega_max=W, separation=SEP, horizon=HORIZON)
    assert closest_to_robot_1s_start(rushed, 3.0) < SEP
    held = plan(*args, v_max=V, omega_max=W, separation=SEP, horizon=HORIZON, hold=3.0)
    assert closest_to_robot_1s_start(held, 3.0) >= SEP - 1e-9
    c = centres(held)
    assert np.hypot(*(c[0] - c[1]).T).min() >= SEP - 1e-9
    np.testing.assert_allclose(c[:, -1], goals)


def test_with_a_grace_a_robot_someone_walks_at_may_set_off_and_keeps_clear_of_them_after_it():
    """Someone walks straight at a robot's start: it can neither stand there nor leave clear of them, unless
    the first seconds at its start are left to its give-way."""
    road, ids = build_roadmap((0, 0, 10, 10), np.zeros((0, 3)), np.zeros((0, 4)), 0.2, separation=0.8,
                              terminals=np.array([[2.0, 5.0], [8.0, 5.0]]))
    walker = pacing((2.6, 5.0), (2.6, 9.0), 0.6)[None]  # 0.6 m from the start, walking off northwards
    args = (road, [int(ids[0])], [int(ids[1])], [0.0])
    with pytest.raises(NoTimedPath):
        plan(*args, v_max=V, omega_max=W, separation=SEP, people=walker, reach=[0.85], horizon=HORIZON, restarts=0)
    (path,) = plan(*args, v_max=V, omega_max=W, separation=SEP, people=walker, reach=[0.85], horizon=HORIZON,
                   grace=2.0)
    c = centres([path])[0]
    after = np.arange(len(TAU)) * TICK > 2.0 + 2.0  # past the grace and the move it set off on meanwhile
    after &= np.arange(len(TAU)) < len(path.t)
    assert np.hypot(*(c[after] - walker[0, after]).T).min() >= 0.85 - 1e-9
    np.testing.assert_allclose(c[-1], [8.0, 5.0])


def test_robots_that_start_too_close_part_instead_of_having_no_plan():
    """Packed at a door (0.5 m apart, the separation 0.7): each is planned, neither gets closer than it stands
    less PART_SLACK, the gap opens at ``part`` once they could turn about, and they are the separation apart
    within a few seconds."""
    starts = np.array([[4.0, 5.0], [4.0, 5.5]])
    goals = np.array([[7.0, 4.5], [7.0, 5.5]])
    road, ids = build_roadmap((0, 0, 10, 10), np.zeros((0, 3)), DOOR_WALLS, 0.2, clearance=0.05,
                              separation=SEP + 0.1, terminals=np.vstack([starts, goals]))
    paths = plan(road, ids[:2].tolist(), ids[2:].tolist(), [0.0, 0.0], v_max=V, omega_max=W, separation=SEP,
                 tick=TICK, horizon=HORIZON, part=0.25)
    c = centres(paths)
    gap = np.hypot(*(c[0] - c[1]).T)
    assert gap.min() >= 0.5 - 0.05 - 1e-9
    opens = 0.25 * np.maximum(TAU - math.pi / W, 0.0)  # once they could turn about
    assert (gap >= np.minimum(SEP, 0.45 + opens) - 1e-9).all()
    assert gap[TAU >= math.pi / W + (SEP - 0.45) / 0.25].min() >= SEP - 1e-9


def test_a_robot_planned_round_a_kept_path_keeps_clear_of_it():
    """Repairing a plan: one robot's path is kept (``fixed``) and the other is planned round it, as it would be
    behind a robot planned before it; without it, the two would meet in the door."""
    starts, goals = np.array([[3.0, 5.0], [7.0, 5.0]]), np.array([[7.0, 5.0], [3.0, 5.0]])
    road, ids = build_roadmap((0, 0, 10, 10), np.zeros((0, 3)), DOOR_WALLS, 0.2, clearance=0.05,
                              separation=SEP + 0.1, terminals=np.vstack([starts, goals]))
    first, alone = plan(road, [int(ids[0]), int(ids[1])], [int(ids[2]), int(ids[3])], [0.0, math.pi], v_max=V,
                        omega_max=W, separation=SEP, tick=TICK, horizon=HORIZON)
    kept = first.poses[np.minimum(np.arange(len(TAU)), len(first.t) - 1), :2]
    (other,) = plan(road, [int(ids[1])], [int(ids[3])], [math.pi], v_max=V, omega_max=W, separation=SEP, tick=TICK,
                    horizon=HORIZON, fixed=kept[None])
    mine = other.poses[np.minimum(np.arange(len(TAU)), len(other.t) - 1), :2]
    assert np.hypot(*(mine - kept).T).min() >= SEP - 1e-9
    np.testing.assert_allclose(mine[-1], goals[1])
    with pytest.raises(ValueError, match="fixed"):
        plan(road, [int(ids[1])], [int(ids[3])], [math.pi], v_max=V, omega_max=W, separation=SEP, tick=TICK,
             horizon=HORIZON, fixed=kept[None, :10])


def test_a_robot_boxed_in_by_people_stands_where_it_is_and_the_others_are_timed_round_it():
    """Someone paces over a robot's start for the whole horizon: no path keeps clear of them. With ``stand`` the
    robot stands where it is (its give-way meets her) and is said to; the other robot is timed to its goal clear
    of her and of the one standing."""
    starts, goals = np.array([[3.0, 5.0], [3.0, 7.0]]), np.array([[7.0, 5.0], [7.0, 7.0]])
    road, ids = build_roadmap((0, 0, 10, 10), np.zeros((0, 3)), DOOR_WALLS, 0.2, clearance=0.05,
                              separation=SEP + 0.1, terminals=np.vstack([starts, goals]))
    walker = pacing((2.6, 5.0), (3.4, 5.0), 0.6)[None]
    args = (road, ids[:2].tolist(), ids[2:].tolist(), [0.0, 0.0])
    with pytest.raises(NoTimedPath):
        plan(*args, v_max=V, omega_max=W, separation=SEP, people=walker, reach=[0.85], horizon=HORIZON)
    standing: set[int] = set()
    paths = plan(*args, v_max=V, omega_max=W, separation=SEP, people=walker, reach=[0.85], horizon=HORIZON,
                 stand=standing)
    assert standing == {0}
    c = centres(paths)
    np.testing.assert_allclose(c[0], np.tile(starts[0], (len(TAU), 1)))
    assert paths[0].t[-1] == pytest.approx(HORIZON)
    assert np.hypot(*(c[0] - c[1]).T).min() >= SEP - 1e-9
    np.testing.assert_allclose(c[1, -1], goals[1])
    person = np.hypot(*(c[1] - walker[0]).T)
    assert person[: len(paths[1].t)].min() >= 0.85 - 1e-9  # the other keeps clear of her


def test_a_robot_planned_first_parts_from_one_standing_close_to_it_instead_of_driving_at_it():
    """Two robots 0.6 m apart, less than the separation; the first planned drives past where the second stands.
    For the hold it must part from the second at ``part`` once it could turn about (never come closer), so that
    the second, planned next, can stand there meanwhile and finds its own path."""
    starts, goals = np.array([[3.0, 5.0], [3.6, 5.0]]), np.array([[8.0, 5.0], [1.0, 5.0]])
    road, ids = build_roadmap((0, 0, 10, 10), np.zeros((0, 3)), np.zeros((0, 4)), 0.2, clearance=0.05,
                              separation=SEP + 0.1, terminals=np.vstack([starts, goals]))
    paths = plan(road, ids[:2].tolist(), ids[2:].tolist(), [0.0, math.pi], v_max=V, omega_max=W, separation=SEP,
                 horizon=HORIZON, hold=3.0, part=0.25)
    c = centres(paths)
    gap = np.hypot(*(c[0] - c[1]).T)
    hold = int(round(3.0 / TICK))
    opens = 0.25 * np.maximum(TICK * np.arange(hold + 1) - math.pi / W, 0.0)  # once it could turn about
    assert (gap[:hold + 1] >= np.minimum(SEP, 0.6 - 0.05 + opens) - 1e-9).all()
    assert gap.min() >= 0.55 - 1e-9
    np.testing.assert_allclose(c[:, -1], goals)


def test_the_compiled_edges_near_points_are_what_the_arrays_say():
    """``near_edges_of``, compiled (Numba), against the same check written as whole-array numpy on random
    instances (NaN points are near nothing)."""
    from coordination.timed import kernel

    rng = np.random.default_rng(7)
    near_edges = kernel("near_edges_of")
    for _ in range(20):
        a, b = rng.uniform(0, 5, (30, 2)), rng.uniform(0, 5, (30, 2))
        q = rng.uniform(0, 5, (40, 2))
        q[rng.random(40) < 0.1] = np.nan
        r = float(rng.uniform(0.2, 1.0))
        ab = b - a
        with np.errstate(invalid="ignore"):
            f = np.clip(((q[None, :, 0] - a[:, None, 0]) * ab[:, None, 0] + (q[None, :, 1] - a[:, None, 1])
                         * ab[:, None, 1]) / np.maximum((ab ** 2).sum(axis=1), 1e-12)[:, None], 0.0, 1.0)
            want = np.hypot(a[:, None, 0] + f * ab[:, None, 0] - q[None, :, 0],
                            a[:, None, 1] + f * ab[:, None, 1] - q[None, :, 1]) < r
        assert (near_edges(a, b, q, r) == want).all()


def test_the_compiled_search_finds_the_paths_its_python_finds(monkeypatch):
    """The door swap with someone pacing through the door, planned with the compiled search and with the very
    Python it is compiled from: the same paths, tick for tick (what Numba compiles is what the code says)."""
    import coordination.timed as timed

    person = pacing((3.5, 5.0), (6.5, 5.0), 0.8, np.arange(int(round(20.0 / TICK)) + 1) * TICK)[None]
    compiled, *_ = door_swap(people=person, reach=[0.75], horizon=20.0)
    monkeypatch.setattr(timed, "kernel", lambda name: getattr(timed, name))
    python, *_ = door_swap(people=person, reach=[0.75], horizon=20.0)
    assert len(compiled) == len(python) == 4
    for a, b in zip(compiled, python):
        assert np.array_equal(a.t, b.t) and np.array_equal(a.x, b.x) and np.array_equal(a.y, b.y)
    assert max(float(p.t[-1]) for p in compiled) > 2.0 + 6.0  # it had to wait for the person: not a trivial plan
