"""The tracking driver, pure (in the simulator core, no bus): plan around the known map, follow the
authorised trajectory with Kanayama, raise aON for an unexpected obstacle ahead, learn it, plan around
robots that will stand on the path."""

from __future__ import annotations

import numpy as np
import pytest

from control.geometry import Circle, path_clearance
from control.planning import NoPath
from robot.tracking import Map, TrackingDriver
from tests.measured import Measured
from world.core import DiscBody, World
from world.models import Perception
from world.process import perception_json

DT = 0.05
ROCK = {"id": "rock", "x": 5.0, "y": 0.0, "radius": 1.0}
MAP = {"bounds": [-2, -5, 12, 5], "discs": [ROCK], "walls": []}


def _driver(**kw) -> TrackingDriver:
    return TrackingDriver((10.0, 0.0), Map.from_config(MAP), radius=0.2, **kw)


def _world(*discs: DiscBody) -> World:
    world = World(sensor_range=2.0)
    world.add_robot("r", 0.0, 0.0, 0.0)
    world.put_disc(DiscBody("rock", 5.0, 0.0, 1.0))
    for d in discs:
        world.put_disc(d)
    world.sense()
    return world


def _perceive(world: World, t: float) -> Perception:
    p = Perception.model_validate_json(perception_json(world, 0))
    return p.model_copy(update={"t": t})


def test_the_plan_keeps_the_clearance_from_the_known_map():
    driver = _driver(clearance=0.3)
    path = driver.plan((0.0, 0.0, 0.0))
    assert np.allclose(path[0], [0, 0]) and np.allclose(path[-1], [10, 0])
    assert path_clearance(path, [Circle(5.0, 0.0, 1.0)]) >= 0.2 + 0.3 - 1e-6


def test_no_path_is_said_not_hidden():
    walled = TrackingDriver((10.0, 0.0), Map.from_config({"bounds": [-2, -5, 12, 5], "walls": [
        {"id": "w", "x0": 8.0, "y0": -5.0, "x1": 8.0, "y1": 5.0}]}), radius=0.2)
    with pytest.raises(NoPath):
        walled.plan((0.0, 0.0, 0.0))


def test_following_the_authorised_trajectory_reaches_the_goal_close_to_the_reference():
    driver = _driver()
    path = driver.plan((0.0, 0.0, 0.0))
    tr = driver.authorised(path, 0.8, start=1.0)
    world, t, errors = _world(), 0.0, []
    m = Measured(world)
    while t < tr.t[-1] + 5 and driver.goal_distance(tuple(world.pose[0])) > 0.3:
        p = _perceive(world, t)
        assert driver.unexpected_ahead(p).event is None  # the rock is on the map: no aON
        v, omega = driver.command(p)
        if t < 1.0:
            assert v == 0 and driver.controller == "waiting"  # the start granted is 1 s from now
        ref = tr.at(t)[0][:2]
        errors.append(float(np.hypot(*(ref - world.pose[0, :2]))))
        m.step(DT, [v], [omega])
        t += DT
    assert driver.goal_distance(tuple(world.pose[0])) <= 0.3
    assert max(errors) < 0.5 and m.contacts_begun == 0


def test_an_unexpected_obstacle_ahead_raises_aON_once_and_is_learnt():
    driver = _driver()
    driver.authorised(driver.plan((0.0, 0.0, 0.0)), 1.0, start=0.0)
    world = _world(DiscBody("box", 1.4, 0.0, 0.3))  # not on the map: 1.1 m to its edge, a gap of 0.9 m
    p = _perceive(world, 0.0)
    first = driver.unexpected_ahead(p)
    assert first.event == "aON" and first.controller == "avoidance"
    assert driver.unexpected_ahead(p).event is None  # no chatter while it stays there
    assert driver.learn(p) == ["box"] and driver.map.knows("box")
    assert driver.unexpected_ahead(p).event == "oAN"  # known now: nothing unexpected any more


def test_a_moving_obstacle_is_avoided_but_never_put_on_the_map():
    driver = _driver()
    world = _world(DiscBody("person", 1.5, 0.0, 0.3, vx=-0.5))
    assert driver.learn(_perceive(world, 0.0)) == [] and not driver.map.knows("person")


