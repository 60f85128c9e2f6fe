"""Generated scenarios (scenarios/generate.py, ``robotopia generate``): they load with no problem and no
warning, keep the separations promised, have the shape their kind says, and the same seed gives the
same bytes. No process is started."""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import pytest

from institution.roles import solve
from institution.spec.validate import validate
from robotopia import cli as robotopia_cli
from scenarios import load_file
from scenarios.generate import KINDS, SEPARATION, generate, write
from scenarios.model import clearance

SIZES, SEEDS = (8, 16), (0, 3)


def options(kind: str) -> dict:
    """People and unexpected obstacles wherever they fit (a rotation's lines are too short for the latter)."""
    return {"people": 2, "unexpected": 0 if kind == "rotation" else 2}


@pytest.fixture(scope="module")
def written(tmp_path_factory) -> dict[tuple[str, int, int], Path]:
    out = tmp_path_factory.mktemp("generated")
    return {(kind, n, seed): write(*generate(kind, n, seed, **options(kind)), out)
            for kind, n, seed in itertools.product(KINDS, SIZES, SEEDS)}


def cases():
    return list(list(itertools.product(KINDS, SIZES, SEEDS)))


@pytest.mark.parametrize("kind,n,seed", cases())
def test_a_written_scenario_loads_with_no_problem_and_no_warning(written, kind, n, seed):
    entry = load_file(written[(kind, n, seed)])
    s = entry.scenario
    assert entry.warnings == []
    assert s.name.startswith(f"{kind}-{n}-s{seed}") and s.organisation == f"{s.name}.xml"
    assert [r.name for r in s.robots] == [f"robot-{i}" for i in range(1, n + 1)]
    assert s.expected.collisions == 0 and s.timeouts.sim >= 60 + 8 * n and s.timeouts.wall >= 300 + 20 * n
    assert len(s.moving) == 2 and all(d.waypoints and d.speed > 0 and d.give_way == 0.3 for d in s.moving)
    assert len(s.unexpected) == options(kind)["unexpected"] and all(u.appear_at for u in s.unexpected)


@pytest.mark.parametrize("kind,n,seed", cases())
def test_starts_and_goals_are_apart_and_clear(written, kind, n, seed):
    s = load_file(written[(kind, n, seed)]).scenario
    for label in ("start", "goal"):
        points = [(getattr(r, label).x, getattr(r, label).y) for r in s.robots]
        for a, b in itertools.combinations(points, 2):
            assert math.dist(a, b) >= SEPARATION - 1e-9, (label, a, b)
        for r, p in zip(s.robots, points):
            assert s.bounds.inside(*p, r.radius + 0.3)
            assert clearance(s, *p)[0] >= r.radius + 0.3 - 1e-9, (label, p)
    standing = [(r.start.x, r.start.y) for r in s.robots] + [(r.goal.x, r.goal.y) for r in s.robots]
    for d in s.moving:  # people walk clear of the places where robots stand
        a, b = d.waypoints
        for k in range(21):
            p = (a[0] + (b[0] - a[0]) * k / 20, a[1] + (b[1] - a[1]) * k / 20)
            assert min(math.dist(p, q) for q in standing) >= d.radius + 0.2 + 0.3 - 1e-6
    for u in s.unexpected:  # down on a straight line, before any robot (at v_max) can be under it
        on = [r for r in s.robots if _to_segment((u.x, u.y), (r.start.x, r.start.y), (r.goal.x, r.goal.y)) < 1e-2]
        assert on
        assert all(math.dist((u.x, u.y), (r.start.x, r.start.y)) - u.appear_at * s.v_max >= u.radius + r.radius
                   for r in s.robots)


def _to_segment(p, a, b) -> float:
    dx, dy = b[0] - a[0], b[1] - a[1]
    t = max(0.0, min(1.0, ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / (dx * dx + dy * dy)))
    return math.dist(p, (a[0] + t * dx, a[1] + t * dy))


def starts_goals(kind: str, n: int, seed: int, **kw):
    s, _ = generate(kind, n, seed, **kw)
    return s, [(r.start.x, r.start.y) for r in s.robots], [(r.goal.x, r.goal.y) for r in s.robots]


@pytest.mark.parametrize("n,seed", list(itertools.product((8, 9, 16), SEEDS)))
def test_circle_goals_are_the_opposite_robots_starts(n, seed):
    s, starts, goals = starts_goals("circle", n, seed)
    assert sorted(goals) == sorted(starts) and all(g != p for g, p in zip(goals, starts))
    centre = (s.bounds.x_max / 2, s.bounds.y_max / 2)
    radius = math.dist(starts[0], centre)
    assert radius >= 3.0 - 1e-3 and all(abs(math.dist(p, centre) - radius) < 1e-2 for p in starts)
    if n % 2 == 0:  # diametrically opposite
        assert all(math.dist(g, p) == pytest.approx(2 * radius, abs=1e-2) for g, p in zip(goals, starts))


@pytest.mark.parametrize("n,seed", list(itertools.product(SIZES, SEEDS)))
def test_rotation_goals_are_the_next_robots_starts(n, seed):
    _, starts, goals = starts_goals("rotation", n, seed)
    assert goals == starts[1:] + starts[:1]


