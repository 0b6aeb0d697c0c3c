"""`vantage send PLACEMENTS --endpoint URL`: drive a robot so its camera ends at a planned pose.

Progress goes to stderr, the final status and pose as JSON to stdout (or `-o`). Exit codes:
0 succeeded, 2 bad input (one line naming the file and field, or the option), 3 rejected,
4 aborted, 5 timed out, 6 canceled, 7 failed (connection refused or lost, malformed messages),
130 interrupted (Ctrl-C: a cancel is sent first).
"""

from __future__ import annotations

import argparse
import time
from typing import Any

from vantage.app.cli.args import EXIT_BAD_INPUT, EXIT_OK, bounded_float
from vantage.app.cli.output import check_output, emit, log, unknown_fields_warned

EXIT_REJECTED = 3
EXIT_ABORTED = 4
EXIT_TIMED_OUT = 5
EXIT_CANCELED = 6
EXIT_FAILED = 7
EXIT_INTERRUPTED = 130
EXIT_CODES = {
    "succeeded": EXIT_OK,
    "rejected": EXIT_REJECTED,
    "aborted": EXIT_ABORTED,
    "timed_out": EXIT_TIMED_OUT,
    "canceled": EXIT_CANCELED,
    "failed": EXIT_FAILED,
}
FEEDBACK_EVERY_S = 1.0


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    send = subparsers.add_parser(
        "send",
        help="send a camera's planned pose to a robot as a navigation goal",
        description=(
            "Drive a robot so that the camera it carries ends at a camera's planned position "
            "and yaw (height and pitch are the robot's own). Endpoints: sim:// (in-process "
            "simulator), ws:// or wss:// (rosbridge v2: Nav2's NavigateToPose, else "
            "/goal_pose), http:// or https:// (Vantage's JSON API). Only this machine's "
            "robots are driven unless --allow-host (or the scene's robot.allowed_hosts) names "
            "the host. A token in $VANTAGE_ROBOT_TOKEN is sent as a bearer token over wss:// / "
            "https:// or to this machine only. Exit: 0 succeeded, 3 rejected, 4 aborted, "
            "5 timed out, 6 canceled, 7 failed (no connection, link lost, bad messages), "
            "2 bad input."
        ),
    )
    send.add_argument("placements", metavar="PLACEMENTS", help="vantage-placements JSON file")
    send.add_argument("--endpoint", required=True, metavar="URL", help="the robot (see above)")
    send.add_argument("--camera", metavar="ID", help="which camera (needed if there are several)")
    send.add_argument(
        "--scene", metavar="SCENE",
        help="the scene: goals are checked against its floor and obstacles, and its robot "
        "object gives the frames and allowed hosts",
    )  # fmt: skip
    send.add_argument(
        "--timeout", type=bounded_float(0.1, 86400.0, "seconds"), default=None, metavar="S",
        help="the goal's deadline (default: 30 s + 10 s per metre to go); then it is cancelled",
    )  # fmt: skip
    send.add_argument(
        "--connect-timeout", type=bounded_float(0.1, 600.0, "seconds"), default=5.0,
        metavar="S", help="per connection attempt (default 5; 3 attempts with backoff)",
    )  # fmt: skip
    send.add_argument(
        "--allow-host", action="append", default=[], metavar="H",
        help="allow this robot host besides loopback (repeatable)",
    )  # fmt: skip
    send.add_argument(
        "--map-from-scene", type=float, nargs=3, metavar=("X", "Y", "YAW"), default=None,
        help="scene-to-map transform (overrides the scene's robot.map_from_scene)",
    )  # fmt: skip
    send.add_argument(
        "--camera-offset", type=float, nargs=3, metavar=("FWD", "LEFT", "YAW"), default=None,
        help="the camera's pose on the robot (overrides the scene's robot.camera_offset)",
    )  # fmt: skip
    send.add_argument(
        "--token-env", default="VANTAGE_ROBOT_TOKEN", metavar="VAR",
        help="environment variable holding the bearer token (default VANTAGE_ROBOT_TOKEN)",
    )  # fmt: skip
    send.add_argument(
        "-o", "--output", metavar="OUT", help="write the result here (default stdout)"
    )
    send.set_defaults(func=run)
    return send


def _pick_camera(poses: tuple[Any, ...], wanted: str | None, file: str) -> tuple[int, Any]:
    from vantage.core.io import VantageInputError

    ids = [p.id for p in poses]
    if wanted is None:
        if len(poses) == 1:
            return 0, poses[0]
        raise VantageInputError(
            file, "cameras", f"{len(poses)} cameras", f"pick one with --camera ({', '.join(ids)})"
        )
    if wanted not in ids:
        raise VantageInputError(
            file, "cameras", f"no camera {wanted!r}", f"the file has {', '.join(ids) or 'none'}"
        )
    index = ids.index(wanted)
    return index, poses[index]


