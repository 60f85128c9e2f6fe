"""The coordinated robot's state table: the module docstring's table and ``TRANSITIONS`` say the same, and
every state can be reached from where a robot begins (``holding``)."""

from __future__ import annotations

import math
import re
from collections import deque

import robot.coordinated as coordinated
from robot.coordinated import TRANSITIONS

BORDER = re.compile(r"^=+( +=+)+$")
LITERAL = re.compile(r"``([^`]+)``")


def table_lines() -> list[str]:
    """The lines of the docstring's (only) simple table: its border and every line up to the last border."""
    lines = (coordinated.__doc__ or "").splitlines()
    borders = [k for k, line in enumerate(lines) if BORDER.match(line)]
    assert len(borders) == 3, f"expected one simple table (3 border lines), found borders at {borders}"
    return lines[borders[0]:borders[2] + 1]


def columns(border: str) -> list[tuple[int, int]]:
    return [(m.start(), m.end()) for m in re.finditer(r"=+", border)]


def cells(line: str, cols: list[tuple[int, int]]) -> list[str]:
    """The text of each column: each word goes to the last column starting at or before it (a word that
    runs into the margin still belongs to the column it started in)."""
    out = [""] * len(cols)
    for m in re.finditer(r"\S+", line):
        k = max(i for i, (start, _) in enumerate(cols) if start <= m.start()) if m.start() >= cols[0][0] else 0
        out[k] = f"{out[k]} {m.group()}".strip()
    return out


def documented() -> dict[tuple[str, str], str]:
    lines = table_lines()
    cols = columns(lines[0])
    header = cells(lines[1], cols)
    assert header[:3] == ["state", "event", "next state"], header
    rows: dict[tuple[str, str], str] = {}
    for line in lines[3:-1]:
        state, event, nxt = (LITERAL.match(cell) for cell in cells(line, cols)[:3])
        assert state and event and nxt, f"a row without state, event and next state: {line!r}"
        key = (state.group(1), event.group(1))
        assert key not in rows, f"{key} twice in the table"
        rows[key] = nxt.group(1)
    return rows


def test_the_docstring_table_is_the_transitions_table():
    docs = documented()
    assert len(docs) >= 14  # the parser read the table (not an empty one)
    missing_in_code = sorted(set(docs) - set(TRANSITIONS))
    missing_in_docs = sorted(set(TRANSITIONS) - set(docs))
    assert not missing_in_code, f"documented but not in TRANSITIONS: {missing_in_code}"
    assert not missing_in_docs, f"in TRANSITIONS but not documented: {missing_in_docs}"
    differ = {k: (docs[k], TRANSITIONS[k]) for k in docs if docs[k] != TRANSITIONS[k]}
    assert not differ, f"(state, event): (documented, coded) next states differ: {differ}"


def test_the_parser_sees_events_with_literals_in_their_description():
    docs = documented()
    assert docs[("parked", "poll")] == "asking"  # its event cell also holds ``parked_poll``
    assert docs[("driving", "obstacle")] == "blocked"  # its description also holds ``blocked``
    assert docs[("giving-way", "clear")] == "returning"  # its state runs into the column margin


def test_the_docstring_table_is_well_formed_rst():
    lines = table_lines()
    cols = columns(lines[0])
    assert all(line == lines[0] for line in (lines[2], lines[-1])), "the borders differ"
    for line in lines[1:-1]:
        for (_, end), (start, _) in zip(cols[:-1], cols[1:]):
            assert not line[end:start].strip(), f"text in a column margin: {line!r}"


def reachable(start: str) -> set[str]:
    seen, todo = {start}, deque([start])
    while todo:
        state = todo.popleft()
        for (source, _), target in TRANSITIONS.items():
            if source == state and target not in seen:
                seen.add(target)
                todo.append(target)
    return seen


def test_every_state_is_reachable_from_holding():
    states = {s for s, _ in TRANSITIONS} | set(TRANSITIONS.values())
    assert states == {"asking", "driving", "following", "holding", "parked", "giving-way", "returning", "blocked"}
    assert reachable("holding") == states


