"""The people yardstick's comparison column: the Coordinator learns the walks from the people's exact motion."""

from __future__ import annotations

from bench.people_spacetime import roadmap_timed
from scenarios.generate import generate


def test_the_walks_are_learned_once_each_person_has_turned():
    """People walk at least 3 m at 0.6 m/s before their first turn: their walks are known after 5 s, not at
    once, and well before the 12 s the comparison waits at most."""
    scenario, _ = generate("swap", 6, 0, people=2, give_way=False)
    known, timed = roadmap_timed(scenario)
    assert 5.0 <= known < 12.0
    assert timed is None or timed > 0.0
