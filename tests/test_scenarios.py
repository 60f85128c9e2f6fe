"""Scenario files: every shipped one loads and is runnable by its organisation; broken ones say file and field."""

from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path

import pytest

from scenarios import SCENARIO_DIR, ScenarioError, discover, load, load_file
from scenarios.cli import add_list_command
from scenarios.run import main as run_main
from world.process import world_from_scenario

SHIPPED = ["centralised", "distributed", "formation", "formation-unexpected", "heterogeneous", "prp", "warehouse"]


def run_list(directory: Path, capsys: pytest.CaptureFixture[str]) -> tuple[int, list[str], str]:
    parser = argparse.ArgumentParser()
    add_list_command(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(["list", "--dir", str(directory)])
    code = args.func(args)
    out, err = capsys.readouterr()
    return code, out.splitlines(), err


@pytest.mark.parametrize("name", SHIPPED)
def test_every_shipped_scenario_loads_and_builds_its_world(name: str) -> None:
    entry = load(name)
    s = entry.scenario
    assert s.name == name and entry.path == SCENARIO_DIR / f"{name}.json"
    world = world_from_scenario(s.to_world())
    assert world.names == [r.name for r in s.robots]
    assert set(world.discs) == {d.id for d in s.obstacles + s.moving}  # unexpected ones come later
    assert len(world.walls) == len(s.all_walls())
    # an unexpected obstacle turns into the message that makes it appear
    for u in s.unexpected:
        assert u.add().id == u.id and (u.appear_at is None) != (u.trigger is None)


def test_the_catalogue_holds_the_shipped_scenarios() -> None:
    entries, errors = discover()
    assert errors == []
    assert [e.name for e in entries] == sorted(SHIPPED)
    assert {e.scenario.mode for e in entries} == {"centralised", "distributed", "prp", "formation",
                                                   "heterogeneous", "warehouse"}


def test_thesis_scenarios_give_every_robot_a_role() -> None:
    for name in SHIPPED:
        assert load(name).warnings == [], name


def test_unexpected_obstacles_sit_on_a_robots_straight_path() -> None:
    """The thesis places them in the way: a robot going straight to its goal would hit them."""
    for name in ["centralised", "prp", "formation-unexpected", "heterogeneous"]:
        s = load(name).scenario
        for u in s.unexpected:
            if u.vx or u.vy:
                continue
            hits = [r.name for r in s.robots if r.goal is not None
                    and _distance_to_segment((u.x, u.y), (r.start.x, r.start.y), (r.goal.x, r.goal.y))
                    < u.radius + r.radius]
            assert hits, f"{name}: {u.id} is on no robot's straight path"


def _distance_to_segment(p, a, b) -> float:
    (px, py), (ax, ay), (bx, by) = p, a, b
    dx, dy = bx - ax, by - ay
    t = max(0.0, min(1.0, ((px - ax) * dx + (py - ay) * dy) / (dx * dx + dy * dy)))
    return ((px - ax - t * dx) ** 2 + (py - ay - t * dy) ** 2) ** 0.5


def test_formations_have_one_leader_per_group_who_plays_a_leader_role() -> None:
    for name, groups in [("formation", 1), ("formation-unexpected", 1), ("heterogeneous", 2)]:
        entry = load(name)
        leaders = [r for r in entry.scenario.robots if r.leader]
        assert len(leaders) == groups and len(entry.scenario.formations) == groups


def test_warehouse_is_large_with_people_walking() -> None:
    entry = load("warehouse")
    s = entry.scenario
    assert len(s.robots) >= 20 and len(s.moving) >= 3
    assert all(d.waypoints and d.speed > 0 for d in s.moving)
    assert s.polygons and s.organisation.endswith("nav-warehouse.xml")  # one robot role per robot
    world = world_from_scenario(s.to_world())
    assert len(world.names) == len(s.robots)


def test_robots_the_organisation_has_no_role_for_are_reported_not_hidden(tmp_path: Path) -> None:
    def fourth(data: dict) -> None:
        data["robots"].append({**data["robots"][0], "name": "robot-4", "start": {"x": 5, "y": 5, "theta": 0},
                               "goal": {"x": 15, "y": 15}})
    entry = load(broken(tmp_path, fourth))  # nav-prp.xml has three robot roles
    assert entry.warnings and "play no role" in entry.warnings[0]
    assert entry.idle == ["robot-4"]


def test_run_refuses_robots_that_would_play_no_role(tmp_path: Path, capsys) -> None:
    def fourth(data: dict) -> None:
        data["robots"].append({**data["robots"][0], "name": "robot-4", "start": {"x": 5, "y": 5, "theta": 0},
                               "goal": {"x": 15, "y": 15}})
    path = broken(tmp_path, fourth)
    # Refused before anything starts: no process, no output directory.
    assert run_main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"error: {path}: robots: 1 robot(s) would play no role")
    assert "robot-4" in err[0] and not (tmp_path / "out").exists()


def test_load_by_path_and_unknown_name(tmp_path: Path) -> None:
    assert load(SCENARIO_DIR / "prp.json").name == "prp"
    with pytest.raises(ScenarioError, match="no scenario named 'nope'.*known: centralised"):
        load("nope")


# -- broken files ---------------------------------------------------------------------------------------


def broken(tmp_path: Path, change, name: str = "prp") -> Path:
    """A copy of a shipped scenario in ``tmp_path``, its organisation copied next to it, with ``change`` applied."""
    data = json.loads((SCENARIO_DIR / f"{name}.json").read_text())
    spec = (SCENARIO_DIR / data["organisation"]).resolve()
    shutil.copy(spec, tmp_path / spec.name)
    data["organisation"] = spec.name
    change(data)
    path = tmp_path / f"{data['name']}.json"
    path.write_text(json.dumps(data))
    return path


