"""What a run that did not complete says about joint coordination (scenarios.report.coordination_why)."""

from __future__ import annotations

from institution.ontology import CoordinationReport, InstitutionReport, Solve, Wait
from scenarios.report import coordination_why


def report(**coordination) -> InstitutionReport:
    return InstitutionReport(spec="x.xml", coordination=CoordinationReport(kind="mapf", **coordination))


def test_a_cycle_of_waits_is_named_as_a_deadlock_with_who_waits_for_whom_since_when():
    why = coordination_why(report(
        solves=[Solve(plan=1, t=0.0, robots=2, solved=True, time_s=0.01, makespan=5, vertices=40)],
        waiting=[Wait(robot="robot-1", waiting_for=["robot-2"], since=3.5),
                 Wait(robot="robot-2", waiting_for=["robot-1"], since=4.0)],
        deadlock=["robot-1", "robot-2"]))
    assert why.startswith("deadlock: robot-1 -> robot-2 -> robot-1 (each waits for the next)")
    assert "robot-1 for robot-2 since t=3.50" in why and "robot-2 for robot-1 since t=4.00" in why


def test_a_plan_that_could_not_be_solved_is_said_with_its_reason():
    why = coordination_why(report(solves=[Solve(plan=2, t=12.0, robots=8, solved=False, time_s=10.0, makespan=0,
                                                vertices=300, reason="no joint plan for 8 robots within 10 s")]))
    assert why == ("the last joint plan (2, t=12.00) was not solved: no joint plan for 8 robots within 10 s")


def test_fifo_runs_and_runs_where_nobody_waits_say_nothing():
    assert coordination_why(InstitutionReport(spec="x.xml")) == ""
    assert coordination_why(report()) == ""
    assert coordination_why(None) == ""