def run(args: argparse.Namespace) -> int:
    import math

    from vantage.core.io import VantageInputError, load_camera_poses, load_scene, robot_settings
    from vantage.core.io.robot_settings import RobotSettings
    from vantage.core.robot import (
        ClientOptions,
        EndpointError,
        GoalOutsideFloor,
        GoalState,
        Pose2D,
        RobotFrames,
        check_goal_in_scene,
        clearance_warning,
        connect,
        parse_endpoint,
    )
    from vantage.core.robot.safety import (
        ALLOW_HOST_CLI,
        token_from_env,
    )

    check_output(args.output)
    with unknown_fields_warned():
        scene = load_scene(args.scene) if args.scene else None
    settings = robot_settings(scene, file=args.scene) if scene is not None else None
    allowed = tuple(args.allow_host) + (settings.allowed_hosts if settings else ())
    try:
        endpoint = parse_endpoint(args.endpoint, allowed, how_to_allow=ALLOW_HOST_CLI)
    except EndpointError as exc:
        log(f"vantage send: error: --endpoint: {exc}")
        return EXIT_BAD_INPUT
    with unknown_fields_warned():
        poses = load_camera_poses(args.placements, default_sensor=scene.sensor if scene else None)
    index, camera = _pick_camera(poses, args.camera, args.placements)
    frames = RobotFrames.from_lists(
        args.map_from_scene or (settings.map_from_scene if settings else (0.0, 0.0, 0.0)),
        args.camera_offset or (settings.camera_offset if settings else (0.0, 0.0, 0.0)),
    )
    planned = Pose2D.from_list([camera.position[0], camera.position[1], camera.yaw_deg])
    goal = frames.base_for_camera(planned)
    where = f"cameras[{index}].position"
    if not goal.is_finite():
        raise VantageInputError(args.placements, where, "the goal is not a finite pose")
    if scene is not None:
        try:
            check_goal_in_scene(scene, frames.base_in_scene(goal), planned)
        except GoalOutsideFloor as exc:
            raise VantageInputError(
                args.placements, where, str(exc), f"check the pose against {args.scene}"
            ) from None
        radius = settings.radius_m if settings is not None else RobotSettings().radius_m
        caution = clearance_warning(scene, frames.base_in_scene(goal), radius)
        if caution is not None:
            log(f"warning: camera {camera.id}: {caution}")
    if abs(camera.pitch_deg) > 1e-9:
        log(f"note: camera {camera.id}: pitch {camera.pitch_deg:.1f} deg is the robot's own "
            "(only position and yaw are sent)")  # fmt: skip
    token = token_from_env(args.token_env)
    options = ClientOptions(
        connect_timeout_s=args.connect_timeout, goal_timeout_s=args.timeout, token=token,
        allowed_hosts=allowed, log=lambda text: log(f"note: {text}"),
    )  # fmt: skip
    client = connect(args.endpoint, options)  # its options are checked before anything is said
    given = ", ".join(f"{k}={v}" for k, v in endpoint.query.items())
    log(
        f"camera {camera.id} -> ({planned.x:.3f}, {planned.y:.3f}, {planned.yaw_deg:.1f} deg) "
        f"in the scene; base goal ({goal.x:.3f}, {goal.y:.3f}, {goal.yaw_deg:.1f} deg) in the "
        f"map; sending to {endpoint.display}" + (f" ({given})" if given else "")
    )
    shown: dict[str, Any] = {"status": "", "at": 0.0}

    def progress(state: GoalState) -> None:
        now = time.monotonic()
        changed = state.status.value != shown["status"]
        if not changed and now - float(shown["at"]) < FEEDBACK_EVERY_S:
            return
        shown.update(status=state.status.value, at=now)
        left = state.distance_remaining_m
        togo = f", {left:.2f} m to go" if left is not None and math.isfinite(left) else ""
        note = f": {state.message}" if changed and state.message else ""
        log(f"{state.status.value}{togo}{note}")

    interrupted = False
    try:
        handle = client.send_goal(goal)
        handle.add_listener(progress)
        try:
            while not handle.done():
                handle.wait(0.2)
        except KeyboardInterrupt:
            interrupted = True
            log("interrupted: cancelling the goal")
            handle.cancel()
            handle.wait(options.cancel_timeout_s + 1.0)
        state = handle.state()
    finally:
        client.close()
    final = state.pose
    result = {
        "goal_id": state.goal_id,
        "status": state.status.value,
        "message": state.message,
        "camera": camera.id,
        "endpoint": endpoint.display,
        "goal": {"map": goal.as_dict(), "camera_in_scene": planned.as_dict()},
        "final": None
        if final is None
        else {"map": final.as_dict(), "camera_in_scene": frames.camera_for_base(final).as_dict()},
        "deadline_s": state.deadline_s,
        "elapsed_s": round(state.elapsed_s, 3),
    }
    emit(result, args.output)
    if interrupted:
        return EXIT_INTERRUPTED
    return EXIT_CODES.get(state.status.value, EXIT_FAILED)
