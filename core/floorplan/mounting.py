"""Where a camera may stand: inside the outline, out of obstacles and at least `WALL_CLEARANCE_M`
from every wall, in a zone when zones exist; mounted on walls, 0.1 m off a wall (either side)
or inside the outline's edge.

The clearance keeps a camera out of the wall itself: a camera on a wall's line would see along
it, past it on both sides, as if the wall were not there. A wall-mounted camera sits
`WALL_CLEARANCE_M` off the wall, so its own wall hides what is behind it (docs/occlusion.md).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numba as nb
import numpy as np

from vantage.core.model.scene import Scene

BOUNDARY_TOLERANCE_M = 1e-9
WALL_CLEARANCE_M = 0.1  # a camera's least distance from a wall; a wall mount's offset
PARALLEL_POINTS = 4096  # point sets this big are tested on both cores (a surface's cells)


@nb.njit(cache=True)
def _inside(px, py, poly, tol):
    """Even-odd rule for one point; a point within `tol` of an edge counts as on the boundary.

    Returns 1 inside, 0 outside, 2 on the boundary.
    """
    n = poly.shape[0]
    inside = False
    for i in range(n):
        ax = poly[i, 0]
        ay = poly[i, 1]
        bx = poly[(i + 1) % n, 0]
        by = poly[(i + 1) % n, 1]
        ex = bx - ax
        ey = by - ay
        den = ex * ex + ey * ey
        t = ((px - ax) * ex + (py - ay) * ey) / den if den > 0 else 0.0
        t = min(1.0, max(0.0, t))
        dx = px - (ax + t * ex)
        dy = py - (ay + t * ey)
        if dx * dx + dy * dy <= tol * tol:
            return 2
        if (ay > py) != (by > py):
            x_at = ax + (py - ay) * ex / ey
            if px < x_at:
                inside = not inside
    return 1 if inside else 0


class MountArrays(NamedTuple):
    """The legal region as the compiled tests take it: the outline (K, 2), the obstacles' and
    zones' vertices stacked (with `*_starts`, each polygon's first row and one past the last;
    zone_starts of length 1: no zones) and the mount segments (M, 4) when cameras mount on
    walls (M = 0: anywhere)."""

    outline: np.ndarray
    obstacles: np.ndarray
    obstacle_starts: np.ndarray
    zones: np.ndarray
    zone_starts: np.ndarray
    lines: np.ndarray
    walls: np.ndarray  # (W, 4) every wall, glazing too: cameras keep WALL_CLEARANCE_M from them


@nb.njit(cache=True, inline="always")
def _distance2(px, py, ax, ay, bx, by):
    ex = bx - ax
    ey = by - ay
    den = ex * ex + ey * ey
    t = ((px - ax) * ex + (py - ay) * ey) / den if den > 0 else 0.0
    t = min(1.0, max(0.0, t))
    dx = px - (ax + t * ex)
    dy = py - (ay + t * ey)
    return dx * dx + dy * dy


@nb.njit(cache=True)
def allowed_one(px, py, mount, tol):
    """Inside the outline, out of every obstacle's interior, `WALL_CLEARANCE_M` from every wall,
    in a zone when zones exist; all within `tol` (a point that close to a boundary counts as on
    it). `mount`: `MountArrays` (its mount lines are tested by the callers, which project onto
    them)."""
    if _inside(px, py, mount.outline, tol) == 0:
        return False
    walls = mount.walls
    reach = WALL_CLEARANCE_M - 1e-6 - tol  # a wall mount's offset line is legal, to rounding
    if reach > 0.0:
        for w in range(walls.shape[0]):
            if (
                _distance2(px, py, walls[w, 0], walls[w, 1], walls[w, 2], walls[w, 3])
                < reach * reach
            ):
                return False
    starts = mount.obstacle_starts
    for o in range(starts.shape[0] - 1):
        # An obstacle's edge is a legal mount (a camera on a pillar), its interior is not.
        poly = mount.obstacles[starts[o] : starts[o + 1]]
        if _inside(px, py, poly, tol) == 1:
            return False
    zone_starts = mount.zone_starts
    if zone_starts.shape[0] > 1:
        for z in range(zone_starts.shape[0] - 1):
            poly = mount.zones[zone_starts[z] : zone_starts[z + 1]]
            if _inside(px, py, poly, tol) != 0:
                return True
        return False
    return True


@nb.njit(cache=True)
def _discs_may_be_allowed(points, radii, mount):
    """`allowed_one` per point with its own tolerance (a disc's radius)."""
    m = points.shape[0]
    ok = np.zeros(m, dtype=np.bool_)
    for k in range(m):
        ok[k] = allowed_one(points[k, 0], points[k, 1], mount, radii[k])
    return ok


@nb.njit(cache=True)
def _allowed(points, mount, tol):
    radii = np.full(points.shape[0], tol)
    return _discs_may_be_allowed(points, radii, mount)


@nb.njit(cache=True, parallel=True)
def _allowed_many(points, mount, tol):
    """`_allowed` over both cores, for big point sets (a surface's cells)."""
    m = points.shape[0]
    ok = np.zeros(m, dtype=np.bool_)
    for k in nb.prange(m):
        ok[k] = allowed_one(points[k, 0], points[k, 1], mount, tol)
    return ok


def _stack(polygons) -> tuple[np.ndarray, np.ndarray]:
    arrays = [np.asarray(p, dtype=np.float64).reshape(-1, 2) for p in polygons]
    starts = np.cumsum([0] + [len(a) for a in arrays]).astype(np.int64)
    flat = np.concatenate(arrays) if arrays else np.zeros((0, 2))
    return np.ascontiguousarray(flat), starts


@nb.njit(cache=True)
def project_to_lines(points, lines):
    """Nearest point on any segment (ax, ay, bx, by) for each point, and its distance."""
    m = points.shape[0]
    out = np.empty((m, 2))
    dist = np.empty(m)
    for k in range(m):
        px = points[k, 0]
        py = points[k, 1]
        best = np.inf
        bx_ = px
        by_ = py
        for i in range(lines.shape[0]):
            ax = lines[i, 0]
            ay = lines[i, 1]
            ex = lines[i, 2] - ax
            ey = lines[i, 3] - ay
            den = ex * ex + ey * ey
            t = ((px - ax) * ex + (py - ay) * ey) / den if den > 0 else 0.0
            t = min(1.0, max(0.0, t))
            cx = ax + t * ex
            cy = ay + t * ey
            d = (px - cx) ** 2 + (py - cy) ** 2
            if d < best:
                best = d
                bx_ = cx
                by_ = cy
        out[k, 0] = bx_
        out[k, 1] = by_
        dist[k] = np.sqrt(best)
    return out, dist


@dataclass(frozen=True)
class MountRegion:
    """The scene's legal camera positions as flat arrays for the numba test.

    With `cameras.mount == "walls"` a camera must sit on the outline or on a wall: `lines` holds
    those segments and `project` moves a position onto the nearest of them.
    """

    outline: np.ndarray
    obstacles: np.ndarray
    obstacle_starts: np.ndarray
    zones: np.ndarray
    zone_starts: np.ndarray
    lines: np.ndarray | None = None  # (M, 4) mount segments when mounting on walls
    walls: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))  # (W, 4) every wall

    @property
    def arrays(self) -> MountArrays:
        """The region as the compiled tests take it."""
        lines = self.lines if self.lines is not None else np.zeros((0, 4))
        lines = np.ascontiguousarray(lines, dtype=np.float64)
        return MountArrays(self.outline, self.obstacles, self.obstacle_starts, self.zones,
                           self.zone_starts, lines, self.walls)  # fmt: skip

    def project(self, points: np.ndarray) -> np.ndarray:
        pts = np.ascontiguousarray(np.asarray(points, dtype=np.float64).reshape(-1, 2))
        if self.lines is None:
            return pts
        return project_to_lines(pts, self.lines)[0]

    def near_mount(self, points: np.ndarray, within: float) -> np.ndarray:
        """True for points within `within` metres of a mount line (all points: anywhere)."""
        pts = np.ascontiguousarray(np.asarray(points, dtype=np.float64).reshape(-1, 2))
        if self.lines is None:
            return np.ones(len(pts), dtype=bool)
        return project_to_lines(pts, self.lines)[1] <= within

    def contains(self, points: np.ndarray) -> np.ndarray:
        pts = np.ascontiguousarray(np.asarray(points, dtype=np.float64).reshape(-1, 2))
        test = _allowed_many if len(pts) >= PARALLEL_POINTS else _allowed
        ok = test(pts, self.arrays, BOUNDARY_TOLERANCE_M)
        if self.lines is not None:
            ok &= project_to_lines(pts, self.lines)[1] <= 1e-6  # on the outline or a wall
        return ok


