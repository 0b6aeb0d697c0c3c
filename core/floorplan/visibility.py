"""Every walk's visible share from one camera position, fast: the visibility polygon by rings.

`line_of_sight.visible_share` clips a walk against every wall: exact, and the reference here,
but (walls x walks) per position, 8 ms a position on the benchmark's 500 walls and 200 walks.
A surface needs 16 000 positions. Here the walls that block every line crossing them (full
height for this camera: top >= max(camera, aim height)) are merged into the *horizon*, the
visibility polygon around the camera, built from the near walls outwards:

1. The horizon is a partition of directions (pseudo-angle keys in [0, 4), as
   `vantage.core.kernels.best_yaw` uses) into intervals, each open or bounded by its nearest
   wall so far, with the farthest distance that wall reaches in the interval.
2. Walls come from a uniform grid of bins, visited in rings around the camera's bin. A bin is
   read only if some direction it covers is still open, or bounded farther than the bin's
   nearest point; the rings stop once the whole horizon is bounded nearer than the next ring.
   In a building this reads the camera's room, and what it sees through doors, not the floor.
3. A wall is merged only if it is in front of the horizon somewhere: within each interval it
   overlaps, the nearer of it and the interval's wall owns the directions (two lines swap at
   most once inside an interval: at their crossing).
4. Each walk is then clipped against the few intervals its directions span: a point is hidden
   where it lies beyond the interval's wall. Walls that hide only part of a line (a low wall,
   a high one above a low camera) are collected on the way when they stand in front of the
   horizon and clipped as in `line_of_sight`; the union of all pieces gives the share.

Exact (the same intervals as the reference, to rounding); tested against it on random floors.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from vantage.core.floorplan.line_of_sight import (
    AX,
    AY,
    BX,
    BY,
    TOP,
    Sight,
    blocking_range,
    clip_interval,
    has_blockers,
    sight_of,
    union_length,
    visible_share,
    wall_hidden_interval,
)
from vantage.core.model.scene import Scene

FEW_WALLS = 12  # up to this many walls, clipping every walk against every wall is faster

KEY_TURN = 4.0  # keys run over [0, 4): a whole turn
RELATIVE_TIE = 1e-12  # relative distance difference treated as a tie (walls meeting at a corner)


@nb.njit(cache=True, inline="always")
def key_of(x, y):
    """Pseudo-angle in [0, 4), monotone in atan2(y, x) taken in [0, 2 pi)."""
    a = abs(x) + abs(y)
    if a == 0.0:
        return 0.0
    if y >= 0.0:
        return y / a if x >= 0.0 else 1.0 - x / a
    return 2.0 - y / a if x < 0.0 else 3.0 + x / a


@nb.njit(cache=True, inline="always")
def direction_of(k):
    """A direction (not unit) whose key is k."""
    if k <= 1.0:
        return 1.0 - k, k
    if k <= 2.0:
        return 1.0 - k, 2.0 - k
    if k <= 3.0:
        return k - 3.0, 2.0 - k
    return k - 3.0, k - 4.0


@nb.njit(cache=True)
def visibility_work(walls, walks):
    """Per-thread scratch for `horizon_shares` on a floor of `walls` walls and `walks` walks."""
    cap = 6 * walls + 8
    return (
        np.empty(cap + 1),  # 0 horizon keys
        np.empty(cap, dtype=np.int64),  # 1 horizon owners (-1: open)
        np.empty(cap),  # 2 horizon farthest distance per interval
        np.empty(cap + 1),  # 3-5: the next partition, built while merging
        np.empty(cap, dtype=np.int64),
        np.empty(cap),
        np.zeros(walls, dtype=np.int64),  # 6 visit stamps per wall
        np.zeros(1, dtype=np.int64),  # 7 the current stamp
        np.empty(walls, dtype=np.int64),  # 8 partial walls in front of the horizon
        np.empty((walls, 3)),  # 9 per wall: normal x, y and n . A (its line, camera at 0)
        np.empty((walls + walks + 8, 2)),  # 10 interval scratch for unions
        np.empty(walls, dtype=np.int64),  # 11 this ring's walls, nearest first
        np.empty(walls),  # 12 their distances
    )


@nb.njit(cache=True, inline="always")
def _line_t(line, w, ux, uy):
    """Along direction u from the camera, the parameter t where wall w's line is met (t u)."""
    den = line[w, 0] * ux + line[w, 1] * uy
    return line[w, 2] / den if den > 0.0 else np.inf


