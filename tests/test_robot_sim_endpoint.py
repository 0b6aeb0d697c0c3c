"""The client interface on `sim://` (in-process simulator): non-blocking goals, callbacks on the
client's thread, cancel from any thread, deadlines, and every fault ending in a clear status."""

from __future__ import annotations

import threading
import time

import pytest
from robot_helpers import wait_until

from vantage.core.robot import ClientOptions, GoalStatus, Pose2D, connect
from vantage.core.robot.sim_endpoint import SimEndpoint

FAST = "sim://?time_scale=50&seed=3"


def test_send_returns_at_once() -> None:
    with connect("sim://?time_scale=1") as client:  # real time: the goal takes ~20 s
        handle = client.send_goal(Pose2D(4.0, 2.0, 90.0))
        assert not handle.done()  # a send that waited for the robot would return it done
        wait_until(lambda: handle.state().status == GoalStatus.ACTIVE, what="active")
        assert not handle.done()
        handle.cancel()
        assert handle.wait(10.0).status == GoalStatus.CANCELED


def test_a_goal_succeeds_and_listeners_run_on_the_clients_thread() -> None:
    seen: list[tuple[str, str]] = []
    with connect(FAST) as client:
        handle = client.send_goal(Pose2D(2.0, 1.0, 90.0))
        handle.add_listener(
            lambda s: seen.append((s.status.value, threading.current_thread().name))
        )
        state = handle.wait(30.0)
    assert state.status == GoalStatus.SUCCEEDED, state
    assert state.pose is not None and state.pose.distance_to(Pose2D(2.0, 1.0)) <= 0.02
    assert state.deadline_s is not None and state.deadline_s > 30.0
    assert seen[-1][0] == "succeeded"
    # Listeners run on the client's thread, never the caller's.
    assert {name for _, name in seen} == {"vantage-robot-sim"}


def test_the_true_pose_differs_from_what_the_robot_believes() -> None:
    with connect(FAST) as client:
        handle = client.send_goal(Pose2D(4.0, 0.0, 180.0))
        assert handle.wait(30.0).status == GoalStatus.SUCCEEDED
        believed, true, fix = client.current_pose(), client.sim_true_pose(), client.localize()
    assert believed is not None and fix is not None
    assert believed.distance_to(true) > 0.005  # odometry drifted
    assert fix.distance_to(true) < 0.02 * 5  # the localiser is within a few sigma of the truth
    assert fix != true


def test_cancel_from_another_thread() -> None:
    with connect(FAST) as client:
        handle = client.send_goal(Pose2D(8.0, 0.0, 0.0))
        wait_until(lambda: handle.state().status == GoalStatus.ACTIVE, what="active")
        threading.Thread(target=handle.cancel).start()
        state = handle.wait(10.0)
        assert state.status == GoalStatus.CANCELED
        assert isinstance(client, SimEndpoint) and client.robot is not None
        assert client.robot.active is None  # the robot really stopped


def test_close_cancels_what_is_still_running() -> None:
    client = connect(FAST)
    handle = client.send_goal(Pose2D(8.0, 0.0, 0.0))
    wait_until(lambda: handle.state().status == GoalStatus.ACTIVE, what="active")
    client.close()
    assert handle.state().status == GoalStatus.CANCELED
    with pytest.raises(RuntimeError, match="closed"):
        client.send_goal(Pose2D(0.0, 0.0))


def test_a_goal_id_is_used_once() -> None:
    with connect(FAST) as client:
        client.send_goal(Pose2D(0.5, 0.0), goal_id="g1")
        with pytest.raises(ValueError, match="already in use"):
            client.send_goal(Pose2D(0.5, 0.0), goal_id="g1")
        with pytest.raises(ValueError, match="finite"):
            client.send_goal(Pose2D(float("inf"), 0.0))


def test_a_robot_that_never_finishes_times_out_and_is_cancelled() -> None:
    with connect("sim://?time_scale=50&fault=stall") as client:
        t0 = time.monotonic()
        handle = client.send_goal(Pose2D(3.0, 0.0, 0.0), timeout_s=0.5)
        state = handle.wait(10.0)
        elapsed = time.monotonic() - t0
        assert state.status == GoalStatus.TIMED_OUT
        assert "deadline" in state.message and 0.5 <= elapsed < 5.0
        assert isinstance(client, SimEndpoint) and client.robot is not None
        wait_until(lambda: client.robot is not None and client.robot.active is None, 5.0)


@pytest.mark.parametrize(
    ("fault", "status", "words"),
    [
        ("reject", GoalStatus.REJECTED, "rejected"),
        ("drop", GoalStatus.FAILED, "connection lost mid-goal"),
        ("malformed", GoalStatus.FAILED, "malformed"),
    ],
)
def test_faults_end_in_a_clear_status(fault: str, status: GoalStatus, words: str) -> None:
    with connect(f"sim://?time_scale=20&fault={fault}&fault_after=0.5") as client:
        state = client.send_goal(Pose2D(3.0, 0.0, 0.0)).wait(10.0)
    assert state.status == status, state
    assert words in state.message


def test_cancel_before_the_goal_is_sent() -> None:
    # A deadline of 0 s on connecting would race; cancel straight after sending instead: the
    # goal ends canceled whether or not it reached the simulator.
    with connect(FAST, ClientOptions()) as client:
        handle = client.send_goal(Pose2D(5.0, 0.0, 0.0))
        handle.cancel()
        assert handle.wait(10.0).status == GoalStatus.CANCELED


def test_sim_options_in_the_url_are_checked() -> None:
    from vantage.core.robot import EndpointError

    with pytest.raises(EndpointError, match="does not know the option"):
        connect("sim://?speed=3")
    with pytest.raises(EndpointError, match="sim:// options"):
        connect("sim://?seed=x")
