"""The people yardstick's comparison column: the Coordinator learns the walks from the people's exact motion."""

from __future__ import annotations

import numpy as np

from bench.people_spacetime import TICK, roadmap_driven, roadmap_timed
from scenarios.generate import generate
from world.core import _loop_position


def test_the_walks_are_learned_once_each_person_has_turned():
    """People walk at least 3 m at 0.6 m/s before their first turn: their walks are known after 5 s, not at
    once, and well before the 12 s the comparison waits at most."""
    scenario, _ = generate("swap", 6, 0, people=2, give_way=False)
    known, timed = roadmap_timed(scenario)
    assert 5.0 <= known < 12.0
    assert timed is None or timed > 0.0


def test_the_roadmap_driven_to_the_tick_keeps_clear_of_people_and_robots():
    """Checked against the world's own motion of the person, not the Coordinator's prediction of it."""
    scenario, _ = generate("swap", 4, 0, people=1, give_way=False)
    paths: dict = {}
    arrivals = roadmap_driven(scenario, horizon=60.0, paths=paths)
    assert isinstance(arrivals, dict) and len(arrivals) == 4, arrivals
    t0 = float(paths.pop("t0")[0])
    person = scenario.moving[0]
    centres = np.stack([paths[r.name] for r in scenario.robots])  # (N, T + 1, 2)
    for k in range(centres.shape[1]):
        px, py, _, _ = _loop_position(np.asarray(person.waypoints, float), person.speed * (t0 + k * TICK))
        assert np.hypot(centres[:, k, 0] - px, centres[:, k, 1] - py).min() > 0.8, k
        gaps = np.hypot(*(centres[:, None, k] - centres[None, :, k]).transpose(2, 0, 1))
        assert gaps[np.triu_indices(len(gaps), 1)].min() >= 0.7 - 1e-9, k
