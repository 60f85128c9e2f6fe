"""Coordination benchmark: our system end to end against ORCA (RVO2) on the same instances, and the lower bound.

    .venv/bin/python bench/coordination.py [--quick] [--peers-python .venv-peers/bin/python]
                                           [--kinds circle,swap] [--sizes 8,16] [--seeds 1]
                                           [--run-timeout S] [--out DIR] [--write]
                                           [--people K [--no-give-way]] [--unexpected K]

For each kind (circle, rotation, swap, crossing, warehouse) and N = 8, 16, 32 robots (``--quick``: N = 8,
one seed), an instance is generated (``scenarios.generate.generate(kind, robots=N, seed=S)``) and
written as a scenario file (``scenarios.generate.write``); then, on that file:

* **ours**: ``python -m robotopia.cli run FILE --out DIR --timeout S``, every participant its own process,
  lock-step; read from ``report.json``: completed, contacts (``collisions``), the smallest robot-robot
  centre distance (``min_separation_m`` + the two radii: the instances' robots all have one radius), the
  makespan (``makespan_s``), the sum of the robots' ``time_to_goal_s``, and the solver's time when the
  report has a ``coordination`` section (``—`` otherwise);
* **ORCA**: ``bench/orca.py FILE`` in the peers' environment (its docstring says what is simulated);
* **lower bound**: each robot alone on the map, its shortest path (``control.planning``'s navigation
  function, shortcut and smoothed: exact where the straight line is free, else within the grid's few
  per cent) over its ``v_max``; makespan bound = the largest, sum bound = the sum.

With ``--people K`` every instance has K people walking to and fro through the robots' ways (``--no-give-way``:
people who do not give way), and ``--write`` fills its own section; likewise ``--unexpected K``: K static
obstacles that no map shows appear on robots' ways (``scenarios.generate``), which ORCA is told of from the
start (``bench/orca.py``).

Then the solver alone: ``coordination.mapf.solve`` on warehouse roadmaps of 100 and 300 robots.

stdout: a markdown table per kind and the solver's; ``--write`` puts them into BENCHMARKS.md under
``## Coordination (bench/coordination.py)``, replacing that section. The last line is a JSON object.

The solver's time of a run is the sum of its joint solves (``coordination.solves[].time_s``); the solver
alone runs with the Supervisor's settings (:class:`coordination.coordinator.Coordinator`: separation,
clearance).
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))  # before bench/ itself, whose world.py would hide the world package

from scenarios.generate import generate, write  # noqa: E402

KINDS = ("circle", "rotation", "swap", "crossing", "warehouse")
SIZES = (8, 16, 32)
SOLVER_SIZES = (100, 300)
SECTION = "## Coordination (bench/coordination.py)"
#: The section of runs with people (``--people K``): its own, so that both stay in BENCHMARKS.md.
SECTION_PEOPLE = "## Coordination with people (bench/coordination.py --people)"
#: The section of runs with unexpected obstacles (``--unexpected K``).
SECTION_UNEXPECTED = "## Coordination with unexpected obstacles (bench/coordination.py --unexpected)"
DASH = "—"


# -- instances ------------------------------------------------------------------------------------------






# -- lower bound ----------------------------------------------------------------------------------------------


def lower_bounds(scenario) -> tuple[float | None, float | None]:
    """``(makespan bound, sum bound)``: every robot alone on the map at its ``v_max`` (None: one has no path)."""
    from control.geometry import Circle, Polygon, wall
    from control.planning import plan_navigation_function

    b = scenario.bounds
    obstacles = [Circle(d.x, d.y, d.radius) for d in scenario.obstacles]
    obstacles += [wall(w.x0, w.y0, w.x1, w.y1) for w in scenario.all_walls()]
    obstacles += [Polygon(p.points) for p in scenario.polygons]
    times = []
    for r in scenario.robots:
        if r.goal is None:
            continue
        v = r.v_max or scenario.v_max or 1.0
        res = plan_navigation_function((r.start.x, r.start.y), (r.goal.x, r.goal.y), obstacles, r.radius, 0.0,
                                       resolution=0.1, bounds=(b.x_min, b.y_min, b.x_max, b.y_max))
        if not res.ok:
            return None, None
        times.append(res.length / v)
    return (max(times), sum(times)) if times else (None, None)


# -- the two systems ---------------------------------------------------------------------------------------------


def run_ours(path: Path, out: Path, timeout_s: float) -> dict:
    """Our system end to end on ``path``; the figures of its report (``error`` if it gave none)."""
    cmd = [sys.executable, "-m", "robotopia.cli", "run", str(path), "--out", str(out), "--timeout", f"{timeout_s:g}"]
    started = time.monotonic()
    try:
        done = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=timeout_s + 120)
    except subprocess.TimeoutExpired:
        return {"error": f"no answer in {timeout_s + 120:g} s"}
    wall = time.monotonic() - started
    report_path = out / "report.json"
    lines = [ln for ln in done.stdout.splitlines() if ln.startswith("{")]
    if lines:
        report_path = Path(json.loads(lines[-1]).get("report") or report_path)
    if not report_path.exists():
        tail = (done.stderr.strip().splitlines() or ["(nothing on stderr)"])[-1]
        return {"error": f"exit {done.returncode}: {tail}"}
    report = json.loads(report_path.read_text(encoding="utf-8"))
    robots = report.get("robots", {})
    radii = 2 * max((r.radius for r in _scenario_robots(path)), default=0.0)
    times = [r.get("time_to_goal_s") for r in robots.values()]
    gap = report.get("min_separation_m")
    solves = (report.get("coordination") or {}).get("solves") or []
    solver = sum(s["time_s"] for s in solves) if solves else None  # every joint solve of the run
    return {
        "completed": bool(report.get("completed")),
        "reached": sum(bool(r.get("reached_goal")) for r in robots.values()),
        "robots": len(robots),
        "collisions": report.get("collisions"),
        "min_centre_distance": None if gap is None else gap + radii,
        "min_separation_supervised_m": report.get("min_separation_supervised_m"),
        "makespan": report.get("makespan_s"),
        "sum_of_times": sum(times) if times and all(t is not None for t in times) else None,
        "solver_s": solver,
        "wall_s": round(wall, 1),
        "reason": report.get("reason"),
    }


def _scenario_robots(path: Path):
    from scenarios.model import parse

    return parse(path).robots


def run_orca(path: Path, peers_python: str, timeout_s: float = 600.0) -> dict:
    cmd = [peers_python, str(ROOT / "bench" / "orca.py"), str(path)]
    try:
        done = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=timeout_s)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return {"error": f"{type(exc).__name__}: {exc}"}
    lines = [ln for ln in done.stdout.splitlines() if ln.startswith("{")]
    if done.returncode != 0 or not lines:
        tail = (done.stderr.strip().splitlines() or ["(nothing on stderr)"])[-1]
        return {"error": f"exit {done.returncode}: {tail}"}
    return json.loads(lines[-1])


# -- the solver alone ---------------------------------------------------------------------------------------------


def solver_alone(sizes: tuple[int, ...], generate, seed: int = 0, time_limit: float = 5.0) -> list[dict]:
    """``coordination.mapf.solve`` on warehouse roadmaps; one row per size (``error`` when it cannot run).

    The arguments follow the signatures agreed for the modules being written (bounds as
    ``(x_min, y_min, x_max, y_max)``, discs ``(K, 3)``, walls ``(M, 4)``, terminals the starts then the goals).
    """
    import numpy as np

    from coordination.coordinator import Coordinator
    from coordination.mapf import solve
    from coordination.roadmap import build_roadmap

    rows = []
    for n in sizes:
        try:
            scenario, _ = generate("warehouse", robots=n, seed=seed)
        except Exception as exc:  # noqa: BLE001 - one row says what failed
            rows.append({"robots": n, "error": f"generate: {type(exc).__name__}: {exc}"})
            continue
        b = scenario.bounds
        discs = np.array([(d.x, d.y, d.radius) for d in scenario.obstacles], float).reshape(-1, 3)
        walls = np.array([(w.x0, w.y0, w.x1, w.y1) for w in scenario.all_walls()], float).reshape(-1, 4)
        starts = [(r.start.x, r.start.y) for r in scenario.robots]
        goals = [(r.goal.x, r.goal.y) for r in scenario.robots]
        radius = max(r.radius for r in scenario.robots)
        t0 = time.perf_counter()
        c = Coordinator((b.x_min, b.y_min, b.x_max, b.y_max), discs, walls)  # the Supervisor's settings
        roadmap, ids = build_roadmap((b.x_min, b.y_min, b.x_max, b.y_max), discs, walls, radius,
                                     clearance=c.clearance, separation=c.separation,
                                     terminals=np.array(starts + goals, float))
        built = time.perf_counter() - t0
        ids = list(ids)
        t0 = time.perf_counter()
        solution = solve(roadmap, ids[:n], ids[n:], time_limit=time_limit, seed=seed)
        wall = time.perf_counter() - t0
        rows.append({"robots": n, "solved": bool(solution.solved), "time_s": float(solution.time_s),
                     "wall_s": wall, "roadmap_s": built})
    return rows


# -- tables -------------------------------------------------------------------------------------------------------


def _f(x: Any, digits: int = 1) -> str:
    if x is None:
        return DASH
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, float):
        return f"{x:.{digits}f}"
    return str(x)


def _orca_state(o: dict) -> str:
    if "error" in o:
        return f"error: {o['error']}"
    if o["completed"]:
        return "yes"
    why = "deadlock" if o.get("deadlock") else "timeout"
    return f"no ({why}, {o['reached']}/{o['robots']})"


def _ours_state(r: dict) -> str:
    if "error" in r:
        return f"error: {r['error']}"
    return "yes" if r["completed"] else f"no ({r['reached']}/{r['robots']})"


HEADER = ("| N | seed | completed | contacts | min centre (m) | makespan (s) | sum of times (s) | LB makespan (s) "
          "| LB sum (s) | solver (s) | ORCA completed | ORCA makespan (s) | ORCA contacts | makespan / ORCA |")


def kind_table(kind: str, rows: list[dict]) -> str:
    lines = [f"**{kind}**", "", HEADER, "|" + "---:|" * 2 + "---|" + "---:|" * 7 + "---|" + "---:|" * 3]
    for row in rows:
        if "error" in row:
            lines.append(f"| {row['robots']} | {row['seed']} | {row['error']} |" + " |" * 11)
            continue
        ours, orca = row["ours"], row["orca"]
        ratio = None
        if ours.get("makespan") and orca.get("makespan"):
            ratio = ours["makespan"] / orca["makespan"]
        lines.append("| " + " | ".join([
            str(row["robots"]), str(row["seed"]), _ours_state(ours), _f(ours.get("collisions")),
            _f(ours.get("min_centre_distance"), 2), _f(ours.get("makespan")), _f(ours.get("sum_of_times")),
            _f(row["lb_makespan"]), _f(row["lb_sum"]), _f(ours.get("solver_s"), 3), _orca_state(orca),
            _f(orca.get("makespan")), _f(orca.get("collisions")), _f(ratio, 2)]) + " |")
    return "\n".join(lines)


def solver_table(rows: list[dict]) -> str:
    lines = ["**solver alone** (`coordination.mapf.solve`, warehouse roadmaps, time limit 5 s)", "",
             "| robots | solved | solver time_s | wall (s) | roadmap built (s) |", "|---:|---|---:|---:|---:|"]
    for r in rows:
        if "error" in r:
            lines.append(f"| {r['robots']} | {r['error']} | | | |")
        else:
            lines.append(f"| {r['robots']} | {_f(r['solved'])} | {r['time_s']:.3f} | {r['wall_s']:.3f} "
                         f"| {r['roadmap_s']:.3f} |")
    return "\n".join(lines)


def machine() -> str:
    model = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{os.cpu_count()} CPU {model}, {platform.system()}; CPython {platform.python_version()}"


def section(command: str, tables: list[str], heading: str = SECTION) -> str:
    today = _dt.date.today().isoformat()
    head = [heading, "",
            f"Command: `make bench` (alone: `{command}`; `make bench-coordination-quick`: N = 8, one seed).",
            f"Machine: {machine()}. Run of {today}.", "",
            "Per instance, in the same run: ours end to end (`robotopia run`, lock-step, one process per "
            "participant; min centre = `min_separation_m` + 2 radii), ORCA (`bench/orca.py`: RVO2 through pyrvo, "
            "agents of radius 0.35 m = half the 0.7 m separation we keep, 0.05 s steps; contacts with the true "
            "radii), and the lower bound (each robot alone on its shortest path at `v_max`). Times are simulated "
            "seconds; ORCA's makespan is its last robot's last arrival. `—`: not measured (no coordination "
            "section in the report, or not completed)."]
    if heading == SECTION_PEOPLE:
        head += ["", "People walk to and fro between two waypoints each (`scenarios.generate`, `--people`), "
                 "through the robots' ways; without `--no-give-way` they give way to robots, with it they do "
                 "not, and every contact with one counts."]
    if heading == SECTION_UNEXPECTED:
        head += ["", "Static obstacles that no map shows appear on robots' ways (`scenarios.generate`, "
                 "`--unexpected`): a robot that meets one goes round it reactively (aON), comes back (oAN) "
                 "and rejoins a plan re-solved round it. ORCA is told where they are from the start (`bench/orca.py`)."]
    return "\n".join(head + [""] + ["\n\n".join(tables)]) + "\n"


def write_section(text: str, path: Path = ROOT / "BENCHMARKS.md", heading: str = SECTION) -> None:
    """Replace the section (up to the next ``## `` heading) or append it."""
    old = path.read_text(encoding="utf-8")
    start = old.find(heading + "\n")
    if start < 0:
        new = old.rstrip("\n") + "\n\n" + text
    else:
        end = old.find("\n## ", start + len(heading))
        new = old[:start] + text + ("" if end < 0 else "\n" + old[end + 1:])
    path.write_text(new, encoding="utf-8")


# -- main -------------------------------------------------------------------------------------------------------------


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="N = 8 only, one seed")
    parser.add_argument("--kinds", default=",".join(KINDS), help="comma-separated (default: all five)")
    parser.add_argument("--sizes", default=None, help="comma-separated robot counts (default 8,16,32)")
    parser.add_argument("--seeds", type=int, default=1, help="seeds 0..K-1 per size (default 1)")
    parser.add_argument("--peers-python", default=str(ROOT / ".venv-peers" / "bin" / "python"),
                        help="the interpreter that has pyrvo (default .venv-peers/bin/python)")
    parser.add_argument("--run-timeout", type=float, default=None,
                        help="wall seconds for one of our runs (default: the scenario's timeouts.wall, else 900)")
    parser.add_argument("--out", default=str(ROOT / "runs" / "bench-coordination"), help="instances and runs")
    parser.add_argument("--no-solver", action="store_true", help="skip the solver-alone part")
    parser.add_argument("--people", type=int, default=0,
                        help="people walking to and fro in each instance (their own section of BENCHMARKS.md)")
    parser.add_argument("--unexpected", type=int, default=0,
                        help="static obstacles off the map on robots' ways in each instance (their own section)")
    parser.add_argument("--no-give-way", action="store_true", help="the people do not give way to robots")
    parser.add_argument("--write", action="store_true", help="replace the section of BENCHMARKS.md")
    args = parser.parse_args(argv)
    kinds = [k for k in args.kinds.split(",") if k]
    unknown = sorted(set(kinds) - set(KINDS))
    if unknown:
        parser.error(f"unknown kinds {unknown}: choose from {', '.join(KINDS)}")
    sizes = tuple(int(s) for s in args.sizes.split(",")) if args.sizes else ((8,) if args.quick else SIZES)
    seeds = range(1 if args.quick else args.seeds)
    out_root = Path(args.out)
    say = lambda line: print(line, file=sys.stderr, flush=True)  # noqa: E731
    results: dict[str, list[dict]] = {}
    tables = []
    for kind in kinds:
        rows = results.setdefault(kind, [])
        for n in sizes:
            for seed in seeds:
                where = out_root / (f"{kind}-{n}-s{seed}" + (f"-p{args.people}" if args.people else "")
                                    + (f"-u{args.unexpected}" if args.unexpected else ""))
                try:
                    scenario, org = generate(kind, robots=n, seed=seed, people=args.people,
                                             give_way=not args.no_give_way, unexpected=args.unexpected)
                    path = Path(write(scenario, org, where))
                except (NotImplementedError, ValueError) as exc:  # e.g. fewer unexpected obstacles fit
                    rows.append({"robots": n, "seed": seed, "error": str(exc)})
                    continue
                lb_makespan, lb_sum = lower_bounds(scenario)
                timeout = args.run_timeout or scenario.timeouts.wall or 900.0
                say(f"{kind} N={n} seed={seed}: ours ({path}) ...")
                ours = run_ours(path, where / "ours", timeout)
                say(f"  ours: {ours}")
                orca = run_orca(path, args.peers_python)
                say(f"  orca: {orca}")
                rows.append({"robots": n, "seed": seed, "path": str(path), "ours": ours, "orca": orca,
                             "lb_makespan": lb_makespan, "lb_sum": lb_sum})
        tables.append(kind_table(kind, rows))
        print(tables[-1] + "\n", flush=True)
    solver_rows: list[dict] = []
    if not args.no_solver:
        solver_rows = solver_alone(SOLVER_SIZES, generate)
        tables.append(solver_table(solver_rows))
        print(tables[-1] + "\n", flush=True)
    if args.write:
        given = list(argv if argv is not None else sys.argv[1:])
        for k in [i for i, a in enumerate(given) if a == "--out"][::-1]:  # where the runs went is not the command
            del given[k:k + 2]
        shown = " ".join(a for a in given if a != "--write" and not a.startswith("--out="))
        heading = SECTION_PEOPLE if args.people else SECTION_UNEXPECTED if args.unexpected else SECTION
        write_section(section(f".venv/bin/python bench/coordination.py {shown}".strip(), tables, heading),
                      heading=heading)
        say("BENCHMARKS.md: section written")
    print(json.dumps({"kinds": results, "solver": solver_rows}), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
