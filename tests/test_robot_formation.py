"""Formations, robot side: the follower driver (pure, in the simulator core), the allocation rounds
(pure), and the formation over the bus (a leader and its followers as in-process agents)."""

from __future__ import annotations

import asyncio

import numpy as np
import pytest

from agents import Agent
from control.formation import slots as make_slots
from robot.follower import FollowerDriver
from robot.formation import FormationMember, Rounds, SlotDistances, allocate_stable
from robot.reactive import ReactiveDriver
from scenarios import load
from scenarios.robots import formation_config
from tests.conftest import wait_until
from tests.measured import Measured
from world import keys as wkeys
from world.core import DiscBody, World
from world.models import FormationSlots, Perception
from world.process import perception_json

DT = 0.05
SAFE = 0.2 + 0.2 + 0.3  # two radii + the follower's safety margin
SAFE_GAP = SAFE - 0.2 - 0.2  # the same between the two discs, as the runner measures separation


def _perceive(world: World, i: int) -> Perception:
    return Perception.model_validate_json(perception_json(world, i))


def _seen(robot: str, x: float, y: float, theta: float = 0.0, t: float = 0.0) -> Perception:
    return Perception(t=t, step=round(t / DT), robot=robot, x=x, y=y, theta=theta, range=2.5, robots=[],
                      obstacles=[], walls=[])


# -- the follower driver ---------------------------------------------------------------------------


def test_follower_reaches_and_holds_a_slot_moving_at_constant_velocity():
    # A leader robot drives east at 0.6 m/s; the follower starts 2.5 m away from its slot (left, behind).
    world = World(sensor_range=2.5)
    world.add_robot("leader", 0.0, 0.0, 0.0)
    world.add_robot("follower", -3.0, 2.5, -1.0)
    world.sense()
    m = Measured(world)
    driver = FollowerDriver(0.2, 1.0, 2.0)
    velocity = (0.6, 0.0)
    errors = []
    for _ in range(int(20 / DT)):
        slot = make_slots(world.pose[0], "triangle", 2, 1.5)[1, :2]
        v, omega = driver.command(_perceive(world, 1), tuple(slot), velocity)
        errors.append(float(np.hypot(*(slot - world.pose[1, :2]))))
        m.step(DT, [velocity[0], v], [0.0, omega])
    assert errors[0] > 2.0
    assert max(errors[int(10 / DT):]) < 0.3  # settled after 10 s, and held
    assert driver.controller == "formation"
    assert min(m.separation.values()) >= SAFE_GAP and m.contacts_begun == 0


def test_follower_stops_at_a_slot_that_does_not_move_and_goes_again_when_it_moves():
    driver = FollowerDriver(0.2, 1.0, 2.0, settle_tolerance=0.1)
    v, _ = driver.command(_seen("f", 0.0, 0.0), (2.0, 0.0), (0.0, 0.0))
    assert v > 0 and driver.controller == "formation"
    assert driver.command(_seen("f", 1.95, 0.0), (2.0, 0.0), (0.0, 0.0)) == (0.0, 0.0)
    assert driver.controller == "stop"
    assert driver.command(_seen("f", 1.8, 0.0), (2.0, 0.0), (0.0, 0.0)) == (0.0, 0.0)  # latched: still there
    v, _ = driver.command(_seen("f", 1.95, 0.0), (2.0, 0.0), (0.5, 0.0))  # the slot moves off
    assert v > 0 and driver.controller == "formation"


def test_follower_goes_round_an_obstacle_between_it_and_its_slot():
    world = World(sensor_range=2.5)
    world.add_robot("follower", 0.0, 0.0, 0.0)
    world.put_disc(DiscBody("rock", 2.5, 0.1, 0.5, known=True))
    world.sense()
    m = Measured(world)
    driver = FollowerDriver(0.2, 1.0, 2.0, margin=0.3, xi=0.05)
    seen = set()
    for _ in range(int(20 / DT)):
        v, omega = driver.command(_perceive(world, 0), (5.0, 0.0), (0.0, 0.0))
        seen.add(driver.controller)
        m.step(DT, [v], [omega])
    assert seen == {"formation", "avoidance", "stop"}
    assert np.hypot(5.0 - world.pose[0, 0], world.pose[0, 1]) <= 0.1
    # The limit cycle's orbit is R_I - xi = rock + robot + margin - xi: the robot stays outside it.
    assert m.clearance["follower"] >= 0.3 - 0.05 and m.contacts_begun == 0


