"""ROS messages as rosbridge carries them (JSON objects), built and parsed in one place.

Message and action definitions followed (ROS 2 names; ROS 1 spells types without `/msg/`):
- `geometry_msgs/msg/PoseStamped`: `header` {`stamp` {`sec`, `nanosec`}, `frame_id`}, `pose`
  {`position` {x, y, z}, `orientation` {x, y, z, w}} (ROS 1 stamps are {`secs`, `nsecs`});
- `nav_msgs/msg/Odometry`: `header`, `child_frame_id`, `pose` {`pose`, `covariance`[36]},
  `twist` {`twist` {`linear`, `angular`}, `covariance`[36]};
- `geometry_msgs/msg/PoseWithCovarianceStamped` (`/amcl_pose`): `header`, `pose` {`pose`,
  `covariance`[36]};
- `nav2_msgs/action/NavigateToPose` (Nav2): goal {`pose`: PoseStamped, `behavior_tree`: string};
  feedback {`current_pose`: PoseStamped, `navigation_time`, `estimated_time_remaining`:
  Duration {`sec`, `nanosec`}, `number_of_recoveries`: int16, `distance_remaining`: float32};
  result {`error_code`: uint16, `error_msg`: string} (Jazzy on; Humble's result is empty);
- `action_msgs/msg/GoalStatus` codes: 0 unknown, 1 accepted, 2 executing, 3 canceling,
  4 succeeded, 5 canceled, 6 aborted; `action_msgs/msg/GoalStatusArray` {`status_list`: [
  {`goal_info` {`goal_id` {`uuid`[16]}, `stamp`}, `status`}]};
- ROS 1 `actionlib_msgs/GoalStatus` codes (`/move_base/status`): 0 pending, 1 active,
  2 preempted, 3 succeeded, 4 aborted, 5 rejected, 6 preempting, 7 recalling, 8 recalled, 9 lost.

Parsers raise `MalformedMessage` (one line, naming the field) on anything that is not such a
message, so that a broken robot ends a goal with a clear status instead of an exception on the
endpoint's thread.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from vantage.core.robot.frames import Pose2D, quaternion_from_yaw, yaw_from_quaternion
from vantage.core.robot.goals import GoalStatus

__all__ = [
    "ACTION_STATUS",
    "MalformedMessage",
    "ROS1_ACTION_STATUS",
    "Types",
    "duration_s",
    "navigate_to_pose_goal",
    "navigate_to_pose_feedback",
    "odometry",
    "pose_from_message",
    "pose_stamped",
    "pose_with_covariance",
    "same_type",
    "stamp",
    "type_name",
]


class MalformedMessage(ValueError):
    """A message from the other side that is not what the protocol says (one-line reason)."""


# action_msgs/msg/GoalStatus
ACTION_STATUS: dict[int, GoalStatus] = {
    1: GoalStatus.ACCEPTED,
    2: GoalStatus.ACTIVE,
    3: GoalStatus.ACTIVE,  # canceling: still moving until it stops
    4: GoalStatus.SUCCEEDED,
    5: GoalStatus.CANCELED,
    6: GoalStatus.ABORTED,
}
STATUS_CODE = {
    GoalStatus.ACCEPTED: 1,
    GoalStatus.ACTIVE: 2,
    GoalStatus.SUCCEEDED: 4,
    GoalStatus.CANCELED: 5,
    GoalStatus.ABORTED: 6,
    GoalStatus.REJECTED: 6,  # no "rejected" code in ROS 2: a rejected goal never gets a status
}
# actionlib_msgs/GoalStatus (ROS 1)
ROS1_ACTION_STATUS: dict[int, GoalStatus] = {
    0: GoalStatus.ACCEPTED,
    1: GoalStatus.ACTIVE,
    2: GoalStatus.CANCELED,
    3: GoalStatus.SUCCEEDED,
    4: GoalStatus.ABORTED,
    5: GoalStatus.REJECTED,
    6: GoalStatus.ACTIVE,
    7: GoalStatus.ACTIVE,
    8: GoalStatus.CANCELED,
    9: GoalStatus.FAILED,
}


def type_name(package: str, kind: str, name: str, *, ros1: bool = False) -> str:
    """`geometry_msgs/msg/PoseStamped` (ROS 2) or `geometry_msgs/PoseStamped` (ROS 1)."""
    return f"{package}/{name}" if ros1 else f"{package}/{kind}/{name}"


def _split_type(name: str) -> tuple[str, str]:
    parts = [p for p in name.strip().split("/") if p]
    if len(parts) == 3 and parts[1] in ("msg", "srv", "action"):
        return parts[0], parts[2]
    if len(parts) == 2:
        return parts[0], parts[1]
    return name, ""


def same_type(a: str, b: str) -> bool:
    """True when two type names are the same type in either spelling (ROS 1 or ROS 2)."""
    return _split_type(a) == _split_type(b)


class Types:
    """The type names Vantage speaks, in the spelling of one ROS generation."""

    def __init__(self, *, ros1: bool = False) -> None:
        self.ros1 = ros1
        self.pose_stamped = type_name("geometry_msgs", "msg", "PoseStamped", ros1=ros1)
        self.pose_with_covariance = type_name(
            "geometry_msgs", "msg", "PoseWithCovarianceStamped", ros1=ros1
        )
        self.odometry = type_name("nav_msgs", "msg", "Odometry", ros1=ros1)
        self.navigate_to_pose = "nav2_msgs/action/NavigateToPose"
        self.goal_status_array = (
            "actionlib_msgs/GoalStatusArray" if ros1 else "action_msgs/msg/GoalStatusArray"
        )
        self.action_servers = "rosapi_msgs/srv/GetActionServers"


def stamp(t: float, *, ros1: bool = False) -> dict[str, int]:
    sec = math.floor(t)
    nanosec = min(999_999_999, int(round((t - sec) * 1e9)))
    return {"secs": sec, "nsecs": nanosec} if ros1 else {"sec": sec, "nanosec": nanosec}


def duration_s(node: Any) -> float:
    """Seconds of a `builtin_interfaces/Duration` ({sec, nanosec}; ROS 1 {secs, nsecs})."""
    if not isinstance(node, Mapping):
        raise MalformedMessage(f"expected a duration object, got {type(node).__name__}")
    sec = node.get("sec", node.get("secs", 0))
    nsec = node.get("nanosec", node.get("nsecs", 0))
    return _number(sec, "sec") + _number(nsec, "nanosec") * 1e-9


def _pose_body(pose: Pose2D, z: float = 0.0) -> dict[str, Any]:
    qx, qy, qz, qw = quaternion_from_yaw(pose.yaw_deg)
    return {
        "position": {"x": pose.x, "y": pose.y, "z": z},
        "orientation": {"x": qx, "y": qy, "z": qz, "w": qw},
    }


def _header(frame_id: str, t: float | None, ros1: bool) -> dict[str, Any]:
    # Without a stamp rosbridge fills in the current time (ROSBRIDGE_PROTOCOL.md, publish);
    # Nav2 takes a zero stamp in a goal as "the latest transform".
    header: dict[str, Any] = {"frame_id": frame_id}
    if t is not None:
        header["stamp"] = stamp(t, ros1=ros1)
    return header


def pose_stamped(
    pose: Pose2D, frame_id: str = "map", t: float | None = None, *, ros1: bool = False
) -> dict[str, Any]:
    return {"header": _header(frame_id, t, ros1), "pose": _pose_body(pose)}


def _covariance(sigma_xy: float, sigma_yaw_rad: float) -> list[float]:
    cov = [0.0] * 36
    cov[0] = cov[7] = sigma_xy**2
    cov[35] = sigma_yaw_rad**2
    return cov


def pose_with_covariance(
    pose: Pose2D, sigma_xy: float, sigma_yaw_rad: float, t: float, frame_id: str = "map"
) -> dict[str, Any]:
    return {
        "header": _header(frame_id, t, False),
        "pose": {"pose": _pose_body(pose), "covariance": _covariance(sigma_xy, sigma_yaw_rad)},
    }


def odometry(
    pose: Pose2D, speed: float, turn_rate: float, t: float, frame_id: str = "odom"
) -> dict[str, Any]:
    zero3 = {"x": 0.0, "y": 0.0, "z": 0.0}
    return {
        "header": _header(frame_id, t, False),
        "child_frame_id": "base_link",
        "pose": {"pose": _pose_body(pose), "covariance": [0.0] * 36},
        "twist": {
            "twist": {"linear": {**zero3, "x": speed}, "angular": {**zero3, "z": turn_rate}},
            "covariance": [0.0] * 36,
        },
    }


def navigate_to_pose_goal(pose: Pose2D, frame_id: str = "map") -> dict[str, Any]:
    """The args of a `send_action_goal` for `nav2_msgs/action/NavigateToPose`."""
    # An empty behavior_tree: Nav2 runs its default navigator tree.
    return {"pose": pose_stamped(pose, frame_id), "behavior_tree": ""}


def navigate_to_pose_feedback(
    pose: Pose2D, distance_remaining: float, navigation_time: float, remaining_time: float, t: float
) -> dict[str, Any]:
    def dur(s: float) -> dict[str, int]:
        return stamp(max(0.0, s))

    return {
        "current_pose": pose_stamped(pose, "map", t),
        "navigation_time": dur(navigation_time),
        "estimated_time_remaining": dur(remaining_time),
        "number_of_recoveries": 0,
        "distance_remaining": float(distance_remaining),
    }


def _number(value: Any, field: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise MalformedMessage(f"{field}: expected a number, got {type(value).__name__}")
    number = float(value)
    if not math.isfinite(number):
        raise MalformedMessage(f"{field}: expected a finite number, got {value!r}")
    return number


def _field(node: Any, name: str, where: str) -> Any:
    if not isinstance(node, Mapping):
        raise MalformedMessage(f"{where}: expected an object, got {type(node).__name__}")
    if name not in node:
        raise MalformedMessage(f"{where}: missing field {name!r}")
    return node[name]


def pose_from_message(msg: Any, where: str = "msg") -> Pose2D:
    """The planar pose in a PoseStamped, Pose, Odometry or PoseWithCovarianceStamped message."""
    node = msg
    # Unwrap PoseStamped.pose / Odometry.pose.pose / PoseWithCovariance(Stamped).pose.pose.
    for _ in range(3):
        if isinstance(node, Mapping) and "position" not in node and "pose" in node:
            node = node["pose"]
            where += ".pose"
    position = _field(node, "position", where)
    orientation = _field(node, "orientation", where)
    x = _number(_field(position, "x", f"{where}.position"), f"{where}.position.x")
    y = _number(_field(position, "y", f"{where}.position.y"), f"{where}.position.y")
    q = [
        _number(_field(orientation, k, f"{where}.orientation"), f"{where}.orientation.{k}")
        for k in ("x", "y", "z", "w")
    ]
    if not 0.5 < math.sqrt(sum(v * v for v in q)) < 1.5:
        raise MalformedMessage(f"{where}.orientation: not a unit quaternion ({q})")
    return Pose2D(x, y, yaw_from_quaternion(*q))


def number_field(msg: Any, name: str, where: str = "msg") -> float:
    return _number(_field(msg, name, where), f"{where}.{name}")
