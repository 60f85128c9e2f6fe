"""The robot's config (:class:`robot.config.RobotConfig`): validated at setup, errors name the field; the roles a
robot wants come from the parsed specification; the map travels in a file, not on the command line."""

from __future__ import annotations

import asyncio
import errno
import json
import subprocess
import sys
from pathlib import Path

import pytest

from agents import keys
from agents.acl import BusError
from institution.spec.model import OrganisationSpec
from robot import RobotAgent
from robot.config import ConfigError, RobotConfig, RobotMap
from robot.formation import FormationConfig
from scenarios import Entry, load
from scenarios.model import Wall
from scenarios.robots import robot_configs, robot_map
from scenarios.run import write_robot_configs
from tests.conftest import agent_options, wait_until
from world import keys as wkeys
from world.models import Command, Disc, Mode

#: Linux's limit on one command-line argument (MAX_ARG_STRLEN, 32 pages): execve fails with E2BIG beyond it.
MAX_ARG_STRLEN = 128 * 1024


# -- the model ----------------------------------------------------------------------------------------


def test_a_typo_or_a_bad_value_is_an_error_naming_the_field():
    with pytest.raises(ConfigError) as info:
        RobotConfig.parse({"v_max": 0, "gaol": {"x": 1, "y": 2}, "formation": {"group": "g"}}, "robot-7")
    text = str(info.value)
    assert text.startswith("robot-7: invalid config")
    assert "v_max: Input should be greater than 0" in text
    assert "gaol: Extra inputs are not permitted" in text
    assert "formation.members: Field required" in text
    with pytest.raises(ConfigError, match="invalid config: map, map_file: give one of them"):
        RobotConfig.parse({"map": {}, "map_file": "/tmp/map.json"})
    with pytest.raises(ConfigError, match="hold: Input should be a finite number"):
        RobotConfig.parse('{"hold": NaN}')


def test_the_defaults_are_the_agents_former_ones():
    c = RobotConfig()
    assert (c.radius, c.v_max, c.omega_max, c.goal_tolerance, c.planner_resolution) == (0.2, 1.0, 2.0, 0.3, 0.1)
    assert (c.lockstep, c.hold, c.startup_hold, c.world_timeout, c.mode_timeout) == (True, 1.5, 30.0, 30.0, 15.0)
    assert (c.stuck_after, c.min_reactive, c.safety_radius) == (3.0, 1.0, 0.7)
    assert (c.role_manager, c.context_manager, c.supervisor, c.world) == \
        ("role-manager", "context-manager", "supervisor", "world")
    assert c.avoidance() == {} and c.load_map() == RobotMap()


def test_the_configs_of_a_scenario_round_trip_through_their_json():
    entry = load("heterogeneous")
    configs = robot_configs(entry, entry.spec, "r")
    for config in configs.values():
        assert RobotConfig.parse(config.model_dump_json()) == config
    follower = configs["robot-5"]
    assert follower.formation == FormationConfig(group="formationB", members=["robot-4", "robot-5", "robot-6"],
                                                 rank=2, leader="robot-4", shape="triangle", side=1.5)
    assert follower.map is not None and follower.map_file is None  # inline unless a file is given


def test_the_roles_wanted_are_the_specifications_roles_not_text_in_it():
    entry = load("prp")
    assert [c.wants for c in robot_configs(entry).values()] == [["rRobot-1"], ["rRobot-2"], ["rRobot-3"]]
    # The same spec without the role rRobot-2 (its id still in the XML's scenes, norms ...): robot-2 offers nothing.
    roles = {k: v for k, v in entry.spec.structural.roles.items() if k != "rRobot-2"}
    spec = entry.spec.model_copy(update={"structural": entry.spec.structural.model_copy(update={"roles": roles})})
    assert isinstance(spec, OrganisationSpec)
    assert [c.wants for c in robot_configs(entry, spec).values()] == [["rRobot-1"], [], ["rRobot-3"]]