def test_robots_that_will_stand_on_the_path_are_planned_around():
    driver = _driver(clearance=0.3)
    assert driver.avoid_parked([("robot-9", 8.0, 0.0, False)]) == ["robot-9"]
    assert driver.avoid_parked([("robot-9", 8.0, 0.0, False)]) == []  # already on the map
    # Somewhere else now (it stood in the way, now it stands at its goal): new to the plan again.
    assert driver.avoid_parked([("robot-9", 7.0, 0.5, False)]) == ["robot-9"]
    assert driver.avoid_parked([("robot-9", 8.0, 0.0, False)]) == ["robot-9"]
    path = driver.plan((0.0, 0.0, 0.0))
    assert path_clearance(path, [Circle(8.0, 0.0, 0.0)]) >= 2 * 0.7 - 1e-6  # centres 1.4 m apart at least
    driver.forget_parked()
    assert driver.parked == {}
    # One only standing for now (waiting at its start) is given room for contact, not the 1.4 m...
    driver.avoid_parked([("robot-8", 8.0, 0.0, True)])
    assert 0.9 <= path_clearance(driver.plan((0.0, 0.0, 0.0)), [Circle(8.0, 0.0, 0.0)]) < 1.4
    # ... and one the robot already stands too close to (it got there avoiding something): the plan
    # leads away from it, never closer than it is (the Supervisor's rule), not through it.
    driver.forget_parked()
    assert driver.avoid_parked([("robot-7", 0.6, 0.0, False)]) == ["robot-7"]
    path = driver.plan((0.0, 0.0, 0.0))
    assert path_clearance(path, [Circle(0.6, 0.0, 0.0)]) >= 0.6 - 0.02


def test_robots_in_the_way_keep_their_distance_whatever_clearance_the_planner_falls_back_to():
    """A robot 0.4 m from a wall cannot plan with its 0.3 m clearance and falls back to less; the parked
    robot's 1.4 m between centres must not shrink with it (it did: refused by the Supervisor to the end)."""
    world_map = Map.from_config({"bounds": [-2, -2, 12, 5], "discs": [],
                                 "walls": [{"id": "w", "x0": -2, "y0": -0.4, "x1": 12, "y1": -0.4}]})
    driver = TrackingDriver((10.0, 0.0), world_map, radius=0.2, clearance=0.3)
    driver.avoid_parked([("robot-9", 5.0, 1.2, False)])
    path = driver.plan((0.0, 0.0, 0.0))
    assert path_clearance(path, [Circle(5.0, 1.2, 0.0)]) >= 2 * 0.7 - 1e-6


def test_a_person_coming_from_behind_at_a_waiting_robot_raises_aON():
    driver = _driver()
    world = _world(DiscBody("person", -1.3, 0.0, 0.3, vx=0.6))  # behind the robot, walking at it
    assert driver.unexpected_ahead(_perceive(world, 0.0)).event == "aON"
    walking_away = _driver()
    world = _world(DiscBody("person", -1.3, 0.0, 0.3, vx=-0.6))
    assert walking_away.unexpected_ahead(_perceive(world, 0.0)).event is None


def test_a_braked_robot_has_its_reference_wait_instead_of_cutting_corners():
    # An L-shaped path round a corner; a robot standing in the way brakes the tracker to a stop for 5 s.
    driver = TrackingDriver((4.0, 4.0), Map.from_config({"bounds": [-2, -2, 6, 6]}), radius=0.2)
    driver.authorised(np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 4.0]]), 1.0, start=0.0)
    world = World(sensor_range=2.0)
    world.add_robot("r", 0.0, 0.0, 0.0)
    world.add_robot("blocker", 0.6, 0.0, 0.0)
    world.sense()
    t, worst = 0.0, 0.0
    while t < 20 and driver.goal_distance(tuple(world.pose[0])) > 0.3:
        if abs(t - 5.0) < DT / 2:
            world.pose[1] = [10.0, -10.0, 0.0]  # the blocker leaves after 5 s
        p = Perception.model_validate_json(perception_json(world, 0)).model_copy(update={"t": t})
        v, omega = driver.command(p)
        x, y = world.pose[0, :2]
        worst = max(worst, min(abs(y), abs(x - 4.0)) if 0.5 < x < 3.5 or 0.5 < y < 3.5 else 0.0)
        world.step(DT, [v, 0.0], [omega, 0.0])
        t += DT
    assert driver.goal_distance(tuple(world.pose[0])) <= 0.3
    assert driver.late > 4.0  # its reference waited for it
    assert worst < 0.3  # it kept to the L: no diagonal across the corner