def mount_region(scene: Scene) -> MountRegion:
    obstacles, obstacle_starts = _stack([o.polygon for o in scene.floor.obstacles])
    zones, zone_starts = _stack(scene.cameras.zones)
    if not scene.cameras.zones:
        zone_starts = np.zeros(1, dtype=np.int64)
    outline = np.ascontiguousarray(np.asarray(scene.outline(), dtype=np.float64))
    walls = np.ascontiguousarray(
        np.array([(*w.a, *w.b) for w in scene.floor.walls], dtype=np.float64).reshape(-1, 4)
    )
    lines = None
    if scene.cameras.mount == "walls":
        lines = mount_lines(outline, walls)
    return MountRegion(outline, obstacles, obstacle_starts, zones, zone_starts, lines, walls)


def mount_lines(outline: np.ndarray, walls: np.ndarray) -> np.ndarray:
    """Where wall-mounted cameras sit: each outline edge moved `WALL_CLEARANCE_M` inwards, and
    each wall's two sides, `WALL_CLEARANCE_M` off it (M, 4)."""
    area2 = float(np.sum(outline[:, 0] * np.roll(outline[:, 1], -1)
                         - outline[:, 1] * np.roll(outline[:, 0], -1)))  # fmt: skip
    inward = 1.0 if area2 > 0 else -1.0  # counter-clockwise: the interior is on the left
    edges = np.concatenate([outline, np.roll(outline, -1, axis=0)], axis=1)
    walls = np.asarray(walls, dtype=np.float64).reshape(-1, 4)
    # Outline edges inwards, then each wall's left side and its right side, in that order.
    segments = np.concatenate([edges, np.repeat(walls, 2, axis=0)])
    side = np.concatenate([np.full(len(edges), inward), np.tile([1.0, -1.0], len(walls))])
    return _offset(segments, side * WALL_CLEARANCE_M)


