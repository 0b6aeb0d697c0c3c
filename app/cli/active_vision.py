"""`vantage active-vision`: the paper's experiment (Section VI, Table I), paper's method vs ours."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from vantage.app.cli.args import EXIT_BAD_INPUT, EXIT_OK, bounded_float, seed
from vantage.app.cli.output import check_output, log

EXIT_ROBOT_FAILED = 7  # as `vantage send`: the robot could not be reached or lost
DEFAULT_ENDPOINT = "sim://"
SIM_TIME_SCALE = 50.0  # sim:// without a time_scale runs this fast


def _trials(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if not 1 <= value <= 1000:
        raise argparse.ArgumentTypeError(f"trials must be 1..1000, got {value}")
    return value


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    exp = subparsers.add_parser(
        "active-vision",
        help="run the paper's active-vision experiment (Table I) on a simulated robot",
        description=(
            "A subject walks back and forth between two points; a camera on a robot starts at "
            "a random pose that sees every walk, the walks are estimated from noisy tracker "
            "positions, the optimum is sent to the robot, and the observability is measured "
            "from its true pose against the true walks (each trial's maximum is 1.0). Two "
            "methods: 'paper' (open loop, nominal optimum) and 'ours' (installation tolerance "
            "plus closed-loop correction from the localiser). Prints the paper's table; -o "
            "writes every trial as JSON. Needs a simulator (sim://, or 'vantage robot-sim' "
            "over ws://): it resets the robot and reads its true pose."
        ),
    )
    exp.add_argument("--trials", type=_trials, default=6, help="trials (default 6, as the paper)")
    exp.add_argument("--seed", type=seed, default=0, help="walks, start poses, noise (default 0)")
    exp.add_argument(
        "--endpoint", default=DEFAULT_ENDPOINT, metavar="URL",
        help=f"the simulator (default {DEFAULT_ENDPOINT}, at {SIM_TIME_SCALE:g}x real time; or "
        "ws://127.0.0.1:9090 for 'vantage robot-sim')",
    )  # fmt: skip
    exp.add_argument(
        "--allow-host", action="append", default=[], metavar="H",
        help="allow this simulator host besides loopback",
    )  # fmt: skip
    exp.add_argument(
        "--rounds", type=int, choices=range(0, 11), default=3, metavar="R",
        help="correction goals at most, for 'ours' (0-10, default 3)",
    )  # fmt: skip
    exp.add_argument(
        "--goal-timeout", type=bounded_float(1.0, 3600.0, "seconds"), default=300.0,
        metavar="S", help="deadline of each goal (default 300 s)",
    )  # fmt: skip
    exp.add_argument("-o", "--output", metavar="OUT", help="write the trials as JSON here")
    exp.set_defaults(func=run)
    return exp


def run(args: argparse.Namespace) -> int:
    import dataclasses

    from vantage.app.cli.interrupt import EXIT_INTERRUPTED
    from vantage.app.cli.output import emit
    from vantage.core.experiments.active_vision import (
        ExperimentInterrupted,
        ExperimentSetup,
        run_experiment,
        table,
    )
    from vantage.core.robot import (
        ClientOptions,
        EndpointError,
        NotASimulator,
        RobotUnavailable,
        connect,
        parse_endpoint,
    )
    from vantage.core.robot.safety import (
        ALLOW_HOST_CLI,
    )

    check_output(args.output)
    url = args.endpoint
    try:
        endpoint = parse_endpoint(url, args.allow_host, how_to_allow=ALLOW_HOST_CLI)
    except EndpointError as exc:
        log(f"vantage active-vision: error: --endpoint: {exc}")
        return EXIT_BAD_INPUT
    if endpoint.scheme == "sim":
        query = dict(endpoint.query)
        query.setdefault("seed", str(args.seed))
        query.setdefault("time_scale", f"{SIM_TIME_SCALE:g}")
        url = "sim://?" + "&".join(f"{k}={v}" for k, v in query.items())
    setup = dataclasses.replace(
        ExperimentSetup(), trials=args.trials, seed=args.seed, rounds=args.rounds,
        goal_timeout_s=args.goal_timeout,
    )  # fmt: skip
    options = ClientOptions(
        allowed_hosts=tuple(args.allow_host), log=lambda text: log(f"note: {text}")
    )
    log(f"active vision: {args.trials} trial(s), seed {args.seed}, on {endpoint.display}")
    try:
        with connect(url, options) as client:
            client.wait_connected()
            result = run_experiment(
                client, setup, progress=log, should_cancel=getattr(args, "should_cancel", None)
            )
    except ExperimentInterrupted as exc:  # Ctrl-C: the running goal was canceled on the robot
        log(str(exc))
        return EXIT_INTERRUPTED
    except NotASimulator as exc:
        log(f"vantage active-vision: error: --endpoint: {exc} (the experiment resets the robot "
            "and reads its true pose: use sim:// or 'vantage robot-sim')")  # fmt: skip
        return EXIT_BAD_INPUT
    except (RobotUnavailable, TimeoutError) as exc:
        log(f"vantage active-vision: error: {exc}")
        return EXIT_ROBOT_FAILED
    sys.stdout.write(table(result))
    sys.stdout.flush()
    if args.output:
        emit(result.as_dict(), args.output)
    return EXIT_OK
