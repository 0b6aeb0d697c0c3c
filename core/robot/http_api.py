"""The small JSON API of DESIGN.md section 6, shared by the client (`http_client`) and the
simulator's server (`http_server`): the shapes of its bodies, parsed in one place.

    POST   /goals        {"goal_id", "pose": {"x", "y", "yaw_deg"}, "frame": "map"}
                         header Idempotency-Key: <goal_id>  ->  201 (new) / 200 (same key, same
                         goal) / 409 (same key, another goal) / 400 (malformed) / 401; the body
                         is the goal's state (a refused goal has status "rejected")
    GET    /goals/{id}   -> 200 state / 404
    DELETE /goals/{id}   -> 200 state (status "canceled" once stopped) / 404
    GET    /pose         -> 200 {"pose": {...}, "frame": "map", "localization": {...} | null}

A goal's state: {"goal_id", "status", "pose": {"x", "y", "yaw_deg"} | null,
"distance_remaining_m": number | null, "message"}; status is one of accepted, active, succeeded,
aborted, canceled, rejected (`GoalStatus` values). With a token configured every request carries
`Authorization: Bearer <token>`. A simulator adds `GET /sim/true_pose` and `POST /sim/reset`
{"pose": {...}} (simulator only, for evaluation and experiments).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from vantage.core.robot.frames import Pose2D, wrap_deg
from vantage.core.robot.goals import GoalStatus
from vantage.core.robot.messages import MalformedMessage

__all__ = ["API_STATUSES", "parse_goal_state", "parse_pose", "pose_body"]

API_STATUSES = {
    s.value: s
    for s in (
        GoalStatus.ACCEPTED,
        GoalStatus.ACTIVE,
        GoalStatus.SUCCEEDED,
        GoalStatus.ABORTED,
        GoalStatus.CANCELED,
        GoalStatus.REJECTED,
    )
}


def pose_body(pose: Pose2D) -> dict[str, float]:
    return {"x": pose.x, "y": pose.y, "yaw_deg": pose.yaw_deg}


def _finite(node: Mapping[str, Any], name: str, where: str) -> float:
    value = node.get(name)
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise MalformedMessage(f"{where}.{name}: expected a finite number, got {value!r}")
    return float(value)


def parse_pose(node: Any, where: str = "pose") -> Pose2D:
    if not isinstance(node, Mapping):
        raise MalformedMessage(f"{where}: expected an object, got {type(node).__name__}")
    return Pose2D(
        _finite(node, "x", where), _finite(node, "y", where),
        wrap_deg(_finite(node, "yaw_deg", where)),
    )  # fmt: skip


def parse_goal_state(
    body: Any, goal_id: str
) -> tuple[GoalStatus, Pose2D | None, float | None, str]:
    """(status, pose, distance remaining, message) of a goal state body."""
    if not isinstance(body, Mapping):
        raise MalformedMessage("goal state: expected a JSON object")
    if str(body.get("goal_id")) != goal_id:
        raise MalformedMessage(f"goal state is for goal {body.get('goal_id')!r}, not {goal_id!r}")
    status = API_STATUSES.get(str(body.get("status")))
    if status is None:
        raise MalformedMessage(f"goal state: unknown status {body.get('status')!r}")
    pose = None if body.get("pose") is None else parse_pose(body["pose"])
    distance = None
    if body.get("distance_remaining_m") is not None:
        distance = _finite(body, "distance_remaining_m", "goal state")
    message = body.get("message") or ""
    return status, pose, distance, str(message)
