"""A goal sent to a robot, its status, and the handle a caller (CLI, GUI thread) holds.

Statuses follow ROS 2's `action_msgs/msg/GoalStatus` where it has a word for the state
(accepted, active = executing, succeeded, canceled, aborted), plus what a client must tell apart
on top: `rejected` (the robot refused the goal), `timed_out` (no result within the goal's
deadline; a cancel was sent) and `failed` (no answer to trust: the connection was refused or
lost mid-goal, or the robot sent a message that does not parse). Every goal ends in exactly one
terminal status; the first terminal report wins, later ones are ignored (a result racing the
deadline cannot turn a time-out into a success after the caller was told).
"""

from __future__ import annotations

import enum
import threading
import time
import uuid
from collections.abc import Callable
from dataclasses import dataclass, replace

from vantage.core.robot.frames import Pose2D

__all__ = [
    "Goal",
    "GoalHandle",
    "GoalListener",
    "GoalState",
    "GoalStatus",
    "new_goal_id",
]


class GoalStatus(enum.StrEnum):
    PENDING = "pending"  # created here, not yet acknowledged by the robot
    ACCEPTED = "accepted"
    ACTIVE = "active"
    SUCCEEDED = "succeeded"
    ABORTED = "aborted"
    CANCELED = "canceled"
    REJECTED = "rejected"
    TIMED_OUT = "timed_out"
    FAILED = "failed"

    @property
    def terminal(self) -> bool:
        return self in _TERMINAL

    def __str__(self) -> str:
        return self.value


_TERMINAL = frozenset(
    {
        GoalStatus.SUCCEEDED,
        GoalStatus.ABORTED,
        GoalStatus.CANCELED,
        GoalStatus.REJECTED,
        GoalStatus.TIMED_OUT,
        GoalStatus.FAILED,
    }
)


def new_goal_id() -> str:
    """A fresh goal id (a UUID4 string: also what ROS 2 uses for its goal ids)."""
    return str(uuid.uuid4())


@dataclass(frozen=True)
class Goal:
    """Where the robot's base should go, in the robot's map frame.

    `goal_id` names the goal across retries (HTTP `Idempotency-Key`, rosbridge `id`)."""

    goal_id: str
    pose: Pose2D


@dataclass(frozen=True)
class GoalState:
    """A snapshot of a goal: what the caller shows or decides on."""

    goal_id: str
    status: GoalStatus
    pose: Pose2D | None = None  # the robot's last reported pose (map frame)
    distance_remaining_m: float | None = None
    message: str = ""
    deadline_s: float | None = None  # seconds after sending by which a result must arrive
    elapsed_s: float = 0.0

    def as_dict(self) -> dict[str, object]:
        return {
            "goal_id": self.goal_id,
            "status": self.status.value,
            "pose": None if self.pose is None else self.pose.as_dict(),
            "distance_remaining_m": self.distance_remaining_m,
            "message": self.message,
            "deadline_s": self.deadline_s,
            "elapsed_s": round(self.elapsed_s, 3),
        }


GoalListener = Callable[[GoalState], None]


class GoalHandle:
    """One goal in flight. Thread-safe: any thread may read, wait or cancel.

    Listeners run on the endpoint's own thread, once per change (status, pose or distance);
    they must return quickly and must not block on the handle (a GUI hands the state over to
    its own thread). `cancel` only asks: the status turns `canceled` when the robot confirms it
    (or the endpoint gives up waiting for the confirmation, which its message says).
    """

    def __init__(self, goal: Goal, request_cancel: Callable[[GoalHandle], None]) -> None:
        self._goal = goal
        self._request_cancel = request_cancel
        self._lock = threading.Lock()
        self._done = threading.Event()
        self._state = GoalState(goal.goal_id, GoalStatus.PENDING)
        self._listeners: list[GoalListener] = []
        self._started = time.monotonic()
        self.cancel_requested = False

    @property
    def goal(self) -> Goal:
        return self._goal

    @property
    def goal_id(self) -> str:
        return self._goal.goal_id

    def state(self) -> GoalState:
        with self._lock:
            return replace(self._state, elapsed_s=time.monotonic() - self._started)

    def done(self) -> bool:
        return self._done.is_set()

    def wait(self, timeout: float | None = None) -> GoalState:
        """Block until the goal ends or `timeout` seconds pass; the state either way."""
        self._done.wait(timeout)
        return self.state()

    def cancel(self) -> None:
        """Ask the robot to stop this goal (non-blocking, idempotent, from any thread)."""
        with self._lock:
            if self.cancel_requested or self._state.status.terminal:
                return
            self.cancel_requested = True
        self._request_cancel(self)

    def add_listener(self, listener: GoalListener) -> None:
        """Call `listener(state)` on every change; at once if the goal has already ended."""
        with self._lock:
            self._listeners.append(listener)
            finished = self._state.status.terminal
            snapshot = self._state
        if finished:
            listener(snapshot)

    # --- for endpoints ---------------------------------------------------------------------

    def report(
        self,
        status: GoalStatus | None = None,
        *,
        pose: Pose2D | None = None,
        distance_remaining_m: float | None = None,
        message: str | None = None,
        deadline_s: float | None = None,
    ) -> bool:
        """Record what the robot said. Returns False (and changes nothing) once the goal has
        ended, or when a non-terminal status would go backwards (active -> accepted)."""
        with self._lock:
            current = self._state
            if current.status.terminal:
                return False
            changes: dict[str, object] = {}
            if status is not None and status != current.status:
                if not status.terminal and _ORDER[status] < _ORDER[current.status]:
                    status = None
                else:
                    changes["status"] = status
            if pose is not None and pose != current.pose:
                changes["pose"] = pose
            if distance_remaining_m is not None:
                changes["distance_remaining_m"] = distance_remaining_m
            if message is not None:
                changes["message"] = message
            if deadline_s is not None:
                changes["deadline_s"] = deadline_s
            if not changes:
                return True
            changes["elapsed_s"] = time.monotonic() - self._started
            self._state = replace(current, **changes)  # type: ignore[arg-type]
            snapshot = self._state
            listeners = list(self._listeners)
            if snapshot.status.terminal:
                self._done.set()
        for listener in listeners:
            listener(snapshot)
        return True

    def finish(self, status: GoalStatus, message: str, *, pose: Pose2D | None = None) -> bool:
        """End the goal with a terminal `status` (no-op if it has ended already)."""
        assert status.terminal, status
        return self.report(status, message=message, pose=pose)


_ORDER = {
    GoalStatus.PENDING: 0,
    GoalStatus.ACCEPTED: 1,
    GoalStatus.ACTIVE: 2,
}