@nb.njit(cache=True, inline="always")
def _far(line, owner, lo, hi, cap):
    """The farthest distance of `owner`'s line over keys [lo, hi] (a line's distance within a
    wedge under half a turn is largest at one of its edges); `cap` when open (nothing that
    matters lies farther than the walks)."""
    if owner < 0:
        return cap
    ux, uy = direction_of(lo)
    vx, vy = direction_of(hi)
    a = _line_t(line, owner, ux, uy) * math.sqrt(ux * ux + uy * uy)
    b = _line_t(line, owner, vx, vy) * math.sqrt(vx * vx + vy * vy)
    return a if a > b else b


@nb.njit(cache=True)
def _crossing_key(line, w, e, lo, hi):
    """The key where the lines of walls w and e meet, clamped into [lo, hi]."""
    det = line[w, 0] * line[e, 1] - line[w, 1] * line[e, 0]
    if det == 0.0:
        return 0.5 * (lo + hi)
    px = (line[w, 2] * line[e, 1] - line[w, 1] * line[e, 2]) / det
    py = (line[w, 0] * line[e, 2] - line[w, 2] * line[e, 0]) / det
    k = key_of(px, py)
    return min(max(k, lo), hi)


@nb.njit(cache=True, inline="always")
def _emit(keys, owners, far, m, lo, hi, owner, d):
    """Append interval [lo, hi] owned by `owner`, reaching at most d, to the partition being
    built (merged into the previous one when that has the same owner); returns the count."""
    if hi <= lo:
        return m
    if m > 0 and owners[m - 1] == owner:
        keys[m] = hi
        if d > far[m - 1]:
            far[m - 1] = d
        return m
    keys[m] = lo
    keys[m + 1] = hi
    owners[m] = owner
    far[m] = d
    return m + 1


@nb.njit(cache=True, inline="always")
def _first_at(hk, m, k):
    """Index of the interval holding key k (binary search)."""
    lo = 0
    hi = m - 1
    while lo < hi:
        mid = (lo + hi + 1) // 2
        if hk[mid] <= k:
            lo = mid
        else:
            hi = mid - 1
    return lo


