"""Role-distribution benchmark (thesis §4.2.2): how fast is the optimum proven?

    bench/roles.py --agents 1000 --roles 200 [--compatibility group|global] [--seed S]
    bench/roles.py --house 20 [--compatibility global] [--baseline]
    bench/roles.py --suite            # the whole set, as a markdown table (what `make bench` runs)

A generated organisation has R leaf roles in families (each role extends one of ~R/10 family
roles), spread over a tree of ~R/20 group specs whose sub-groups have 1..3 instances;
compatibilities are declared between families at the root (extends_subgroups: they hold
everywhere) and between a few leaf roles locally; role minimums are scaled so that the total
demand is about N, so N agents always suffice. ``--house K`` is the Moise house-building
group replicated K times. ``--baseline`` also runs the naive one-boolean-per-agent-and-slot
CP-SAT model (and a brute force on tiny instances) and checks they agree.

The last line printed is a JSON object: {"solve_s", "agents_used", "optimal", ...}.
"""

from __future__ import annotations

import argparse
import json
import random
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from institution.roles import solve  # noqa: E402
from institution.roles.baseline import brute_force, naive  # noqa: E402
from institution.roles.examples import group, houses, slot, sub  # noqa: E402
from institution.roles.structure import instantiate  # noqa: E402
from institution.spec.model import Compatibility, GroupSpec, RoleDef, StructuralSpec  # noqa: E402


