"""A building mesh (OBJ, GLB/glTF, STL, PLY via trimesh) sliced into walls and obstacles.

The mesh is turned Z-up (glTF's standard is Y-up, so GLB defaults to "y"; other formats to
"z") and scaled to metres. The floor level is the height with the most upward-facing area in
the lower half of the mesh (the top of the floor slab), else its lowest point. Horizontal
cross-sections every `slice_step_m` from a quarter step above the floor (`section_multiplane`)
say what stands where:

- the lowest section's shapes are the plan: elongated ones (or rings: an outer wall all round)
  are walls, and their edges go through `walls.merge_wall_lines` like a DXF's double lines;
  compact ones (at most 3:1, under 4 m across) are obstacles; specks under 50 cm^2 (chair
  legs) are dropped;
- how high each piece stands is read from the sections above it: a wall is split where its
  height changes (a window's sill makes a low stretch), and its top is the highest vertex of
  the mesh above it below the first section that misses it. A piece still standing in the top
  section is full height (`height_m` None).
"""

from __future__ import annotations

import io
import math
import os
from typing import Any

import numpy as np
import shapely
from shapely.geometry import Polygon

from vantage.core.exchange.report import ImportReport
from vantage.core.exchange.sources import (
    FILE_FIELD,
    Source,
    describe_content,
    read_source,
    sniff,
)
from vantage.core.exchange.walls import merge_wall_lines, outline_from_walls, polygon_points
from vantage.core.io import VantageInputError
from vantage.core.model.scene import Floor, Obstacle, Wall

__all__ = ["MESH_TYPES", "read_mesh", "up_rotation"]

MESH_TYPES = ("obj", "glb", "gltf", "stl", "ply")
UNIT_METRES = {"mm": 0.001, "cm": 0.01, "m": 1.0, "in": 0.0254, "ft": 0.3048}
SAMPLE_M = 0.1  # wall heights are read every 10 cm along the wall
MIN_AREA_M2 = 0.005
MAX_SECTIONS = 24


TALL_STOREY_M = 6.0  # taller than a hall's storey: worth a word when the floor is narrower


def up_rotation(up_axis: str) -> np.ndarray:
    """The 3x3 rotation taking `up_axis` ("x", "-y", ...) to +z, right-handed (column vectors)."""
    axis = up_axis.strip().lower()
    sign = -1.0 if axis.startswith("-") else 1.0
    name = axis.lstrip("+-")
    if name == "z":
        return np.diag([1.0, sign, sign])  # -z up: turn half way round x
    if name == "y":  # y -> z, z -> -y: glTF's Y-up to Z-up
        return np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -sign], [0.0, sign, 0.0]])
    if name == "x":  # x -> z, z -> -x
        return np.array([[0.0, 0.0, -sign], [0.0, 1.0, 0.0], [sign, 0.0, 0.0]])
    raise ValueError(f"unknown up axis {up_axis!r} (x, y, z, -x, -y or -z)")