def test_from_every_state_a_robot_can_hold_again():
    """No state is a dead end: from each, some events lead back to ``holding``."""
    states = {s for s, _ in TRANSITIONS} | set(TRANSITIONS.values())
    assert {s for s, _ in TRANSITIONS} == states
    for state in states:
        assert "holding" in reachable(state) or state == "holding", f"from {state!r} a robot never holds again"


def test_a_way_back_that_gets_no_closer_is_given_up_and_the_robot_rejoins_from_where_it_is():
    """Stepped aside far (round a disc, a second person) and held on the way back: after ``BACK_PATIENCE``
    of no progress it stops trying, and its next ask asks for a plan from where it is (``rejoin``)."""
    import logging
    from types import SimpleNamespace

    from robot.give_way import BACK_PATIENCE
    from world.models import Perception

    robot = SimpleNamespace(robot_config=SimpleNamespace(v_max=1.0, omega_max=2.0),
                            tracking=SimpleNamespace(radius=0.2, map=SimpleNamespace(discs={}, walls={})),
                            log=logging.getLogger("test"), controller="")
    c = coordinated.Coordinated(robot)  # type: ignore[arg-type]
    c.state, c.standing_at, c.resume = "returning", (0.0, 0.0), True
    c.side.go_back(2.0, 0.0, (0.0, 0.0), 0.0)
    t, commanded = 0.0, False
    while c.state == "returning":  # every command ignored: it stays 2 m from where it stood
        seen = Perception.model_validate({"t": t, "step": round(t / 0.05), "robot": "r", "x": 2.0, "y": 0.0,
                                          "theta": 0.0, "range": 2.0, "robots": [], "obstacles": [], "walls": []})
        v, omega = c.control(seen)
        commanded |= abs(v) + abs(omega) > 0
        t += 0.05
        assert t < BACK_PATIENCE + 1.0
    assert commanded and t >= BACK_PATIENCE  # it did try to go back, for the whole patience
    assert c.state == "blocked" and c.rejoin and c.standing_at is None and not c.resume


def test_a_driving_robot_held_where_it_is_asks_again():
    """Driving its released legs but held in place (the guard, a robot whose plan was re-solved meanwhile):
    after ``STALL`` seconds it asks, driving on, so that a plan re-solved since reaches it; not before."""
    import logging
    from types import SimpleNamespace

    from world.models import Perception

    asked: list[float] = []
    robot = SimpleNamespace(robot_config=SimpleNamespace(v_max=1.0, omega_max=2.0),
                            tracking=SimpleNamespace(radius=0.2, map=SimpleNamespace(knows=lambda _: True, discs={},
                                                                                     walls={})),
                            log=logging.getLogger("test"), controller="",
                            deliberate=lambda _: asked.append(t) or True)
    c = coordinated.Coordinated(robot)  # type: ignore[arg-type]
    c.route.start(1, (0.0, 0.0))
    c.route.extend(1, 0, [(3.0, 0.0), (6.0, 0.0)])  # two legs: not on its last one
    c.state = "driving"
    t = 0.0
    while not asked:
        seen = Perception.model_validate({"t": t, "step": round(t / 0.05), "robot": "r", "x": 0.0, "y": 0.0,
                                          "theta": 0.0, "range": 2.0, "robots": [], "obstacles": [], "walls": []})
        v, _ = c.control(seen)  # every command ignored: it stays where it is
        assert v > 0 or t < 0.1, "it stopped driving"
        t += 0.05
        assert t < coordinated.STALL + 1.0
    assert coordinated.STALL < asked[0] <= coordinated.STALL + 0.1, asked
    assert c.state == "asking" and c.driving_on


