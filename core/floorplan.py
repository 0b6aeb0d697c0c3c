"""Where a camera may stand: inside the outline, out of obstacles, inside a zone when zones exist."""

from __future__ import annotations

import numpy as np

from vantage.core.scene import Scene


def points_in_polygon(points: np.ndarray, polygon) -> np.ndarray:
    """Even-odd rule for (M, 2) points against one polygon; boundary points count as inside."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    poly = np.asarray(polygon, dtype=np.float64).reshape(-1, 2)
    x, y = pts[:, 0:1], pts[:, 1:2]
    ax, ay = poly[:, 0], poly[:, 1]
    bx, by = np.roll(ax, -1), np.roll(ay, -1)
    crosses = (ay > y) != (by > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_at = ax + (y - ay) * (bx - ax) / (by - ay)
    inside = np.count_nonzero(crosses & (x < x_at), axis=1) % 2 == 1
    return inside | _on_boundary(pts, poly)


def _on_boundary(pts: np.ndarray, poly: np.ndarray, tol: float = 1e-9) -> np.ndarray:
    a = poly[None, :, :]
    b = np.roll(poly, -1, axis=0)[None, :, :]
    p = pts[:, None, :]
    ab = b - a
    denom = np.maximum((ab**2).sum(axis=2), 1e-300)
    t = np.clip(((p - a) * ab).sum(axis=2) / denom, 0.0, 1.0)
    closest = a + t[:, :, None] * ab
    return (np.linalg.norm(p - closest, axis=2) <= tol).any(axis=1)


def allowed_positions(scene: Scene, points: np.ndarray) -> np.ndarray:
    """True where a camera may be mounted (DESIGN.md: cameras.mount 'anywhere', zones)."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    ok = points_in_polygon(pts, scene.outline())
    for obstacle in scene.floor.obstacles:
        inside = points_in_polygon(pts, obstacle.polygon)
        # An obstacle's edge is a legal mount (a camera on a pillar), its interior is not.
        ok &= ~inside | _on_boundary(pts, np.asarray(obstacle.polygon, dtype=np.float64))
    if scene.cameras.zones:
        in_zone = np.zeros(len(pts), dtype=bool)
        for zone in scene.cameras.zones:
            in_zone |= points_in_polygon(pts, zone)
        ok &= in_zone
    return ok


def bounding_box(scene: Scene) -> tuple[float, float, float, float]:
    outline = np.asarray(scene.outline(), dtype=np.float64)
    return (
        float(outline[:, 0].min()),
        float(outline[:, 1].min()),
        float(outline[:, 0].max()),
        float(outline[:, 1].max()),
    )
