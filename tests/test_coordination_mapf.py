"""The solver end to end: solved, valid under the conflict rule, goals reached, and an asynchronous
execution (random speeds, pauses, delays) released by the dependencies never brings two centres closer
than the separation and never deadlocks."""

from __future__ import annotations

import numpy as np
import pytest

from coordination import prioritised
from coordination.conflicts import follow_cycle, points_to_segment, segment_distances, tight_rotation, trainable
from coordination.dependencies import dependencies, makespan_estimate
from coordination.execution import execute, validate
from coordination.instances import antipodal, random_points, rectangle_walls, warehouse
from coordination.mapf import UnreachableGoal, solve
from coordination.roadmap import Roadmap, build_roadmap
from coordination.smoothing import segments_free, straight_plan, straighten

RADIUS = 0.2
D = 0.7
DOOR_WALLS = np.array([[5.0, 0.0, 5.0, 4.4], [5.0, 5.6, 5.0, 10.0]])


def plan_and_run(bounds, discs, walls, starts, goals, seed=0, min_distance=D):
    starts, goals = np.asarray(starts, float), np.asarray(goals, float)
    n = len(starts)
    road, vid = build_roadmap(bounds, discs, walls, RADIUS, separation=D,
                              terminals=np.concatenate([starts, goals]))
    sol = solve(road, vid[:n], vid[n:], time_limit=20.0, seed=seed)
    assert sol.solved
    assert validate(road, sol.paths, vid[n:]) == []
    np.testing.assert_allclose(road.xy[sol.paths[:, -1]], goals)
    np.testing.assert_allclose(road.xy[sol.paths[:, 0]], starts)
    deps = dependencies(road, sol.paths)
    res = execute(road, sol.paths, deps, np.random.default_rng(seed), dt=0.04)
    assert res.completed
    assert res.min_distance >= min_distance - 1e-6
    straightened = check_straightened(road, sol.paths, discs, walls, vid[n:], seed, min_distance)
    pp = prioritised.plan(road, vid[:n], vid[n:])
    if pp is not None:  # it may fail (it is incomplete); when it does not, its plan holds as LaCAM's does
        assert validate(road, pp, vid[n:]) == []
        assert (pp[:, 0] == vid[:n]).all()
        check_straightened(road, pp, discs, walls, vid[n:], seed, min_distance)  # executed straightened
    return road, sol, pp, straightened


def check_straightened(road, paths, discs, walls, goals, seed, min_distance):
    """The straightened plan is valid, starts and ends where the grid plan does, never longer, its new legs
    clear of the map, and runs to the end with random delays without two robots closer than allowed."""
    free = segments_free(discs, walls, RADIUS + 0.05)
    smooth, spaths = straighten(road, paths, free)
    assert validate(smooth, spaths, goals) == []
    np.testing.assert_allclose(smooth.xy[spaths[:, [0, -1]]], road.xy[paths[:, [0, -1]]])
    legs = np.stack([spaths[:, :-1].ravel(), spaths[:, 1:].ravel()], axis=1)
    legs = legs[legs[:, 0] != legs[:, 1]]
    assert free(smooth.xy[legs[:, 0]], smooth.xy[legs[:, 1]]).all()

    def length(r, p):
        return np.hypot(*np.diff(r.xy[p], axis=1).transpose(2, 0, 1)).sum(axis=1)

    assert (length(smooth, spaths) <= length(road, paths) + 1e-9).all()
    res = execute(smooth, spaths, dependencies(smooth, spaths), np.random.default_rng(seed + 1), dt=0.04)
    assert res.completed
    assert res.min_distance >= min_distance - 1e-6
    return int((spaths != paths).any(axis=1).sum())


NO_DISCS, NO_WALLS = np.zeros((0, 3)), np.zeros((0, 4))


@pytest.mark.parametrize("n", [8, 16])
def test_antipodal_circle(n):
    inst = antipodal(n)
    plan_and_run(inst.bounds, inst.discs, inst.walls, inst.starts, inst.goals)


def test_ring_rotation_each_goal_is_the_next_start():
    ang = 2 * np.pi * np.arange(6) / 6
    s = np.stack([4 + 1.5 * np.cos(ang), 4 + 1.5 * np.sin(ang)], axis=1)
    plan_and_run((0, 0, 8, 8), NO_DISCS, NO_WALLS, s, np.roll(s, -1, axis=0))


def ring(n, radius, centre=5.0):
    ang = 2 * np.pi * np.arange(n) / n
    return np.stack([centre + radius * np.cos(ang), centre + radius * np.sin(ang)], axis=1)