def test_a_robot_braked_to_a_standstill_by_another_counts_the_time():
    driver = _driver()
    driver.authorised(driver.plan((0.0, 0.0, 0.0)), 1.0, start=0.0)
    world = World(sensor_range=2.0)
    world.add_robot("r", 0.0, 0.0, 0.0)
    world.add_robot("other", 0.45, 0.0, 3.14159)  # head on, 5 cm between the discs
    world.sense()
    for k in range(40):
        driver.command(Perception.model_validate_json(perception_json(world, 0)).model_copy(update={"t": k * DT}))
    assert driver.stuck_for == pytest.approx(39 * DT)


def test_far_behind_a_waiting_reference_abeam_it_still_goes_there():
    """Kanayama with v_r ~ 0 and the reference abeam (e_x ~ 0) commands nothing at all; the driver
    goes to the reference point instead, and then follows on to the goal."""
    driver = TrackingDriver((0.0, 6.0), Map.from_config(MAP), radius=0.2)
    driver.authorised(np.array([[0.0, 1.0], [0.0, 6.0]]), 1.0, start=0.0)  # north along x = 0
    world = World(sensor_range=2.0)
    world.add_robot("r", -1.5, 1.0, np.pi / 2)  # 1.5 m west of the start, facing north: abeam, lagging
    world.sense()
    driver.command(_perceive(world, 0.0))
    for k in range(1, 400):
        v, omega = driver.command(_perceive(world, k * DT))
        world.step(DT, [v], [omega])
    assert np.hypot(world.pose[0, 0] - 0.0, world.pose[0, 1] - 6.0) < driver.goal_tolerance


def test_a_robot_closer_to_a_learnt_obstacle_than_its_margin_still_plans_away_from_it():
    """It avoided a pallet reactively and stands 0.07 m from it: inside the margin the pallet was learnt
    with (+0.15 m), whatever the clearance. The plan starts there and never gets closer to it."""
    driver = TrackingDriver((10.0, 0.0), Map.from_config({"bounds": [-2, -5, 12, 5]}), radius=0.25)
    world = World(sensor_range=2.0)
    world.add_robot("r", 3.0, -0.82, 0.0)
    world.put_disc(DiscBody("pallet", 3.0, 0.0, 0.5, known=False))
    world.sense()
    assert driver.learn(_perceive(world, 0.0)) == ["pallet"]
    path = driver.plan((3.0, -0.82, 0.0))
    dense = np.concatenate([np.linspace(a, b, 20) for a, b in zip(path[:-1], path[1:])])
    assert np.allclose(path[-1], [10, 0]) and np.hypot(dense[:, 0] - 3.0, dense[:, 1]).min() >= 0.82 - 0.02


def test_a_delayed_start_comes_even_with_a_robot_close_ahead():
    """Before its start the reference stands still: the clock must run all the same (braked, it did not,
    and the robot waited for ever); from the start on, the robot close ahead brakes it (then stuck_for)."""
    driver = TrackingDriver((10.0, 0.0), Map.from_config({"bounds": [-2, -5, 12, 5]}), radius=0.25)
    driver.authorised(np.array([[0.0, 0.0], [10.0, 0.0]]), 1.0, start=2.0)
    world = World(sensor_range=2.0)
    world.add_robot("r", 0.0, 0.0, 0.0, 0.25)
    world.add_robot("ahead", 0.55, 0.0, 0.0, 0.25)  # 0.05 m gap, straight ahead
    world.sense()
    for k in range(60):
        driver.command(Perception.model_validate_json(perception_json(world, 0)).model_copy(update={"t": k * DT}))
    assert driver.tau >= 2.0 and driver.controller != "waiting" and driver.stuck_for > 0.5