@nb.njit(cache=True)
def _merge(hk, hw, hd, nk, nw, nd, m, line, w, klo, khi, cap):
    """Merge wall w over keys [klo, khi] (no wrap) into the horizon of m intervals; returns the
    new count, or -1 when the buffers are full (the caller then uses the reference).

    Only the overlapped intervals are rebuilt (into nk, nw, nd), then spliced back."""
    i0 = _first_at(hk, m, klo)
    i1 = i0
    while i1 < m and hk[i1] < khi:
        i1 += 1  # intervals i0 .. i1-1 overlap the wall
    if i1 == i0:
        return m
    if m + 2 * (i1 - i0) + 4 >= hw.shape[0]:
        return -1
    out = 0
    for i in range(i0, i1):
        a = hk[i]
        b = hk[i + 1]
        owner = hw[i]
        lo = a if a > klo else klo
        hi = b if b < khi else khi
        if lo > a:
            out = _emit(nk, nw, nd, out, a, lo, owner, _far(line, owner, a, lo, cap))
        if owner < 0:
            out = _emit(nk, nw, nd, out, lo, hi, w, _far(line, w, lo, hi, cap))
        else:
            ux, uy = direction_of(lo)
            vx, vy = direction_of(hi)
            s_lo = _line_t(line, owner, ux, uy)
            s_hi = _line_t(line, owner, vx, vy)
            d_lo = _line_t(line, w, ux, uy) - s_lo
            d_hi = _line_t(line, w, vx, vy) - s_hi
            tie_lo = abs(d_lo) <= RELATIVE_TIE * s_lo
            tie_hi = abs(d_hi) <= RELATIVE_TIE * s_hi
            if (tie_lo or d_lo > 0.0) and (tie_hi or d_hi > 0.0):
                # Behind (or along) the interval's wall: it keeps the directions.
                d = hd[i] if (lo == a and hi == b) else _far(line, owner, lo, hi, cap)
                out = _emit(nk, nw, nd, out, lo, hi, owner, d)
            elif (tie_lo or d_lo < 0.0) and (tie_hi or d_hi < 0.0):
                out = _emit(nk, nw, nd, out, lo, hi, w, _far(line, w, lo, hi, cap))
            else:
                kc = _crossing_key(line, w, owner, lo, hi)
                first = w if d_lo < 0.0 else owner
                second = owner if d_lo < 0.0 else w
                out = _emit(nk, nw, nd, out, lo, kc, first, _far(line, first, lo, kc, cap))
                out = _emit(nk, nw, nd, out, kc, hi, second, _far(line, second, kc, hi, cap))
        if hi < b:
            out = _emit(nk, nw, nd, out, hi, b, owner, _far(line, owner, hi, b, cap))
    # Splice: the new pieces replace intervals i0 .. i1-1 (their ends stay where they were).
    shift = out - (i1 - i0)
    if shift > 0:
        for i in range(m - 1, i1 - 1, -1):
            hk[i + 1 + shift] = hk[i + 1]
            hw[i + shift] = hw[i]
            hd[i + shift] = hd[i]
    elif shift < 0:
        for i in range(i1, m):
            hk[i + 1 + shift] = hk[i + 1]
            hw[i + shift] = hw[i]
            hd[i + shift] = hd[i]
    for i in range(out):
        hk[i0 + i] = nk[i]
        hw[i0 + i] = nw[i]
        hd[i0 + i] = nd[i]
    hk[i0 + out] = nk[out]
    return m + shift


@nb.njit(cache=True, inline="always")
def _in_front(hk, hd, m, klo, khi, near):
    """Whether some direction in [klo, khi] (no wrap) is bounded farther than `near`."""
    i = _first_at(hk, m, klo)
    while i < m and hk[i] < khi:
        if hd[i] > near:
            return True
        i += 1
    return False


@nb.njit(cache=True, inline="always")
def _span_in_front(hk, hd, m, klo, khi, near):
    if klo <= khi:
        return _in_front(hk, hd, m, klo, khi, near)
    return _in_front(hk, hd, m, klo, KEY_TURN, near) or _in_front(hk, hd, m, 0.0, khi, near)


@nb.njit(cache=True, inline="always")
def _segment_distance(ax, ay, bx, by):
    ex = bx - ax
    ey = by - ay
    den = ex * ex + ey * ey
    t = -(ax * ex + ay * ey) / den if den > 0.0 else 0.0
    t = min(1.0, max(0.0, t))
    px = ax + t * ex
    py = ay + t * ey
    return math.sqrt(px * px + py * py)


