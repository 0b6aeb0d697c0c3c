"""`vantage` — one entry point, subcommands as in DESIGN.md section 5.

Without `-o` a command writes its JSON to stdout and logs to stderr. Exit 0 on success, 2 on bad
input with a one-line message naming the file and the field — never a traceback for input a user
can get wrong. Heavy modules (numba, scipy, OpenCV, viser) are imported inside the commands so
that `vantage --help` and a warm `vantage optimize` start fast.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections.abc import Sequence

# SLSQP/BLAS threads that spin idle halve numba's speed on two cores (DESIGN.md section 8).
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

EXIT_OK = 0
EXIT_BAD_INPUT = 2
PROGRESS_AFTER_S = 1.0  # optimize prints its phases once it has run this long


def _log(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def _emit(document: dict, out: str | None) -> None:
    """Write a JSON document to `out` atomically, or to stdout."""
    if out:
        from vantage.core.io._jsonfile import write_json_atomic

        write_json_atomic(document, out)
        _log(f"wrote {out}")
    else:
        sys.stdout.write(json.dumps(document, indent=1) + "\n")


class _OneLineParser(argparse.ArgumentParser):
    """Usage errors in one line (DESIGN.md section 5), pointing at the command's --help."""

    def error(self, message: str):  # type: ignore[override]
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _bounded_float(low: float, high: float, unit: str):
    """A finite number in [low, high] (argparse type), for options in physical units."""

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number of {unit}, got {text!r}") from None
        if not low <= value <= high:  # also rejects nan
            raise argparse.ArgumentTypeError(
                f"must be between {low:g} and {high:g} {unit}, got {text}"
            )
        return value

    return parse


