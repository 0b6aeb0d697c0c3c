"""Line of sight: which part of a walk a camera at a position sees past the walls and obstacles.

The model (docs/occlusion.md): a point of a walk is visible from a camera when the straight line
from the camera's centre C = (x, y, h) to the person's aim point P = (p, a) there passes over or
beside every blocker. A wall (segment A-B, top hw) blocks the line when the line crosses it,
seen from above, at a height below hw. An obstacle (a prism) blocks as its edges do, as walls of
its height, and hides outright the part of a walk inside it when the aim height is below its
top. Transparent blockers (glazing) block nothing. The outline is the floor's extent, not a
wall: exterior walls that should block are drawn as walls.

The visible share of a walk is the visible fraction of its length, computed exactly as
intervals of its parameter t in [0, 1], never by sampling:

- Seen from C, the aim points that wall W hides form a convex region. With the homothety
  P = C + s (X - C), X on W's line, the sight line from P crosses W at the fraction 1/s of the
  way from C, at height a + (h - a)(1 - 1/s). The crossing is below hw for s in [s_lo, s_hi]:
  a full-height wall (or hw >= max(h, a)) hides s >= 1, everything behind it; a low wall under
  a higher camera (a < hw < h) hides 1 <= s < 1 / (1 - k), k = (hw - a) / (h - a): a band just
  behind it; a wall above a low camera (h < hw < a) hides s > 1 / (1 - k'),
  k' = (a - hw) / (a - h). With the wedge between C's rays through A and B that is at most
  four half-planes, each linear in the walk's t: a Liang-Barsky clip gives W's hidden
  interval.
- The share is 1 minus the length of the union of the walls' intervals and the walk's parts
  inside tall obstacles.

Scenes without (opaque) blockers never reach this module's arithmetic: the kernels use the
weights as they are, bit for bit as before walls blocked anything.
"""

from __future__ import annotations

from typing import NamedTuple

import numba as nb
import numpy as np

from vantage.core.model.scene import Scene

FULL_HEIGHT = np.inf  # a wall's top when it has no height: it blocks every crossing line
EDGE_ON = 1e-12  # |cross| below this (relative): the camera on a wall's line sees it edge-on
# Columns of `Sight.walls`.
AX, AY, BX, BY, TOP = range(5)


class Sight(NamedTuple):
    """The opaque blockers as the compiled code takes them.

    `walls` (M, 5): ax, ay, bx, by, top (inf: full height): the walls and every obstacle edge.
    `inside_starts` (N + 1,) and `inside` (K, 2): per walk, the t-intervals that lie inside an
    obstacle taller than the aim height (hidden from everywhere); rows inside_starts[j] ..
    inside_starts[j + 1] - 1 belong to walk j.
    """

    walls: np.ndarray
    inside_starts: np.ndarray
    inside: np.ndarray
    # A uniform grid of square bins over the walls (`vantage.core.floorplan.visibility`): bin
    # (i, j) covers [x0 + i cell, x0 + (i + 1) cell) x [y0 + j cell, ...) and lists the walls
    # bin_walls[bin_starts[b] : bin_starts[b + 1]], b = i * grid_ny + j, that touch it.
    grid_x0: float
    grid_y0: float
    grid_cell: float
    grid_nx: int
    grid_ny: int
    bin_starts: np.ndarray
    bin_walls: np.ndarray
    reach_box: np.ndarray  # (4,) x0, y0, x1, y1 of the walks: nothing farther matters


def no_sight(walk_count: int = 0) -> Sight:
    """A floor where nothing blocks the view."""
    starts = np.zeros(walk_count + 1, dtype=np.int64)
    return _with_grid(np.zeros((0, 5)), starts, np.zeros((0, 2)), np.zeros(4))


WALLS_PER_BIN = 4.0  # the grid's bins hold about this many walls each on an even floor