@nb.njit(cache=True, inline="always")
def _bin_span(x0, y0, g):
    """(klo, khi, near): the directions of the bin [x0, x0 + g] x [y0, y0 + g] (camera at the
    origin) and its nearest point's distance; all directions for a bin holding the camera."""
    x1 = x0 + g
    y1 = y0 + g
    if x0 <= 0.0 <= x1 and y0 <= 0.0 <= y1:
        return 0.0, KEY_TURN, 0.0
    dx = x0 if x0 > 0.0 else (-x1 if x1 < 0.0 else 0.0)
    dy = y0 if y0 > 0.0 else (-y1 if y1 < 0.0 else 0.0)
    near = math.sqrt(dx * dx + dy * dy)
    kc = key_of(0.5 * (x0 + x1), 0.5 * (y0 + y1))
    lo = 0.0
    hi = 0.0
    for corner in range(4):
        cx = x1 if corner & 1 else x0
        cy = y1 if corner & 2 else y0
        rel = key_of(cx, cy) - kc
        rel = rel - KEY_TURN if rel > 2.0 else (rel + KEY_TURN if rel < -2.0 else rel)
        lo = rel if rel < lo else lo
        hi = rel if rel > hi else hi
    klo = kc + lo
    khi = kc + hi
    klo = klo + KEY_TURN if klo < 0.0 else klo
    khi = khi - KEY_TURN if khi >= KEY_TURN else khi
    return klo, khi, near


@nb.njit(cache=True)
def build_horizon(sight, work, x, y, h, aim_h, cap):
    """The horizon around a camera at (x, y, h) and the partial walls in front of it, to the
    distance `cap` (no walk point lies farther). Returns (intervals, partial walls), intervals
    -1 when a buffer overflowed (the caller then uses the reference)."""
    hk, hw, hd, nk, nw, nd, seen, stamp_box, partial, line = work[:10]
    ring_walls, ring_near = work[11], work[12]
    walls = sight.walls
    hk[0] = 0.0
    hk[1] = KEY_TURN
    hw[0] = -1
    hd[0] = cap
    m = 1
    n_partial = 0
    stamp_box[0] += 1
    stamp = stamp_box[0]
    g = sight.grid_cell
    nx = sight.grid_nx
    ny = sight.grid_ny
    ci = int(math.floor((x - sight.grid_x0) / g))
    cj = int(math.floor((y - sight.grid_y0) / g))
    rings = max(abs(ci), abs(ci - nx + 1), abs(cj), abs(cj - ny + 1)) + 1
    for rho in range(rings):
        if rho >= 2:
            far = 0.0
            for i in range(m):
                far = hd[i] if hd[i] > far else far
            if far <= (rho - 1) * g:
                break
        # This ring's unseen walls from bins some open (or farther) direction reaches, then
        # merged nearest first: a far wall met after the near ones is mostly rejected unmerged.
        count = 0
        for bi in range(ci - rho, ci + rho + 1):
            if bi < 0 or bi >= nx:
                continue
            step = 1 if (bi == ci - rho or bi == ci + rho) else 2 * rho
            bj = cj - rho
            while bj <= cj + rho:
                if 0 <= bj < ny:
                    b = bi * ny + bj
                    if sight.bin_starts[b + 1] > sight.bin_starts[b]:
                        klo, khi, near = _bin_span(sight.grid_x0 + bi * g - x,
                                                   sight.grid_y0 + bj * g - y, g)  # fmt: skip
                        if _span_in_front(hk, hd, m, klo, khi, near):
                            for k in range(sight.bin_starts[b], sight.bin_starts[b + 1]):
                                w = sight.bin_walls[k]
                                if seen[w] == stamp:
                                    continue
                                seen[w] = stamp
                                d = _segment_distance(
                                    walls[w, AX] - x,
                                    walls[w, AY] - y,
                                    walls[w, BX] - x,
                                    walls[w, BY] - y,
                                )
                                # insertion into the ring's list, nearest first
                                i = count
                                while i > 0 and ring_near[i - 1] > d:
                                    ring_walls[i] = ring_walls[i - 1]
                                    ring_near[i] = ring_near[i - 1]
                                    i -= 1
                                ring_walls[i] = w
                                ring_near[i] = d
                                count += 1
                bj += step
        for r in range(count):
            w = ring_walls[r]
            near_w = ring_near[r]
            s_lo, s_hi = blocking_range(walls[w, TOP], h, aim_h)
            if s_lo > s_hi:
                continue  # too low to hide anything from this height
            ax = walls[w, AX] - x
            ay = walls[w, AY] - y
            bx = walls[w, BX] - x
            by = walls[w, BY] - y
            cross = ax * by - ay * bx
            scale = abs(ax) + abs(ay) + abs(bx) + abs(by)
            if abs(cross) <= 1e-12 * scale * scale:
                continue  # seen edge-on
            if cross > 0.0:
                wlo, whi = key_of(ax, ay), key_of(bx, by)
            else:
                wlo, whi = key_of(bx, by), key_of(ax, ay)
            if not _span_in_front(hk, hd, m, wlo, whi, near_w):
                continue  # wholly behind walls already merged
            if not (s_lo == 1.0 and s_hi == np.inf):
                partial[n_partial] = w
                n_partial += 1
                continue
            lx = by - ay
            ly = ax - bx
            lc = lx * ax + ly * ay
            if lc < 0.0:
                lx, ly, lc = -lx, -ly, -lc
            line[w, 0] = lx
            line[w, 1] = ly
            line[w, 2] = lc
            if wlo <= whi:
                m = _merge(hk, hw, hd, nk, nw, nd, m, line, w, wlo, whi, cap)
            else:
                m = _merge(hk, hw, hd, nk, nw, nd, m, line, w, wlo, KEY_TURN, cap)
                if m >= 0:
                    m = _merge(hk, hw, hd, nk, nw, nd, m, line, w, 0.0, whi, cap)
            if m < 0:
                return -1, 0
    return m, n_partial


