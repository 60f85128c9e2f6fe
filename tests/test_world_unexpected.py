"""When the scenario's unexpected obstacles are due (pure; the world process asks after every step)."""

from world.models import Unexpected
from world.unexpected import UnexpectedSchedule


def test_unexpected_obstacles_are_due_once_each_at_their_time_or_on_their_trigger():
    timed = Unexpected(id="a", x=5, y=5, radius=0.3, appear_at=2.0)
    triggered = Unexpected(id="b", x=10, y=0, radius=0.3, trigger={"robot": "r1", "within": 3.0})
    schedule = UnexpectedSchedule([timed, triggered])
    assert schedule.due(1.95, {"r1": (0, 0)}) == []
    assert [(u, a.cause) for u, a in schedule.due(2.0, {"r1": (6.0, 0)})] == [(timed, "appear_at")]
    assert schedule.due(2.05, {"r2": (10, 0)}) == []  # another robot does not trigger it
    assert [(u, a.cause) for u, a in schedule.due(2.1, {"r1": (7.0, 0)})] == [(triggered, "trigger")]  # within 3 m
    assert schedule.due(3.0, {"r1": (10, 0)}) == []  # never twice
    assert [a.model_dump() for a in schedule.done] == [
        {"id": "a", "t": 2.0, "cause": "appear_at", "x": 5.0, "y": 5.0, "radius": 0.3},
        {"id": "b", "t": 2.1, "cause": "trigger", "x": 10.0, "y": 0.0, "radius": 0.3}]
    assert timed.add().model_dump() == {"id": "a", "x": 5.0, "y": 5.0, "radius": 0.3, "vx": 0.0, "vy": 0.0}


def test_an_obstacle_due_on_a_robot_waits_until_the_place_is_free():
    pallet = Unexpected(id="p", x=5, y=5, radius=0.5, appear_at=2.0)
    schedule = UnexpectedSchedule([pallet], radii={"r1": 0.25})
    assert schedule.due(2.0, {"r1": (5.7, 5)}) == []  # 0.7 m: the discs would be 0.05 m apart
    assert [u for u, _ in schedule.due(2.5, {"r1": (5.9, 5)})] == [pallet]  # 0.15 m apart: free
    assert schedule.done[0].t == 2.5
