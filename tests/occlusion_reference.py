"""An independent reference for walls blocking the view: dense sampling and plain intersection.

Written from the model's words (docs/occlusion.md), not from the kernels: a point of a walk is
visible when the straight line from the camera's centre to the aim point there passes over or
beside every opaque wall and obstacle. A line crossing a wall (seen from above) is blocked when
its height at the crossing is below the wall's top; an obstacle blocks where the line inside
its polygon is below its top (checked at its edges, and at the aim point when that lies inside).
"""

from __future__ import annotations

import numpy as np

from vantage.core.model.scene import Scene


def _segments_cross(p, q, a, b):
    """For sight lines p[i] -> q (arrays (S, 2) and (2,)) and a segment a-b: whether each
    crosses it, and where along p -> q (fraction from p)."""
    r = q - p  # (S, 2)
    e = b - a
    den = r[:, 0] * e[1] - r[:, 1] * e[0]
    w = a - p
    with np.errstate(divide="ignore", invalid="ignore"):
        u = (w[:, 0] * e[1] - w[:, 1] * e[0]) / den  # along the sight line
        v = (w[:, 0] * r[:, 1] - w[:, 1] * r[:, 0]) / den  # along the segment
    hit = (np.abs(den) > 1e-15) & (u >= 0) & (u <= 1) & (v >= 0) & (v <= 1)
    return hit, u


def _inside(points, poly):
    poly = np.asarray(poly, dtype=float)
    x, y = points[:, 0], points[:, 1]
    inside = np.zeros(len(points), dtype=bool)
    n = len(poly)
    for i in range(n):
        ax, ay = poly[i]
        bx, by = poly[(i + 1) % n]
        cond = (ay > y) != (by > y)
        with np.errstate(divide="ignore", invalid="ignore"):
            xc = ax + (y - ay) * (bx - ax) / (by - ay)
        inside ^= cond & (x < xc)
    return inside


def visible_mask(scene: Scene, camera, points: np.ndarray) -> np.ndarray:
    """Visibility of aim points (S, 2) at aim height from camera (x, y, z)."""
    cam = np.asarray(camera, dtype=float)
    aim = scene.subject.aim_height_m
    visible = np.ones(len(points), dtype=bool)
    blockers = []
    for wall in scene.floor.walls:
        if not wall.transparent:
            top = np.inf if wall.height_m is None else wall.height_m
            blockers.append((np.asarray(wall.a, float), np.asarray(wall.b, float), top))
    for ob in scene.floor.obstacles:
        if ob.transparent:
            continue
        top = np.inf if ob.height_m is None else ob.height_m
        poly = np.asarray(ob.polygon, float)
        for i in range(len(poly)):
            blockers.append((poly[i], poly[(i + 1) % len(poly)], top))
        if aim < top:
            visible &= ~_inside(points, poly)
    for a, b, top in blockers:
        hit, u = _segments_cross(points, cam[:2], a, b)
        height = aim + (cam[2] - aim) * u  # the line's height where it crosses
        visible &= ~(hit & (height < top))
    return visible


def sampled_share(scene: Scene, camera, walk, samples: int = 4001) -> float:
    """The visible fraction of a walk's length, by dense sampling (midpoint rule)."""
    return sampled_share_with_error(scene, camera, walk, samples)[0]


def sampled_share_with_error(scene: Scene, camera, walk, samples: int = 4001):
    """(share, bound on its sampling error): each change between visible and hidden that the
    samples see puts at most one sample's width (1 / samples) on the wrong side, and a piece
    shorter than a sample may be missed whole; so (changes + 2) / samples bounds the error."""
    t = (np.arange(samples) + 0.5) / samples
    s = np.asarray(walk.start, float)
    e = np.asarray(walk.end, float)
    pts = s[None] + t[:, None] * (e - s)[None]
    visible = visible_mask(scene, camera, pts)
    changes = int(np.count_nonzero(visible[1:] != visible[:-1]))
    return float(visible.mean()), (changes + 2) / samples
