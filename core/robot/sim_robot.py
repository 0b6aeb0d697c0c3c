"""The simulated robot: a differential drive (`motion`), its goals, a localiser and faults.

One `SimulatedRobot` lives on one asyncio loop and is driven by its own task; every method is
called on that loop (the rosbridge server, the HTTP API and the in-process `sim://` endpoint all
do). Time: the simulation steps a fixed `step_s` of simulated time and keeps `time_scale`
simulated seconds per wall second (1 = real time, the default of `vantage robot-sim`; tests and
the experiment run it faster). Rates of what is sent out (odometry, feedback) are wall rates, so
a fast simulation does not flood its clients.

What the robot believes and what is true are kept apart, as on a real robot:
- `odom_pose`: dead reckoning, what it navigates by and reports (`/odom`, action feedback); a
  goal succeeds when this pose reaches it;
- `localization`: an independent fix of the true pose with a localiser's error (σ 2 cm, 0.5° by
  default: AMCL on a mapped floor), the error held while the robot stands still and redrawn once
  it has moved 0.25 m or turned 0.2 rad (AMCL's `update_min_d` / `update_min_a` defaults), so
  repeated fixes at rest cannot be averaged into the truth;
- `true_pose`: for evaluation only (the simulator's `/sim/true_pose`).

Faults (`SimOptions.fault`), for tests: `drop` (the connection carrying the goal is cut
`fault_after_s` simulated seconds into it), `reject` (every goal is refused), `stall` (the robot
stops moving mid-goal and never finishes), `malformed` (a broken message is sent mid-goal).
"""

from __future__ import annotations

import asyncio
import contextlib
import math
import time
import uuid
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from vantage.core.robot.frames import IDENTITY, Pose2D, wrap_deg
from vantage.core.robot.goals import GoalStatus
from vantage.core.robot.motion import (
    DiffDriveRobot,
    DriveLimits,
    MotionPhase,
    OdometryErrorModel,
)

__all__ = ["FAULTS", "SimGoal", "SimOptions", "SimulatedRobot"]

FAULTS = ("none", "drop", "reject", "stall", "malformed")
MAX_STEPS_PER_TICK = 5000  # a tick that falls further behind drops the lag instead
KEEP_FINISHED_GOALS = 64


@dataclass(frozen=True)
class SimOptions:
    seed: int = 0
    time_scale: float = 1.0
    start: Pose2D = IDENTITY
    fault: str = "none"
    fault_after_s: float = 1.0  # simulated seconds into a goal
    action_server: bool = True  # False: no NavigateToPose server (only the /goal_pose topic)
    rosapi: bool = True  # False: no rosapi services (clients cannot ask for action servers)
    localization_sigma_m: float = 0.02
    localization_sigma_deg: float = 0.5
    errors: OdometryErrorModel = field(default_factory=OdometryErrorModel)
    limits: DriveLimits = field(default_factory=DriveLimits)
    step_s: float = 0.02
    feedback_hz: float = 10.0  # wall rate of goal feedback

    def __post_init__(self) -> None:
        if self.fault not in FAULTS:
            raise ValueError(f"unknown fault {self.fault!r}; expected one of {', '.join(FAULTS)}")
        if not (0.0 < self.time_scale <= 1000.0):
            raise ValueError(f"time scale must be in (0, 1000], got {self.time_scale}")


GoalEvent = Callable[["SimGoal", str], None]  # (goal, "status" | "feedback" | "fault")


@dataclass
class SimGoal:
    goal_id: str
    pose: Pose2D  # in the frame the robot navigates in (its map = odometry frame)
    source: str  # "action", "topic" or "http"
    status: GoalStatus = GoalStatus.ACCEPTED
    message: str = ""
    accepted_at: float = 0.0  # simulated time
    error_code: int = 0  # NavigateToPose result error_code (0 none, 999 unknown)
    uuid: bytes = b""
    listeners: list[GoalEvent] = field(default_factory=list)
    fault_fired: bool = False

    def as_dict(self, pose: Pose2D | None, distance: float | None) -> dict[str, object]:
        return {
            "goal_id": self.goal_id,
            "status": self.status.value,
            "pose": None if pose is None else pose.as_dict(),
            "distance_remaining_m": distance,
            "message": self.message,
        }


