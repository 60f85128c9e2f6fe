"""Properties of hierarchical action selection: aON / oAN events and hysteresis."""

import numpy as np
import pytest

from control.selection import ActionSelector, SelectionParams, Situation, select

PRM = SelectionParams(danger_distance=0.8, clear_distance=1.2)


def _run(mode, distances, unexpected=True, bearing=0.0):
    sel = ActionSelector(PRM)
    return [sel.update(mode, Situation(d, bearing, unexpected, 5.0)) for d in distances]


def test_unexpected_obstacle_preempts_tracking_then_clears():
    d = np.r_[np.linspace(3.0, 0.5, 30), np.linspace(0.5, 3.0, 30)]
    out = _run("tracking", d)
    events = [(i, s.event) for i, s in enumerate(out) if s.event]
    assert [e for _, e in events] == ["aON", "oAN"]
    on, off = events[0][0], events[1][0]
    assert d[on] <= PRM.danger_distance and d[on - 1] > PRM.danger_distance
    assert d[off] > PRM.clear_distance and d[off - 1] <= PRM.clear_distance
    assert all(s.controller == "avoidance" for s in out[on:off])
    assert out[off].controller == "tracking" and out[0].controller == "tracking"


def test_hysteresis_no_chatter_inside_band():
    rng = np.random.default_rng(3)
    d = np.r_[1.0, 0.7, rng.uniform(0.81, 1.19, 200)]  # trigger once, then jitter inside the band
    out = _run("tracking", d)
    assert [s.event for s in out if s.event] == ["aON"]
    quiet = _run("tracking", rng.uniform(0.81, 1.19, 200))  # never below danger: nothing at all
    assert all(s.event is None and s.controller == "tracking" for s in quiet)


def test_known_or_behind_obstacles_do_not_preempt_tracking():
    assert all(s.event is None for s in _run("tracking", [0.3] * 5, unexpected=False))
    assert all(s.event is None for s in _run("tracking", [0.3] * 5, bearing=np.pi))


def test_other_modes():
    s, _ = select("reactive", Situation(0.5, 0.0, False, 5.0), False, PRM)
    assert s.controller == "avoidance" and s.event is None
    s, _ = select("reactive", Situation(goal_distance=0.01), False, PRM)
    assert s.controller == "stop"
    s, _ = select("follower", Situation(goal_distance=0.01), False, PRM)
    assert s.controller == "formation"
    s, avoiding = select("stop", Situation(0.1, 0.0, True), True, PRM)
    assert s.controller == "stop" and not avoiding
    with pytest.raises(ValueError):
        select("dance", Situation(), False, PRM)
