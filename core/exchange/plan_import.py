"""One entry point for floor plans: the format from the file name, else the content (or the
caller's `format`), then the reader of that format (`dxf_import`, `image_import`, `mesh_import`)."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

from vantage.core.exchange.report import ImportReport
from vantage.core.exchange.sources import (
    FORMAT_OF,
    Source,
    describe_content,
    read_source,
    sniff,
)
from vantage.core.io import VantageInputError
from vantage.core.model.scene import Floor

__all__ = ["plan_format", "read_floor_plan"]

FILE_FIELD = "(file)"
SUFFIX_FORMAT = {
    "dxf": "dxf",
    "png": "image",
    "jpg": "image",
    "jpeg": "image",
    "obj": "mesh",
    "glb": "mesh",
    "gltf": "mesh",
    "stl": "mesh",
    "ply": "mesh",
}
FORMAT_WORDS = {"dxf": "a DXF drawing", "image": "a PNG or JPG image", "mesh": "a mesh"}
FORMAT_SUFFIX = {"dxf": ".dxf", "image": ".png or .jpg", "mesh": ".obj, .glb, .stl or .ply"}


def plan_format(name: str, content: bytes, *, format_option: bool = False) -> str:
    """ "dxf", "image" or "mesh": the suffix's format, else the content's.

    A name is what the user chose, so content of another known kind than the suffix says (a
    PNG named .dxf) is refused with the suffix to use rather than quietly read as something
    else. `format_option`: the caller has a `--format` option to name in the hint.

    Raises:
        VantageInputError: the content is another known kind than the suffix says, or the
            format cannot be told at all.
    """
    kind = sniff(content)
    by_content = FORMAT_OF.get(kind)
    by_name = SUFFIX_FORMAT.get(Path(name).suffix.lower().lstrip("."))
    if kind == "empty":
        raise VantageInputError(name, FILE_FIELD, "is empty")
    if by_name is not None and by_content is not None and by_name != by_content:
        hint = f"name it {FORMAT_SUFFIX[by_content]} to open it as {FORMAT_WORDS[by_content]}"
        if format_option:
            hint += f" (or give --format {by_content})"
        raise VantageInputError(
            name, FILE_FIELD, f"is {describe_content(kind)}, not {FORMAT_WORDS[by_name]}", hint
        )
    fmt = by_name or by_content
    if fmt is None:
        raise VantageInputError(
            name,
            FILE_FIELD,
            f"is {describe_content(kind)}: cannot tell what kind of floor plan this is",
            "open a DXF drawing, a PNG or JPG image, or an OBJ, GLB, STL or PLY mesh"
            + (" (or give --format dxf, image or mesh)" if format_option else ""),
        )
    return fmt


def read_floor_plan(
    source: Source,
    *,
    name: str | None = None,
    format: str | None = None,
    units: str | None = None,
    layers: Sequence[str] | None = None,
    wall_height_m: float | None = None,
    max_wall_thickness_m: float = 0.6,
    scale_points: Sequence[float] | None = None,
    distance_m: float | None = None,
    origin_m: Sequence[float] = (0.0, 0.0),
    rotation_deg: float = 0.0,
    extract_walls: bool = False,
    embed: bool | None = None,
    scene_dir: str | os.PathLike[str] | None = None,
    up_axis: str = "auto",
) -> tuple[Floor, ImportReport]:
    """Read a floor plan of any supported format (see the readers for the options).

    Args:
        source: A path or the file's bytes.
        format: "dxf", "image" or "mesh"; None: from the content, then the file name.

    Returns:
        (floor, report). Options that do not apply to the format are ignored.
    """
    plan = read_source(source, name=name)
    if format is None:
        format = plan_format(plan.name, plan.data, format_option=True)
    # Readers take the bytes already read (and the path, for linking an image).
    data: Source = plan.data
    if format == "dxf":
        from vantage.core.exchange.dxf_import import read_dxf

        return read_dxf(
            data,
            name=plan.name,
            units=units,
            layers=layers,
            wall_height_m=wall_height_m,
            max_wall_thickness_m=max_wall_thickness_m,
        )
    if format == "image":
        from vantage.core.exchange.image_import import read_image

        return read_image(
            plan.path if plan.path is not None and not embed else data,
            name=plan.name,
            scale_points=scale_points,
            distance_m=distance_m,
            origin_m=origin_m,
            rotation_deg=rotation_deg,
            extract_walls=extract_walls,
            embed=embed,
            scene_dir=scene_dir,
            wall_height_m=wall_height_m,
            max_wall_thickness_m=max_wall_thickness_m,
        )
    if format == "mesh":
        from vantage.core.exchange.mesh_import import read_mesh

        return read_mesh(
            data,
            name=plan.name,
            file_type=plan.suffix if plan.suffix in ("obj", "glb", "gltf", "stl", "ply") else None,
            units=units,
            up_axis=up_axis,
            max_wall_thickness_m=max_wall_thickness_m,
        )
    raise VantageInputError(plan.name, "--format", f"unknown format {format!r}")