def generate(n_agents: int, n_roles: int, seed: int = 0) -> StructuralSpec:
    """A seeded random organisation with ``n_roles`` roles whose total demand is about ``n_agents``."""
    rng = random.Random(seed)
    n_fam, n_groups = max(2, n_roles // 10), max(1, n_roles // 20)
    families = [f"family{i}" for i in range(n_fam)]
    roles = {f: RoleDef(id=f, abstract=True) for f in families}
    leaves = [f"role{j}" for j in range(n_roles)]
    roles |= {r: RoleDef(id=r, extends=[rng.choice(families)]) for r in leaves}
    # the group tree: spec k > 0 hangs under a random earlier spec, with 1..3 instances
    parent = [None] + [rng.randrange(k) for k in range(1, n_groups)]
    count = [1] + [rng.choice([1, 1, 2, 3]) for _ in range(1, n_groups)]
    copies = [1] * n_groups  # how many instances a spec gets in all
    for k in range(1, n_groups):
        copies[k] = copies[parent[k]] * count[k]
    home = [k % n_groups if k < n_groups else rng.randrange(n_groups) for k in range(n_roles)]
    weight = [rng.randint(1, 4) for _ in leaves]
    scale = n_agents / sum(w * copies[h] for w, h in zip(weight, home))
    specs: list[GroupSpec] = []
    for k in range(n_groups):
        mine = [j for j in range(n_roles) if home[j] == k]
        slots = []
        for j in mine:
            lo = max(1, round(weight[j] * scale))
            slots.append(slot(leaves[j], lo, rng.choice([lo, lo + 1, lo + 2, None])))
        local = [(leaves[a], leaves[b]) for a, b in (rng.sample(mine, 2) for _ in range(len(mine) // 4)) if
                 len(mine) >= 2] if len(mine) >= 2 else []
        specs.append(group(f"g{k}", slots, compat=local))
    fam_pairs = [(a, b) for i, a in enumerate(families) for b in families[i:] if rng.random() < 0.3]
    specs[0].compatibilities += [Compatibility(a=a, b=b, extends_subgroups=True) for a, b in fam_pairs]
    for k in range(n_groups - 1, 0, -1):  # attach children, deepest first
        specs[parent[k]].subgroups.append(sub(specs[k], count[k], count[k] + rng.choice([0, 1])))
    return StructuralSpec(roles=roles, root=specs[0])


def run(ss: StructuralSpec, label: str, reading: str, agents: int | None, time_limit_s: float,
        baseline: bool, baseline_limit_s: float) -> dict:
    st = instantiate(ss)
    demand = sum(s.min for s in st.slots)
    a = solve(ss, agents, compatibility=reading, time_limit_s=time_limit_s)
    row = {"case": label, "reading": reading, "slots": len(st.slots), "instances": len(st.instances),
           "demand": demand, "agents_given": agents, "solve_s": round(a.solve_s, 4), "agents_used": a.agents_used,
           "optimal": a.optimal, "lower_bound": a.lower_bound, "method": a.method, "bundle_types": a.bundle_types}
    if baseline:
        ref = naive(ss, reading, agents if agents is not None and agents < demand else None, baseline_limit_s)
        row |= {"naive_s": round(ref.solve_s, 3), "naive_agents": ref.agents_used, "naive_optimal": ref.optimal}
        if demand <= 10:
            row["brute_force"] = brute_force(ss, reading, demand)
        row["agree"] = (not ref.optimal or ref.agents_used == a.agents_used) and row.get(
            "brute_force", a.agents_used) == a.agents_used
    return row


def case(args_agents: int, args_roles: int, house: int | None, seed: int) -> tuple[StructuralSpec, str, int | None]:
    if house:
        return houses(house), f"house x{house}", None
    return generate(args_agents, args_roles, seed), f"{args_agents} agents / {args_roles} roles", args_agents


def suite(time_limit_s: float, baseline_limit_s: float) -> list[dict]:
    rows = []
    for reading in ("global", "group"):
        rows.append(run(*case(1000, 200, None, 0)[:2], reading, 1000, time_limit_s, False, 0))
        rows.append(run(houses(20), "house x20", reading, None, time_limit_s, False, 0))
    for n, r in [(100, 20), (300, 60), (1000, 200), (3000, 600)]:
        for seed in (1, 2):
            rows.append(run(generate(n, r, seed), f"sweep {n}/{r} seed {seed}", "global", n, time_limit_s, False, 0))
    # the naive model against the bundle program, where it can finish
    for k in (2, 3, 5):
        for reading in ("global", "group"):
            rows.append(run(houses(k), f"house x{k}", reading, None, time_limit_s, True, baseline_limit_s))
    for seed in range(3):
        for reading in ("global", "group"):
            rows.append(run(generate(8, 6, seed), f"small 8/6 seed {seed}", reading, 8, time_limit_s, True,
                            baseline_limit_s))
    for k in (10, 20):  # where the naive model cannot prove the optimum in its time limit
        rows.append(run(houses(k), f"house x{k}", "global", None, time_limit_s, True, baseline_limit_s))
    return rows


COLUMNS = ["case", "reading", "slots", "instances", "demand", "agents_used", "optimal", "lower_bound", "solve_s",
           "method", "bundle_types", "naive_agents", "naive_optimal", "naive_s", "brute_force", "agree"]


def table(rows: list[dict]) -> str:
    lines = ["| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
    for row in rows:
        lines.append("| " + " | ".join("" if row.get(c) is None else str(row[c]) for c in COLUMNS) + " |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--agents", type=int, default=1000)
    p.add_argument("--roles", type=int, default=200)
    p.add_argument("--compatibility", choices=["group", "global"], default="global")
    p.add_argument("--house", type=int, default=None, metavar="K", help="the Moise house group replicated K times")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--baseline", action="store_true", help="also run the naive CP-SAT model (and brute force)")
    p.add_argument("--time-limit", type=float, default=5.0, help="solver time limit (s)")
    p.add_argument("--baseline-limit", type=float, default=10.0, help="naive model time limit (s)")
    p.add_argument("--suite", action="store_true", help="run the whole set and print a markdown table")
    args = p.parse_args(argv)
    if args.suite:
        start = time.perf_counter()
        rows = suite(args.time_limit, args.baseline_limit)
        print(table(rows))
        bad = [r["case"] for r in rows if r.get("agree") is False]
        print(json.dumps({"solve_s": max(r["solve_s"] for r in rows), "agents_used": None,
                          "optimal": all(r["optimal"] for r in rows), "cases": len(rows), "disagreements": bad,
                          "wall_s": round(time.perf_counter() - start, 2)}))
        return 1 if bad else 0
    ss, label, agents = case(args.agents, args.roles, args.house, args.seed)
    row = run(ss, label, args.compatibility, agents, args.time_limit, args.baseline, args.baseline_limit)
    print(f"{label}, {args.compatibility} reading: {row['slots']} slots in {row['instances']} group instances, "
          f"demand {row['demand']}")
    print(f"  {row['agents_used']} agents ({'proven optimal' if row['optimal'] else 'not proven'}; "
          f"lower bound {row['lower_bound']}) in {row['solve_s']} s, {row['bundle_types']} bundle types")
    if args.baseline:
        print(f"  naive model: {row['naive_agents']} agents ({'optimal' if row['naive_optimal'] else 'not proven'}) "
              f"in {row['naive_s']} s; brute force: {row.get('brute_force', '-')}; agree: {row['agree']}")
    print(json.dumps(row))
    return 0 if row.get("agree", True) else 1


if __name__ == "__main__":
    sys.exit(main())