def test_follower_waits_rather_than_close_in_on_a_robot_next_to_its_slot():
    world = World(sensor_range=2.5)
    world.add_robot("follower", 0.0, 0.0, 0.0)
    world.add_robot("other", 2.5, 0.0, 0.0)
    world.sense()
    m = Measured(world)
    driver = FollowerDriver(0.2, 1.0, 2.0, safety_margin=0.3)
    for _ in range(int(15 / DT)):
        v, omega = driver.command(_perceive(world, 0), (3.2, 0.0), (0.0, 0.0))  # 0.7 m beyond the other
        m.step(DT, [v, 0.0], [omega, 0.0])
    assert m.separation["follower"] >= SAFE_GAP - 1e-9
    assert m.separation["follower"] < SAFE_GAP + 0.05  # it did come up to the safety distance


def test_two_followers_swapping_slots_pass_each_other_safely():
    world = World(sensor_range=2.5)
    world.add_robot("a", 0.0, 0.0, 0.0)
    world.add_robot("b", 4.0, 0.05, np.pi)
    world.sense()
    m = Measured(world)
    a, b = FollowerDriver(), FollowerDriver()
    for _ in range(int(20 / DT)):
        va, wa = a.command(_perceive(world, 0), (4.0, 0.0), (0.0, 0.0))
        vb, wb = b.command(_perceive(world, 1), (0.0, 0.0), (0.0, 0.0))
        m.step(DT, [va, vb], [wa, wb])
    assert a.controller == b.controller == "stop"
    assert np.hypot(*(world.pose[0, :2] - (4, 0))) <= 0.1 and np.hypot(*world.pose[1, :2]) <= 0.1
    assert min(m.separation.values()) >= SAFE_GAP - 1e-9 and m.contacts_begun == 0


# -- the allocation (pure) -----------------------------------------------------------------------


def _report(robot: str, rank: int, t: float, distances: list[float]) -> SlotDistances:
    return SlotDistances(group="g", robot=robot, rank=rank, t=t, distances=distances)


def test_a_round_is_decided_once_every_follower_answered_and_the_higher_rank_wins():
    rounds = Rounds(["a", "b"])
    assert not rounds.open(0.0, 2, {})
    assert not rounds.report(_report("b", 1, 0.0, [1.75, 0.25]))  # b is nearer to slot 1 ...
    assert rounds.assignment == {}
    assert rounds.report(_report("a", 2, 0.0, [2.05, 0.55]))  # ... but a ranks higher
    assert rounds.assignment == {"a": 1, "b": 0} and rounds.decided == 0.0


def test_hysteresis_keeps_a_slot_unless_another_is_nearer_by_the_margin():
    d = np.array([[1.0, 0.7], [5.0, 5.0]])  # robot 0 holds slot 0; slot 1 is 0.3 m nearer
    assert allocate_stable(d, [2, 1], [0, 1], hysteresis=0.5) == [0, 1]
    assert allocate_stable(d, [2, 1], [0, 1], hysteresis=0.2) == [1, 0]
    assert allocate_stable(d, [2, 1], [-1, -1], hysteresis=0.5) == [1, 0]  # nothing held: nearest


def test_members_decide_the_same_rounds_whatever_the_order_messages_arrive_in():
    rng = np.random.default_rng(7)
    events = []
    carried: dict[str, int] = {}
    reference = Rounds(["a", "b", "c"], hysteresis=0.3)
    for i in range(30):
        t = round(0.2 * i, 1)
        reports = [_report(r, rank, t, rng.uniform(0, 3, 3).tolist()) for r, rank in (("a", 3), ("b", 2), ("c", 1))]
        events.append(("open", t, dict(carried)))
        events += [("report", rep) for rep in reports]
        reference.open(t, 3, carried)
        for rep in reports:
            reference.report(rep)
        carried = dict(reference.assignment)  # what the leader publishes in the next message
    for seed in range(5):
        other = Rounds(["a", "b", "c"], hysteresis=0.3)
        # Each sender's messages stay in order (one key, one publisher); senders interleave at random.
        queues = {"open": [e for e in events if e[0] == "open"]}
        for r in "abc":
            queues[r] = [e for e in events if e[0] == "report" and e[1].robot == r]
        order = np.random.default_rng(seed)
        while any(queues.values()):
            q = order.choice([k for k, v in queues.items() if v])
            e = queues[q].pop(0)
            other.open(e[1], 3, e[2]) if e[0] == "open" else other.report(e[1])
        assert other.assignment == reference.assignment and other.decided == reference.decided