def read_mesh(
    source: Source,
    *,
    name: str | None = None,
    file_type: str | None = None,
    units: str | None = None,
    up_axis: str = "auto",
    slice_step_m: float = 0.5,
    max_wall_thickness_m: float = 0.6,
) -> tuple[Floor, ImportReport]:
    """Slice a building mesh into a floor.

    Args:
        source: A path, or the file's bytes.
        name: The name to report it by.
        file_type: "obj", "glb", "gltf", "stl" or "ply" (default: from the content, then the
            name).
        units: The mesh's unit (default m; glTF is metres by its standard).
        up_axis: "auto" (y for GLB/glTF, z otherwise), or "x", "y", "z", "-x", "-y", "-z".
        slice_step_m: Spacing of the horizontal sections.
        max_wall_thickness_m: The thickest wall merged into one centre line.
    """
    import trimesh

    plan = read_source(source, name=name)
    kind = sniff(plan.data)
    if file_type is None:
        file_type = kind if kind in MESH_TYPES else plan.suffix
    file_type = file_type.lower()
    if file_type not in MESH_TYPES or kind in ("png", "jpeg", "dxf", "dxf-binary", "pdf"):
        raise VantageInputError(
            plan.name,
            FILE_FIELD,
            f"is {describe_content(kind)}, not a mesh (OBJ, GLB, STL or PLY)",
            "use --format dxf for drawings, --format image for pictures",
        )
    report = ImportReport(source=plan.name, format="mesh")
    try:
        loaded: Any = trimesh.load(io.BytesIO(plan.data), file_type=file_type, force="scene")
        mesh = loaded.to_mesh()  # the scene graph's transforms applied (GLB nodes)
    except Exception as exc:  # loaders raise anything from ValueError to struct.error
        raise VantageInputError(
            plan.name,
            FILE_FIELD,
            f"is not a readable {file_type.upper()} mesh ({type(exc).__name__}: {str(exc)[:100]})",
        ) from None
    faces = getattr(mesh, "faces", None)
    if faces is None or len(faces) == 0:
        raise VantageInputError(
            plan.name, FILE_FIELD, "the mesh has no faces", "export the building as a surface mesh"
        )
    if up_axis == "auto":
        up_axis = "y" if file_type in ("glb", "gltf") else "z"
    scale = UNIT_METRES[units] if units else 1.0
    report.units = units or "m"
    report.units_source = (
        "--units"
        if units
        else ("glTF standard (metres)" if file_type in ("glb", "gltf") else "assumed")
    )
    report.metres_per_unit = scale
    report.notes.append(f"up axis {up_axis}")
    vertices = np.asarray(mesh.vertices, dtype=np.float64) @ up_rotation(up_axis).T * scale
    mesh = trimesh.Trimesh(vertices=vertices, faces=np.asarray(mesh.faces), process=False)
    floor_z = _floor_level(mesh)
    top = float(vertices[:, 2].max())
    if top - floor_z < 0.2:
        raise VantageInputError(
            plan.name,
            FILE_FIELD,
            f"the mesh is {top - floor_z:.3g} m tall above its floor: nothing to slice",
            "check --up-axis and --units",
        )
    # At most MAX_SECTIONS: a mesh in millimetres read as metres is 3 000 m tall.
    step = max(slice_step_m, (top - floor_z) / MAX_SECTIONS)
    heights = np.arange(floor_z + step / 4.0, top - 0.02, step)
    if len(heights) == 0:
        heights = np.array([floor_z + (top - floor_z) / 2.0])
    sections = _sections(mesh, heights)
    report.notes.append(
        f"floor at z = {floor_z:.3g} m; {len(heights)} section(s) from {heights[0] - floor_z:.3g} "
        f"to {heights[-1] - floor_z:.3g} m above it; top at {top - floor_z:.3g} m"
    )
    entry = report.layer("lowest section", "walls")
    plan_shapes = sections[0]
    entry.count("shapes", len(plan_shapes))
    wall_shapes, obstacle_shapes = [], []
    for shape in plan_shapes:
        if shape.area < MIN_AREA_M2:
            entry.skip("specks under 50 cm^2 (legs, fixings)")
            continue
        rect = shape.minimum_rotated_rectangle
        xy = np.asarray(rect.exterior.coords)[:4]
        sides = np.hypot(*np.diff(np.concatenate([xy, xy[:1]]), axis=0).T)[:2]
        long_side, short_side = max(sides), max(min(sides), 1e-9)
        if len(shape.interiors) == 0 and long_side <= 3.0 * short_side and long_side <= 4.0:
            obstacle_shapes.append(shape)
        else:
            wall_shapes.append(shape)
    # Each section grown by a centimetre, so that a point on a wall's face counts as in it.
    prepared = [shapely.unary_union(s).buffer(0.01) if s else Polygon() for s in sections]
    for section in prepared:
        shapely.prepare(section)
    walls = _walls(
        wall_shapes, prepared, heights, vertices, top, floor_z, max_wall_thickness_m, report
    )
    entry.walls = len(walls)
    obstacles = _obstacles(obstacle_shapes, prepared, heights, vertices, top, floor_z)
    entry.obstacles = len(obstacles)
    report.walls, report.obstacles = len(walls), len(obstacles)
    edges_a = np.array([w.a for w in walls]).reshape(-1, 2)
    edges_b = np.array([w.b for w in walls]).reshape(-1, 2)
    poly, how = outline_from_walls(edges_a, edges_b) if len(walls) >= 3 else (None, "")
    if poly is None:
        footprint = shapely.unary_union(plan_shapes) if plan_shapes else None
        if footprint is None or footprint.is_empty:
            raise VantageInputError(
                plan.name,
                FILE_FIELD,
                "no walls or obstacles stand on the mesh's floor",
                "check --up-axis: the sections found nothing",
            )
        x0, y0, x1, y1 = footprint.bounds
        poly = Polygon([(x0, y0), (x1, y0), (x1, y1), (x0, y1)])
        how = "bounding box of the lowest section"
    report.outline = how
    outline = polygon_points(poly)
    size = np.ptp(np.asarray(outline), axis=0)
    report.extent_m = (float(size[0]), float(size[1]))
    if max(size) > 2000 or max(size) < 1:
        report.warn(
            f"the floor is {size[0]:.6g} x {size[1]:.6g} m, implausible for a building: check "
            "--units (meshes from CAD are often in mm)"
        )
    tall = top - floor_z
    if tall > min(size) and tall > TALL_STOREY_M:
        # A building lying on its side: read along the wrong axis, a 10 m "storey" stands on a
        # floor 3 m across (a review found it imported without a word).
        others = ", ".join(a for a in ("z", "y", "x") if a != up_axis.lstrip("-"))
        report.warn(
            f"the mesh is {tall:.3g} m tall above its floor, more than the floor is wide "
            f"({min(size):.3g} m): is the up axis right? Try --up-axis {others}"
        )
    return (
        Floor(
            outline=outline,
            walls=walls,
            obstacles=obstacles,
            extra={"source": {"file": os.path.basename(plan.name), "format": "mesh", "units": "m"}},
        ),
        report,
    )


