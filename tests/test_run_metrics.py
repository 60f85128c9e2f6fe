"""The runner's own computations: formation error from the slots a leader publishes, obstacles added
at run time in clearance and collisions, the unexpected obstacles the world announced.

The pure parts are fed messages directly; one run (the distributed scenario with a parked robot and
two unexpected obstacles) checks them end to end, with formation slots the test itself publishes on
the run's bus."""

from __future__ import annotations

import asyncio
import json
import math
from pathlib import Path

import numpy as np
import pytest

from agents.processes import free_port
from agents.transport import Bus, ZenohOptions
from control.conflicts import SAFETY_RADIUS
from scenarios import load
from scenarios.metrics import Metrics
from scenarios.model import clearance
from tests.test_run_support import RunInThread, left_alive
from world import keys as wkeys

pytestmark = pytest.mark.process  # every test here starts processes

ROOT = Path(__file__).resolve().parent.parent  # the repository


def poses(t: float, **robots: tuple[float, float]) -> bytes:
    return json.dumps({"t": t, "robots": {n: {"x": x, "y": y, "theta": 0.0, "v": 0.0, "omega": 0.0}
                                          for n, (x, y) in robots.items()}}).encode()


def slots_key(run_id: str, group: str) -> str:
    return wkeys.formation_slots(run_id, group)


# -- pure --------------------------------------------------------------------------------------------------


def test_formation_error_is_each_robots_distance_to_its_slot_at_every_slots_message():
    m = Metrics(load("distributed").scenario, "r")
    m.on_message(wkeys.poses("r"), poses(1.0, **{"robot-1": (5, 5), "robot-2": (2, 2), "robot-3": (0, 0)}))
    slots = {"t": 1.0, "leader": "robot-1", "slots": [[2, 3], [3, 0]], "assignment": {"robot-2": 0, "robot-3": 1}}
    m.on_message(slots_key("r", "team"), json.dumps(slots).encode())
    m.on_message(wkeys.poses("r"), poses(1.05, **{"robot-1": (5, 5), "robot-2": (2, 2), "robot-3": (1, 0)}))
    m.on_message(slots_key("r", "team"), json.dumps(slots).encode())
    robots, run = m.robots(), m.run_wide()
    assert robots["robot-2"]["formation_error_m"] == {"mean": 1.0, "max": 1.0, "final": 1.0, "samples": 2}
    assert robots["robot-3"]["formation_error_m"] == {"mean": 2.5, "max": 3.0, "final": 2.0, "samples": 2}
    assert "formation_error_m" not in robots["robot-1"]  # the leader has no slot
    assert run["formation_error_m"] == {"team": {"mean": 1.75, "max": 3.0}}
    assert "formation_error_m" not in Metrics(load("distributed").scenario, "r").run_wide()  # no slots, no field


def test_a_slots_message_that_does_not_parse_is_not_counted_and_says_why():
    m = Metrics(load("distributed").scenario, "r")
    m.on_message(wkeys.poses("r"), poses(1.0, **{"robot-1": (5, 5)}))
    m.on_message(slots_key("r", "team"), json.dumps({"t": 1, "leader": "robot-1", "slots": [[0, 0]],
                                                     "assignment": {"robot-1": 3}}).encode())
    m.on_message(slots_key("r", "team"), b'{"t": 1, "leader": "robot-1"}')
    assert "formation_error_m" not in m.robots()["robot-1"] and m.ignored_count == 2
    assert "assignment" in m.ignored[0]["reason"] and "slots" in m.ignored[1]["reason"]
    assert m.ignored[0]["key"] == slots_key("r", "team")


