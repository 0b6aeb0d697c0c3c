"""The simulated robot's body (core/robot/motion.py): it navigates on odometry, which errs."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vantage.core.robot import Pose2D
from vantage.core.robot.motion import (
    DiffDriveRobot,
    DriveLimits,
    MotionPhase,
    OdometryErrorModel,
    OdometryErrors,
)


def drive(robot: DiffDriveRobot, goal: Pose2D, limit_s: float = 300.0) -> float:
    robot.set_goal(goal)
    t = 0.0
    while robot.phase != MotionPhase.ARRIVED:
        robot.step(0.02)
        t += 0.02
        assert t < limit_s, f"never arrived ({robot.phase})"
    return t


def test_a_perfect_robot_arrives_where_it_believes() -> None:
    robot = DiffDriveRobot(Pose2D(0, 0, 0), OdometryErrors(), np.random.default_rng(0))
    goal = Pose2D(3.0, 2.0, -120.0)
    t = drive(robot, goal)
    true = robot.true_pose()
    assert true.distance_to(goal) < DriveLimits().xy_tolerance_m
    assert abs(true.yaw_error_deg(goal)) < DriveLimits().yaw_tolerance_deg * 1.01
    assert robot.true_pose() == robot.odom_pose()
    # Realistic speeds: 3.6 m at <= 0.4 m/s plus two turns at <= 45 deg/s.
    assert 3.6 / 0.4 < t < 3.6 / 0.4 + 360 / 45 + 10


def test_it_reports_arrival_by_odometry_while_the_truth_is_off() -> None:
    errors = OdometryErrors(scale=0.03, diameter_ratio=0.003, wheelbase=0.01)
    robot = DiffDriveRobot(Pose2D(0, 0, 0), errors, np.random.default_rng(1))
    goal = Pose2D(4.0, 1.0, 90.0)
    drive(robot, goal)
    assert robot.arrived_within_tolerance()
    assert robot.odom_pose().distance_to(goal) <= DriveLimits().xy_tolerance_m
    assert robot.true_pose().distance_to(goal) > 0.05  # 3 % scale error over 4 m and more


def test_the_same_seed_drives_the_same_way() -> None:
    def run(seed: int) -> Pose2D:
        rng = np.random.default_rng(seed)
        robot = DiffDriveRobot(Pose2D(1, 1, 30), OdometryErrorModel().draw(rng), rng)
        drive(robot, Pose2D(4, -1, 180))
        return robot.true_pose()

    assert run(5) == run(5)
    assert run(5) != run(6)


def test_a_short_goal_behind_is_reached_in_reverse() -> None:
    robot = DiffDriveRobot(Pose2D(0, 0, 0), OdometryErrors(), np.random.default_rng(0))
    robot.set_goal(Pose2D(-0.3, 0.0, 0.0))
    speeds = []
    while robot.phase != MotionPhase.ARRIVED:
        robot.step(0.02)
        speeds.append(robot.speed)
    assert min(speeds) < -0.05 and max(speeds) <= 1e-9  # backwards, never turned around
    assert robot.true_pose().distance_to(Pose2D(-0.3, 0.0, 0.0)) < 0.02


def test_final_errors_fall_mostly_within_the_papers_5_to_25_cm() -> None:
    # Moves like the experiment's (1-10 m, random headings), 10 robots of the default model.
    rng = np.random.default_rng(42)
    errors = []
    for _ in range(80):
        model_rng = np.random.default_rng(int(rng.integers(1 << 30)))
        robot = DiffDriveRobot(
            Pose2D(0, 0, float(rng.uniform(-180, 180))),
            OdometryErrorModel().draw(model_rng),
            model_rng,
        )
        distance, bearing = rng.uniform(1.0, 8.0), rng.uniform(-math.pi, math.pi)
        goal = Pose2D(
            distance * math.cos(bearing), distance * math.sin(bearing), float(rng.uniform(-90, 90))
        )
        drive(robot, goal)
        errors.append(robot.true_pose().distance_to(goal))
    errors = np.array(errors)
    within = np.mean((errors >= 0.05) & (errors <= 0.25))
    assert within >= 0.55, f"only {within:.0%} within 5-25 cm"
    assert 0.06 <= float(np.median(errors)) <= 0.22


def test_a_stalled_robot_stops_and_never_arrives() -> None:
    robot = DiffDriveRobot(Pose2D(0, 0, 0), OdometryErrors(), np.random.default_rng(0))
    robot.set_goal(Pose2D(3.0, 0.0, 0.0))
    for _ in range(100):
        robot.step(0.02)
    robot.stall()
    before = robot.true_pose()
    for _ in range(1000):
        robot.step(0.02)
    assert robot.true_pose() == before
    assert robot.phase == MotionPhase.STALLED


@pytest.mark.parametrize("fault", ["drop", "nope"])
def test_sim_options_check_the_fault(fault: str) -> None:
    from vantage.core.robot import SimOptions

    if fault == "nope":
        with pytest.raises(ValueError, match="unknown fault"):
            SimOptions(fault=fault)
    else:
        assert SimOptions(fault=fault).fault == "drop"