def test_the_map_is_read_from_its_file_and_a_bad_file_is_named(tmp_path):
    entry = load("warehouse")
    configs = write_robot_configs(entry, tmp_path, "r", tmp_path / "organisation.xml")
    config = configs["robot-1"]
    assert config.map is None and config.map_file == (tmp_path / "map.json").resolve()
    assert config.load_map() == robot_map(entry.scenario)
    with pytest.raises(ConfigError, match=r"map_file: cannot read .*nowhere\.json"):
        config.model_copy(update={"map_file": tmp_path / "nowhere.json"}).load_map()
    (tmp_path / "bad.json").write_text('{"bounds": [0, 0, 1], "walls": []}')
    with pytest.raises(ConfigError, match=r"map_file: .*bad\.json is not a map: bounds"):
        config.model_copy(update={"map_file": tmp_path / "bad.json"}).load_map()


async def test_a_robot_with_a_bad_config_stops_in_setup_and_says_why(bus, run_id):
    errors = []
    sub = bus.subscribe(keys.errors(run_id), lambda batch: errors.extend(BusError.model_validate_json(p)
                                                                         for _k, p in batch))
    try:
        with pytest.raises(ConfigError, match="robot-1: invalid config: v_max: Input should be greater than 0"):
            async with RobotAgent("robot-1", run_id, {"v_max": -1.0}).started(bus):
                pass
        bus.flush()
        for _ in range(100):  # delivered through the loop: wait for it (bounded), however loaded the machine
            if errors:
                break
            await asyncio.sleep(0.05)
    finally:
        sub.undeclare()
    assert [(e.agent, e.kind) for e in errors] == [("robot-1", "invalid-config")]
    assert "v_max" in errors[0].reason


# -- processes ------------------------------------------------------------------------------------------


def big_map_entry(walls: int = 3000, discs: int = 1500) -> Entry:
    """The PRP scenario with thousands of small walls and discs in a strip along its top edge (away from
    the robots): inline, the map alone passes the per-argument limit twice over."""
    entry = load("prp")
    s = entry.scenario
    b = s.bounds
    width = b.x_max - b.x_min
    extra_walls = [Wall(id=f"w{k}", x0=b.x_min + width * k / walls, y0=b.y_max - 0.3,
                        x1=b.x_min + width * (k + 0.5) / walls, y1=b.y_max - 0.3) for k in range(walls)]
    extra_discs = [Disc(id=f"d{k}", x=b.x_min + width * (k + 0.5) / discs, y=b.y_max - 0.6, radius=0.005)
                   for k in range(discs)]
    big = s.model_copy(update={"walls": [*s.walls, *extra_walls], "obstacles": [*s.obstacles, *extra_discs]})
    return Entry(path=entry.path, scenario=big, spec=entry.spec)


def test_the_big_maps_inline_config_is_refused_as_an_argument():
    """What the runner did before: the map inline in ``--config``. The kernel refuses to start such a process."""
    entry = big_map_entry()
    old_argument = robot_configs(entry, entry.spec, "r")["robot-1"].model_dump_json()
    assert len(old_argument) > 2 * MAX_ARG_STRLEN
    with pytest.raises(OSError) as refused:  # execve fails: nothing is started
        subprocess.run([sys.executable, "-c", "pass", old_argument], check=False)
    assert refused.value.errno == errno.E2BIG


@pytest.mark.process
async def test_a_map_too_large_for_the_command_line_reaches_the_robot_in_a_file(processes, router, router_bus,
                                                                                 me, run_id, tmp_path):
    entry = big_map_entry()
    spec_file = tmp_path / "organisation.xml"
    spec_file.write_text(entry.scenario.organisation_path(entry.path).read_text())
    configs = write_robot_configs(entry, tmp_path, run_id, spec_file)  # what the runner does
    argument = configs["robot-1"].model_dump_json()
    assert len(argument) < 4096

    commands, modes = [], []
    subs = [router_bus.subscribe(wkeys.command(run_id, "robot-1"),
                                 lambda batch: commands.extend(Command.model_validate_json(p) for _k, p in batch)),
            router_bus.subscribe(wkeys.mode(run_id, "robot-1"),
                                 lambda batch: modes.extend(Mode.model_validate_json(p) for _k, p in batch))]
    # The robot's setup waits for the world's presence: this test stands in for the world (it adds nothing else).
    world = router_bus.token(keys.presence(run_id, "world"))
    try:
        process = processes.spawn_agent("robot-1", "robot:RobotAgent", run_id, agent_options(router), argument)
        await me.presence.wait_for("robot-1", timeout=60)
        assert process.poll() is None
        log = (tmp_path / "logs" / "robot-1.log").read_text()
        n_walls, n_discs = len(entry.scenario.all_walls()), len(entry.scenario.obstacles)
        assert f"map: {n_walls} walls, {n_discs} discs from {tmp_path.resolve() / 'map.json'}" in log
        # Its setup said what it does, from the model; in lock-step it commands only in answer to the world's
        # perceptions (the world sends the current one when it sees the robot go live; none here).
        await wait_until(lambda: modes, timeout=10)
        assert modes[0] == Mode(mode="waiting") and commands == []
    finally:
        world.undeclare()
        for sub in subs:
            sub.undeclare()


