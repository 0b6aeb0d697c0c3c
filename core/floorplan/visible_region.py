"""A camera's visible floor region: its view footprint minus the walls' shadows, inside the outline.

What the app draws for each camera (issue 16). The footprint (`vantage.core.model.footprint`) is
the view pyramid cut by the floor; from it this removes every place whose aim point the walls
and obstacles hide from the camera, with the same rule as the score (`line_of_sight`): behind a
wall within its wedge, in the band of homothety ratios its height blocks. The shadows are those
of the aim height, where the score looks: a person standing in the drawn region is seen, one
standing outside it is not (or not at their aim point). Polygons are shapely's.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Polygon

from vantage.core.floorplan.line_of_sight import blocking_range, sight_of
from vantage.core.model.footprint import DEFAULT_MAX_RANGE_M, camera_footprint
from vantage.core.model.scene import CameraPose, Scene, Sensor


def _shadow(cx: float, cy: float, a, b, s_lo: float, s_hi: float, reach: float) -> Polygon | None:
    """The aim points wall a-b hides from (cx, cy): the wedge through its ends between the
    homothety ratios s_lo and s_hi (capped where it passes `reach` metres)."""
    ax, ay = a[0] - cx, a[1] - cy
    bx, by = b[0] - cx, b[1] - cy
    if abs(ax * by - ay * bx) <= 1e-12 * (abs(ax) + abs(ay) + abs(bx) + abs(by)) ** 2:
        return None  # seen edge-on
    near = min(math.hypot(ax, ay), math.hypot(bx, by))
    top = min(s_hi, 1.0 + reach / max(near, 1e-9))
    if top <= s_lo:
        return None
    ring = [(cx + s_lo * ax, cy + s_lo * ay), (cx + s_lo * bx, cy + s_lo * by),
            (cx + top * bx, cy + top * by), (cx + top * ax, cy + top * ay)]  # fmt: skip
    poly = Polygon(ring)
    return poly if poly.is_valid and poly.area > 0 else poly.buffer(0)


def visible_floor_region(
    scene: Scene,
    pose: CameraPose,
    sensor: Sensor | None = None,
    *,
    max_range_m: float = DEFAULT_MAX_RANGE_M,
) -> Polygon | MultiPolygon:
    """The part of the camera's footprint inside the outline that no opaque wall or obstacle
    hides from it (empty when the camera sees no floor)."""
    lens = pose.sensor or sensor or scene.sensor
    foot = camera_footprint(pose, lens, max_range_m=max_range_m)
    if len(foot) < 3:
        return Polygon()
    region = Polygon(foot).intersection(Polygon(scene.outline()).buffer(0))
    sight = sight_of(scene)
    cx, cy, h = (float(v) for v in pose.position)
    aim = scene.subject.aim_height_m
    shadows = []
    for ax, ay, bx, by, top in sight.walls:
        s_lo, s_hi = blocking_range(float(top), h, aim)
        if s_lo > s_hi:
            continue
        shadow = _shadow(cx, cy, (ax, ay), (bx, by), s_lo, s_hi, max_range_m)
        if shadow is not None and not shadow.is_empty:
            shadows.append(shadow)
    for obstacle in scene.floor.obstacles:
        if not obstacle.transparent and (obstacle.height_m is None or obstacle.height_m > aim):
            shadows.append(Polygon(obstacle.polygon).buffer(0))  # no one stands inside it
    if shadows:
        region = region.difference(shapely.union_all(shadows))
    if isinstance(region, Polygon | MultiPolygon):
        return region
    parts = [g for g in getattr(region, "geoms", []) if isinstance(g, Polygon) and g.area > 0]
    return MultiPolygon(parts) if parts else Polygon()


def region_mesh(region: Polygon | MultiPolygon, z: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """(vertices (V, 3), faces (F, 3)) of a floor region, triangulated with its holes."""
    if region.is_empty:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int32)
    triangles = shapely.constrained_delaunay_triangles(region)
    vertices: list[tuple[float, float, float]] = []
    faces: list[tuple[int, int, int]] = []
    for tri in getattr(triangles, "geoms", [triangles]):
        pts = list(tri.exterior.coords)[:3]
        base = len(vertices)
        vertices.extend((float(x), float(y), z) for x, y in pts)
        faces.append((base, base + 1, base + 2))
    return np.array(vertices, dtype=np.float64).reshape(-1, 3), np.array(faces, np.int32)