def _seed(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if not 0 <= value < 2**63:
        raise argparse.ArgumentTypeError(f"must be 0 or more, got {value}")
    return value


def _check_output(out: str | None) -> None:
    """Fail before minutes of work when `-o` cannot be written: its folder must exist."""
    if not out:
        return
    folder = os.path.dirname(os.path.abspath(out))
    if not os.path.isdir(folder):
        raise OSError(2, "no such folder", out)
    if os.path.isdir(out):
        raise OSError(21, "is a folder, not a file", out)


def _failed_path(exc: OSError, out: str | None) -> str:
    """The path to blame for an OSError: `-o`'s, when the error is about writing it (its
    temporary file, or no file named at all, as for a full disk)."""
    name = exc.filename
    if out and (
        name is None or os.path.basename(str(name)).startswith(f".{os.path.basename(out)}.")
    ):
        return out
    return str(name) if name is not None else "output"


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 1 or value > 16:
        raise argparse.ArgumentTypeError(f"camera count must be 1..16, got {value}")
    return value


def _with_tolerance(scene, args: argparse.Namespace, default=None, where: str = "", poses=None):
    """The scene with the installation tolerance of the flags (else `default`, else its own),
    checked against the lenses it applies to (`poses`' when given) so that a margin too wide
    fails here, in one line."""
    from vantage.core.model.margins import ToleranceError, check_tolerance, with_tolerance
    from vantage.core.model.scene import InstallTolerance

    base = default or scene.cameras.tolerance
    if args.tolerance_m is not None or args.tolerance_deg is not None:
        base = InstallTolerance(
            base.position_m if args.tolerance_m is None else args.tolerance_m,
            base.angle_deg if args.tolerance_deg is None else args.tolerance_deg,
        )
        where = f"--tolerance-m {base.position_m:g} --tolerance-deg {base.angle_deg:g}"
    scene = with_tolerance(scene, base)
    try:
        check_tolerance(scene, poses=poses)
    except ToleranceError as exc:
        raise ToleranceError(f"{where or args.scene + ': cameras.tolerance'}: {exc}") from None
    return scene


def _log_tolerance(result) -> None:
    block = result.extra.get("tolerance")
    if block:
        inst = block["installed"]
        _log(
            f"tolerance {block['position_m']:g} m / {block['angle_deg']:g} deg "
            f"(image margin {block['edge_margin_deg']:.2f} deg): nominal "
            f"{block['nominal']['normalized']:.4f}; {inst['trials']} simulated installations: "
            f"mean {inst['mean_normalized']:.4f}, worst {inst['worst_normalized']:.4f}"
        )


def _run_optimize(args: argparse.Namespace) -> int:
    from vantage.core.io import load_scene, placements_to_dict
    from vantage.core.objective.simulated_installs import with_tolerance_report
    from vantage.core.optimize.placement import optimize

    _check_output(args.output)
    scene = _with_tolerance(load_scene(args.scene), args)
    total = args.cameras or scene.cameras.count
    fixed = len(scene.cameras.fixed)
    if fixed >= total:
        _log(
            f"note: {args.scene}: cameras.fixed has {fixed} camera(s) and the count is {total}: "
            "nothing to place (raise --cameras or cameras.count to add cameras)"
        )
    if not scene.walks:
        _log(f"note: {args.scene}: paths is empty: every placement scores 0 (add walks)")
    started = time.perf_counter()

    def progress(text: str) -> None:
        # Quiet for a quick run; on a big floor, one line per phase so it does not look hung.
        elapsed = time.perf_counter() - started
        if elapsed >= PROGRESS_AFTER_S:
            _log(f"... {text} ({elapsed:.1f} s)")

    result = optimize(
        scene, cameras=args.cameras, objective=args.objective, seed=args.seed, progress=progress
    )
    result = with_tolerance_report(scene, result)
    _log(
        f"{len(result.cameras)} camera(s), {len(scene.walks)} walks: objective "
        f"{result.objective_kind} = {result.objective_value:.4f} "
        f"(normalized {result.normalized:.4f}) in {time.perf_counter() - started:.2f} s"
    )
    proof = result.extra.get("optimality")
    if proof:
        _log(
            f"proven: no single camera pose scores more than {proof['bound']:.4f} "
            f"(within {100 * proof['single_camera_gap']:.3f} % of this placement)"
        )
    _log_tolerance(result)
    _emit(placements_to_dict(result), args.output)
    return EXIT_OK


def _run_evaluate(args: argparse.Namespace) -> int:
    from vantage.core.io import load_placements_input, load_scene, placements_to_dict
    from vantage.core.objective.evaluate import evaluate
    from vantage.core.objective.simulated_installs import with_tolerance_report

    _check_output(args.output)
    scene = load_scene(args.scene)
    poses, kind, scored_with = load_placements_input(args.placements, default_sensor=scene.sensor)
    where = f"{args.placements}: tolerance" if scored_with is not None else ""
    scene = _with_tolerance(scene, args, scored_with, where, poses)
    # The file's objective unless --objective says otherwise: evaluate reproduces the file.
    objective = args.objective or kind
    result = with_tolerance_report(scene, evaluate(scene, poses, objective=objective))
    _log(
        f"{len(poses)} camera(s): objective {result.objective_kind} = "
        f"{result.objective_value:.4f} (normalized {result.normalized:.4f})"
    )
    _log_tolerance(result)
    _emit(placements_to_dict(result), args.output)
    return EXIT_OK


def build_parser() -> argparse.ArgumentParser:
    parser = _OneLineParser(
        prog="vantage",
        description=(
            "Place surveillance cameras where they best observe how people walk "
            "(path observability of Bodor et al.). Units: metres, millimetres for lenses, "
            "degrees for angles."
        ),
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_OneLineParser)

    opt = sub.add_parser(
        "optimize",
        help="place cameras for a scene and write placements JSON",
        description=(
            "Find camera positions, yaws and pitches that maximise the scene objective. "
            "'best' credits each walk to the camera that sees it best (cameras spread out); "
            "'sum' is the paper's eq. 5 (all cameras pile onto the single best spot)."
        ),
    )
    opt.add_argument("scene", metavar="SCENE", help="vantage-scene JSON file")
    opt.add_argument(
        "--cameras",
        type=_positive_int,
        default=None,
        metavar="K",
        help="number of cameras including the scene's fixed ones (default: the scene's count)",
    )
    opt.add_argument(
        "--objective",
        choices=["best", "sum"],
        default=None,
        help="scene objective (default: the scene's, normally 'best')",
    )
    _add_tolerance_options(opt)
    opt.add_argument("--seed", type=_seed, default=0, help="seed of the restarts (default 0)")
    opt.add_argument("-o", "--output", metavar="OUT", help="write placements here (default stdout)")
    opt.set_defaults(func=_run_optimize)

    ev = sub.add_parser(
        "evaluate",
        help="score given camera poses against a scene",
        description=(
            "Compute the objective and per-camera / per-walk figures for the cameras in a "
            "placements file (per camera: id, position [x,y,z], yaw_deg, optional pitch_deg and "
            "lens fields). Output has the same format as 'optimize'."
        ),
    )
    ev.add_argument("scene", metavar="SCENE", help="vantage-scene JSON file")
    ev.add_argument("placements", metavar="PLACEMENTS", help="vantage-placements JSON file")
    ev.add_argument(
        "--objective",
        choices=["best", "sum"],
        default=None,
        help="scene objective (default: the placements file's, else the scene's)",
    )
    _add_tolerance_options(ev, evaluate=True)
    ev.add_argument("-o", "--output", metavar="OUT", help="write placements here (default stdout)")
    ev.set_defaults(func=_run_evaluate)

    for module in ("vantage.app.cli_paths", "vantage.app.serve_cli"):
        _add_optional(sub, module)
    return parser


def _add_tolerance_options(parser, *, evaluate: bool = False) -> None:
    default = (
        "the placements file's, else the scene's cameras.tolerance, else 0"
        if evaluate
        else "the scene's cameras.tolerance, else 0"
    )
    parser.add_argument(
        "--tolerance-m",
        type=_bounded_float(0.0, 2.0, "metres"),
        default=None,
        metavar="S",
        help=(
            "installation tolerance: cameras may end up S metres from the plan in any direction; "
            f"a walk counts only from d0 + S on (default: {default})"
        ),
    )
    parser.add_argument(
        "--tolerance-deg",
        type=_bounded_float(0.0, 20.0, "degrees"),
        default=None,
        metavar="A",
        help=(
            "installation tolerance: yaw and pitch may each be A degrees off; counted walks keep "
            "a margin from the image edges that covers both errors, and the output reports the "
            "objective over 200 simulated installations"
        ),
    )


def _add_optional(sub, module: str) -> None:
    """Subcommands that live in their own modules register themselves."""
    import importlib

    try:
        mod = importlib.import_module(module)
    except ModuleNotFoundError as exc:
        if exc.name != module:
            raise
        return
    mod.add_parser(sub)


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return EXIT_BAD_INPUT
    from vantage.core.io import VantageInputError

    try:
        return int(args.func(args) or 0)
    except VantageInputError as exc:
        _log(f"error: {exc}")
        return EXIT_BAD_INPUT
    except ValueError as exc:
        # Typed input errors of other layers (calibration, tracks, video) subclass ValueError
        # and carry a one-line message fit for the user.
        if type(exc).__module__.startswith("vantage."):
            _log(f"error: {exc}")
            return EXIT_BAD_INPUT
        raise
    except OSError as exc:
        # Output that cannot be written (missing folder, permissions, full disk): name the
        # path the user gave, not the temporary file beside it.
        _log(f"error: {_failed_path(exc, getattr(args, 'output', None))}: {exc.strerror or exc}")
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        _log("interrupted")
        return 130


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


if __name__ == "__main__":
    run()