def test_obstacles_added_at_run_time_count_in_clearance_and_collisions_where_they_are_now():
    m = Metrics(load("distributed").scenario, "r")
    m.on_message(wkeys.poses("r"), poses(0.0, **{"robot-3": (4, 10)}))
    clear = m.clearance["robot-3"]
    # A box moving at 1 m/s towards robot-3, from 2 m away: in contact one second later.
    m.on_message(wkeys.obstacles_add("r"), json.dumps({"id": "box", "x": 6, "y": 10, "radius": 0.3,
                                                       "vx": -1.0}).encode())
    m.on_message(wkeys.poses("r"), poses(0.5, **{"robot-3": (4, 10)}))
    assert m.clearance["robot-3"] == pytest.approx(min(clear, 1.5 - 0.3 - 0.2))
    m.on_message(wkeys.poses("r"), poses(1.9, **{"robot-3": (4, 10)}))
    m.on_message(wkeys.poses("r"), poses(1.95, **{"robot-3": (4, 10)}))  # still the same contact
    assert m.robots()["robot-3"]["collisions"] == 1 and m.run_wide()["collisions"] == 1
    assert m.run_wide()["contacts"] == [{"t": 1.9, "between": ["robot-3", "obstacle 'box'"],
                                         "where": {"robot-3": [4.0, 10.0]}, "modes": {"robot-3": "waiting"}}]
    assert m.run_wide()["injected"] == [{"id": "box", "t": 0.0, "x": 6.0, "y": 10.0, "radius": 0.3,
                                         "vx": -1.0, "vy": 0.0}]
    m.on_message(wkeys.obstacles_remove("r"), b'{"id": "box"}')
    m.on_message(wkeys.poses("r"), poses(2.0, **{"robot-3": (4, 10)}))
    m.on_message(wkeys.poses("r"), poses(2.05, **{"robot-3": (4.1, 10)}))
    assert m.robots()["robot-3"]["collisions"] == 1  # gone: no new contact


def test_mode_switches_carry_the_time_and_the_pose_of_the_switch():
    m = Metrics(load("distributed").scenario, "r")
    m.on_message(wkeys.mode("r", "robot-1"), b'{"mode": "waiting"}')  # before any pose: where it starts
    m.on_message(wkeys.poses("r"), poses(2.5, **{"robot-1": (3, 4)}))
    m.on_message(wkeys.mode("r", "robot-1"), b'{"mode": "avoidance"}')
    m.on_message(wkeys.mode("r", "robot-1"), b'{"mode": "avoidance"}')  # no change, no switch
    start = next(r.start for r in m.s.robots if r.name == "robot-1")
    assert m.robots()["robot-1"]["mode_switches"] == [{"t": 0.0, "mode": "waiting", "x": start.x, "y": start.y},
                                                      {"t": 2.5, "mode": "avoidance", "x": 3.0, "y": 4.0}]


def test_the_report_does_not_depend_on_hearing_the_first_poses():
    """The world's first poses (t = 0) may go out before its session knows the runner listens: paths are
    measured from where the robots start, so a run that missed them reports the same."""
    heard, missed = Metrics(load("distributed").scenario, "r"), Metrics(load("distributed").scenario, "r")
    start = next(r.start for r in heard.s.robots if r.name == "robot-1")
    heard.on_message(wkeys.poses("r"), poses(0.0, **{"robot-1": (start.x, start.y)}))
    for m in (heard, missed):
        m.on_message(wkeys.poses("r"), poses(0.05, **{"robot-1": (start.x + 0.05, start.y)}))
        m.on_message(wkeys.poses("r"), poses(0.1, **{"robot-1": (start.x + 0.1, start.y)}))
    assert heard.robots()["robot-1"] == missed.robots()["robot-1"]
    assert missed.robots()["robot-1"]["moving_from_s"] == 0.05
    assert missed.robots()["robot-1"]["path_length_m"] == pytest.approx(0.1)