def test_a_robot_told_to_drive_but_held_in_place_gives_way_to_a_person_walking_into_it():
    """Its route says drive on west at 1 m/s, but it stands (the guard holds it in a door): a person walking
    north across its place 0.45 m behind it would miss a robot driving on, not one standing there, and it
    must be judged as it is, standing. Before, judged by its command, it stood in the door while the person
    brushed past it (``swap --robots 8 --seed 8 --people 2 --no-give-way``)."""
    import logging
    from types import SimpleNamespace

    from world.models import Perception

    # Its asks are never sent (something else is being decided): it drives on, asking at every step.
    robot = SimpleNamespace(robot_config=SimpleNamespace(v_max=1.0, omega_max=2.0),
                            tracking=SimpleNamespace(radius=0.2, map=SimpleNamespace(knows=lambda _: True, discs={},
                                                                                     walls={})),
                            log=logging.getLogger("test"), controller="", deliberate=lambda _: False)
    c = coordinated.Coordinated(robot)  # type: ignore[arg-type]
    c.route.start(1, (0.0, 0.0))
    c.route.extend(1, 0, [(-3.0, 0.0), (-6.0, 0.0)])
    c.state = "driving"
    states, commands = [], []
    for k in range(80):  # 4 s: the person walks north along x = 0.45, from 2.4 m south of its way
        t = 0.05 * k
        person = {"id": "person-1", "x": 0.45, "y": -2.4 + 0.6 * t, "radius": 0.3, "vx": 0.0, "vy": 0.6,
                  "known": True, "distance": 1.0}
        seen = Perception.model_validate({"t": t, "step": k, "robot": "r", "x": 0.0, "y": 0.0, "theta": math.pi,
                                          "range": 2.0, "robots": [], "obstacles": [person], "walls": []})
        v, _ = c.control(seen)  # every command ignored: it stays where it is
        states.append(c.state)
        commands.append(v)
    assert max(commands[:10]) > 0.5, "it was not told to drive: the test tests nothing"
    assert "giving-way" in states, states


def test_a_robot_whose_timed_path_just_ended_at_its_goal_gives_way_and_comes_back_there():
    """Its timed path ended at its goal a step ago (``holding``, not yet ``parked``), and a person walks at it:
    it steps aside and comes back to its goal, where it stands now, not to where it stood before it set off;
    and it goes back there however long people keep it away. Before, it headed for its start across the
    person's walk and gave up its goal (``circle --robots 16 --seed 0 --people 2 --no-give-way``: robot-12
    ended 3.4 m from its goal)."""
    import logging
    from types import SimpleNamespace

    from control.unicycle import step
    from world.models import Perception

    goal = (0.0, 0.0)
    robot = SimpleNamespace(robot_config=SimpleNamespace(v_max=1.0, omega_max=2.0),
                            tracking=SimpleNamespace(radius=0.2, map=SimpleNamespace(knows=lambda _: True, discs={},
                                                                                     walls={}),
                                                     goal_distance=lambda pose: math.dist(pose[:2], goal),
                                                     goal_tolerance=0.1),
                            log=logging.getLogger("test"), controller="", navigation_mode="tracking", arrived=False,
                            deliberate=lambda _: False)  # its asks are never sent: it only gives way
    c = coordinated.Coordinated(robot)  # type: ignore[arg-type]
    c.state, c.standing_at = "holding", (-3.0, 2.0)  # where it stood before its first plan
    pose, person, states = (0.0, 0.0, 0.3), [-4.0, 0.05], []
    for k in range(280):  # 14 s; the person walks east at 0.8 m/s, straight through its goal
        t = 0.05 * k
        walker = {"id": "person-1", "x": person[0], "y": person[1], "radius": 0.25, "vx": 0.8, "vy": 0.0,
                  "known": True, "distance": math.dist(person, pose[:2])}
        seen = Perception.model_validate({"t": t, "step": k, "robot": "r", "x": pose[0], "y": pose[1],
                                          "theta": pose[2], "range": 5.0, "robots": [],
                                          "obstacles": [walker] if walker["distance"] < 5.0 else [], "walls": []})
        v, omega = c.control(seen)
        states.append(c.state)
        pose = tuple(float(q) for q in step(pose, v, omega, 0.05))
        person[0] += 0.8 * 0.05
        assert math.dist(person, pose[:2]) > 0.45, f"contact at t={t:.2f}"
    assert "giving-way" in states and c.settled
    assert c.state == "holding" and math.dist(pose[:2], goal) < 0.1, (c.state, pose)
