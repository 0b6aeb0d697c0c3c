"""`vantage export PLACEMENTS --scene SCENE`: the layout as a DXF drawing or a printable plan.

The figures drawn (observability, DORI class, pixel density) are recomputed from the poses, as
`evaluate` does, with the placements file's objective and installation tolerance, so the
drawing says what the placements file says.
"""

from __future__ import annotations

import argparse
import os
from typing import Any

from vantage.app.cli.args import EXIT_OK
from vantage.app.cli.output import check_output, log
from vantage.app.cli.placement_checks import read_scene_and_placements

FORMATS = ("dxf", "pdf", "png", "svg")


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    ex = subparsers.add_parser(
        "export",
        help="draw a camera layout: DXF for CAD, PDF/PNG/SVG to print",
        description=(
            "Draw the cameras of a placements file on the scene's plan: a DXF drawing (floor "
            "plan, camera blocks with attributes, footprints, labelled walks) in the unit of "
            "the drawing the floor came from, or a printable plan (PNG, SVG, or PDF with the "
            "camera schedule and per-walk table)."
        ),
    )
    ex.add_argument("placements", metavar="PLACEMENTS", help="vantage-placements JSON file")
    ex.add_argument("--scene", required=True, metavar="SCENE", help="vantage-scene JSON file")
    ex.add_argument(
        "--format", choices=FORMATS, default=None, help="output format (default: from -o's suffix)"
    )
    ex.add_argument(
        "--units",
        choices=["mm", "cm", "m", "in", "ft"],
        default=None,
        help="DXF unit (default: the unit of the drawing the floor was imported from, else m)",
    )
    ex.add_argument(
        "--no-heatmap", action="store_true", help="plan drawings: leave out the heatmap"
    )
    ex.add_argument("-o", "--output", required=True, metavar="FILE", help="the drawing")
    ex.set_defaults(func=run)
    return ex


def run(args: argparse.Namespace) -> int:
    from vantage.core.io import VantageInputError
    from vantage.core.model import with_tolerance
    from vantage.core.objective import evaluate

    fmt = args.format or os.path.splitext(args.output)[1].lower().lstrip(".")
    if fmt not in FORMATS:
        raise VantageInputError(
            args.output,
            "--format",
            f"cannot tell the format from {args.output!r}",
            "give --format dxf, pdf, png or svg",
        )
    check_output(args.output)
    scene, poses, kind, tolerance = read_scene_and_placements(args.scene, args.placements)
    if tolerance is not None:
        scene = with_tolerance(scene, tolerance)
    placements = evaluate(scene, poses, objective=kind)
    if fmt == "dxf":
        from vantage.core.exchange.dxf_export import placements_dxf

        data = placements_dxf(scene, placements, units=args.units)
    else:
        from vantage.core.exchange.plan_drawing import plan_drawing

        data = plan_drawing(
            scene,
            placements,
            fmt,
            heatmap=not args.no_heatmap,
            scene_dir=os.path.dirname(os.path.abspath(args.scene)),
        )
    from vantage.core.io import write_bytes_atomic

    write_bytes_atomic(data, args.output)
    log(
        f"wrote {args.output} ({fmt}, {len(placements.cameras)} camera(s), "
        f"{len(scene.walks)} walk(s), normalized {placements.normalized:.3f})"
    )
    return EXIT_OK