def test_separations_and_clearances_count_the_starts_heard_or_not():
    """Where every robot moves away from the others at once, the smallest gaps are at the starts: a run that
    missed the t = 0 poses reports them too (a lock-step run's report was seen to differ in just that)."""
    heard, missed = Metrics(load("distributed").scenario, "r"), Metrics(load("distributed").scenario, "r")
    starts = {r.name: (r.start.x, r.start.y) for r in heard.s.robots}
    cx, cy = (sum(x for x, _ in starts.values()) / len(starts), sum(y for _, y in starts.values()) / len(starts))
    away = {n: (x + 0.2 * (x - cx), y + 0.2 * (y - cy)) for n, (x, y) in starts.items()}
    heard.on_message(wkeys.poses("r"), poses(0.0, **starts))
    for m in (heard, missed):
        m.on_message(wkeys.poses("r"), poses(0.05, **away))
    assert heard.robots() == missed.robots()
    assert heard.run_wide() == missed.run_wide()
    first = min(math.dist(starts[a], starts[b]) - heard.radius[a] - heard.radius[b]
                for a in starts for b in starts if a < b)
    assert missed.run_wide()["min_separation_m"] == pytest.approx(first, abs=1e-4)


def test_the_mode_at_a_time_is_the_last_one_said_for_it():
    """Whether the runner hears the "waiting" a robot says as it starts depends on when it subscribed: at one
    simulated time only the last mode counts, so a lock-step run reports the same switches every time."""
    heard, missed = Metrics(load("distributed").scenario, "r"), Metrics(load("distributed").scenario, "r")
    heard.on_message(wkeys.mode("r", "robot-1"), b'{"mode": "waiting", "t": 0.0}')
    for m in (heard, missed):
        m.on_message(wkeys.mode("r", "robot-1"), b'{"mode": "tracking", "t": 0.0, "x": 1.0, "y": 2.0}')
        m.on_message(wkeys.mode("r", "robot-1"), b'{"mode": "waiting", "t": 1.5, "x": 1.0, "y": 2.0}')
        m.on_message(wkeys.mode("r", "robot-1"), b'{"mode": "tracking", "t": 1.5, "x": 1.0, "y": 2.0}')
    assert heard.robots()["robot-1"]["mode_switches"] == missed.robots()["robot-1"]["mode_switches"] == [
        {"t": 0.0, "mode": "tracking", "x": 1.0, "y": 2.0}]


# -- end to end ------------------------------------------------------------------------------------------------


PARKED = (2.0, 10.0)  # robot-3 is given its start as goal: it stays there


@pytest.fixture
def scenario_with_extras(tmp_path):
    """The distributed scenario, robot-3 parked, one obstacle appearing at 2 s out of everyone's way and one
    appearing on robot-1's way once it comes within 3 m."""
    data = json.loads((ROOT / "specs" / "scenarios" / "distributed.json").read_text())
    data["name"] = "distributed-extras"
    data["organisation"] = str(ROOT / "specs" / "nav-distributed.xml")
    data["robots"][2]["goal"] = {"x": PARKED[0], "y": PARKED[1]}
    data["unexpected"] = [
        {"id": "crate-timed", "x": 14, "y": 10, "radius": 0.3, "appear_at": 2.0},
        # On robot-1's way from the central rock to its goal.
        {"id": "crate-trigger", "x": 15.0, "y": 15.7, "radius": 0.3, "trigger": {"robot": "robot-1", "within": 3.0}},
    ]
    path = tmp_path / "distributed-extras.json"
    path.write_text(json.dumps(data))
    return path