@pytest.mark.parametrize("n,radius", [(6, 1.5), (12, 2.0), (24, 4.0)])
def test_a_loose_ring_rotates_in_one_step_as_a_train(n, radius):
    """Each robot straight into the next one's place, all at once: a cycle of follows, driven as a train
    (each up to the separation behind what the one ahead has left). Random speeds and pauses: it completes,
    never closer than the separation."""
    s = ring(n, radius)
    road, vid = build_roadmap((0, 0, 10, 10), NO_DISCS, NO_WALLS, RADIUS, separation=D,
                              terminals=np.concatenate([s, np.roll(s, -1, axis=0)]))
    straight = straight_plan(road, vid[:n], vid[n:], segments_free(NO_DISCS, NO_WALLS, RADIUS + 0.05))
    assert straight is not None
    road1, P = straight
    assert P.shape == (n, 2)
    assert tight_rotation(road1.xy, D, P[:, 0], P[:, 1]) is None
    assert follow_cycle(road1.xy, D, P[:, 0], P[:, 1]) is not None  # a rotation indeed
    deps = dependencies(road1, P)
    estimate = makespan_estimate(road1.xy, P, deps)
    assert estimate == pytest.approx(float(np.hypot(*(s[1] - s[0]))))  # the ring moves as one
    for seed in range(3):
        res = execute(road1, P, deps, np.random.default_rng(seed), dt=0.02)
        assert res.completed
        assert res.min_distance >= D - 1e-6


def test_a_ring_too_tight_to_move_as_a_train_is_refused():
    # 16 places 0.82 m apart, separation 0.7 m: the one behind could never go 0.15 m further.
    s = ring(16, 0.82 / (2 * np.sin(np.pi / 16)))
    P = np.stack([np.arange(16), np.roll(np.arange(16), -1)], axis=1)
    assert tight_rotation(s, D, P[:, 0], P[:, 1]) is not None
    assert not trainable(tuple(s[0]), tuple(s[1]), tuple(s[1]), tuple(s[2]), D)
    loose = ring(8, 2.0)
    assert trainable(tuple(loose[0]), tuple(loose[1]), tuple(loose[1]), tuple(loose[2]), D)


def test_two_groups_swap_sides_through_a_door():
    left = np.array([[2.0, 3.0], [2.0, 5.0], [2.0, 7.0]])
    right = np.array([[8.0, 3.0], [8.0, 5.0], [8.0, 7.0]])
    plan_and_run((0, 0, 10, 10), NO_DISCS, DOOR_WALLS, np.concatenate([left, right]),
                 np.concatenate([right, left]))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_random_crossings_among_discs(seed):
    rng = np.random.default_rng(seed)
    bounds = (0.0, 0.0, 10.0, 10.0)
    discs = np.column_stack([rng.uniform(2, 8, (5, 2)), rng.uniform(0.3, 0.7, 5)])
    s = random_points(10, bounds, discs, NO_WALLS, 0.3, 0.9, rng)
    g = random_points(10, bounds, discs, NO_WALLS, 0.3, 0.9, rng)
    road, sol, pp, straightened = plan_and_run(bounds, discs, NO_WALLS, s, g, seed=seed)
    assert pp is not None, "robots that hardly meet, planned one after the other"
    assert pp.shape[1] <= sol.paths.shape[1]
    assert straightened >= 3, "hardly a staircase pulled tight"


def test_a_robot_parked_in_a_one_lane_aisle_steps_out_and_comes_back():
    walls = np.concatenate([rectangle_walls(2, 0, 10, 2.2), rectangle_walls(2, 3.8, 10, 6)])
    starts = np.array([[6.0, 3.0], [0.8, 3.0]])
    goals = np.array([[6.0, 3.0], [11.2, 3.0]])
    road, sol, _, _ = plan_and_run((0, 0, 12, 6), NO_DISCS, walls, starts, goals)
    assert len(set(sol.paths[0].tolist())) > 1  # the parked one moved


def test_the_goal_of_one_is_the_start_of_another():
    starts = np.array([[1.0, 1.0], [3.0, 1.0], [5.0, 1.0]])
    goals = np.array([[3.0, 1.0], [5.0, 1.0], [5.0, 4.0]])
    plan_and_run((0, 0, 6, 5), NO_DISCS, NO_WALLS, starts, goals)