def _floor_level(mesh: Any) -> float:
    z = mesh.vertices[:, 2]
    low, high = float(z.min()), float(z.max())
    normals = mesh.face_normals
    up = normals[:, 2] > 0.99
    centres = mesh.triangles_center[:, 2]
    lower = up & (centres <= low + 0.5 * (high - low))
    if not lower.any():
        return low
    levels = np.round(centres[lower], 2)
    area = mesh.area_faces[lower]
    values, inverse = np.unique(levels, return_inverse=True)
    totals = np.bincount(inverse, weights=area)
    return float(values[int(np.argmax(totals))])


def _sections(mesh: Any, heights: np.ndarray) -> list[list[Polygon]]:
    """Each section's shapes (with holes), in floor coordinates.

    Buildings are often separate bodies that overlap (a box per wall), so each connected body is
    sectioned on its own and filled even-odd (a loop inside another is a hole), and the bodies'
    shapes are united. Shapely does the filling, not trimesh's `polygons_full` (it needs rtree).
    """
    bodies = [
        b for b in mesh.split(only_watertight=False)
        if b.vertices[:, 2].min() < heights[-1] and b.vertices[:, 2].max() > heights[0]
    ]  # fmt: skip
    per_height: list[list[Polygon]] = [[] for _ in heights]
    for body in bodies:
        bz = body.vertices[:, 2]
        inside = [k for k, h in enumerate(heights) if bz.min() < h < bz.max()]
        if not inside:
            continue
        paths = body.section_multiplane(
            plane_origin=[0.0, 0.0, 0.0],
            plane_normal=[0.0, 0.0, 1.0],
            heights=[float(heights[k]) for k in inside],
        )
        for k, path in zip(inside, paths, strict=True):
            if path is not None:
                per_height[k] += _filled(path)
    out: list[list[Polygon]] = []
    for shapes in per_height:
        if not shapes:
            out.append([])
            continue
        union = shapely.unary_union(shapes)
        out.append([g for g in shapely.get_parts(union) if isinstance(g, Polygon)])
    return out


def _filled(path: Any) -> list[Polygon]:
    """A section's closed loops filled even-odd, in floor coordinates."""
    to_3d = np.asarray(path.metadata.get("to_3D", np.eye(4)))
    rings = []
    for loop in path.discrete:
        xy = np.asarray(loop, dtype=np.float64)[:, :2] @ to_3d[:2, :2].T + to_3d[:2, 3]
        if len(xy) >= 4:
            ring = shapely.make_valid(Polygon(xy))
            rings += [g for g in shapely.get_parts(ring) if isinstance(g, Polygon)]
    if not rings:
        return []
    filled = rings[0]
    for ring in rings[1:]:
        filled = shapely.symmetric_difference(filled, ring)
    return [g for g in shapely.get_parts(filled) if isinstance(g, Polygon)]