@nb.njit(cache=True, inline="always")
def _range_pieces(hk, hw, m, line, ka, kb, sx, sy, dx, dy, buf, count):
    """Hidden pieces of the walk S + t D from the horizon intervals over keys [ka, kb] (no
    wrap): inside each interval's wedge and beyond its wall."""
    i = _first_at(hk, m, ka)
    while i < m and hk[i] < kb:
        owner = hw[i]
        if owner >= 0:
            a = hk[i] if hk[i] > ka else ka
            b = hk[i + 1] if hk[i + 1] < kb else kb
            ux, uy = direction_of(a)
            vx, vy = direction_of(b)
            lo, hi = clip_interval(ux * sy - uy * sx, ux * dy - uy * dx, 0.0, 1.0)
            lo, hi = clip_interval(sx * vy - sy * vx, dx * vy - dy * vx, lo, hi)
            lo, hi = clip_interval(line[owner, 0] * sx + line[owner, 1] * sy - line[owner, 2],
                            line[owner, 0] * dx + line[owner, 1] * dy, lo, hi)  # fmt: skip
            if hi > lo:
                buf[count, 0] = lo
                buf[count, 1] = hi
                count += 1
        i += 1
    return count


@nb.njit(cache=True)
def horizon_shares(sight, work, m, n_partial, base, sxs, sys_, exs, eys, x, y, h, aim_h, out):
    """out[j] = base[j] times walk j's visible share, for walks with base > 0, from the camera
    the horizon (m intervals, `n_partial` partial walls) in `work` was built for; -1 where a
    walk is seen end-on (the caller then uses the reference). Walk j runs from
    (sxs[j], sys_[j]) to (exs[j], eys[j])."""
    hk, hw = work[0], work[1]
    partial, line, buf = work[8], work[9], work[10]
    walls = sight.walls
    for j in range(base.shape[0]):
        if base[j] <= 0.0:
            out[j] = base[j]
            continue
        px = sxs[j] - x
        py = sys_[j] - y
        qx = exs[j] - x
        qy = eys[j] - y
        cross = px * qy - py * qx
        scale = abs(px) + abs(py) + abs(qx) + abs(qy)
        if abs(cross) <= 1e-12 * scale * scale:
            out[j] = -1.0
            continue
        flip = cross < 0.0
        if flip:
            px, py, qx, qy = qx, qy, px, py
        dx = qx - px
        dy = qy - py
        ka = key_of(px, py)
        kb = key_of(qx, qy)
        if not _span_in_front(hk, work[2], m, ka, kb, _segment_distance(px, py, qx, qy)):
            out[j] = 0.0  # wholly behind the horizon's walls
            continue
        if ka <= kb:
            count = _range_pieces(hk, hw, m, line, ka, kb, px, py, dx, dy, buf, 0)
        else:
            count = _range_pieces(hk, hw, m, line, ka, KEY_TURN, px, py, dx, dy, buf, 0)
            count = _range_pieces(hk, hw, m, line, 0.0, kb, px, py, dx, dy, buf, count)
        simple = count
        for p in range(n_partial):
            w = partial[p]
            s_lo, s_hi = blocking_range(walls[w, TOP], h, aim_h)
            lo, hi = wall_hidden_interval(walls[w, AX] - x, walls[w, AY] - y, walls[w, BX] - x,
                                          walls[w, BY] - y, s_lo, s_hi, px, py, dx, dy)  # fmt: skip
            if hi > lo:
                buf[count, 0] = lo
                buf[count, 1] = hi
                count += 1
        for k in range(sight.inside_starts[j], sight.inside_starts[j + 1]):
            lo = sight.inside[k, 0]
            hi = sight.inside[k, 1]
            buf[count, 0] = 1.0 - hi if flip else lo
            buf[count, 1] = 1.0 - lo if flip else hi
            count += 1
        if count == 0:
            out[j] = base[j]
            continue
        if count == simple:
            # Pieces from disjoint wedges do not overlap: their lengths add up.
            hidden = 0.0
            for i in range(count):
                hidden += buf[i, 1] - buf[i, 0]
        else:
            hidden = union_length(buf, count)
        out[j] = base[j] * (1.0 - hidden) if hidden < 1.0 else 0.0
    return out


