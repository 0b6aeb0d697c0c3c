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

    The caps are triangulated by ear clipping, so concave footprints (an L-shaped counter) work;
    faces wind outward.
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
    cap = _ear_clip(poly)
    faces = [[c, b, a] for a, b, c in cap]  # bottom faces down
    faces += [[a + n, b + n, c + n] for a, b, c in cap]  # top faces up
    for i in range(n):
        j = (i + 1) % n
        faces += [[i, j, j + n], [i, j + n, i + n]]
    return vertices, np.array(faces, dtype=np.int32)


def _ear_clip(poly: np.ndarray) -> list[tuple[int, int, int]]:
    """Triangles of a simple counter-clockwise polygon (O(n^2); floor plans are small)."""
    idx = list(range(len(poly)))
    triangles: list[tuple[int, int, int]] = []
    guard = 0
    while len(idx) > 3 and guard < 10 * len(poly) ** 2:
        guard += 1
        for k in range(len(idx)):
            i, j, m = idx[k - 1], idx[k], idx[(k + 1) % len(idx)]
            a, b, c = poly[i], poly[j], poly[m]
            if _cross(a, b, c) <= 1e-12:
                continue  # reflex or degenerate corner
            others = [poly[t] for t in idx if t not in (i, j, m)]
            if any(_in_triangle(p, a, b, c) for p in others):
                continue
            triangles.append((i, j, m))
            del idx[k]
            break
        else:
            break  # not simple: fall back to a fan over what is left
    for k in range(1, len(idx) - 1):
        triangles.append((idx[0], idx[k], idx[k + 1]))
    return triangles


def _cross(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> float:
    return float((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]))


def _in_triangle(p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> bool:
    return _cross(a, b, p) >= 0 and _cross(b, c, p) >= 0 and _cross(c, a, p) >= 0
