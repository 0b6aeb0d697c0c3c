"""`vantage import FILE`: a floor plan (DXF, image, building mesh) into a scene file.

The readers live in `vantage.core.exchange`; this command picks one, prints its report to
stderr and writes the scene (a new one, or `--into SCENE` with only its floor replaced).
"""

from __future__ import annotations

import argparse
import os
from typing import Any

from vantage.app.cli.args import EXIT_OK, bounded_float
from vantage.app.cli.output import check_output, emit, log, unknown_fields_warned


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    imp = subparsers.add_parser(
        "import",
        help="read a floor plan (DXF, PNG/JPG, OBJ/GLB/STL/PLY) into a scene",
        description=(
            "Read a floor plan into a vantage-scene: walls, columns (obstacles) and the outline "
            "from a DXF drawing's layers, an image as an underlay (with walls from its dark "
            "lines on request), or a building mesh sliced at a few heights. Prints what was "
            "read, used and skipped to stderr."
        ),
    )
    imp.add_argument("file", metavar="FILE", help="the floor plan")
    imp.add_argument(
        "--format",
        choices=["dxf", "image", "mesh"],
        default=None,
        help="what FILE is (default: from its content)",
    )
    imp.add_argument(
        "--units",
        choices=["mm", "cm", "m", "in", "ft"],
        default=None,
        help="the drawing's unit (DXF: overrides $INSUNITS; mesh: default m)",
    )
    imp.add_argument(
        "--layers",
        nargs="+",
        metavar="ROLE=NAMES",
        default=None,
        help=(
            "DXF: read only these layers, e.g. walls=A-WALL,S-WALL glazing=A-GLAZ "
            "columns=S-COLS outline=A-AREA-BNDY (names case-insensitive, * and ? wildcards; a "
            "bare NAME is walls). Default: the usual names (WALL, MAUER, WAND, MUR; COLUMN, "
            "STUETZE, A-COLS; WINDOW, GLAZ, FENSTER as glass; doors and furniture ignored)"
        ),
    )
    imp.add_argument(
        "--wall-height-m",
        type=bounded_float(0.01, 1000.0, "metres"),
        default=None,
        metavar="H",
        help="height of the imported walls the drawing gives none (DXF thickness 0; default: "
        "full height)",
    )
    imp.add_argument(
        "--max-wall-thickness-m",
        type=bounded_float(0.01, 5.0, "metres"),
        default=0.6,
        metavar="T",
        help="the thickest wall whose two drawn faces merge into one centre line (default 0.6)",
    )
    img = imp.add_argument_group("images (PNG, JPG)")
    img.add_argument(
        "--scale-points",
        nargs=4,
        type=float,
        metavar=("X1", "Y1", "X2", "Y2"),
        help="two points in the image (pixels, from the top-left corner) a known distance apart",
    )
    img.add_argument(
        "--distance-m",
        type=bounded_float(1e-3, 1e6, "metres"),
        metavar="D",
        help="the distance between the two scale points, metres",
    )
    img.add_argument(
        "--origin-m",
        nargs=2,
        type=float,
        default=(0.0, 0.0),
        metavar=("X", "Y"),
        help="scene coordinates of the first scale point (default 0 0)",
    )
    img.add_argument(
        "--rotation-deg",
        type=bounded_float(-360.0, 360.0, "degrees"),
        default=0.0,
        metavar="A",
        help="turn the image counter-clockwise by A degrees on the floor (default 0)",
    )
    img.add_argument(
        "--extract-walls",
        action="store_true",
        help="also trace walls along the image's dark lines (check them against the underlay)",
    )
    img.add_argument(
        "--embed",
        action="store_true",
        help="embed the image in the scene (downscaled to 1 MB) instead of linking to it",
    )
    mesh = imp.add_argument_group("building meshes (OBJ, GLB, STL, PLY)")
    mesh.add_argument(
        "--up-axis",
        choices=["auto", "x", "y", "z", "-x", "-y", "-z"],
        default="auto",
        help="the mesh's up axis (default: y for GLB/glTF, whose standard is Y-up; z otherwise)",
    )
    imp.add_argument(
        "--into",
        metavar="SCENE",
        default=None,
        help="replace only the floor of this scene (its walks, sensor and cameras are kept)",
    )
    imp.add_argument(
        "-o", "--output", metavar="SCENE", help="write the scene here (default stdout)"
    )
    imp.set_defaults(func=run)
    return imp


def run(args: argparse.Namespace) -> int:
    from vantage.core.exchange import read_floor_plan, scene_with_floor
    from vantage.core.io import load_scene, scene_to_dict

    check_output(args.output)
    with unknown_fields_warned():
        into = load_scene(args.into) if args.into else None
    scene_dir = os.path.dirname(os.path.abspath(args.output)) if args.output else os.getcwd()
    floor, report = read_floor_plan(
        args.file,
        format=args.format,
        units=args.units,
        layers=args.layers,
        wall_height_m=args.wall_height_m,
        max_wall_thickness_m=args.max_wall_thickness_m,
        scale_points=args.scale_points,
        distance_m=args.distance_m,
        origin_m=tuple(args.origin_m),
        rotation_deg=args.rotation_deg,
        extract_walls=args.extract_walls,
        embed=args.embed,
        scene_dir=scene_dir,
        up_axis=args.up_axis,
    )
    for line in report.lines():
        log(line)
    stem = os.path.splitext(os.path.basename(args.file))[0]
    scene, warnings = scene_with_floor(floor, into=into, name=stem)
    for warning in warnings:
        log(f"warning: {warning}")
    emit(scene_to_dict(scene), args.output)
    return EXIT_OK