def _with_grid(
    walls: np.ndarray, inside_starts: np.ndarray, inside: np.ndarray, reach: np.ndarray
) -> Sight:
    """The Sight of these blockers with its grid of bins."""
    if len(walls) == 0:
        empty = np.zeros(0, dtype=np.int64)
        return Sight(walls, inside_starts, inside, 0.0, 0.0, 1.0, 0, 0, np.zeros(1, np.int64),
                     empty, reach)  # fmt: skip
    lo = np.minimum(walls[:, [AX, AY]], walls[:, [BX, BY]]).min(axis=0)
    hi = np.maximum(walls[:, [AX, AY]], walls[:, [BX, BY]]).max(axis=0)
    span = np.maximum(hi - lo, 1e-6)
    cell = max(0.25, float(np.sqrt(span[0] * span[1] * WALLS_PER_BIN / len(walls))))
    nx = max(1, int(np.ceil(span[0] / cell)))
    ny = max(1, int(np.ceil(span[1] / cell)))
    lists: list[list[int]] = [[] for _ in range(nx * ny)]
    for w, (ax, ay, bx, by, _) in enumerate(walls):
        for i, j in _bins_of_segment(ax, ay, bx, by, lo[0], lo[1], cell, nx, ny):
            lists[i * ny + j].append(w)
    starts = np.cumsum([0] + [len(b) for b in lists]).astype(np.int64)
    flat = np.array([w for b in lists for w in b], dtype=np.int64)
    return Sight(walls, inside_starts, inside, float(lo[0]), float(lo[1]), cell, nx, ny, starts,
                 flat, reach)  # fmt: skip


