"""jackal_sim2d's simulated lift (issue 37): a robot at the lift's spot is held still for the ride,
its lidar on the storey it left, then the world is the destination's with the robot where it was."""
import math

import numpy as np
import pytest

from jackal_sim2d import config
from jackal_sim2d.lift import LiftControl, LiftError, robot_named
from jackal_sim2d.simulation import Simulation
from storey_building import GROUND_PARTITION_X, HALL, LIFT_SPOT, two_storeys

LASER_X = LIFT_SPOT[0] + config.LidarConfig().offset_x
GROUND_AHEAD = GROUND_PARTITION_X - 0.1 - LASER_X
FIRST_AHEAD = HALL - 0.1 - LASER_X


def make_sim(robots=None, **params):
    cfg, unused = config.from_params({"x": LIFT_SPOT[0], "y": LIFT_SPOT[1], "yaw": 0.0, "cmd_vel_timeout": 0.0,
                                      "storey": "Ground", **params})
    assert not unused
    return Simulation(two_storeys(), cfg, robots=robots)


def ahead(sim):
    """The true range of the beam straight ahead of the first robot (it faces east)."""
    return sim.lidar.true_ranges(sim.true_pose)[int(np.argmin(np.abs(sim.lidar.angles)))]


def step(sim, lifts):
    """One step of the simulator node's loop: the simulation, then the lift."""
    sim.step_all()
    return lifts.update(sim)


def test_a_ride_holds_the_robot_on_the_old_storey_then_puts_it_on_the_new_one_where_it_was():
    lifts = LiftControl(ride_time=1.0, tolerance=0.5)
    with make_sim() as sim:
        pose = sim.true_pose
        ride = lifts.call(sim, "", "lift1", "Ground", "First", (LIFT_SPOT[0] + 0.3, LIFT_SPOT[1]))
        assert (ride.from_storey, ride.to_storey, ride.state, ride.started) == ("Ground", "First", "riding", 0.0)
        arrived = None
        for _ in range(99):  # 0.99 s: riding
            sim.set_command(1.0, 0.5)  # ignored in the car
            arrived = step(sim, lifts)
            assert arrived is None and sim.true_pose == pose and sim.storey == "Ground"
        assert ahead(sim) == pytest.approx(GROUND_AHEAD, abs=1e-3), "the lidar sees the storey left"
        assert not ride.done.is_set()
        arrived = step(sim, lifts)  # 1.0 s
        assert arrived is ride and ride.done.is_set() and ride.state == "arrived"
        assert ride.ride_s == pytest.approx(1.0) and lifts.ride is None
        assert sim.storey == "First" and sim.true_pose == pose and sim.odom_pose == pytest.approx((0, 0, 0))
        assert ahead(sim) == pytest.approx(FIRST_AHEAD, abs=1e-3)
        assert sim.set_storey("First") is False, "the map server's /birs/storey after the ride changes nothing"
        sim.drive(0.5, 0.0, 1.0)  # released: it drives again
        assert sim.true_pose[0] > pose[0] + 0.3


def test_the_lift_is_called_by_a_robot_of_a_fleet_by_name_the_others_drive_on():
    robots = [("jackal1", (LIFT_SPOT[0], LIFT_SPOT[1], 0.0)), ("jackal2", (4.0, 2.0, math.pi / 2))]
    lifts = LiftControl(ride_time=0.5, tolerance=0.5)
    with make_sim(robots=robots) as sim:
        ride = lifts.call(sim, "/jackal1", "lift1", "Ground", "First", LIFT_SPOT)
        assert ride.robot == "jackal1" and sim.member("jackal1").held and not sim.member("jackal2").held
        for _ in range(50):
            sim.set_command(1.0, 0.0, robot="jackal1")
            sim.set_command(1.0, 0.0, robot="jackal2")
            step(sim, lifts)
        assert ride.done.is_set() and sim.storey == "First"
        assert sim.member("jackal1").robot.pose == robots[0][1]
        assert sim.member("jackal2").robot.y > 2.1, "not in the car: it drove"


@pytest.mark.parametrize("robot, from_storey, to_storey, position, message", [
    ("", "Ground", "First", (LIFT_SPOT[0] + 3.0, LIFT_SPOT[1]),
     r"the robot stands 3\.00 m from the lift at \(5\.00, 5\.00\); it must be within 0\.50 m"),
    ("", "Ground", "Attic", LIFT_SPOT, r"unknown storey 'Attic' \(known: Ground, First\)"),
    ("", "Ground", "Ground", LIFT_SPOT, r"to_storey 'Ground': the robot is on that storey already"),
    ("", "g", "g", LIFT_SPOT, r"to_storey 'g': the robot is on that storey already"),  # GlobalIds
    ("", "First", "Ground", LIFT_SPOT, r"from_storey 'First': the robot is on storey 'Ground'"),
    ("", "", "", LIFT_SPOT, r"no storey named \(known: Ground, First\)"),
    ("", "Ground", "First", (math.nan, 5.0), r"the lift's position \(nan, 5\.0\) must be finite"),
])
def test_a_call_the_lift_refuses_says_why_and_starts_nothing(robot, from_storey, to_storey, position, message):
    lifts = LiftControl(ride_time=1.0, tolerance=0.5)
    with make_sim() as sim:
        with pytest.raises(LiftError, match=message):
            lifts.call(sim, robot, "lift1", from_storey, to_storey, position)
        assert lifts.ride is None and not sim.member().held
        sim.drive(0.5, 0.0, 0.5)
        assert sim.true_pose[0] > LIFT_SPOT[0] + 0.1


