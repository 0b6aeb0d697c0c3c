"""Floor geometry the app draws and picks on: pick rays meeting the floor, distances to walks,
polygons extruded into prisms (walls, obstacles)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def signed_area(points: np.ndarray) -> float:
    if len(points) < 3:
        return 0.0
    x, y = points[:, 0], points[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def drop_repeats(points: np.ndarray, tol: float = 1e-9) -> np.ndarray:
    """Remove consecutive duplicates (rays clipped to the same spot) so the polygon stays simple."""
    if len(points) == 0:
        return points
    keep = np.linalg.norm(points - np.roll(points, 1, axis=0), axis=1) > tol
    if not keep.any():
        return points[:1]
    return points[keep]


def floor_point(
    ray_origin: Sequence[float], ray_direction: Sequence[float]
) -> tuple[float, float] | None:
    """Where a pick ray meets the floor z = 0, or None if it points away from it."""
    ox, oy, oz = (float(v) for v in ray_origin)
    dx, dy, dz = (float(v) for v in ray_direction)
    if abs(dz) < 1e-12:
        return None
    t = -oz / dz
    if t < 0:
        return None
    return ox + t * dx, oy + t * dy


def distances_to_segments(
    point: Sequence[float], starts: np.ndarray, ends: np.ndarray
) -> np.ndarray:
    """Distance from a floor point to each of N segments (used to pick the walk under a click)."""
    p = np.asarray(point, dtype=np.float64).reshape(1, 2)
    a = np.asarray(starts, dtype=np.float64).reshape(-1, 2)
    b = np.asarray(ends, dtype=np.float64).reshape(-1, 2)
    ab = b - a
    denom = np.maximum((ab**2).sum(axis=1), 1e-300)
    t = np.clip(((p - a) * ab).sum(axis=1) / denom, 0.0, 1.0)
    return np.linalg.norm(p - (a + t[:, None] * ab), axis=1)


def prism_mesh(
    polygon: Sequence[Sequence[float]], height_m: float
) -> tuple[np.ndarray, np.ndarray]:
    """(vertices, faces) of a floor polygon extruded from z = 0 to `height_m` (walls, obstacles).

    Convex caps are fans; concave ones (an L-shaped counter) are triangulated by trimesh
    (earcut on the shapely polygon). Faces wind outward. Vertices: the n corners at z = 0, then the
    same n corners at `height_m`.
    """
    poly = drop_repeats(np.asarray(polygon, dtype=np.float64).reshape(-1, 2))
    if len(poly) >= 2 and np.allclose(poly[0], poly[-1]):
        poly = poly[:-1]
    if signed_area(poly) < 0:
        poly = poly[::-1]
    n = len(poly)
    if n < 3:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int32)
    bottom = np.concatenate([poly, np.zeros((n, 1))], axis=1)
    top = np.concatenate([poly, np.full((n, 1), float(height_m))], axis=1)
    vertices = np.concatenate([bottom, top])
    cap = _cap_triangles(poly)
    faces = np.concatenate([cap[:, ::-1], cap + n])  # bottom faces down, top faces up
    i = np.arange(n)
    j = (i + 1) % n
    sides = np.concatenate([np.stack([i, j, j + n], 1), np.stack([i, j + n, i + n], 1)])
    return vertices, np.concatenate([faces, sides]).astype(np.int32)


def _cap_triangles(poly: np.ndarray) -> np.ndarray:
    """Counter-clockwise triangles (indices into `poly`) covering a simple polygon."""
    n = len(poly)
    fan = np.array([[0, k, k + 1] for k in range(1, n - 1)], dtype=np.int64)
    edges = np.roll(poly, -1, axis=0) - poly
    turns = edges[:, 0] * np.roll(edges[:, 1], -1) - edges[:, 1] * np.roll(edges[:, 0], -1)
    if np.all(turns >= -1e-12):
        return fan  # convex (columns, counters): a fan is exact, and trimesh stays unloaded
    from shapely.geometry import Polygon
    from trimesh.creation import triangulate_polygon

    points, triangles = triangulate_polygon(Polygon(poly))
    index = {(float(x), float(y)): k for k, (x, y) in enumerate(poly)}
    lookup = [index.get((float(x), float(y))) for x, y in np.asarray(points)[:, :2]]
    tri = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    if len(tri) == 0 or any(lookup[k] is None for k in np.unique(tri)):
        return fan  # not simple (or the engine added points): a fan over the corners, as before
    cap = np.array([[lookup[k] for k in t] for t in tri], dtype=np.int64)
    a, b, c = poly[cap[:, 0]], poly[cap[:, 1]], poly[cap[:, 2]]
    cross = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    cap[cross < 0] = cap[cross < 0][:, ::-1]
    return cap[np.abs(cross) > 0]