def test_starts_closer_than_the_separation_are_accepted_and_never_closer():
    # 0 and 1 start 0.5 m apart, 4 is 0.65 m from both: a re-solve after robots stepped aside.
    starts = np.array([[3.0, 3.0], [3.5, 3.0], [1.0, 1.0], [5.0, 5.0], [3.25, 3.6]])
    goals = np.array([[6.0, 3.0], [0.5, 3.0], [5.0, 1.0], [1.0, 5.0], [3.25, 0.5]])
    road, sol, _, _ = plan_and_run((0, 0, 7, 7), NO_DISCS, NO_WALLS, starts, goals, min_distance=0.5)
    d0 = np.hypot(*(starts[:, None] - starts[None]).transpose(2, 0, 1))
    np.fill_diagonal(d0, np.inf)
    allowed = np.minimum(d0, D) - 1e-6
    deps = dependencies(road, sol.paths)
    for seed in range(3):
        res = execute(road, sol.paths, deps, np.random.default_rng(seed), dt=0.04)
        assert res.completed
        assert (res.pair_min >= allowed).all()  # the close pairs never closer than they started, others D


def test_starts_on_one_vertex_and_goals_closer_than_the_separation_are_named():
    road, vid = build_roadmap((0, 0, 6, 6), NO_DISCS, NO_WALLS, RADIUS,
                              terminals=np.array([[1, 1], [1, 1], [3, 1], [4, 4], [4.5, 4]], float))
    with pytest.raises(ValueError, match="agents 0 and 1 start on the same vertex"):
        solve(road, vid[:2], vid[3:])
    with pytest.raises(ValueError, match="goals of agents 0 and 1"):
        solve(road, vid[1:3], vid[3:])


def test_an_unreachable_goal_names_the_agent_or_it_stays():
    room = rectangle_walls(7, 7, 9, 9)  # a closed room with the goal of agent 1 inside
    starts = np.array([[1.0, 1.0], [3.0, 1.0]])
    goals = np.array([[5.0, 1.0], [8.0, 8.0]])
    with pytest.raises(ValueError, match="terminal 3"):
        build_roadmap((0, 0, 10, 10), NO_DISCS, room, RADIUS, separation=D, terminals=np.concatenate([starts, goals]))
    road, vid = build_roadmap((0, 0, 10, 10), NO_DISCS, room, RADIUS, separation=D,
                              terminals=np.concatenate([starts, goals]), isolated="keep")
    with pytest.raises(UnreachableGoal, match="agent 1 cannot reach its goal") as err:
        solve(road, vid[:2], vid[2:])
    assert err.value.agents == [1]
    sol = solve(road, vid[:2], vid[2:], on_unreachable="stay")
    assert sol.solved and sol.unreachable == (1,)
    assert sol.paths[0, -1] == vid[2] and sol.paths[1, -1] == vid[1]
    assert validate(road, sol.paths, [vid[2], vid[1]]) == []


def test_deterministic_for_a_seed():
    inst = antipodal(8)
    road, vid = build_roadmap(inst.bounds, inst.discs, inst.walls, RADIUS,
                              terminals=np.concatenate([inst.starts, inst.goals]))
    a, b = (solve(road, vid[:8], vid[8:], seed=3) for _ in range(2))
    np.testing.assert_array_equal(a.paths, b.paths)


def reference_dependencies(road, paths):
    """The rule of coordination.dependencies, directly: every pair, every step (no exempt pairs)."""
    P = np.asarray(paths)
    N, T1 = P.shape
    X = road.xy[P]
    A = np.concatenate([X[:, :1], X[:, :-1]], axis=1)
    out = []
    for j in range(N):
        moves = []
        for step in np.flatnonzero(P[j, 1:] != P[j, :-1]) + 1:
            req = {}
            for i in range(N):
                close = [k for k in range(step) if segment_distances(A[i, k:k + 1], X[i, k:k + 1], A[j, step:step + 1],
                                                                    X[j, step:step + 1])[0, 0] < D]
                if i != j and close:
                    k = close[-1]
                    m = k + int(points_to_segment(X[i, k:k + 1], A[j, step], X[j, step])[0] < D)
                    if m >= 1:
                        req[i] = m
            moves.append((int(step), req))
        out.append(moves)
    return out


def test_dependencies_match_the_rule_pair_by_pair():
    rng = np.random.default_rng(5)
    bounds = (0.0, 0.0, 6.0, 6.0)
    s = random_points(8, bounds, NO_DISCS, NO_WALLS, 0.3, 0.9, rng)
    g = random_points(8, bounds, NO_DISCS, NO_WALLS, 0.3, 0.9, rng)
    road, vid = build_roadmap(bounds, NO_DISCS, NO_WALLS, RADIUS, separation=D, terminals=np.concatenate([s, g]))
    sol = solve(road, vid[:8], vid[8:], seed=1)
    assert sol.solved
    assert dependencies(road, sol.paths) == reference_dependencies(road, sol.paths)


