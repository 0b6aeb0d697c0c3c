"""`--tolerance-m` / `--tolerance-deg`, shared by `optimize` and `evaluate` (DESIGN.md section
5)."""

from __future__ import annotations

import argparse

from vantage.app.cli.args import bounded_float
from vantage.app.cli.output import log
from vantage.core.model import limits


def add_tolerance_options(parser: argparse.ArgumentParser, *, evaluate: bool = False) -> None:
    default = (
        "the placements file's, else the scene's cameras.tolerance, else 0"
        if evaluate
        else "the scene's cameras.tolerance, else 0"
    )
    parser.add_argument(
        "--tolerance-m",
        type=bounded_float(*limits.TOLERANCE_POSITION_M.bounds, "metres"),
        default=None,
        metavar="S",
        help=(
            "installation tolerance: cameras may end up S metres from the plan in any direction; "
            f"a walk counts only from d0 + S on (default: {default})"
        ),
    )
    parser.add_argument(
        "--tolerance-deg",
        type=bounded_float(*limits.TOLERANCE_ANGLE_DEG.bounds, "degrees"),
        default=None,
        metavar="A",
        help=(
            "installation tolerance: yaw and pitch may each be A degrees off; counted walks keep "
            "a margin from the image edges that covers both errors, and the output reports the "
            "objective over 200 simulated installations"
        ),
    )


def scene_with_tolerance(
    scene, args: argparse.Namespace, default=None, where: str = "", poses=None
):
    """The scene with the installation tolerance of the flags (else `default`, else its own),
    checked against the lenses it applies to (`poses`' when given) so that a margin too wide
    fails here, in one line."""
    from vantage.core.model import InstallTolerance, ToleranceError, check_tolerance, with_tolerance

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


def log_tolerance(result) -> None:
    block = result.extra.get("tolerance")
    if block:
        inst = block["installed"]
        log(
            f"tolerance {block['position_m']:g} m / {block['angle_deg']:g} deg "
            f"(image margin {block['edge_margin_deg']:.2f} deg): nominal "
            f"{block['nominal']['normalized']:.4f}; {inst['trials']} simulated installations: "
            f"mean {inst['mean_normalized']:.4f}, worst {inst['worst_normalized']:.4f}"
        )