def problems_of(path: Path) -> str:
    with pytest.raises(ScenarioError) as info:
        load_file(path)
    assert info.value.file == str(path)
    text = str(info.value)
    assert all(line.startswith(f"{path}: ") for line in text.splitlines())
    return text


def test_a_copy_in_another_folder_loads(tmp_path: Path) -> None:
    assert load_file(broken(tmp_path, lambda d: None)).name == "prp"


def test_unknown_field_is_named(tmp_path: Path) -> None:
    text = problems_of(broken(tmp_path, lambda d: d["robots"][1].update(colour="blue")))
    assert "robots[1].colour: unknown field" in text


def test_duplicate_robot_is_named(tmp_path: Path) -> None:
    def dup(d): d["robots"][2]["name"] = "robot-1"
    assert "robots[2].name: robot 'robot-1' is listed 2 times" in problems_of(broken(tmp_path, dup))


def test_start_inside_an_obstacle_is_named(tmp_path: Path) -> None:
    def inside(d): d["robots"][0]["start"].update(x=10.0, y=4.0)  # rock-1's centre
    assert "robots[0].start: (10.0, 4.0) is 0.00 m from obstacle 'rock-1'" in problems_of(broken(tmp_path, inside))


def test_goal_outside_the_map_is_named(tmp_path: Path) -> None:
    def outside(d): d["robots"][1]["goal"].update(x=25.0)
    assert "robots[1].goal: (25.0, 2.0) is not inside the map" in problems_of(broken(tmp_path, outside))


def test_start_inside_a_shelf_is_named(tmp_path: Path) -> None:
    def on_shelf(d): d["robots"][3]["start"].update(x=12.0, y=5.5)
    text = problems_of(broken(tmp_path, on_shelf, "warehouse"))
    assert "robots[3].start:" in text and "rack-w1" in text


def test_missing_organisation_is_named(tmp_path: Path) -> None:
    def gone(d): d["organisation"] = "no-such.xml"
    assert "organisation: 'no-such.xml' is not a file" in problems_of(broken(tmp_path, gone))


def test_invalid_organisation_is_named(tmp_path: Path) -> None:
    def bad(d):
        (tmp_path / "bad.xml").write_text("<organisational-specification")
        d["organisation"] = "bad.xml"
    assert "organisation: 'bad.xml' is not a valid specification" in problems_of(broken(tmp_path, bad))


def test_too_few_robots_for_the_roles(tmp_path: Path) -> None:
    def two(d):
        d["robots"] = d["robots"][:2]
        d["expected"]["transitions"].pop("robot-3")
    assert "robots: the roles of 'nav-prp.xml' cannot be played by these 2 robot(s)" in problems_of(
        broken(tmp_path, two))


def test_unexpected_obstacle_needs_one_cause_and_a_known_robot(tmp_path: Path) -> None:
    def both(d):
        d["unexpected"][0]["appear_at"] = 1.0
        d["unexpected"][1]["trigger"] = {"robot": "robot-9", "within": 2.0}
    text = problems_of(broken(tmp_path, both))
    assert "unexpected[0]: give exactly one of appear_at" in text


def test_unknown_transition_and_robot_in_expected(tmp_path: Path) -> None:
    def wrong(d):
        d["expected"]["transitions"]["robot-2"] = ["aON9"]
        d["expected"]["reach_goal"] = ["robot-7"]
    text = problems_of(broken(tmp_path, wrong))
    assert "expected.transitions.robot-2[0]: 'nav-prp.xml' has no transition 'aON9'" in text
    assert "expected.reach_goal[0]: no robot 'robot-7'" in text


def test_formation_needs_one_leader(tmp_path: Path) -> None:
    def two_leaders(d):
        d["robots"][1]["leader"] = True
        d["robots"][1]["goal"] = {"x": 27, "y": 11}
    text = problems_of(broken(tmp_path, two_leaders, "formation"))
    assert "group 'formation' has 2 leaders" in text


def test_name_must_match_the_file(tmp_path: Path) -> None:
    path = broken(tmp_path, lambda d: None)
    path = path.rename(tmp_path / "other.json")
    assert "name: 'prp' differs from the file's name 'other'" in problems_of(path)


def test_not_json(tmp_path: Path) -> None:
    path = tmp_path / "x.json"
    path.write_text("{")
    assert f"{path}: (file): not JSON" in problems_of(path)


# -- list -----------------------------------------------------------------------------------------------


def test_list_prints_one_scenario_per_line_name_first(capsys: pytest.CaptureFixture[str]) -> None:
    code, lines, err = run_list(SCENARIO_DIR, capsys)
    assert code == 0
    assert [line.split()[0] for line in lines] == sorted(SHIPPED)
    warehouse = next(line for line in lines if line.startswith("warehouse"))
    assert warehouse.split()[1:3] == ["warehouse", "20"]
    assert "warning" not in err


def test_list_reports_a_broken_file_and_still_lists_the_good_ones(tmp_path: Path,
                                                                   capsys: pytest.CaptureFixture[str]) -> None:
    broken(tmp_path, lambda d: None)
    broken(tmp_path, lambda d: d.update(name="typo", colour="red"))
    code, lines, err = run_list(tmp_path, capsys)
    assert code == 2
    assert [line.split()[0] for line in lines] == ["prp"]
    assert f"{tmp_path / 'typo.json'}: colour: unknown field" in err