def _bins_of_segment(ax, ay, bx, by, x0, y0, cell, nx, ny):
    """The bins a segment touches: those of its bounding box that it meets (Liang-Barsky)."""
    i0 = min(nx - 1, max(0, int((min(ax, bx) - x0) // cell)))
    i1 = min(nx - 1, max(0, int((max(ax, bx) - x0) // cell)))
    j0 = min(ny - 1, max(0, int((min(ay, by) - y0) // cell)))
    j1 = min(ny - 1, max(0, int((max(ay, by) - y0) // cell)))
    dx, dy = bx - ax, by - ay
    out = []
    for i in range(i0, i1 + 1):
        for j in range(j0, j1 + 1):
            lo, hi = 0.0, 1.0
            pad = 1e-9 * cell
            for p, q in (
                (-dx, ax - (x0 + i * cell) + pad),
                (dx, x0 + (i + 1) * cell - ax + pad),
                (-dy, ay - (y0 + j * cell) + pad),
                (dy, y0 + (j + 1) * cell - ay + pad),
            ):
                if p == 0.0:
                    if q < 0.0:
                        hi = -1.0
                    continue
                t = q / p
                if p < 0.0:
                    lo = max(lo, t)
                else:
                    hi = min(hi, t)
            if lo <= hi:
                out.append((i, j))
    return out


_CACHE: dict[int, tuple[Scene, Sight]] = {}
_CACHE_SIZE = 8


def sight_of(scene: Scene) -> Sight:
    """The scene's opaque walls and obstacles in `Sight`'s layout (cached per scene object:
    scenes are immutable, and one optimisation asks for the same scene's many times)."""
    hit = _CACHE.get(id(scene))
    if hit is not None and hit[0] is scene:
        return hit[1]
    sight = _build_sight(scene)
    if len(_CACHE) >= _CACHE_SIZE:
        _CACHE.pop(next(iter(_CACHE)))
    _CACHE[id(scene)] = (scene, sight)
    return sight


def _build_sight(scene: Scene) -> Sight:
    rows: list[tuple[float, float, float, float, float]] = []
    for wall in scene.floor.walls:
        if wall.transparent or wall.a == wall.b:
            continue
        top = FULL_HEIGHT if wall.height_m is None else float(wall.height_m)
        rows.append((float(wall.a[0]), float(wall.a[1]), float(wall.b[0]), float(wall.b[1]), top))
    tall: list[np.ndarray] = []
    for obstacle in scene.floor.obstacles:
        if obstacle.transparent:
            continue
        top = FULL_HEIGHT if obstacle.height_m is None else float(obstacle.height_m)
        poly = np.asarray(obstacle.polygon, dtype=np.float64).reshape(-1, 2)
        for i in range(len(poly)):
            a, b = poly[i], poly[(i + 1) % len(poly)]
            if not np.array_equal(a, b):
                rows.append((float(a[0]), float(a[1]), float(b[0]), float(b[1]), top))
        if top > scene.subject.aim_height_m:
            tall.append(poly)
    walls = np.ascontiguousarray(_joined(np.array(rows, dtype=np.float64).reshape(-1, 5)))
    starts = [0]
    inside: list[tuple[float, float]] = []
    boxes = [(poly.min(axis=0), poly.max(axis=0)) for poly in tall]
    for walk in scene.walks:
        lo = np.minimum(walk.start, walk.end)
        hi = np.maximum(walk.start, walk.end)
        for poly, (p_lo, p_hi) in zip(tall, boxes, strict=True):
            if np.all(lo <= p_hi) and np.all(p_lo <= hi):  # only where the boxes meet
                inside.extend(_inside_intervals(walk.start, walk.end, poly))
        starts.append(len(inside))
    ends = np.array([p for w in scene.walks for p in (w.start, w.end)], dtype=np.float64)
    reach = np.concatenate([ends.min(axis=0), ends.max(axis=0)]) if len(ends) else np.zeros(4)
    return _with_grid(
        walls,
        np.asarray(starts, dtype=np.int64),
        np.ascontiguousarray(np.asarray(inside, dtype=np.float64).reshape(-1, 2)),
        np.ascontiguousarray(reach, dtype=np.float64),
    )


JOIN_TOLERANCE_M = 1e-9


def _joined(walls: np.ndarray) -> np.ndarray:
    """Collinear pieces of one wall that touch or overlap, with the same top, joined into one
    segment: they block exactly what the joined wall blocks, and a CAD floor plan splits walls
    into many pieces (the benchmark floor: 495 pieces, 153 walls)."""
    if len(walls) < 2:
        return walls
    d = walls[:, [BX, BY]] - walls[:, [AX, AY]]
    length = np.hypot(d[:, 0], d[:, 1])
    keep = length > 0
    walls, d, length = walls[keep], d[keep], length[keep]
    u = d / length[:, None]
    flip = (u[:, 0] < -1e-12) | ((np.abs(u[:, 0]) <= 1e-12) & (u[:, 1] < 0))
    u[flip] *= -1.0
    normal = np.stack([-u[:, 1], u[:, 0]], axis=1)
    offset = (normal * walls[:, [AX, AY]]).sum(axis=1)
    groups: dict[tuple[float, float, float, float], list[int]] = {}
    for i in range(len(walls)):
        key = (round(float(u[i, 0]), 9), round(float(u[i, 1]), 9), round(float(offset[i]), 6),
               float(walls[i, TOP]))  # fmt: skip
        groups.setdefault(key, []).append(i)
    out = []
    for members in groups.values():
        i0 = members[0]
        axis = u[i0]
        spans = []
        for i in members:
            t0 = float(axis @ walls[i, [AX, AY]])
            t1 = float(axis @ walls[i, [BX, BY]])
            spans.append((min(t0, t1), max(t0, t1), i))
        spans.sort()
        cur_lo, cur_hi, first = spans[0]
        for lo, hi, i in spans[1:]:
            if lo <= cur_hi + JOIN_TOLERANCE_M:
                cur_hi = max(cur_hi, hi)
            else:
                out.append(_segment_on(walls[first], axis, normal[i0], offset[i0], cur_lo, cur_hi))
                cur_lo, cur_hi, first = lo, hi, i
        out.append(_segment_on(walls[first], axis, normal[i0], offset[i0], cur_lo, cur_hi))
    return np.array(out, dtype=np.float64).reshape(-1, 5)


def _segment_on(wall, axis, normal, offset, lo, hi):
    base = normal * offset
    a = base + axis * lo
    b = base + axis * hi
    return (float(a[0]), float(a[1]), float(b[0]), float(b[1]), float(wall[TOP]))


def _inside_intervals(start, end, poly: np.ndarray) -> list[tuple[float, float]]:
    """The t-intervals of the segment start-end inside a simple polygon (even-odd crossings)."""
    s = np.asarray(start, dtype=np.float64)
    d = np.asarray(end, dtype=np.float64) - s
    ts = [0.0, 1.0]
    n = len(poly)
    for i in range(n):
        a, b = poly[i], poly[(i + 1) % n]
        e = b - a
        den = d[0] * e[1] - d[1] * e[0]
        if abs(den) < 1e-15:
            continue
        w = a - s
        t = (w[0] * e[1] - w[1] * e[0]) / den
        u = (w[0] * d[1] - w[1] * d[0]) / den
        if 0.0 < t < 1.0 and 0.0 <= u <= 1.0:
            ts.append(float(t))
    ts = sorted(set(ts))
    out: list[tuple[float, float]] = []
    for t0, t1 in zip(ts[:-1], ts[1:], strict=True):
        mid = s + 0.5 * (t0 + t1) * d
        if _point_in_polygon(mid, poly):
            if out and abs(out[-1][1] - t0) < 1e-15:
                out[-1] = (out[-1][0], t1)
            else:
                out.append((t0, t1))
    return out


def _point_in_polygon(p: np.ndarray, poly: np.ndarray) -> bool:
    inside = False
    n = len(poly)
    for i in range(n):
        a, b = poly[i], poly[(i + 1) % n]
        if (a[1] > p[1]) != (b[1] > p[1]):
            x = a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1])
            if p[0] < x:
                inside = not inside
    return inside


@nb.njit(cache=True, inline="always")
def blocking_range(top, h, aim_h):
    """(s_lo, s_hi) of the homothety ratios a wall of this top hides (module doc); s_lo > s_hi:
    it hides nothing from a camera at height h."""
    hi = h if h > aim_h else aim_h
    lo = h if h < aim_h else aim_h
    if top >= hi:
        return 1.0, np.inf
    if top <= lo:
        return 1.0, 0.0
    if h > aim_h:
        k = (top - aim_h) / (h - aim_h)
        return 1.0, 1.0 / (1.0 - k)
    k = (aim_h - top) / (aim_h - h)
    return 1.0 / (1.0 - k), np.inf


@nb.njit(cache=True, inline="always")
def clip_interval(alpha, beta, lo, hi):
    """Liang-Barsky step: [lo, hi] intersected with {t : alpha + beta t >= 0} (hi = -1: empty
    because alpha < 0 with beta = 0). Shared with the horizon's clipping in `visibility`."""
    if beta > 0.0:
        t = -alpha / beta
        lo = t if t > lo else lo
    elif beta < 0.0:
        t = -alpha / beta
        hi = t if t < hi else hi
    elif alpha < 0.0:
        hi = -1.0
    return lo, hi


@nb.njit(cache=True)
def wall_hidden_interval(ax, ay, bx, by, s_lo, s_hi, sx, sy, dx, dy):
    """(lo, hi) of the walk points S + t D hidden by the wall A-B, all relative to the camera
    (C at the origin), for the homothety range [s_lo, s_hi]; lo >= hi: none."""
    cross = ax * by - ay * bx
    scale = abs(ax) + abs(ay) + abs(bx) + abs(by)
    if abs(cross) <= EDGE_ON * scale * scale or s_lo > s_hi:
        return 0.0, -1.0  # edge-on (the camera on the wall's line) or too low to block
    if cross < 0.0:
        ax, ay, bx, by = bx, by, ax, ay
        cross = -cross
    lo = 0.0
    hi = 1.0
    # Inside the wedge: cross(A, P) >= 0 and cross(P, B) >= 0, P = S + t D.
    lo, hi = clip_interval(ax * sy - ay * sx, ax * dy - ay * dx, lo, hi)
    lo, hi = clip_interval(sx * by - sy * bx, dx * by - dy * bx, lo, hi)
    # P = s X with X on the wall's line: s = n . P / n . A for n normal to B - A; with
    # n = (by - ay, ax - bx), n . A = n . B = cross(A, B) > 0.
    nx = by - ay
    ny = ax - bx
    inv = 1.0 / cross
    s0 = (nx * sx + ny * sy) * inv
    s1 = (nx * dx + ny * dy) * inv
    lo, hi = clip_interval(s0 - s_lo, s1, lo, hi)
    if s_hi < np.inf:
        lo, hi = clip_interval(s_hi - s0, -s1, lo, hi)
    return lo, hi


@nb.njit(cache=True)
def union_length(buf, count):
    """Length of the union of intervals buf[:count] (rows lo, hi), sorting them in place."""
    for i in range(1, count):  # insertion sort by lo: counts are small
        lo = buf[i, 0]
        hi = buf[i, 1]
        k = i - 1
        while k >= 0 and buf[k, 0] > lo:
            buf[k + 1, 0] = buf[k, 0]
            buf[k + 1, 1] = buf[k, 1]
            k -= 1
        buf[k + 1, 0] = lo
        buf[k + 1, 1] = hi
    total = 0.0
    cur_lo = -1.0
    cur_hi = -1.0
    for i in range(count):
        lo = buf[i, 0]
        hi = buf[i, 1]
        if lo > cur_hi:
            total += cur_hi - cur_lo
            cur_lo = lo
            cur_hi = hi
        elif hi > cur_hi:
            cur_hi = hi
    return total + (cur_hi - cur_lo)


@nb.njit(cache=True)
def visible_share(sight, sx, sy, ex, ey, j, x, y, h, aim_h, buf):
    """Walk j's (from (sx, sy) to (ex, ey)) visible share from a camera at (x, y, h).

    `buf`: scratch of at least walls + inside intervals rows, 2 columns."""
    walls = sight.walls
    count = 0
    for k in range(sight.inside_starts[j], sight.inside_starts[j + 1]):
        buf[count, 0] = sight.inside[k, 0]
        buf[count, 1] = sight.inside[k, 1]
        count += 1
    px = sx - x
    py = sy - y
    dx = ex - sx
    dy = ey - sy
    for w in range(walls.shape[0]):
        s_lo, s_hi = blocking_range(walls[w, TOP], h, aim_h)
        lo, hi = wall_hidden_interval(walls[w, AX] - x, walls[w, AY] - y, walls[w, BX] - x,
                                      walls[w, BY] - y, s_lo, s_hi, px, py, dx, dy)  # fmt: skip
        if hi > lo:
            buf[count, 0] = lo
            buf[count, 1] = hi
            count += 1
    if count == 0:
        return 1.0
    hidden = union_length(buf, count)
    return 1.0 - hidden if hidden < 1.0 else 0.0


@nb.njit(cache=True)
def box_share_bound(sight, sx, sy, ex, ey, j, x, y, half, h, aim_h, buf):
    """An upper bound of walk j's visible share over the square (x, y) +- half at height h.

    Seen from a fixed aim point, the camera positions a wall hides it from form a convex
    region; so a point hidden by a wall from the square's four corners is hidden by that wall
    from the whole square. The union over walls of those points (and the walk's parts inside
    tall obstacles) is hidden from every position of the square: 1 minus its length bounds the
    share there. Hiding by several walls together is not counted, so the bound is loose where
    a square straddles a shadow's edge; it tends to the exact share as the square shrinks."""
    walls = sight.walls
    count = 0
    for k in range(sight.inside_starts[j], sight.inside_starts[j + 1]):
        buf[count, 0] = sight.inside[k, 0]
        buf[count, 1] = sight.inside[k, 1]
        count += 1
    dx = ex - sx
    dy = ey - sy
    for w in range(walls.shape[0]):
        s_lo, s_hi = blocking_range(walls[w, TOP], h, aim_h)
        if s_lo > s_hi:
            continue
        lo = 0.0
        hi = 1.0
        for corner in range(4):
            cx = x + (half if corner & 1 else -half)
            cy = y + (half if corner & 2 else -half)
            c_lo, c_hi = wall_hidden_interval(walls[w, AX] - cx, walls[w, AY] - cy,
                                              walls[w, BX] - cx, walls[w, BY] - cy, s_lo, s_hi,
                                              sx - cx, sy - cy, dx, dy)  # fmt: skip
            lo = c_lo if c_lo > lo else lo
            hi = c_hi if c_hi < hi else hi
            if hi <= lo:
                break
        if hi > lo:
            buf[count, 0] = lo
            buf[count, 1] = hi
            count += 1
    if count == 0:
        return 1.0
    hidden = union_length(buf, count)
    return 1.0 - hidden if hidden < 1.0 else 0.0


def has_blockers(sight: Sight) -> bool:
    return bool(sight.walls.shape[0] or sight.inside.shape[0])


__all__ = [
    "AX",
    "AY",
    "BX",
    "BY",
    "TOP",
    "FULL_HEIGHT",
    "Sight",
    "blocking_range",
    "box_share_bound",
    "clip_interval",
    "has_blockers",
    "no_sight",
    "sight_of",
    "union_length",
    "visible_share",
    "wall_hidden_interval",
]
