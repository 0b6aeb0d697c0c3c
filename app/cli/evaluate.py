"""`vantage evaluate SCENE PLACEMENTS`: score given camera poses, in optimize's output format."""

from __future__ import annotations

import argparse
from typing import Any

from vantage.app.cli.args import EXIT_OK
from vantage.app.cli.output import check_output, emit, log
from vantage.app.cli.placement_checks import read_scene_and_placements
from vantage.app.cli.tolerance_flags import (
    add_tolerance_options,
    log_tolerance,
    scene_with_tolerance,
)


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    ev = subparsers.add_parser(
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
    add_tolerance_options(ev, evaluate=True)
    ev.add_argument("-o", "--output", metavar="OUT", help="write placements here (default stdout)")
    ev.set_defaults(func=run)
    return ev


def run(args: argparse.Namespace) -> int:
    from vantage.core.io import placements_to_dict
    from vantage.core.objective import evaluate, with_tolerance_report

    check_output(args.output)
    scene, poses, kind, scored_with = read_scene_and_placements(args.scene, args.placements)
    where = f"{args.placements}: tolerance" if scored_with is not None else ""
    scene = scene_with_tolerance(scene, args, scored_with, where, poses)
    # The file's objective unless --objective says otherwise: evaluate reproduces the file.
    objective = args.objective or kind
    result = with_tolerance_report(scene, evaluate(scene, poses, objective=objective))
    log(
        f"{len(poses)} camera(s): objective {result.objective_kind} = "
        f"{result.objective_value:.4f} (normalized {result.normalized:.4f})"
    )
    log_tolerance(result)
    emit(placements_to_dict(result), args.output)
    return EXIT_OK
