"""Lock-step FIFO: the requests of a step are served by robot name, once nobody else can still ask there."""

from __future__ import annotations

from institution.step_order import StepOrder

ROBOTS = {"robot-1", "robot-2", "robot-3"}


def test_requests_of_a_step_wait_for_every_robot_then_go_by_name():
    order: StepOrder[str] = StepOrder()
    order.add(4, "robot-3", "c")
    assert not order.ready(ROBOTS - {"robot-3"}) and order.blocking(ROBOTS - {"robot-3"}) == ["robot-1", "robot-2"]
    order.answer("robot-2", 4)  # robot-2 is done with step 4 without asking
    assert order.blocking(ROBOTS - {"robot-3"}) == ["robot-1"]
    order.add(4, "robot-1", "a")  # arrives later, served first
    assert order.ready(ROBOTS) and order.pop() == (4, "robot-1", "a")
    # Answered, robot-1 may ask again at step 4 (it was refused and plans round): robot-3 waits for it.
    assert order.blocking(ROBOTS - {"robot-3"}) == ["robot-1"]
    order.answer("robot-1", 4)
    assert order.ready(ROBOTS) and order.pop() == (4, "robot-3", "c")
    assert order.head() is None and not order.ready(ROBOTS)


def test_an_earlier_step_goes_first_and_a_robot_keeps_its_own_order():
    order: StepOrder[str] = StepOrder()
    order.add(5, "robot-1", "late")
    order.add(4, "robot-2", "early")
    order.add(4, "robot-2", "again")  # the same robot asks twice at a step: in the order it asked
    order.answer("robot-3", 5)
    assert [order.pop()[2] for _ in range(3)] == ["early", "again", "late"]


def test_an_old_answer_does_not_count_for_a_later_step():
    order: StepOrder[str] = StepOrder()
    order.answer("robot-2", 7)
    order.answer("robot-2", 3)  # late delivery of an older command
    order.add(7, "robot-1", "x")
    assert order.blocking({"robot-2", "robot-3"}) == ["robot-3"]
    order.add(8, "robot-1", "y")
    order.answer("robot-3", 8)
    order.pop()
    assert order.blocking({"robot-2", "robot-3"}) == ["robot-2"]  # it answered 7, not 8