def _offset(segments: np.ndarray, distance: np.ndarray) -> np.ndarray:
    """Segments (M, 4) each moved its `distance` to its left (negative: right); segments with
    no length are dropped. Vectorised: a 500-wall floor's lines were 0.4 s as a Python loop."""
    d = segments[:, 2:] - segments[:, :2]
    length = np.hypot(d[:, 0], d[:, 1])
    keep = length > 0.0
    d, length, segments, distance = d[keep], length[keep], segments[keep], distance[keep]
    left = np.stack([-d[:, 1], d[:, 0]], axis=1) / length[:, None] * distance[:, None]
    return np.ascontiguousarray(np.concatenate([segments[:, :2] + left, segments[:, 2:] + left],
                                               axis=1).reshape(-1, 4))  # fmt: skip


def boxes_may_be_allowed(
    region: MountRegion, xs: np.ndarray, ys: np.ndarray, radii: np.ndarray
) -> np.ndarray:
    """False only where the whole disc (centre, radius) is certainly not a legal position: its
    centre is farther than the radius from every legal point (outside the outline, deep in an
    obstacle or, mounting on walls, away from every mount line). Conservative by design: the
    branch and bound over positions only drops what it may."""
    pts = np.ascontiguousarray(np.stack([xs, ys], axis=1), dtype=np.float64)
    r = np.ascontiguousarray(radii, dtype=np.float64)
    ok = _discs_may_be_allowed(pts, r, region.arrays)
    if region.lines is not None:
        ok &= project_to_lines(pts, region.lines)[1] <= r
    return ok


