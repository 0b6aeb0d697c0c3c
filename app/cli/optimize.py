"""`vantage optimize SCENE`: place cameras for a scene and write a placements file."""

from __future__ import annotations

import argparse
import time
from typing import TYPE_CHECKING, Any

from vantage.app.cli.args import EXIT_OK, camera_count, seed
from vantage.app.cli.interrupt import EXIT_INTERRUPTED
from vantage.app.cli.output import check_output, emit, log, unknown_fields_warned
from vantage.app.cli.tolerance_flags import (
    add_tolerance_options,
    log_tolerance,
    scene_with_tolerance,
)

if TYPE_CHECKING:
    from vantage.core.model.scene import Scene

PROGRESS_AFTER_S = 1.0  # optimize prints its phases once it has run this long
clock = time.perf_counter  # the run's clock (tests replace it to test the reporting rule)


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    opt = subparsers.add_parser(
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
        type=camera_count,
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
    add_tolerance_options(opt)
    opt.add_argument("--seed", type=seed, default=0, help="seed of the restarts (default 0)")
    opt.add_argument("-o", "--output", metavar="OUT", help="write placements here (default stdout)")
    opt.set_defaults(func=run)
    return opt


def run(args: argparse.Namespace) -> int:
    from vantage.core.io import load_scene, placements_to_dict
    from vantage.core.objective import with_tolerance_report
    from vantage.core.optimize import optimize
    from vantage.core.optimize.placement import Cancelled

    check_output(args.output)
    from vantage.core.exchange.floor_swap import off_floor_warnings

    with unknown_fields_warned():
        scene = scene_with_tolerance(load_scene(args.scene), args)
    total = args.cameras or scene.cameras.count
    fixed = len(scene.cameras.fixed)
    if fixed >= total:
        log(
            f"note: {args.scene}: cameras.fixed has {fixed} camera(s) and the count is {total}: "
            "nothing to place (raise --cameras or cameras.count to add cameras)"
        )
    if not scene.walks:
        log(f"note: {args.scene}: paths is empty: every placement scores 0 (add walks)")
    if kernels_to_compile(scene):
        log(
            "note: the first optimisation of this model after an install or an edit of core/ "
            "compiles its kernels first (one to a few minutes on two cores, once)"
        )
    started = clock()

    def progress(text: str) -> None:
        # Quiet for a quick run; on a big floor, one line per phase so it does not look hung.
        elapsed = clock() - started
        if elapsed >= PROGRESS_AFTER_S:
            log(f"... {text} ({elapsed:.1f} s)")

    try:
        result = optimize(
            scene, cameras=args.cameras, objective=args.objective, seed=args.seed,
            progress=progress, should_cancel=getattr(args, "should_cancel", None),
        )  # fmt: skip
    except Cancelled:  # Ctrl-C, taken between two refinements (`interrupt`)
        log("interrupted")
        return EXIT_INTERRUPTED
    result = with_tolerance_report(scene, result)
    # After the run, beside its figures (an error stays one line: a zone off the floor is
    # refused as "no legal camera position", and that says it).
    for warning in off_floor_warnings(scene):
        log(f"warning: {args.scene}: {warning}")
    log(
        f"{len(result.cameras)} camera(s), {len(scene.walks)} walks: objective "
        f"{result.objective_kind} = {result.objective_value:.4f} "
        f"(normalized {result.normalized:.4f}) in {clock() - started:.2f} s"
    )
    proof = result.extra.get("optimality")
    if proof:
        log(
            f"proven: no single camera pose scores more than {proof['bound']:.4f} "
            f"(within {100 * proof['single_camera_gap']:.3f} % of this placement)"
        )
    log_tolerance(result)
    emit(placements_to_dict(result), args.output)
    return EXIT_OK


def kernels_to_compile(scene: Scene) -> bool:
    """True when optimising `scene` compiles numba kernels first: an empty cache, or the planar
    model's own kernels, which set-up does not warm (it stays quiet for a minute otherwise)."""
    from vantage.core import jit_cache
    from vantage.core.kernels.problem import is_planar

    return not jit_cache.is_warm(jit_cache.PLANAR_OPTIMIZER if is_planar(scene) else ())