async def test_a_run_publishes_its_unexpected_obstacles_and_measures_the_formation_error(
        scenario_with_extras, tmp_path, run_id):
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    out = tmp_path / "run"
    published = 5
    with RunInThread(scenario_with_extras, out_dir=out, run_id=run_id, listen=endpoint, timeout_s=90) as run:
        await asyncio.to_thread(run.wait_listening, 30)
        bus = Bus.open(ZenohOptions(connect=(endpoint,)))
        moving, seen_trigger = asyncio.Event(), asyncio.Event()

        def on_poses(batch: list[tuple[str, bytes]]) -> None:
            for _key, payload in batch:
                p = json.loads(payload)["robots"].get("robot-1")
                if p and math.hypot(p["x"] - 2, p["y"] - 2) > 1.0:
                    moving.set()

        def on_perception(batch: list[tuple[str, bytes]]) -> None:
            for _key, payload in batch:
                if b"crate-trigger" in payload and any(o["id"] == "crate-trigger" and not o["known"]
                                                       for o in json.loads(payload)["obstacles"]):
                    seen_trigger.set()

        subs = [bus.subscribe(wkeys.poses(run_id), on_poses),
                bus.subscribe(wkeys.perception(run_id, "robot-1"), on_perception)]
        try:
            await asyncio.wait_for(moving.wait(), timeout=60)
            slots = {"t": 0.0, "leader": "robot-1", "slots": [[PARKED[0] + 1.0, PARKED[1]]],
                     "assignment": {"robot-3": 0}}
            for _ in range(published):
                bus.put(slots_key(run_id, "team"), json.dumps(slots).encode())
            await asyncio.wait_for(seen_trigger.wait(), timeout=30)  # the world has the triggered obstacle
        finally:
            for sub in subs:
                sub.undeclare()
            bus.close()
        report = await asyncio.to_thread(run.result, 90)

    assert report["completed"], report["reason"]
    appeared = report["unexpected"]
    assert [(u["id"], u["cause"]) for u in appeared] == [("crate-timed", "appear_at"), ("crate-trigger", "trigger")]
    assert appeared[0]["t"] >= 2.0 and appeared[1]["t"] > appeared[0]["t"]
    assert appeared[1] | {"t": 0} == {"id": "crate-trigger", "t": 0, "cause": "trigger", "x": 15.0, "y": 15.7,
                                      "radius": 0.3}
    robot_1 = report["robots"]["robot-1"]
    avoided = [s for s in robot_1["mode_switches"] if s["mode"] == "avoidance" and s["t"] >= appeared[1]["t"]]
    assert avoided and math.hypot(avoided[0]["x"] - 15.0, avoided[0]["y"] - 15.7) < 2.0, robot_1["mode_switches"]
    assert robot_1["reached_goal"] and robot_1["min_clearance_m"] > 0
    assert report["injected"] == []  # the runner's own obstacles are not someone else's injections
    assert report["robots"]["robot-3"]["formation_error_m"] == {"mean": 1.0, "max": 1.0, "final": 1.0,
                                                               "samples": published}
    assert report["formation_error_m"] == {"team": {"mean": 1.0, "max": 1.0}}
    assert report["collisions"] == 0
    assert left_alive(out) == {}


@pytest.mark.parametrize("name", ["distributed", "warehouse", "centralised"])
def test_clearance_of_many_robots_at_once_is_the_scenarios_clearance_of_each(name):
    s = load(name).scenario.model_copy(update={"moving": []})  # people: the test below
    m = Metrics(s, "r")
    b = s.bounds
    rng = np.random.default_rng(7)
    xy = np.column_stack([rng.uniform(b.x_min - 1, b.x_max + 1, 400), rng.uniform(b.y_min - 1, b.y_max + 1, 400)])
    gaps, which = m._clearances(xy)
    for (x, y), gap, what in zip(xy, gaps, which):
        expected, expected_what = clearance(s, float(x), float(y))
        assert gap == pytest.approx(expected, abs=1e-9) and what == expected_what, (x, y)


def test_people_count_in_clearance_and_collisions_where_the_poses_say_they_are():
    s = load("warehouse").scenario
    person = next(d for d in s.moving if d.id == "person-1")
    m = Metrics(s, "r")
    assert m.moving_at["person-1"] == tuple(person.waypoints[0])  # until a poses message says: its start
    message = json.loads(poses(5.0, **{"robot-1": (20.4, 5.0)}))
    message["obstacles"] = {"person-1": {"x": 20.0, "y": 5.0, "vx": 0.0, "vy": 0.6}}
    m.on_message(wkeys.poses("r"), json.dumps(message).encode())
    assert m.clearance["robot-1"] == pytest.approx(0.4 - person.radius - 0.25)
    assert m.run_wide()["contacts"][0]["between"] == ["robot-1", "obstacle 'person-1'"]