@nb.njit(cache=True)
def horizon_box_bounds(sight, work, m, n_partial, base, sxs, sys_, exs, eys, x, y, half, h,
                       aim_h, out):  # fmt: skip
    """out[j] = base[j] times an upper bound of walk j's visible share over the square
    (x, y) +- half, from the horizon (m intervals) built at its centre.

    As `line_of_sight.box_share_bound`, a point counts as hidden only when one wall hides it
    from the square's four corners; the walls tried are the ones bounding the centre's horizon
    in the walk's directions, and the partial walls in front of it (a subset of all walls:
    the bound can only be looser, never wrong). Small squares see what their centre sees, so
    the bound still tends to the exact share."""
    hk, hw = work[0], work[1]
    partial, buf = work[8], work[10]
    walls = sight.walls
    for j in range(base.shape[0]):
        if base[j] <= 0.0:
            out[j] = base[j]
            continue
        dx = exs[j] - sxs[j]
        dy = eys[j] - sys_[j]
        px = sxs[j] - x
        py = sys_[j] - y
        qx = exs[j] - x
        qy = eys[j] - y
        cross = px * qy - py * qx
        count = 0
        for k in range(sight.inside_starts[j], sight.inside_starts[j + 1]):
            buf[count, 0] = sight.inside[k, 0]
            buf[count, 1] = sight.inside[k, 1]
            count += 1
        if cross > 0.0:
            ka, kb = key_of(px, py), key_of(qx, qy)
        else:
            ka, kb = key_of(qx, qy), key_of(px, py)
        last = -2
        for piece in range(2):
            if ka <= kb:
                lo_k, hi_k = (ka, kb) if piece == 0 else (1.0, 0.0)
            else:
                lo_k, hi_k = (ka, KEY_TURN) if piece == 0 else (0.0, kb)
            if hi_k < lo_k:
                continue
            i = _first_at(hk, m, lo_k)
            while i < m and hk[i] <= hi_k:
                w = hw[i]
                i += 1
                if w < 0 or w == last:
                    continue
                last = w
                count = _box_clip(walls, w, x, y, half, h, aim_h, sxs[j], sys_[j], dx, dy, buf,
                                  count)  # fmt: skip
        for p in range(n_partial):
            count = _box_clip(walls, partial[p], x, y, half, h, aim_h, sxs[j], sys_[j], dx, dy,
                              buf, count)  # fmt: skip
        if count == 0:
            out[j] = base[j]
            continue
        hidden = union_length(buf, count)
        out[j] = base[j] * (1.0 - hidden) if hidden < 1.0 else 0.0
    return out