def test_a_silent_member_is_assumed_far_once_rounds_are_stale():
    rounds = Rounds(["a", "b"], stale_after=1.0)
    for i in range(5):
        t = round(0.2 * i, 1)
        rounds.open(t, 2, {})
        rounds.report(_report("a", 1, t, [0.2, 1.5]))
        assert rounds.assignment == {}  # b never answers: no round is complete
    rounds.open(1.0, 2, {})
    assert rounds.assignment == {"a": 0, "b": 1}  # decided with what is known


def test_a_triangle_follows_a_leader_that_turns_back_without_anyone_coming_too_close():
    """The pure pieces together (no bus): leader, two followers and their three allocation rounds."""
    world = World(sensor_range=2.5)
    world.add_robot("leader", 10.0, 10.0, 0.0)
    world.add_robot("a", 10 - 1.299, 10.75, 0.0)
    world.add_robot("b", 10 - 1.299, 9.25, 0.0)
    world.sense()
    m = Measured(world)
    leader = ReactiveDriver((0.0, 10.0), v_max=0.7)  # straight back west: a U-turn
    followers = {"a": FollowerDriver(), "b": FollowerDriver()}
    rank = {"a": 2, "b": 1}
    rounds = {n: Rounds(["a", "b"], hysteresis=0.75) for n in ("leader", "a", "b")}
    last = None
    changes = 0
    for _ in range(int(40 / DT)):
        seen = [_perceive(world, i) for i in range(3)]
        p = seen[0]
        if last is None or p.t - last[0] >= 0.2 - 1e-9:
            pts = make_slots([p.x, p.y, p.theta], "triangle", 2, 1.5)[:, :2]
            vel = np.zeros_like(pts) if last is None or leader.arrived else (pts - last[1]) / (p.t - last[0])
            carried, last = dict(rounds["leader"].assignment), (p.t, pts, vel)
            for n in rounds:
                rounds[n].open(p.t, 2, carried)
                for i, f in ((1, "a"), (2, "b")):
                    rounds[n].report(_report(f, rank[f], p.t, np.hypot(*(pts - [seen[i].x, seen[i].y]).T).tolist()))
            assert rounds["a"].assignment == rounds["b"].assignment == rounds["leader"].assignment
            changes += carried != rounds["leader"].assignment and bool(carried)
        v, omega = leader.command(p)
        vs, omegas = [v], [omega]
        for i, f in ((1, "a"), (2, "b")):
            k = rounds[f].assignment[f]
            target = last[1][k] + last[2][k] * (seen[i].t - last[0])
            v, omega = followers[f].command(seen[i], tuple(target), tuple(last[2][k]))
            vs.append(v)
            omegas.append(omega)
        m.step(DT, vs, omegas)
    assert leader.arrived
    assert changes == 1  # the followers swapped sides once as the leader turned, and only once
    assert min(m.separation.values()) >= SAFE_GAP - 1e-9 and m.contacts_begun == 0
    pts = last[1]
    for i, f in ((1, "a"), (2, "b")):
        assert followers[f].controller == "stop"
        assert np.hypot(*(pts[rounds[f].assignment[f]] - world.pose[i, :2])) <= 0.1


def test_formation_config_comes_from_the_scenario():
    s = load("heterogeneous").scenario
    assert formation_config(s, "robot-5") == {"group": "formationB", "members": ["robot-4", "robot-5", "robot-6"],
                                              "rank": 2, "leader": "robot-4", "shape": "triangle", "side": 1.5}
    assert formation_config(load("distributed").scenario, "robot-1") is None


# -- the formation over the bus ----------------------------------------------------------------------


class Member(Agent):
    """The least agent that takes part in a formation (the robot agent does the same in its setup)."""

    async def setup(self) -> None:
        c = self.config
        self.formation = FormationMember(self, group=c["group"], members=c["members"], rank=c["rank"],
                                         leader=c["leader"], side=1.5)

    async def takedown(self) -> None:
        self.formation.close()


def _group(run_id: str, group: str, names: list[str], ranks: list[int]) -> list[Member]:
    return [Member(n, run_id, {"group": group, "members": names, "rank": r, "leader": names[0]})
            for n, r in zip(names, ranks)]


def _collect(bus, key: str) -> tuple[asyncio.Queue[tuple[str, FormationSlots]], object]:
    got: asyncio.Queue[tuple[str, FormationSlots]] = asyncio.Queue()
    sub = bus.subscribe(key, lambda batch: [got.put_nowait((k, FormationSlots.model_validate_json(p)))
                                            for k, p in batch])
    return got, sub


