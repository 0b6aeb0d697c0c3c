"""`vantage robot-sim`: a simulated differential-drive robot behind a rosbridge v2 server."""

from __future__ import annotations

import argparse
from typing import Any

from vantage.app.cli.args import EXIT_BAD_INPUT, EXIT_OK, bounded_float, seed
from vantage.app.cli.output import log

FAULT_CHOICES = ("none", "drop", "reject", "stall", "malformed")


def _port(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a port number, got {text!r}") from None
    if not 0 <= value <= 65535:
        raise argparse.ArgumentTypeError(f"port must be 0..65535 (0: any free port), got {value}")
    return value


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    sim = subparsers.add_parser(
        "robot-sim",
        help="run a simulated robot (rosbridge v2, Nav2's NavigateToPose)",
        description=(
            "A simulated differential-drive robot that navigates on its odometry (with "
            "realistic wheel errors: 5-25 cm off after a few metres) behind a rosbridge v2 "
            "WebSocket server: NavigateToPose action, /goal_pose, /odom, /amcl_pose, and the "
            "simulator-only /sim/true_pose. Drive it with 'vantage send --endpoint ws://...' "
            "or any rosbridge client. Runs until Ctrl-C."
        ),
    )
    sim.add_argument("--host", default="127.0.0.1", help="address to bind (default 127.0.0.1)")
    sim.add_argument(
        "--port", type=_port, default=9090, help="rosbridge port (default 9090; 0: any free port)"
    )
    sim.add_argument("--seed", type=seed, default=0, help="the robot's odometry errors (default 0)")
    sim.add_argument(
        "--time-scale",
        type=bounded_float(0.01, 1000.0, "times real time"),
        default=1.0,
        metavar="X",
        help="simulated seconds per wall second (default 1: real time)",
    )
    sim.add_argument(
        "--http-port", type=_port, default=None, metavar="P",
        help="also serve the JSON API (DESIGN.md section 6) on this port",
    )  # fmt: skip
    sim.add_argument(
        "--start", type=float, nargs=3, metavar=("X", "Y", "YAW"), default=(0.0, 0.0, 0.0),
        help="start pose in the map frame (metres, degrees; default 0 0 0)",
    )  # fmt: skip
    faults = sim.add_argument_group("faults (for testing clients)")
    faults.add_argument(
        "--fault", choices=FAULT_CHOICES, default="none",
        help="drop the connection mid-goal, reject goals, stall (never finish), or send a "
        "malformed message mid-goal",
    )  # fmt: skip
    faults.add_argument(
        "--fault-after", type=bounded_float(0.0, 3600.0, "seconds"), default=1.0, metavar="S",
        help="simulated seconds into a goal when the fault strikes (default 1)",
    )  # fmt: skip
    faults.add_argument(
        "--no-action-server", action="store_true",
        help="no NavigateToPose server: goals only through the /goal_pose topic",
    )  # fmt: skip
    faults.add_argument(
        "--no-rosapi", action="store_true", help="no rosapi services (/rosapi/action_servers)"
    )
    sim.add_argument(
        "--require-token", action="store_true",
        help="refuse clients without 'Authorization: Bearer $VANTAGE_ROBOT_TOKEN'",
    )  # fmt: skip
    sim.set_defaults(func=run)
    return sim


def run(args: argparse.Namespace) -> int:
    import asyncio
    import contextlib
    import signal

    from vantage.core.robot import Pose2D, SimOptions, is_loopback, token_from_env
    from vantage.core.robot.simulator import SimulatorAddress, serve_forever

    token = None
    if args.require_token:
        token = token_from_env()
        if token is None:
            log("vantage robot-sim: error: --require-token: VANTAGE_ROBOT_TOKEN is not set")
            return EXIT_BAD_INPUT
    if not is_loopback(args.host):
        log(f"warning: listening on {args.host}: other machines can drive this simulator")
    options = SimOptions(
        seed=args.seed,
        time_scale=args.time_scale,
        start=Pose2D.from_list(args.start),
        fault=args.fault,
        fault_after_s=args.fault_after,
        action_server=not args.no_action_server,
        rosapi=not args.no_rosapi,
    )

    def ready(address: SimulatorAddress) -> None:
        extra = f", JSON API on {address.http_url}" if address.http_url else ""
        log(
            f"robot-sim: listening on {address.ws_url}{extra} (seed {args.seed}, "
            f"time x{args.time_scale:g}, fault {args.fault}); Ctrl-C stops"
        )

    async def main() -> None:
        task = asyncio.current_task()
        assert task is not None
        loop = asyncio.get_running_loop()
        # SIGTERM stops it cleanly, as Ctrl-C (only possible on the main thread, on POSIX).
        with contextlib.suppress(NotImplementedError, RuntimeError, ValueError):
            loop.add_signal_handler(signal.SIGTERM, task.cancel)
        await serve_forever(
            options, host=args.host, port=args.port, http_port=args.http_port, token=token,
            log=log, ready=ready,
        )  # fmt: skip

    from vantage.app.ports import port_is_free

    for flag, port in (("--port", args.port), ("--http-port", args.http_port)):
        if port and not port_is_free(args.host, port):  # say which option's port is taken
            log(f"vantage robot-sim: error: {flag}: port {port} on {args.host} is already in use "
                f"(choose another {flag}, or 0 for any free port)")  # fmt: skip
            return EXIT_BAD_INPUT
    try:
        asyncio.run(main())
    except OSError as exc:
        ports = f"port {args.port}" + (f" or HTTP port {args.http_port}" if args.http_port else "")
        log(f"vantage robot-sim: error: cannot listen on {args.host} {ports}: "
            f"{exc.strerror or exc}")  # fmt: skip
        return EXIT_BAD_INPUT
    except (KeyboardInterrupt, asyncio.CancelledError):
        pass
    log("robot-sim: stopped")
    return EXIT_OK