@nb.njit(cache=True, inline="always")
def _box_clip(walls, w, x, y, half, h, aim_h, sx, sy, dx, dy, buf, count):
    """Append the part of the walk S + t D that wall w hides from all four corners of the
    square (x, y) +- half (hidden from the corners: from the whole square, module doc of
    `line_of_sight.box_share_bound`)."""
    s_lo, s_hi = blocking_range(walls[w, TOP], h, aim_h)
    if s_lo > s_hi:
        return count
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
            return count
    buf[count, 0] = lo
    buf[count, 1] = hi
    return count + 1


@nb.njit(cache=True, inline="always")
def reach_from(sight, x, y):
    """The farthest any walk point lies from (x, y): a corner of the walks' box."""
    box = sight.reach_box
    dx = max(abs(box[0] - x), abs(box[2] - x))
    dy = max(abs(box[1] - y), abs(box[3] - y))
    return math.sqrt(dx * dx + dy * dy) * (1.0 + 1e-9) + 1e-9


@nb.njit(cache=True, parallel=True)
def visible_shares(sight, starts, ends, positions, aim_h):
    """(K, N) visible shares of N walks (starts, ends: (N, 2)) from K cameras (positions (K, 3)):
    from the horizon past `FEW_WALLS` walls, else (and for walks seen end-on) wall by wall."""
    k_count = positions.shape[0]
    n = starts.shape[0]
    out = np.ones((k_count, n))
    rows = sight.walls.shape[0] + sight.inside.shape[0] + 1
    fast = sight.walls.shape[0] > FEW_WALLS
    sx = np.ascontiguousarray(starts[:, 0])
    sy = np.ascontiguousarray(starts[:, 1])
    ex = np.ascontiguousarray(ends[:, 0])
    ey = np.ascontiguousarray(ends[:, 1])
    ones = np.ones(n)
    for i in nb.prange(k_count):
        buf = np.empty((rows, 2))
        work = visibility_work(sight.walls.shape[0] if fast else 0, n)
        x = positions[i, 0]
        y = positions[i, 1]
        h = positions[i, 2]
        m = -1
        if fast:
            m, n_partial = build_horizon(sight, work, x, y, h, aim_h, reach_from(sight, x, y))
            if m > 0:
                horizon_shares(sight, work, m, n_partial, ones, sx, sy, ex, ey, x, y, h, aim_h,
                               out[i])  # fmt: skip
        for j in range(n):
            if m > 0 and out[i, j] >= 0.0:
                continue
            out[i, j] = visible_share(sight, sx[j], sy[j], ex[j], ey[j], j, x, y, h, aim_h, buf)
    return out


def scene_visible_shares(scene: Scene, positions: np.ndarray, sight: Sight | None = None):
    """(K, N) visible shares of the scene's walks from cameras at `positions` (K, 3); all ones
    when nothing blocks the view."""
    positions = np.ascontiguousarray(np.asarray(positions, dtype=np.float64).reshape(-1, 3))
    n = len(scene.walks)
    sight = sight_of(scene) if sight is None else sight
    if not has_blockers(sight) or n == 0:
        return np.ones((positions.shape[0], n))
    starts = np.ascontiguousarray([w.start for w in scene.walks], dtype=np.float64)
    ends = np.ascontiguousarray([w.end for w in scene.walks], dtype=np.float64)
    return visible_shares(sight, starts, ends, positions, float(scene.subject.aim_height_m))
