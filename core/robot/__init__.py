"""Robot endpoints: send a camera's planned pose to a robot that carries it (DESIGN.md section 6).

One client interface (`connect(url)` -> `RobotClient`: `send_goal` -> `GoalHandle`, `cancel`,
`current_pose`, `localize`) over three URL schemes:

- `sim://` — the simulated robot, in this process (`sim_endpoint`);
- `ws://`, `wss://` — rosbridge v2, e.g. ROS 2 with Nav2 (`rosbridge_client`);
- `http://`, `https://` — the small JSON API (`http_api`, `http_client`).

`frames` converts between the floor plan's frame, the robot's map and its base (the camera sits
on the base at an offset); `safety` holds the checks every goal passes (allowed hosts, token,
floor, deadline). The simulator behind `vantage robot-sim` is `motion` (differential drive and
odometry errors), `sim_robot` (goals, localiser, faults), `rosbridge_server`, `http_server` and
`simulator` (all of it on one loop, foreground or background). The client is made for a GUI:
nothing blocks the caller unless it waits, listeners run on the client's own thread, and any
thread may cancel.
"""

from __future__ import annotations

from vantage.core.robot.client import NotASimulator, RobotClient, RobotUnavailable, connect
from vantage.core.robot.frames import (
    IDENTITY,
    Pose2D,
    RobotFrames,
    quaternion_from_yaw,
    wrap_deg,
    yaw_from_quaternion,
)
from vantage.core.robot.goals import Goal, GoalHandle, GoalState, GoalStatus, new_goal_id
from vantage.core.robot.safety import (
    TOKEN_ENV,
    ClientOptions,
    Endpoint,
    EndpointError,
    GoalOutsideFloor,
    Secret,
    check_goal_in_scene,
    clearance_warning,
    goal_deadline_s,
    is_loopback,
    parse_endpoint,
    token_from_env,
)
from vantage.core.robot.sim_robot import FAULTS, SimOptions, SimulatedRobot

__all__ = [
    "FAULTS",
    "IDENTITY",
    "TOKEN_ENV",
    "ClientOptions",
    "Endpoint",
    "EndpointError",
    "Goal",
    "GoalHandle",
    "GoalOutsideFloor",
    "GoalState",
    "GoalStatus",
    "NotASimulator",
    "Pose2D",
    "RobotClient",
    "RobotFrames",
    "RobotUnavailable",
    "Secret",
    "SimOptions",
    "SimulatedRobot",
    "check_goal_in_scene",
    "clearance_warning",
    "connect",
    "goal_deadline_s",
    "is_loopback",
    "new_goal_id",
    "parse_endpoint",
    "quaternion_from_yaw",
    "token_from_env",
    "wrap_deg",
    "yaw_from_quaternion",
]