def _level(prepared: list[Any], x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """How many sections from the bottom contain each point without a break."""
    level = np.zeros(len(x), dtype=np.int64)
    alive = np.ones(len(x), dtype=bool)
    for section in prepared:
        if section.is_empty:
            alive[:] = False
        else:
            alive &= shapely.contains_xy(section, x, y)
        level += alive
    return level


def _top(vertices: np.ndarray, region: Polygon, low: float, high: float) -> float:
    """The highest mesh vertex over `region` between `low` and `high`."""
    x0, y0, x1, y1 = region.bounds
    v = vertices
    near = (v[:, 0] >= x0) & (v[:, 0] <= x1) & (v[:, 1] >= y0) & (v[:, 1] <= y1)
    near &= (v[:, 2] >= low) & (v[:, 2] <= high)
    if not near.any():
        return low
    inside = shapely.contains_xy(region, v[near, 0], v[near, 1])
    return float(v[near][inside, 2].max()) if inside.any() else low


def _height(
    level: int,
    heights: np.ndarray,
    region: Polygon,
    vertices: np.ndarray,
    top: float,
    floor_z: float,
) -> float | None:
    if level >= len(heights):
        return None  # stands in the top section: full height
    high = heights[level] if level < len(heights) else top
    z = _top(vertices, region, heights[level - 1], high)
    return round(float(max(z, heights[level - 1]) - floor_z), 3)


def _walls(
    shapes: list[Polygon],
    prepared: list[Any],
    heights: np.ndarray,
    vertices: np.ndarray,
    top: float,
    floor_z: float,
    max_thickness: float,
    report: ImportReport,
) -> tuple[Wall, ...]:
    if not shapes:
        return ()
    starts, ends = [], []
    for shape in shapes:
        for ring in (shape.exterior, *shape.interiors):
            xy = np.asarray(ring.coords)
            starts.append(xy[:-1])
            ends.append(xy[1:])
    merged = merge_wall_lines(
        np.concatenate(starts), np.concatenate(ends), max_thickness_m=max_thickness
    )
    report.double_line_walls = int(np.count_nonzero(merged.thickness > 0))
    walls = []
    for p, q, t in zip(merged.a, merged.b, merged.thickness, strict=True):
        length = float(np.hypot(*(q - p)))
        n = min(max(2, math.ceil(length / SAMPLE_M) + 1), 400)
        f = np.linspace(0.0, 1.0, n)
        pts = p + f[:, None] * (q - p)
        levels = _level(prepared, pts[:, 0], pts[:, 1])
        # Runs of equal height along the wall, split half way between samples.
        cuts = np.flatnonzero(np.diff(levels)) + 1
        bounds = [0, *cuts.tolist(), n]
        for k0, k1 in zip(bounds[:-1], bounds[1:], strict=True):
            lvl = int(levels[k0])
            if lvl == 0:
                continue
            f0 = 0.0 if k0 == 0 else (f[k0 - 1] + f[k0]) / 2.0
            f1 = 1.0 if k1 == n else (f[k1 - 1] + f[k1]) / 2.0
            a, b = p + f0 * (q - p), p + f1 * (q - p)
            if np.hypot(*(b - a)) < 0.05:
                continue
            # The wall's own footprint, a little grown: its top corners lie on its faces.
            region = shapely.buffer(
                shapely.linestrings([a, b]), max(float(t), 0.05) / 2.0 + 0.05, cap_style="square"
            )
            walls.append(
                Wall(
                    a=(round(float(a[0]), 6), round(float(a[1]), 6)),
                    b=(round(float(b[0]), 6), round(float(b[1]), 6)),
                    height_m=_height(lvl, heights, region, vertices, top, floor_z),
                )
            )
    return tuple(walls)


def _obstacles(
    shapes: list[Polygon],
    prepared: list[Any],
    heights: np.ndarray,
    vertices: np.ndarray,
    top: float,
    floor_z: float,
) -> tuple[Obstacle, ...]:
    out: list[Obstacle] = []
    for shape in shapes:
        point = shape.representative_point()
        level = int(_level(prepared, np.array([point.x]), np.array([point.y]))[0])
        if level == 0:
            continue
        out.append(
            Obstacle(
                polygon=polygon_points(shape),
                height_m=_height(level, heights, shape.buffer(0.05), vertices, top, floor_z),
            )
        )
    return tuple(out)