async def _one_round(leader: Member, followers: list[Member], got, t: float, x: float = 0.0,
                     **kw) -> FormationSlots:
    """The leader publishes at ``t`` from ``(x, 0)``; wait for its message, then for every member to
    decide that round."""
    leader.formation.on_perception(_seen(leader.name, x, 0.0, 0.0, t=t), **kw)
    _key, m = await asyncio.wait_for(got.get(), 5)
    await wait_until(lambda: all(a.formation.rounds.decided == t for a in [leader, *followers]))
    return m


async def test_followers_agree_on_the_allocation_and_the_leader_publishes_it(bus, run_id):
    leader, a, b = _group(run_id, "g", ["lead", "fa", "fb"], [3, 2, 1])
    got, sub = _collect(bus, wkeys.formation_slots(run_id, "g"))
    try:
        async with leader.started(bus), a.started(bus), b.started(bus):
            # Leader at the origin heading east: slot 0 behind-right (-1.3, -0.75), slot 1 behind-left.
            # Both followers are nearest to slot 1; fb is nearer, fa ranks higher: fa gets it.
            a.formation.on_perception(_seen("fa", -1.3, 1.3))
            b.formation.on_perception(_seen("fb", -1.3, 1.0))
            first = await _one_round(leader, [a, b], got, 0.0)
            assert first.leader == "lead" and first.group == "g" and first.assignment == {}
            np.testing.assert_allclose(first.slots, [[-1.299, -0.75], [-1.299, 0.75]], atol=1e-3)
            assert a.formation.assignment == b.formation.assignment == {"fa": 1, "fb": 0}

            second = await _one_round(leader, [a, b], got, 0.2)
            assert second.assignment == {"fa": 1, "fb": 0} and not second.arrived
            (x, y), velocity = a.formation.target()
            assert (x, y) == pytest.approx((-1.299, 0.75), abs=1e-3) and velocity == (0.0, 0.0)
            assert a.formation.slot_error == pytest.approx(np.hypot(0.001, 0.55), abs=1e-3)
            assert b.formation.target()[0] == pytest.approx((-1.299, -0.75), abs=1e-3)
            assert leader.formation.target() is None and leader.formation.slot_error is None

            moving = await _one_round(leader, [a, b], got, 0.4, x=0.1)  # 0.1 m east in 0.2 s
            assert moving.velocity == pytest.approx((0.5, 0.0))
            np.testing.assert_allclose(moving.slot_velocities, [[0.5, 0.0], [0.5, 0.0]])
            assert not a.formation.leader_arrived
            third = await _one_round(leader, [a, b], got, 0.6, x=0.1, arrived=True)
            assert third.arrived and third.velocity == (0.0, 0.0)
            await wait_until(lambda: a.formation.leader_arrived and b.formation.leader_arrived)
    finally:
        sub.undeclare()


async def test_two_formations_in_one_world_keep_to_themselves(bus, run_id):
    east = _group(run_id, "formationA", ["lead-a", "a1", "a2"], [3, 2, 1])
    west = _group(run_id, "formationB", ["lead-b", "b1", "b2"], [3, 2, 1])
    got, sub = _collect(bus, wkeys.formation_slots(run_id, None))
    try:
        async with east[0].started(bus), east[1].started(bus), east[2].started(bus), \
                west[0].started(bus), west[1].started(bus), west[2].started(bus):
            # Every follower stands at the same spot behind its leader: the ranks decide in both groups.
            for group in (east, west):
                for f in group[1:]:
                    f.formation.on_perception(_seen(f.name, -1.3, 0.0))
            seen: dict[str, FormationSlots] = {}
            for t in (0.0, 0.2):
                for group in (east, west):
                    group[0].formation.on_perception(_seen(group[0].name, 0.0, 0.0, t=t))
                for _ in range(2):
                    key, m = await asyncio.wait_for(got.get(), 5)
                    assert key == wkeys.formation_slots(run_id, m.group)
                    seen[m.group] = m
                await wait_until(lambda t=t: all(m.formation.rounds.decided == t for m in east + west))
            assert seen["formationA"].leader == "lead-a" and seen["formationB"].leader == "lead-b"
            assert set(seen["formationA"].assignment) == {"a1", "a2"}
            assert set(seen["formationB"].assignment) == {"b1", "b2"}
            assert east[1].formation.assignment == east[2].formation.assignment == seen["formationA"].assignment
            assert west[1].formation.assignment == west[2].formation.assignment == seen["formationB"].assignment
    finally:
        sub.undeclare()