def test_an_empty_from_storey_is_the_robots_and_the_destination_may_be_a_global_id():
    lifts = LiftControl(ride_time=0.0, tolerance=0.5)
    with make_sim() as sim:
        ride = lifts.call(sim, "", "lift1", "", "f", LIFT_SPOT)
        assert (ride.from_storey, ride.to_storey) == ("Ground", "First")
        assert step(sim, lifts) is ride and sim.storey == "First", "no ride time: it arrives at the next step"


def test_one_car_at_a_time_and_robots_named_as_the_simulation_knows_them():
    robots = [("jackal1", (LIFT_SPOT[0], LIFT_SPOT[1], 0.0)), ("jackal2", (LIFT_SPOT[0], LIFT_SPOT[1] + 1.0, 0.0))]
    lifts = LiftControl(ride_time=1.0, tolerance=1.5)
    with make_sim(robots=robots) as sim:
        with pytest.raises(LiftError, match="no robot named: the simulation has robots jackal1, jackal2"):
            lifts.call(sim, "", "lift1", "Ground", "First", LIFT_SPOT)
        with pytest.raises(LiftError, match="no robot 'jackal3'"):
            lifts.call(sim, "jackal3", "lift1", "Ground", "First", LIFT_SPOT)
        lifts.call(sim, "jackal1", "lift1", "Ground", "First", LIFT_SPOT)
        with pytest.raises(LiftError, match=r"the lift is busy: robot jackal1 is riding lift 'lift1' to 'First'"):
            lifts.call(sim, "jackal2", "lift1", "Ground", "First", LIFT_SPOT)
        assert not sim.member("jackal2").held
    with make_sim() as alone:
        assert robot_named(alone, "") == robot_named(alone, "jackal1") == "", "a lone robot answers to any name"


def test_a_storey_switch_during_the_ride_does_not_stop_it():
    """Someone sets the destination storey during the ride (/birs/storey): the car still arrives."""
    lifts = LiftControl(ride_time=0.5, tolerance=0.5)
    with make_sim() as sim:
        ride = lifts.call(sim, "", "lift1", "Ground", "First", LIFT_SPOT)
        step(sim, lifts)
        assert sim.set_storey("First") is True
        while step(sim, lifts) is None:
            assert sim.time < 1.0
        assert ride.done.is_set() and sim.storey == "First" and not sim.member().held


def test_the_lift_parameters_are_simulator_parameters():
    cfg, unused = config.from_params({"lift_ride_time": 4, "lift_tolerance": 0.3})
    assert (cfg.lift_ride_time, cfg.lift_tolerance, unused) == (4.0, 0.3, [])
    assert (config.SimConfig().lift_ride_time, config.SimConfig().lift_tolerance) == (6.0, 0.5)
    with pytest.raises(config.ConfigError, match="parameter lift_ride_time: must be >= 0"):
        config.from_params({"lift_ride_time": -1})
    with pytest.raises(config.ConfigError, match="parameter lift_tolerance: must be > 0"):
        config.from_params({"lift_tolerance": 0})


def test_the_sample_buildings_lift_takes_the_robot_to_the_storey_above(sample_building):
    """Whatever lift the sample building has (model.transitions finds it): its spot is free on both
    storeys, and after the ride the lidar sees the other storey."""
    from birs_planner.model.transitions import find_transitions
    lifts = [t for t in find_transitions(sample_building) if t.kind == "lift" and len(t.storeys) > 1]
    if not lifts:
        pytest.skip("the sample building has no lift between two storeys")
    lift = lifts[0]
    cfg, _ = config.from_params({"x": lift.position[0], "y": lift.position[1], "storey": lift.storeys[0]})
    control = LiftControl(ride_time=0.1, tolerance=0.5)
    with Simulation(sample_building, cfg) as sim:
        assert not sim.in_collision()
        before = sim.lidar.true_ranges(sim.true_pose)
        control.call(sim, "", lift.id, lift.storeys[0], lift.storeys[1], lift.position)
        while step(sim, control) is None:
            pass
        assert sim.storey == lift.storeys[1] and not sim.in_collision()
        after = sim.lidar.true_ranges(sim.true_pose)
        assert not np.array_equal(np.nan_to_num(before, posinf=-1), np.nan_to_num(after, posinf=-1))
