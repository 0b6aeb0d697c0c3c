"""Conformance: roslibpy (a third-party rosbridge client, 2.x) drives `vantage robot-sim`.

roslibpy's ROS 2 `ActionClient` speaks rosbridge's action ops (`send_action_goal` with
`feedback: true`, `action_feedback`, `action_result` with `status`, `cancel_action_goal`), so all
three are tested: topics (subscribe to /odom, publish a goal on /goal_pose), services (rosapi and
the simulator's /sim/true_pose) and the NavigateToPose action with feedback and cancel. Its
ROS 1 `actionlib` module (goals over /move_base/goal topics) is not served by the simulator.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Iterator

import pytest
from robot_helpers import wait_until

from vantage.core.robot import SimOptions
from vantage.core.robot.simulator import BackgroundSimulator

roslibpy = pytest.importorskip("roslibpy")


@pytest.fixture
def sim() -> Iterator[BackgroundSimulator]:
    with BackgroundSimulator(SimOptions(time_scale=50, seed=2), port=0) as running:
        yield running


@pytest.fixture
def ros(sim: BackgroundSimulator) -> Iterator[object]:
    assert sim.address is not None
    client = roslibpy.Ros(host="127.0.0.1", port=sim.address.port)
    client.run(timeout=10)
    yield client
    client.close()


def goal_pose(x: float, y: float, yaw_deg: float) -> dict:
    half = math.radians(yaw_deg) / 2
    return {"header": {"frame_id": "map"},
            "pose": {"position": {"x": x, "y": y, "z": 0.0},
                     "orientation": {"x": 0.0, "y": 0.0, "z": math.sin(half),
                                     "w": math.cos(half)}}}  # fmt: skip


def test_topics_odometry_and_a_goal_on_goal_pose(sim: BackgroundSimulator, ros) -> None:
    odom: list[dict] = []
    lock = threading.Lock()

    def on_odom(message: dict) -> None:
        with lock:
            odom.append(message)

    listener = roslibpy.Topic(ros, "/odom", "nav_msgs/msg/Odometry")
    listener.subscribe(on_odom)
    wait_until(lambda: odom, 10.0, "odometry")
    goal = roslibpy.Topic(ros, "/goal_pose", "geometry_msgs/msg/PoseStamped")
    goal.publish(roslibpy.Message(goal_pose(1.5, 0.5, 0.0)))

    def near_goal() -> bool:
        with lock:
            p = odom[-1]["pose"]["pose"]["position"]
        return math.hypot(p["x"] - 1.5, p["y"] - 0.5) < 0.05

    wait_until(near_goal, 20.0, "the odometry at the goal")
    wait_until(lambda: sim.robot.active is None, 10.0, "the goal to end")
    assert [g.status.value for g in sim.robot.goals.values()] == ["succeeded"]
    listener.unsubscribe()
    goal.unadvertise()


def test_ros1_spelled_goal_topic(sim: BackgroundSimulator, ros) -> None:
    goal = roslibpy.Topic(ros, "/move_base_simple/goal", "geometry_msgs/PoseStamped")
    goal.publish(roslibpy.Message(goal_pose(-1.0, 0.0, 180.0)))
    wait_until(lambda: sim.robot.goals, 10.0, "the goal")
    wait_until(lambda: sim.robot.active is None, 20.0, "the goal to end")
    assert [g.status.value for g in sim.robot.goals.values()] == ["succeeded"]


def test_services(ros) -> None:
    servers = roslibpy.Service(ros, "/rosapi/action_servers", "rosapi_msgs/srv/GetActionServers")
    assert servers.call(roslibpy.ServiceRequest(), timeout=10)["action_servers"] == [
        "/navigate_to_pose"
    ]
    true_pose = roslibpy.Service(ros, "/sim/true_pose", "vantage_sim/srv/TruePose")
    pose = true_pose.call(roslibpy.ServiceRequest(), timeout=10)["pose"]["pose"]
    assert pose["position"]["x"] == 0.0 and pose["orientation"]["w"] == 1.0


def test_the_navigate_to_pose_action_with_feedback(ros) -> None:
    client = roslibpy.ActionClient(ros, "/navigate_to_pose", "nav2_msgs/action/NavigateToPose")
    feedback: list[dict] = []
    results: list[object] = []
    errors: list[object] = []
    goal_id = client.send_goal(
        roslibpy.Goal({"pose": goal_pose(2.0, -1.0, -90.0), "behavior_tree": ""}),
        results.append, feedback.append, errors.append,
    )  # fmt: skip
    client.wait_goal(goal_id, timeout=30)
    assert not errors, errors
    assert results[0]["status"] == roslibpy.GoalStatus.SUCCEEDED
    assert results[0]["values"]["error_code"] == 0
    assert feedback and feedback[0]["distance_remaining"] > 0.5
    last = feedback[-1]["current_pose"]["pose"]["position"]
    assert math.hypot(last["x"] - 2.0, last["y"] + 1.0) <= 0.02


def test_the_action_cancelled_by_roslibpy(sim: BackgroundSimulator, ros) -> None:
    client = roslibpy.ActionClient(ros, "/navigate_to_pose", "nav2_msgs/action/NavigateToPose")
    results: list[object] = []
    goal_id = client.send_goal(
        roslibpy.Goal({"pose": goal_pose(8.0, 0.0, 0.0), "behavior_tree": ""}),
        results.append, lambda _: None, results.append,
    )  # fmt: skip
    wait_until(lambda: sim.robot.active is not None, 10.0, "the goal running")
    client.cancel_goal(goal_id)
    client.wait_goal(goal_id, timeout=10)
    assert results[0]["status"] == roslibpy.GoalStatus.CANCELED
    assert sim.robot.active is None
