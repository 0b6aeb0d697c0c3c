"""`vantage` — one entry point, subcommands as in DESIGN.md section 5.

Without `-o` a command writes its JSON to stdout and logs to stderr. Exit 0 on success, 2 on bad
input with a one-line message naming the file and the field — never a traceback for input a user
can get wrong. Each command lives in its own module (`vantage.app.cli.<command>`) with an
`add_parser` and a `run`; heavy modules (numba, scipy, OpenCV, viser) are imported inside `run`
so that `vantage --help` and a warm `vantage optimize` start fast.
"""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Sequence

# SLSQP/BLAS threads that spin idle halve numba's speed on two cores (DESIGN.md section 8).
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from vantage.app.cli import (  # noqa: E402
    active_vision,
    evaluate,
    export,
    import_plan,
    optimize,
    paths,
    robot_sim,
    send,
    serve,
)
from vantage.app.cli.args import EXIT_BAD_INPUT, OneLineParser  # noqa: E402
from vantage.app.cli.interrupt import EXIT_INTERRUPTED, interrupt_requests  # noqa: E402
from vantage.app.cli.output import failed_path, log  # noqa: E402

COMMANDS = (optimize, evaluate, paths, import_plan, export, serve, robot_sim, send, active_vision)
# Commands that compute (numba kernels, OpenCV): Ctrl-C is a request they poll
# (`args.should_cancel`), never an exception inside a kernel. The others wait on a server or a
# robot and handle KeyboardInterrupt themselves (stop the server, cancel the goal).
COMPUTING = frozenset(
    m.__name__ for m in (optimize, evaluate, paths, import_plan, export, active_vision)
)


def build_parser() -> OneLineParser:
    parser = OneLineParser(
        prog="vantage",
        description=(
            "Place surveillance cameras where they best observe how people walk "
            "(path observability of Bodor et al.). Units: metres, millimetres for lenses, "
            "degrees for angles."
        ),
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=OneLineParser)
    for command in COMMANDS:
        command.add_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return EXIT_BAD_INPUT
    from vantage.core.io import VantageInputError

    computing = args.func.__module__ in COMPUTING
    requests = interrupt_requests() if computing else contextlib.nullcontext(lambda: False)
    try:
        with requests as should_cancel:
            args.should_cancel = should_cancel
            return int(args.func(args) or 0)
    except VantageInputError as exc:
        log(f"error: {exc}")
        return EXIT_BAD_INPUT
    except ValueError as exc:
        # Typed input errors of other layers (calibration, tracks, video) subclass ValueError
        # and carry a one-line message fit for the user.
        if type(exc).__module__.startswith("vantage."):
            log(f"error: {exc}")
            return EXIT_BAD_INPUT
        raise
    except OSError as exc:
        # Output that cannot be written (missing folder, permissions, full disk): name the
        # path the user gave, not the temporary file beside it.
        log(f"error: {failed_path(exc, getattr(args, 'output', None))}: {exc.strerror or exc}")
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        log("interrupted")
        return EXIT_INTERRUPTED


def run() -> None:
    """The console script: `main`, then exit without the interpreter's teardown.

    Tearing down numba's compiled state takes ~0.15 s after every command (measured on the
    demo's `vantage optimize`: 0.18 s of its 1.2 s), and nothing is left to clean up once
    `main` returns: output files are closed by then and standard streams are flushed here.
    """
    code = main()
    try:
        sys.stdout.flush()
        sys.stderr.flush()
    except (BrokenPipeError, ValueError):  # a reader that went away, or closed streams
        code = code or 1
    os._exit(code)