@pytest.mark.parametrize("n,seed", list(itertools.product(SIZES, SEEDS)))
def test_swap_has_one_door_and_robots_on_both_sides_changing_side(n, seed):
    s, starts, goals = starts_goals("swap", n, seed, door=1.5)
    (south, north) = sorted(s.walls, key=lambda w: w.y0)
    wall_x = south.x0
    assert south.x1 == north.x0 == north.x1 == wall_x
    assert north.y0 - south.y1 == pytest.approx(1.5)  # the door
    west = [p for p in starts if p[0] < wall_x]
    assert len(west) == n // 2 and len(starts) - len(west) == n // 2
    assert sorted(goals) == sorted(starts)
    assert all((p[0] < wall_x) != (g[0] < wall_x) and g == (pytest.approx(2 * wall_x - p[0]), p[1])
               for p, g in zip(starts, goals))


@pytest.mark.parametrize("n", SIZES)
def test_warehouse_goals_are_in_the_aisles_half_of_them_other_robots_starts(n):
    s, starts, goals = starts_goals("warehouse", n, 1)
    assert len(s.polygons) >= 6
    shared = [g for g in goals if g in starts]
    assert len(shared) == n // 2 and all(g != p for g, p in zip(goals, starts))


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("mode", ["prp", "centralised", "distributed"])
def test_the_organisation_validates_and_every_robot_plays_its_role(tmp_path, kind, mode):
    s, xml = generate(kind, 8, 0, mode=mode)
    assert s.mode == mode
    path = tmp_path / s.organisation
    path.write_text(xml, encoding="utf-8")
    spec, problems = validate(path)
    assert problems == [] and spec.id == s.name
    assignment = solve(spec.structural, ["supervisor"] + [r.name for r in s.robots])
    assert {(a.agent, a.role) for a in assignment.assignment} == \
        {("supervisor", "rSupervisor")} | {(f"robot-{i}", f"rRobot-{i}") for i in range(1, 9)}


@pytest.mark.parametrize("kind", KINDS)
def test_the_same_seed_gives_the_same_bytes(tmp_path, kind):
    first = write(*generate(kind, 8, 5, **options(kind)), tmp_path / "a")
    second = write(*generate(kind, 8, 5, **options(kind)), tmp_path / "b")
    assert first.read_bytes() == second.read_bytes()
    assert first.with_suffix(".xml").read_bytes() == second.with_suffix(".xml").read_bytes()


@pytest.mark.parametrize("kind", ["crossing", "warehouse"])
def test_another_seed_gives_another_layout(kind):
    _, starts, goals = starts_goals(kind, 8, 0)
    _, other_starts, other_goals = starts_goals(kind, 8, 1)
    assert (starts, goals) != (other_starts, other_goals)


def test_options_name_the_scenario_and_reach_it():
    s, _ = generate("swap", 8, 2, mode="centralised", coordination="fifo", people=1, give_way=False,
                    unexpected=1, door=1.5)
    assert s.name == "swap-8-s2-centralised-fifo-door1.5-p1-nogiveway-u1"
    assert s.coordination == "fifo" and s.mode == "centralised" and s.moving[0].give_way == 0
    assert generate("circle", 8)[0].coordination == "mapf"


def call(argv: list[str], capsys) -> tuple[int, str, str]:
    try:
        code = robotopia_cli.main(argv)
    except SystemExit as exc:
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def test_the_command_writes_files_that_list_lists(tmp_path, capsys):
    out = tmp_path / "gen"
    for kind in KINDS:
        code, stdout, err = call(["generate", kind, "--robots", "8", "--seed", "1", "--out", str(out),
                                  "--people", "1"], capsys)
        assert code == 0 and err == ""
        assert Path(stdout.strip()).is_file() and Path(stdout.strip()).parent == out
    code, stdout, err = call(["generate", "swap", "--robots", "6", "--out", str(out), "--mode", "centralised",
                              "--coordination", "fifo", "--no-give-way", "--people", "1", "--unexpected", "1",
                              "--door", "1.4"], capsys)
    assert code == 0 and stdout.strip().endswith("swap-6-s0-centralised-fifo-door1.4-p1-nogiveway-u1.json")
    code, stdout, err = call(["list", "--dir", str(out)], capsys)
    assert code == 0 and err == ""
    assert len(stdout.splitlines()) == len(KINDS) + 1


@pytest.mark.parametrize("argv,says", [
    (["generate", "circle", "--robots", "1"], "at least 2 robots"),
    (["generate", "spiral", "--robots", "8"], "unknown kind"),
    (["generate", "swap", "--robots", "8", "--door", "0.5"], "too narrow"),
    (["generate", "circle", "--robots", "8", "--mode", "teleport"], "unknown navigation mode"),
    (["generate", "circle", "--robots", "8", "--coordination", "chaos"], "unknown coordination"),
    (["generate", "rotation", "--robots", "8", "--unexpected", "1"], "no room"),
    (["generate", "circle", "--robots", "many"], "not a whole number"),
    (["generate", "circle", "--robots", "8", "--out", "{file}/sub"], "cannot write there"),
    (["generate", "circle", "--robots", "8", "--out", "{file}"], "not a directory"),
])
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, argv, says):
    (tmp_path / "a-file").write_text("x")
    argv = [a.replace("{file}", str(tmp_path / "a-file")) for a in argv]
    if "--out" not in argv:
        argv += ["--out", str(tmp_path / "out")]
    code, stdout, err = call(argv, capsys)
    assert code == 2 and stdout == "" and "Traceback" not in err
    lines = [line for line in err.splitlines() if line.strip() and not line.startswith(("usage:", "  "))]
    assert len(lines) == 1 and "error:" in lines[0] and says in lines[0], err