def goal_uuid(goal_id: str) -> bytes:
    """16 bytes naming a goal in `GoalStatusArray`: the id itself when it is a UUID."""
    try:
        return uuid.UUID(goal_id).bytes
    except ValueError:
        return uuid.uuid5(uuid.NAMESPACE_URL, f"vantage-goal:{goal_id}").bytes


class SimulatedRobot:
    """The robot behind `vantage robot-sim` and `sim://` (see the module docstring)."""

    def __init__(self, options: SimOptions | None = None) -> None:
        self.options = options or SimOptions()
        o = self.options
        self.rng = np.random.default_rng(o.seed)
        self.errors = o.errors.draw(self.rng)
        self.robot = DiffDriveRobot(o.start, self.errors, self.rng, o.limits)
        self.t = 0.0  # simulated seconds
        self.goals: dict[str, SimGoal] = {}
        self.active: SimGoal | None = None
        self.tick_listeners: list[Callable[[], None]] = []  # after every wall tick
        self._task: asyncio.Task[None] | None = None
        self._loc_rng = np.random.default_rng([o.seed, 1])
        self._loc_error = (0.0, 0.0, 0.0)
        self._loc_anchor: Pose2D | None = None
        self._last_feedback = 0.0
        self._wake = asyncio.Event()

    # --- running ------------------------------------------------------------------------------

    def start(self) -> None:
        if self._task is None:
            self._task = asyncio.get_running_loop().create_task(self._run(), name="robot-sim")

    async def stop(self) -> None:
        if self._task is not None:
            self._task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._task
            self._task = None

    async def _run(self) -> None:
        o = self.options
        wall0, sim0 = time.monotonic(), self.t
        while True:
            target = sim0 + (time.monotonic() - wall0) * o.time_scale
            steps = 0
            if self.active is None and self.robot.phase == MotionPhase.IDLE:
                self.t = max(self.t, target)  # time passes; nothing moves
            while self.t + o.step_s <= target and steps < MAX_STEPS_PER_TICK:
                self._step(o.step_s)
                steps += 1
            if steps == MAX_STEPS_PER_TICK:  # fell behind (a busy machine): drop the lag
                wall0, sim0 = time.monotonic(), self.t
            self._emit_feedback()
            for listener in list(self.tick_listeners):
                listener()
            moving = self.active is not None
            # Idle: wake on a new goal; moving: come back when the next step is due (>= 2 ms).
            wait = 0.05 if not moving else max(0.002, min(0.02, o.step_s / o.time_scale))
            self._wake.clear()
            with contextlib.suppress(TimeoutError):
                await asyncio.wait_for(self._wake.wait(), wait)
            if not moving and self.active is not None:  # a goal arrived: start its clock now
                wall0, sim0 = time.monotonic(), self.t

    def _step(self, dt: float) -> None:
        self.robot.step(dt)
        self.t += dt
        goal = self.active
        if goal is None:
            return
        o = self.options
        due = self.t - goal.accepted_at >= o.fault_after_s
        if due and not goal.fault_fired and o.fault in ("drop", "malformed", "stall"):
            goal.fault_fired = True
            if o.fault == "stall":
                self.robot.stall()
            else:
                self._notify(goal, "fault")
        if self.robot.phase == MotionPhase.ARRIVED:
            if self.robot.arrived_within_tolerance():
                self._finish(goal, GoalStatus.SUCCEEDED, "reached the goal (odometry)")
            else:
                self._finish(goal, GoalStatus.ABORTED, "stopped short of the goal", 999)

    def _emit_feedback(self) -> None:
        goal = self.active
        if goal is None:
            return
        now = time.monotonic()
        if now - self._last_feedback >= 1.0 / self.options.feedback_hz:
            self._last_feedback = now
            self._notify(goal, "feedback")

    def _notify(self, goal: SimGoal, kind: str) -> None:
        for listener in list(goal.listeners):
            listener(goal, kind)

    def _finish(self, goal: SimGoal, status: GoalStatus, message: str, code: int = 0) -> None:
        if goal.status.terminal:
            return
        goal.status, goal.message, goal.error_code = status, message, code
        if self.active is goal:
            self.active = None
            self.robot.stop()
        self._notify(goal, "status")
        self._forget_old_goals()

    def _forget_old_goals(self) -> None:
        finished = [g for g in self.goals.values() if g.status.terminal]
        for g in finished[: max(0, len(finished) - KEEP_FINISHED_GOALS)]:
            del self.goals[g.goal_id]

    # --- goals ----------------------------------------------------------------------------

    def submit(
        self, goal_id: str, pose: Pose2D, source: str, listener: GoalEvent | None = None
    ) -> SimGoal:
        """Take a goal (idempotent by id: a known id returns that goal unchanged)."""
        known = self.goals.get(goal_id)
        if known is not None:
            if listener is not None and listener not in known.listeners:
                known.listeners.append(listener)
            return known
        goal = SimGoal(goal_id, pose, source, accepted_at=self.t, uuid=goal_uuid(goal_id))
        if listener is not None:
            goal.listeners.append(listener)
        self.goals[goal_id] = goal
        if self.options.fault == "reject":
            goal.status, goal.message = GoalStatus.REJECTED, "goal rejected (simulated fault)"
            self._notify(goal, "status")
            return goal
        if not pose.is_finite():
            goal.status, goal.message = GoalStatus.REJECTED, "goal pose is not finite"
            self._notify(goal, "status")
            return goal
        if self.active is not None:
            # Nav2's navigator takes the newest goal and drops the one it was working on.
            self._finish(self.active, GoalStatus.CANCELED, f"preempted by goal {goal_id}")
        self.active = goal
        goal.status = GoalStatus.ACTIVE
        self.robot.set_goal(pose)
        self._last_feedback = 0.0
        self._notify(goal, "status")
        self._wake.set()
        return goal

    def cancel(self, goal_id: str, message: str = "canceled on request") -> bool:
        """Stop a goal that is still running; False if it is unknown or has ended."""
        goal = self.goals.get(goal_id)
        if goal is None or goal.status.terminal:
            return False
        self._finish(goal, GoalStatus.CANCELED, message)
        return True

    def cancel_all(self, message: str = "canceled on request") -> list[SimGoal]:
        canceled = [g for g in self.goals.values() if not g.status.terminal]
        for goal in canceled:
            self._finish(goal, GoalStatus.CANCELED, message)
        return canceled

    def reset(self, pose: Pose2D) -> None:
        """Simulator only: put the robot at `pose` (true and believed), cancelling its goal."""
        self.cancel_all("simulator reset")
        self.robot.teleport(pose)
        self._loc_anchor = None

    # --- poses ------------------------------------------------------------------------------

    def odom_pose(self) -> Pose2D:
        return self.robot.odom_pose()

    def true_pose(self) -> Pose2D:
        """Simulator only, for evaluation: where the robot really is."""
        return self.robot.true_pose()

    def distance_remaining(self, goal: SimGoal) -> float:
        if goal is self.active:
            return self.robot.distance_remaining()
        return (
            0.0 if goal.status == GoalStatus.SUCCEEDED else self.odom_pose().distance_to(goal.pose)
        )

    def time_remaining(self, goal: SimGoal) -> float:
        lim = self.options.limits
        return self.distance_remaining(goal) / lim.max_speed_m_s + 180.0 / lim.max_turn_rate_deg_s

    def localization(self) -> Pose2D:
        """A localiser's fix of the true pose (see the module docstring)."""
        true = self.true_pose()
        anchor = self._loc_anchor
        moved = (
            anchor is None
            or anchor.distance_to(true) >= 0.25
            or abs(math.radians(anchor.yaw_error_deg(true))) >= 0.2
        )
        if moved:
            o = self.options
            ex, ey = self._loc_rng.normal(0.0, o.localization_sigma_m, 2)
            eyaw = self._loc_rng.normal(0.0, o.localization_sigma_deg)
            self._loc_error = (float(ex), float(ey), float(eyaw))
            self._loc_anchor = true
        ex, ey, eyaw = self._loc_error
        return Pose2D(true.x + ex, true.y + ey, wrap_deg(true.yaw_deg + eyaw))

    def status_list(self) -> list[SimGoal]:
        """Goals for a `GoalStatusArray`, oldest first."""
        return list(self.goals.values())