def test_supervised_separation_counts_only_robots_both_tracking_authorised_paths():
    m = Metrics(load("distributed").scenario, "r")
    for robot, mode in (("robot-1", "tracking"), ("robot-2", "tracking"), ("robot-3", "avoidance")):
        m.on_message(wkeys.mode("r", robot), json.dumps({"mode": mode}).encode())
    m.on_message(wkeys.poses("r"), poses(3.0, **{"robot-1": (0, 0), "robot-2": (2, 0), "robot-3": (2.5, 0)}))
    run = m.run_wide()
    radius = m.radius["robot-1"]
    assert run["min_separation_supervised_m"] == pytest.approx(2.0 - 2 * radius)  # not robot-3's 0.5 m
    assert run["closest_supervised"] == {"t": 3.0, "between": ["robot-1", "robot-2"]}
    assert run["min_separation_m"] == pytest.approx(0.5 - 2 * radius)
    assert Metrics(load("distributed").scenario, "r").run_wide()["min_separation_supervised_m"] is None


def test_a_supervised_pair_that_starts_close_counts_once_apart():
    """Robot-2 granted a path out of where it avoided robot-1 (0.3 m apart): the Supervisor could not keep
    the safety radius there; from when they are apart, it could, and the gap counts."""
    m = Metrics(load("distributed").scenario, "r")
    for robot in ("robot-1", "robot-2"):
        m.on_message(wkeys.mode("r", robot), json.dumps({"mode": "tracking"}).encode())
    radius = m.radius["robot-1"]
    close = 2 * radius + 0.1  # centres: less than the safety radius
    m.on_message(wkeys.poses("r"), poses(1.0, **{"robot-1": (0, 0), "robot-2": (close, 0)}))
    m.on_message(wkeys.poses("r"), poses(1.1, **{"robot-1": (0, 0), "robot-2": (close - 0.05, 0)}))
    m.on_message(wkeys.poses("r"), poses(1.5, **{"robot-1": (0, 0), "robot-2": (SAFETY_RADIUS + 0.01, 0)}))
    assert m.run_wide()["min_separation_supervised_m"] is None  # at the radius, held there: not yet apart
    assert m.run_wide()["supervised_started_close"] == 1
    m.on_message(wkeys.poses("r"), poses(2.0, **{"robot-1": (0, 0), "robot-2": (2.0, 0)}))  # apart now
    m.on_message(wkeys.poses("r"), poses(3.0, **{"robot-1": (0, 0), "robot-2": (1.0, 0)}))  # and back closer
    run = m.run_wide()
    assert run["min_separation_supervised_m"] == pytest.approx(1.0 - 2 * radius)
    assert run["closest_supervised"] == {"t": 3.0, "between": ["robot-1", "robot-2"]}
    # out of tracking and back in while close: it starts close again, and is not counted until apart
    m.on_message(wkeys.mode("r", "robot-2"), json.dumps({"mode": "avoidance"}).encode())
    m.on_message(wkeys.poses("r"), poses(4.0, **{"robot-1": (0, 0), "robot-2": (close, 0)}))
    m.on_message(wkeys.mode("r", "robot-2"), json.dumps({"mode": "tracking"}).encode())
    m.on_message(wkeys.poses("r"), poses(5.0, **{"robot-1": (0, 0), "robot-2": (close - 0.1, 0)}))
    assert m.run_wide()["min_separation_supervised_m"] == pytest.approx(1.0 - 2 * radius)
    assert m.run_wide()["supervised_started_close"] == 2