@pytest.mark.process
def test_an_agents_config_may_be_a_file_and_a_bad_one_stops_it_naming_the_field(processes, router, run_id,
                                                                               tmp_path):
    config = tmp_path / "robot.json"
    config.write_text(json.dumps({"v_max": 1.0, "clearence": 0.2}))

    def argv(name: str, file: Path) -> list[str]:
        return ["python", "-m", "agents", "run", "robot:RobotAgent", "--name", name, "--run-id", run_id,
                "--connect", router, "--config", f"@{file}"]

    process = processes.spawn("robot-1", argv("robot-1", config))
    assert process.wait(timeout=60) == 1
    log = (tmp_path / "logs" / "robot-1.log").read_text()
    # The last line says why, alone (the traceback above it is for the developer).
    assert log.rstrip().splitlines()[-1] == "error: robot-1: invalid config: clearence: Extra inputs are not permitted"
    missing = processes.spawn("robot-2", argv("robot-2", tmp_path / "none.json"))
    assert missing.wait(timeout=60) == 2
    assert f"--config: cannot read {tmp_path / 'none.json'}" in (tmp_path / "logs" / "robot-2.log").read_text()


# -- the wire JSON, now built from the models --------------------------------------------------------------


def test_poses_and_perceptions_keep_their_keys_and_shapes():
    from world.core import DiscBody, WallBody, World
    from world.process import perception_json, poses_json

    world = World(sensor_range=2.0)
    world.add_robot("a", 0.0, 0.0, 0.0, 0.2)
    world.add_robot("b", 1.0, 0.0, 3.0, 0.25)
    world.put_disc(DiscBody("rock", 0.0, 1.5, 1, known=True))  # an int radius stays a number
    world.walls = [WallBody("w", -1.0, -1.0, 1.0, -1.0)]
    assert json.loads(poses_json(world)) == {  # no moving obstacle: no "obstacles" key at all
        "t": 0.0, "robots": {"a": {"x": 0.0, "y": 0.0, "theta": 0.0, "v": 0.0, "omega": 0.0},
                             "b": {"x": 1.0, "y": 0.0, "theta": 3.0, "v": 0.0, "omega": 0.0}}}
    world.put_disc(DiscBody("cart", 5.0, 5.0, 0.5, vx=0.5))
    assert json.loads(poses_json(world))["obstacles"] == {
        "cart": {"x": 5.0, "y": 5.0, "vx": 0.5, "vy": 0.0, "radius": 0.5}}
    world.sensing = None
    seen = json.loads(perception_json(world, 0))
    assert list(seen) == ["t", "step", "robot", "x", "y", "theta", "range", "robots", "obstacles", "walls"]
    assert (seen["robot"], seen["step"], seen["range"]) == ("a", 0, 2.0)
    assert [list(r) for r in seen["robots"]] == [["name", "x", "y", "radius", "distance", "v"]]
    assert seen["obstacles"][0] == {"id": "rock", "x": 0.0, "y": 1.5, "radius": 1, "vx": 0.0, "vy": 0.0,
                                    "known": True, "distance": pytest.approx(0.5)}
    assert [list(w) for w in seen["walls"]] == [["id", "x", "y", "distance"]]