def allowed_positions(scene: Scene, points: np.ndarray) -> np.ndarray:
    """True where a camera may be mounted (DESIGN.md: cameras.mount 'anywhere', zones)."""
    return mount_region(scene).contains(points)


def points_in_polygon(points: np.ndarray, polygon) -> np.ndarray:
    """Inside-or-on-boundary test of (M, 2) points against one polygon."""
    pts = np.ascontiguousarray(np.asarray(points, dtype=np.float64).reshape(-1, 2))
    poly = np.ascontiguousarray(np.asarray(polygon, dtype=np.float64).reshape(-1, 2))
    empty = np.zeros((0, 2))
    none = np.zeros(1, dtype=np.int64)
    only = MountArrays(poly, empty, none, empty, none, np.zeros((0, 4)), np.zeros((0, 4)))
    return _allowed(pts, only, BOUNDARY_TOLERANCE_M)


def bounding_box(scene: Scene) -> tuple[float, float, float, float]:
    outline = np.asarray(scene.outline(), dtype=np.float64)
    return (
        float(outline[:, 0].min()),
        float(outline[:, 1].min()),
        float(outline[:, 0].max()),
        float(outline[:, 1].max()),
    )


class NoMountPosition(ValueError):
    """The scene leaves no legal camera position (the message names the fields to change)."""


LEGAL_GRID = 64  # candidates per side of the bounding box (polygon corners catch small zones)


def legal_points(scene: Scene, region: MountRegion | None = None) -> np.ndarray:
    """Legal camera positions spread over the mount region: a grid over the floor, every
    polygon's corners nudged inward and its centroid (so a zone smaller than the grid's cells
    is found), and points along every mount line. (M, 2); M = 0: no legal position at all."""
    region = region or mount_region(scene)
    x0, y0, x1, y1 = bounding_box(scene)
    gx, gy = np.meshgrid(np.linspace(x0, x1, LEGAL_GRID), np.linspace(y0, y1, LEGAL_GRID))
    parts = [np.stack([gx.ravel(), gy.ravel()], axis=1)]
    polygons = [scene.outline(), *scene.cameras.zones, *(o.polygon for o in scene.floor.obstacles)]
    for poly in polygons:
        p = np.asarray(poly, dtype=np.float64)
        centre = p.mean(axis=0)
        parts += [centre[None], p + 1e-3 * (centre - p), p + 0.25 * (centre - p)]
        # Midpoints of the edges, nudged inward, for slivers whose corners are all sharp.
        mid = 0.5 * (p + np.roll(p, -1, axis=0))
        parts.append(mid + 1e-3 * (centre - mid))
    if region.lines is not None:
        t = np.linspace(0.0, 1.0, 33)[:, None]
        for a_x, a_y, b_x, b_y in region.lines:
            parts.append(np.hstack([a_x + t * (b_x - a_x), a_y + t * (b_y - a_y)]))
    points = region.project(np.vstack(parts))
    return points[region.contains(points)]


def no_mount_position_message(scene: Scene) -> str:
    rules = ["floor.outline"]
    if scene.cameras.zones:
        rules.append("cameras.zones")
    if scene.floor.obstacles:
        rules.append("floor.obstacles")
    if scene.cameras.mount == "walls":
        rules.append('cameras.mount "walls" (the outline\'s edges and floor.walls)')
    return (
        f"no legal camera position: {', '.join(rules)} leave no place to mount a camera "
        "(make a zone overlap the floor, or shrink an obstacle)"
    )
