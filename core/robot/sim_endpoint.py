"""`sim://`: the simulated robot of `vantage robot-sim`, in this process, with no network.

Options come from the URL's query or from a `SimOptions`: `sim://?seed=3&time_scale=50`
(`fault=stall`, `fault_after=2`, `start=x,y,yaw_deg`, `no_action=1` are accepted too; see
`sim_robot.SimOptions`). The goal path is the same as over rosbridge — goals, feedback, results,
faults — minus the wire: a simulated `drop` is a lost connection, `malformed` a message that
could not be read.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping

from vantage.core.robot.client import RobotClient
from vantage.core.robot.frames import Pose2D
from vantage.core.robot.goals import GoalHandle, GoalStatus
from vantage.core.robot.safety import ClientOptions, Endpoint, EndpointError
from vantage.core.robot.sim_robot import SimGoal, SimOptions, SimulatedRobot

__all__ = ["SimEndpoint", "sim_options_from_query"]


def sim_options_from_query(query: Mapping[str, str], base: SimOptions | None = None) -> SimOptions:
    """`SimOptions` from a `sim://` URL's query (unknown keys are an error)."""
    options = base or SimOptions()
    changes: dict[str, object] = {}
    try:
        for key, value in query.items():
            if key == "seed":
                changes["seed"] = int(value)
            elif key in ("time_scale", "timescale"):
                changes["time_scale"] = float(value)
            elif key == "fault":
                changes["fault"] = value
            elif key == "fault_after":
                changes["fault_after_s"] = float(value)
            elif key == "start":
                changes["start"] = Pose2D.from_list([float(v) for v in value.split(",")])
            elif key == "no_rosapi":
                changes["rosapi"] = value.lower() not in ("1", "true", "yes")
            elif key == "no_action":
                changes["action_server"] = value.lower() not in ("1", "true", "yes")
            else:
                raise EndpointError(
                    f"sim:// does not know the option {key!r} (seed, time_scale, fault, "
                    "fault_after, start)"
                )
        return dataclasses.replace(options, **changes)  # type: ignore[arg-type]
    except (TypeError, ValueError) as exc:
        if isinstance(exc, EndpointError):
            raise
        raise EndpointError(f"sim:// options: {exc}") from None


class SimEndpoint(RobotClient):
    """A `RobotClient` driving an in-process `SimulatedRobot`."""

    def __init__(
        self, endpoint: Endpoint, options: ClientOptions, *, sim: SimOptions | None = None
    ) -> None:
        self.sim_options = sim_options_from_query(endpoint.query, sim)
        self.robot: SimulatedRobot | None = None
        super().__init__(endpoint, options)

    async def _open(self) -> None:
        if self.robot is None:
            self.robot = SimulatedRobot(self.sim_options)
            self.robot.tick_listeners.append(self._on_tick)
            self.robot.start()
        self._set_pose(self.robot.odom_pose())

    def _on_tick(self) -> None:
        assert self.robot is not None
        self._set_pose(self.robot.odom_pose())

    def _sim(self) -> SimulatedRobot:
        if self.robot is None:
            raise ConnectionError("the simulator is not running")
        return self.robot

    async def _send(self, handle: GoalHandle) -> None:
        robot = self._sim()

        def on_event(goal: SimGoal, kind: str) -> None:
            self._on_event(handle, goal, kind)

        goal = robot.submit(handle.goal_id, handle.goal.pose, "sim", on_event)
        self._on_event(handle, goal, "status")

    def _on_event(self, handle: GoalHandle, goal: SimGoal, kind: str) -> None:
        robot = self._sim()
        pose = robot.odom_pose()
        if kind == "fault":
            if robot.options.fault == "drop":
                self._connection_lost("simulated drop")
            else:
                handle.finish(GoalStatus.FAILED, "malformed message from the robot (simulated)")
                robot.cancel(goal.goal_id, "client could not read the robot's messages")
            return
        if goal.status.terminal:
            handle.finish(goal.status, goal.message, pose=pose)
            return
        handle.report(goal.status, pose=pose, distance_remaining_m=robot.distance_remaining(goal))

    async def _cancel(self, handle: GoalHandle) -> None:
        self._sim().cancel(handle.goal_id)

    async def _shutdown(self) -> None:
        if self.robot is not None:
            await self.robot.stop()

    async def _localize(self, timeout_s: float) -> Pose2D | None:
        await self._ensure_connected()
        return self._sim().localization()

    async def _sim_true_pose(self) -> Pose2D:
        await self._ensure_connected()
        return self._sim().true_pose()

    async def _sim_reset(self, pose: Pose2D) -> None:
        await self._ensure_connected()
        self._sim().reset(pose)
        self._set_pose(pose)
