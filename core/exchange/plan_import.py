"""One entry point for floor plans: the format from the content (or the caller), then the
reader of that format (`dxf_import`, `image_import`, `mesh_import`)."""

from __future__ import annotations

import os
from collections.abc import Sequence

from vantage.core.exchange.report import ImportReport
from vantage.core.exchange.sources import FORMAT_OF, Source, read_source, sniff
from vantage.core.io import VantageInputError
from vantage.core.model.scene import Floor

__all__ = ["read_floor_plan"]

_SUFFIX_FORMAT = {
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
        format = FORMAT_OF.get(sniff(plan.data)) or _SUFFIX_FORMAT.get(plan.suffix)
        if format is None:
            raise VantageInputError(
                plan.name,
                "(file)",
                "cannot tell what kind of floor plan this is",
                "give --format dxf, image or mesh",
            )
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