@pytest.mark.parametrize("seed,aisle", [(0, 1.6), (3, 2.0)])
def test_a_small_warehouse_with_one_lane_aisles(seed, aisle):
    inst = warehouse(24, seed=seed, aisle=aisle, size=(16.0, 13.0))
    road, vid = build_roadmap(inst.bounds, inst.discs, inst.walls, RADIUS, separation=0.8,
                              terminals=np.concatenate([inst.starts, inst.goals]))
    sol = solve(road, vid[:24], vid[24:], time_limit=20.0, seed=seed)
    assert sol.solved
    assert validate(road, sol.paths, vid[24:]) == []
    res = execute(road, sol.paths, dependencies(road, sol.paths), np.random.default_rng(seed), dt=0.05)
    assert res.completed and res.min_distance >= 0.8 - 1e-6


def test_the_makespan_estimate_adds_legs_turns_and_waits():
    xy = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [2.0, 1.0], [1.0, -3.0]])
    edges = [(0, 1), (1, 2), (2, 3), (1, 4)]
    nbrs = [sorted([b for a, b in edges if a == v] + [a for a, b in edges if b == v]) for v in range(len(xy))]
    indptr = np.cumsum([0] + [len(n) for n in nbrs])
    road = Roadmap(xy, indptr, np.array(sum(nbrs, []), np.int64), separation=0.7, spacing=1.0, n_grid=0)
    alone = np.array([[0, 1, 2, 3]])
    # Two legs in line (2 m), a quarter turn at 2 rad/s, one more metre.
    assert makespan_estimate(xy, alone, dependencies(road, alone)) == pytest.approx(3.0 + np.pi / 4)
    # Robot 1 drives 3 m into (1, 0), which robot 0 leaves with its step-2 move (done at 2 s): 2 + 3 = 5 s.
    both = np.array([[0, 1, 2, 3, 3], [4, 4, 4, 4, 1]])
    deps = dependencies(road, both)
    assert deps[1] == [(4, {0: 2})]
    assert makespan_estimate(xy, both, deps) == pytest.approx(5.0)


def test_prefix_clear_is_the_first_point_closer_than_d():
    """Against dense sampling on random segments: every point before the prefix is >= D from the
    segment, and (when it is not the whole move) the point just after is closer."""
    from coordination.conflicts import point_segment, prefix_clear

    rng = np.random.default_rng(3)
    D = 0.8
    for _ in range(400):
        a, b, p, q = (tuple(rng.uniform(0.0, 3.0, 2)) for _ in range(4))
        if _ % 5 == 0:
            q = p  # a robot standing
        if _ % 7 == 0:
            q = (p[0] + 2.0 * (b[0] - a[0]), p[1] + 2.0 * (b[1] - a[1]))  # parallel legs
        u = prefix_clear(a, b, p, q, D)
        f = [point_segment(a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1]), *p, *q)
             for s in np.linspace(0.0, u, 100)]
        if point_segment(*a, *p, *q) < D:
            assert u == 0.0
            continue
        assert min(f) >= D - 1e-6, (a, b, p, q, u)
        if u < 1.0:
            s = min(u + 1e-3, 1.0)
            assert point_segment(a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1]), *p, *q) < D + 1e-3


def test_a_prioritised_plan_timed_round_a_person_waits_for_them_to_pass():
    """A robot drives east along y = 5 from x = 1 to 9; a person walks down x = 5 and is on its way (within
    0.85 m) from step 2 to step 6. Without the hazard it drives straight through; with it, the plan never has
    it within reach of the person at any step, and it still gets there."""
    starts, goals = np.array([[1.0, 5.0]]), np.array([[9.0, 5.0]])
    road, vid = build_roadmap((0, 0, 10, 10), NO_DISCS, NO_WALLS, RADIUS, separation=D,
                              terminals=np.concatenate([starts, goals]))
    T, S = 40, 3
    y = np.clip(8.0 - 0.6 * (np.arange(T)[:, None] + np.linspace(-0.5, 0.5, S)[None, :]), 0.0, 10.0)
    people = np.stack([np.full_like(y, 5.0), y], axis=-1)[:, :, None, :]  # (T, S, 1, 2)
    reach = np.array([0.85])
    hazard = prioritised.Hazard.of(road, people, reach)
    plain = prioritised.plan(road, vid[:1], vid[1:])
    timed = prioritised.plan(road, vid[:1], vid[1:], hazard=hazard)
    assert plain is not None and timed is not None

    def meets(path):
        return [t for t in range(1, min(len(path), T))
                if hazard.blocks(road, int(path[t - 1]), int(path[t]), t)]

    assert meets(plain[0]), "the person never crosses the plain plan: the test tests nothing"
    assert meets(timed[0]) == []
    assert timed[0, -1] == vid[1]
    assert hazard.blocks(road, int(vid[0]), int(vid[0]), T + 5) is False  # past the table: free
