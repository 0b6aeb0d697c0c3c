"""Where a camera's view meets the floor, and the floor geometry the app draws and picks on.

The footprint is the view frustum cut by the floor plane z = 0 (the paper's Fig. 13/14): the floor
points inside all four side planes of the view pyramid. A camera whose image holds the horizon would
see an unbounded region, so the footprint stops at `max_range_m` from the camera, measured
horizontally.

Frames follow DESIGN.md section 2. The renderer needs the camera's orientation as an OpenCV frame
(+x image right, +y image down, +z forward), which is what `camera_rotation` returns.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from vantage.core.model import camera_axes
from vantage.core.scene import CameraPose, Sensor

DEFAULT_MAX_RANGE_M = 60.0


def camera_rotation(yaw_deg: float, pitch_deg: float) -> np.ndarray:
    """World-from-camera rotation of the OpenCV camera frame: columns are right, down, forward.

    Note that `camera_rotation(yaw, pitch) == yaw_rotation(yaw) @ camera_rotation(0, pitch)`.
    """
    axis, right, up = camera_axes(
        np.array([math.radians(yaw_deg)]), np.array([math.radians(pitch_deg)])
    )
    return np.stack([right[0], -up[0], axis[0]], axis=1)


def yaw_rotation(yaw_deg: float) -> np.ndarray:
    """Rotation about +z by `yaw_deg` (the frame a camera's drag handle turns in)."""
    c, s = math.cos(math.radians(yaw_deg)), math.sin(math.radians(yaw_deg))
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def yaw_pitch_from_rotation(rotation: np.ndarray) -> tuple[float, float]:
    """(yaw_deg, pitch_deg) of an OpenCV camera rotation; roll is dropped (cameras have none)."""
    forward = np.asarray(rotation, dtype=np.float64)[:, 2]
    forward = forward / max(float(np.linalg.norm(forward)), 1e-300)
    pitch = math.degrees(math.asin(max(-1.0, min(1.0, float(forward[2])))))
    # Straight up or down the yaw is undefined by the axis; the image-right vector still fixes it.
    if math.hypot(forward[0], forward[1]) < 1e-9:
        right = np.asarray(rotation, dtype=np.float64)[:, 0]
        return math.degrees(math.atan2(right[0], -right[1])), pitch
    return math.degrees(math.atan2(forward[1], forward[0])), pitch


def rotation_to_wxyz(rotation: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a rotation matrix (Shepperd's method, stable everywhere)."""
    m = np.asarray(rotation, dtype=np.float64)
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    if trace > 0:
        s = 2.0 * math.sqrt(trace + 1.0)
        q = [0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s]
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = [(m[2, 1] - m[1, 2]) / s, 0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s]
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = [(m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s]
    else:
        s = 2.0 * math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = [(m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s]
    q = np.array(q)
    q /= np.linalg.norm(q)
    return q if q[0] >= 0 else -q


def wxyz_to_rotation(wxyz: Sequence[float] | np.ndarray) -> np.ndarray:
    """Rotation matrix of a (w, x, y, z) quaternion (normalised first)."""
    w, x, y, z = np.asarray(wxyz, dtype=np.float64) / max(float(np.linalg.norm(wxyz)), 1e-300)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def camera_footprint(
    pose: CameraPose,
    sensor: Sensor,
    *,
    max_range_m: float = DEFAULT_MAX_RANGE_M,
    circle_segments: int = 96,
    bounds: tuple[float, float, float, float] | None = None,
) -> np.ndarray:
    """The camera's view on the floor z = 0 as an (M, 2) convex polygon, counter-clockwise.

    The floor points a camera images are those inside all four side planes of its view pyramid:
    four half-planes on the floor. Intersected with the disc of `max_range_m` around the camera
    (an inscribed polygon) the region is bounded even when the image holds the horizon.

    Args:
        pose: the camera; `pose.sensor` overrides `sensor` when set.
        sensor: the lens giving the horizontal and vertical field of view.
        max_range_m: how far, horizontally, the footprint reaches at most.
        circle_segments: sides of the polygon standing in for the range circle.
        bounds: optional (x0, y0, x1, y1) box to clip to, e.g. the floor plan's extent.

    Returns:
        The polygon's vertices; empty (0, 2) when the camera is at or below the floor or sees
        no floor within range.
    """
    lens = pose.sensor or sensor
    centre = np.asarray(pose.position, dtype=np.float64).reshape(3)
    if centre[2] <= 0.0:
        return np.zeros((0, 2))
    rot = camera_rotation(pose.yaw_deg, pose.pitch_deg)
    tx, ty = math.tan(lens.hfov_rad / 2.0), math.tan(lens.vfov_rad / 2.0)
    # Inward normals of the pyramid's sides in the camera frame (x right, y down, z forward).
    inward = np.array([[-1.0, 0.0, tx], [1.0, 0.0, tx], [0.0, -1.0, ty], [0.0, 1.0, ty]]) @ rot.T
    angles = np.linspace(0.0, 2.0 * math.pi, max(8, int(circle_segments)), endpoint=False)
    polygon = centre[:2] + max_range_m * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    # Floor point p is inside when normal . ((p, 0) - C) >= 0, a half-plane in p.
    planes = [(normal[:2], float(normal @ centre)) for normal in inward]
    if bounds is not None:
        x0, y0, x1, y1 = (float(v) for v in bounds)
        planes += [
            (np.array([1.0, 0.0]), x0),
            (np.array([-1.0, 0.0]), -x1),
            (np.array([0.0, 1.0]), y0),
            (np.array([0.0, -1.0]), -y1),
        ]
    for normal, offset in planes:
        polygon = _clip_half_plane(polygon, normal, offset)
        if len(polygon) == 0:
            return np.zeros((0, 2))
    return _drop_repeats(polygon)


def _clip_half_plane(polygon: np.ndarray, normal: np.ndarray, offset: float) -> np.ndarray:
    """Sutherland-Hodgman: the part of a convex polygon where normal . p >= offset."""
    side = polygon @ normal - offset
    out = []
    n = len(polygon)
    for i in range(n):
        j = (i + 1) % n
        if side[i] >= 0:
            out.append(polygon[i])
        if (side[i] >= 0) != (side[j] >= 0):
            t = side[i] / (side[i] - side[j])
            out.append(polygon[i] + t * (polygon[j] - polygon[i]))
    return np.array(out).reshape(-1, 2)


def footprint_area(polygon: np.ndarray) -> float:
    """Area of a footprint polygon, m^2."""
    return abs(_signed_area(np.asarray(polygon, dtype=np.float64).reshape(-1, 2)))


def _signed_area(points: np.ndarray) -> float:
    if len(points) < 3:
        return 0.0
    x, y = points[:, 0], points[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def _drop_repeats(points: np.ndarray, tol: float = 1e-9) -> np.ndarray:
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
    poly = _drop_repeats(np.asarray(polygon, dtype=np.float64).reshape(-1, 2))
    if len(poly) >= 2 and np.allclose(poly[0], poly[-1]):
        poly = poly[:-1]
    if _signed_area(poly) < 0:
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
