"""Honour agents' wishes without changing the role distribution's optimum.

The integer program treats agents as interchangeable, so any permutation of
an optimal distribution among the candidates is optimal too. Among those,
pick the one where agents get the roles they asked for (the supervisor asks
for ``rSupervisor``, robot-1 for ``rRobot-1``): an assignment problem, slot
(the roles one agent plays) x agent, maximising the wishes met.
"""

from __future__ import annotations

from collections.abc import Sequence

from ortools.graph.python import linear_sum_assignment


def relabel(assignment: Sequence[tuple[str, str, str]], agents: Sequence[str],
            wants: dict[str, list[str]]) -> dict[str, str]:
    """A renaming old agent -> new agent of ``assignment`` ((agent, role, group) triples) meeting most wishes.

    Agents whose wishes cannot be improved keep their slot (ties keep the original agent).
    """
    slots: dict[str, set[str]] = {}
    for agent, role, _ in assignment:
        slots.setdefault(agent, set()).add(role)
    if not any(wants.values()) or not slots:
        return {a: a for a in slots}
    slot_names, candidates = sorted(slots), list(agents)
    solver = linear_sum_assignment.SimpleLinearSumAssignment()
    # The solver wants a perfect matching: idle agents get empty slots (cost 0).
    for i in range(len(candidates)):
        slot = slot_names[i] if i < len(slot_names) else None
        for j, agent in enumerate(candidates):
            met = len(slots[slot] & set(wants.get(agent, ()))) if slot else 0
            # Wishes first; then keep agents where they were, so nothing moves without a reason.
            solver.add_arc_with_cost(i, j, -(2 * met + (1 if agent == slot else 0)))
    if solver.solve() != solver.OPTIMAL:
        return {a: a for a in slots}
    return {slot_names[i]: candidates[solver.right_mate(i)] for i in range(len(slot_names))}
