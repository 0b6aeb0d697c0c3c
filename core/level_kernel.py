"""The paper's planar model at many positions: a level camera, paths checked end to end.

Same problem as `vantage.core.kernels.best_yaw` with pitch 0 and `view_check` "path", laid out
for speed because the objective surface solves it at every floor cell:

1. One branch-free pass over all walks, vectorised by LLVM, gives each walk's in-view yaw arc
   (end directions turned by half the field of view, pseudo-angle keys, no trigonometry) and its
   coefficients `p cos(yaw) + q sin(yaw)`; a walk never in view gets zeros.
2. A scalar pass files each arc's two ends into `LEVEL_BINS` yaw bins (and event lists of
   `_SUB` sub-bins) and sums per bin the (p, q) of the arcs starting and of those ending there.
   Running sums of those give, per bin, the arcs in view at its edges: exact values there.
3. A walk in view lies within half the field of view (under 90 degrees) of the optical axis, so
   it adds a non-negative amount: the edge values are lower bounds, and the sum over every arc
   that touches a bin, maximised over the bin, is an upper bound (`tight_bounds`). Bins whose
   bound beats the best edge value are solved exactly (an ordered sweep of their few events),
   highest bound first, until no bound is more than `tol` (relative) above the best value: the
   value is within `tol` of the position's optimum, and exact with `tol=0`.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from vantage.core.kernels import _bin_edges
from vantage.core.sweep import CX, CY, D0, D0_TOLERANCE, EX, EY, NX, NY, SX, SY

__all__ = [
    "LEVEL_BINS",
    "level_best_yaw",
    "level_points_kernel",
    "level_surface_kernel",
    "make_level_work",
]

LEVEL_BINS = 64
_SUB = 4  # event lists per bin: a solved bin's events arrive almost sorted
EDGES = _bin_edges(LEVEL_BINS)
# Per-walk scratch rows (the end of an arc is its start's row + 1 for keys, + 2 for directions).
_LOX, _LOY, _HIX, _HIY, _P, _Q, _AMP, _KLO, _KHI = range(9)
_ROWS = 9
# Per-bin sums (one row per bin): (p, q) of the arcs that start in the bin and stay in view past
# its upper edge, of those that end in it having been in view at its lower edge, the amplitudes
# of the arcs that start and end inside it, and of every arc with an end in it.
_SP, _SQ, _EP, _EQ, _SLACK_IN, _SLACK_ALL = range(6)
_BIN_ROWS = 6


@nb.njit(cache=True)
def make_level_work(n: int):
    """Scratch for one thread: per-walk rows, per-bin sums and bounds, event lists."""
    rows = np.empty((_ROWS, n))
    bins = np.empty((LEVEL_BINS, _BIN_ROWS))
    edge_sums = np.empty((LEVEL_BINS, 2))  # sum over the arcs in view at each bin's lower edge
    ub = np.empty(LEVEL_BINS)
    head = np.empty(LEVEL_BINS * _SUB, dtype=np.int64)
    nxt = np.empty(2 * n, dtype=np.int64)  # event 2j: walk j's arc starts, 2j + 1: it ends
    ev_key = np.empty(2 * n + 2)
    ev_idx = np.empty(2 * n + 2, dtype=np.int64)
    order = np.empty(LEVEL_BINS, dtype=np.int64)
    return rows, bins, edge_sums, ub, head, nxt, ev_key, ev_idx, order


@nb.njit(cache=True, inline="always")
def _sub_bin(key):
    """Sub-bin of a pseudo-angle key in [0, 4); its bin is `sub // _SUB`."""
    b = int(key * (LEVEL_BINS * _SUB / 4.0))
    return LEVEL_BINS * _SUB - 1 if b >= LEVEL_BINS * _SUB else b


# error_model="numpy": no zero-division branch, so LLVM vectorises the loop.
@nb.njit(cache=True, error_model="numpy")
def _level_rows(cols, weight, x, y, vz, ce, se, cos_h, rows):
    """Every walk's arc and coefficients; `_AMP` 0 = never in view at this position. Branch-free."""
    n = cols.shape[1]
    vz2 = vz * vz
    c2 = cos_h * cos_h
    wide = cos_h < 0.0
    lim_f = (1.0 - D0_TOLERANCE) ** 2
    for j in range(n):
        vx = cols[CX, j] - x
        vy = cols[CY, j] - y
        rho2 = vx * vx + vy * vy
        d2 = rho2 + vz2
        d0 = cols[D0, j]
        sx = cols[SX, j] - x
        sy = cols[SY, j] - y
        ex = cols[EX, j] - x
        ey = cols[EY, j] - y
        dot = sx * ex + sy * ey
        r2s = sx * sx + sy * sy
        r2e = ex * ex + ey * ey
        rr = c2 * r2s * r2e
        # The walk's angular span fits the horizontal field of view (the paper's level test).
        narrow_ok = (dot >= 0.0) & (dot * dot >= rr)
        wide_ok = (dot >= 0.0) | (dot * dot <= rr)
        fits = wide_ok if wide else narrow_ok
        live = fits & (d2 >= d0 * d0 * lim_f) & (rho2 > 0.0) & (r2s > 0.0) & (r2e > 0.0)
        later = sx * ey - sy * ex > 0.0
        lx = ex if later else sx
        ly = ey if later else sy
        hx = sx if later else ex
        hy = sy if later else ey
        # End directions, not normalised: divisions and square roots dominate this loop.
        lox = lx * ce + ly * se
        loy = ly * ce - lx * se
        hix = hx * ce - hy * se
        hiy = hy * ce + hx * se
        # Pseudo-angle keys of both ends (see kernels._diamond) and 1 / d2 from one division:
        # the divider, not the arithmetic, limits this loop.
        al = abs(lox) + abs(loy)
        al = al if al > 0.0 else 1.0
        ah = abs(hix) + abs(hiy)
        ah = ah if ah > 0.0 else 1.0
        inv = 1.0 / (d2 * al * ah)
        inv_d2 = inv * al * ah
        inv_a = inv * d2
        ratio2 = d0 * d0 * inv_d2
        ratio2 = ratio2 if ratio2 < 1.0 else 1.0  # min() would stop LLVM vectorising
        amp = weight[j] * ratio2 * abs(cols[NX, j] * vx + cols[NY, j] * vy) * inv_d2
        amp = amp if live else 0.0  # after the division: a dead walk's 0/0 must not leak
        l_up = loy >= 0.0
        l_right = lox >= 0.0
        l_base = (0.0 if l_right else 1.0) if l_up else (3.0 if l_right else 2.0)
        l_num = (loy if l_right else -lox) if l_up else (lox if l_right else -loy)
        h_up = hiy >= 0.0
        h_right = hix >= 0.0
        h_base = (0.0 if h_right else 1.0) if h_up else (3.0 if h_right else 2.0)
        h_num = (hiy if h_right else -hix) if h_up else (hix if h_right else -hiy)
        rows[_LOX, j] = lox
        rows[_LOY, j] = loy
        rows[_HIX, j] = hix
        rows[_HIY, j] = hiy
        rows[_P, j] = amp * vx
        rows[_Q, j] = amp * vy
        rows[_AMP, j] = amp  # > 0 exactly when the walk can be in view
        rows[_KLO, j] = l_base + l_num * ah * inv_a
        rows[_KHI, j] = h_base + h_num * al * inv_a


@nb.njit(cache=True)
def tight_bounds(tan_h):
    """Half the field of view plus the widest bin stays under 90 degrees: an arc in view at a
    bin edge then adds a non-negative amount over the whole bin. (A pseudo-angle step dp spans
    at most 2 dp radians, and a bin is 4 / LEVEL_BINS wide.)"""
    return math.atan(tan_h) + 8.0 / LEVEL_BINS < 0.5 * math.pi


@nb.njit(cache=True, inline="always")
def _solve(b, rows, head, nxt, sx, sy, ev_key, ev_idx):
    """Exact maximum over bin b: an ordered sweep of the arc ends listed in it.

    (sx, sy): the sum over the arcs in view at the bin's lower edge. Events are 2j (walk j's arc
    starts) and 2j + 1 (it ends); the loops are branch-free where the branch is a coin flip.
    """
    # Events come listed per sub-bin, in order; each sub-bin's few are insertion-sorted by
    # (key, start before end): closed arcs, both count where they touch.
    m = 0
    for sub in range(b * _SUB, (b + 1) * _SUB):
        m0 = m
        e = head[sub]
        while e >= 0:
            kk = rows[_KLO + (e & 1), e >> 1]
            k = m - 1
            while k >= m0 and (ev_key[k] > kk or (ev_key[k] == kk and (ev_idx[k] & 1) > (e & 1))):
                ev_key[k + 1] = ev_key[k]
                ev_idx[k + 1] = ev_idx[k]
                k -= 1
            ev_key[k + 1] = kk
            ev_idx[k + 1] = e
            m += 1
            e = nxt[e]
    ax = EDGES[b, 0]
    ay = EDGES[b, 1]
    best = sx * ax + sy * ay
    bx = ax
    by = ay
    for i in range(m + 1):
        if i < m:
            e = ev_idx[i]
            j = e >> 1
            end = e & 1
            nx_ = rows[_LOX + 2 * end, j]  # not normalised: compare squares below
            ny_ = rows[_LOY + 2 * end, j]
        else:
            end = 0
            j = 0
            nx_ = EDGES[b + 1, 0]
            ny_ = EDGES[b + 1, 1]
        # The sum's peak inside the segment from the previous event to this one.
        if ax * sy - ay * sx > 0.0 and sx * ny_ - sy * nx_ > 0.0:
            rad2 = sx * sx + sy * sy
            if rad2 > best * best:
                rad = math.sqrt(rad2)
                best, bx, by = rad, sx / rad, sy / rad
        # At the event: a start counts there, an end still counts there.
        p = rows[_P, j] if i < m else 0.0
        q = rows[_Q, j] if i < m else 0.0
        add = 1.0 - end
        sx += add * p
        sy += add * q
        v = sx * nx_ + sy * ny_
        n2 = nx_ * nx_ + ny_ * ny_
        if v > 0.0 and v * v > best * best * n2:
            inv = 1.0 / math.sqrt(n2)
            best, bx, by = v * inv, nx_ * inv, ny_ * inv
        sx -= end * p
        sy -= end * q
        ax = nx_
        ay = ny_
    return best, bx, by


@nb.njit(cache=True, inline="always")
def _top(fx, fy, b):
    """Maximum of (fx, fy) . u over the directions u of bin b."""
    e0x = EDGES[b, 0]
    e0y = EDGES[b, 1]
    e1x = EDGES[b + 1, 0]
    e1y = EDGES[b + 1, 1]
    if e0x * fy - e0y * fx >= 0.0 and fx * e1y - fy * e1x >= 0.0:
        return math.sqrt(fx * fx + fy * fy)
    return max(fx * e0x + fy * e0y, fx * e1x + fy * e1y)


@nb.njit(cache=True)
def level_best_yaw(cols, weight, x, y, vz, ce, se, cos_h, tight, tol, work):
    """(value, yaw) of the best level camera at (x, y), within `tol` (relative) of the optimum.

    `cols` is the packed walk array transposed; ce, se = cos, sin of half the horizontal field
    of view and cos_h the cosine of the whole; vz = aim height - camera height. `tight`: half
    the field of view plus a bin is under 90 degrees (see `tight_bounds`).
    """
    rows, bins, edge_sums, ub, head, nxt, ev_key, ev_idx, order = work
    n = cols.shape[1]
    _level_rows(cols, weight, x, y, vz, ce, se, cos_h, rows)
    nb_ = LEVEL_BINS
    for b in range(nb_):
        for r in range(_BIN_ROWS):
            bins[b, r] = 0.0
    for b in range(nb_ * _SUB):
        head[b] = -1
    base_x = 0.0
    base_y = 0.0
    first = -1
    for j in range(n):
        if rows[_AMP, j] <= 0.0:
            continue
        if first < 0:
            first = j
        klo = rows[_KLO, j]
        khi = rows[_KHI, j]
        slo = _sub_bin(klo)
        shi = _sub_bin(khi)
        nxt[2 * j] = head[slo]
        head[slo] = 2 * j
        nxt[2 * j + 1] = head[shi]
        head[shi] = 2 * j + 1
        blo = slo // _SUB
        bhi = shi // _SUB
        p = rows[_P, j]
        q = rows[_Q, j]
        if bhi == blo and khi >= klo:
            amp = math.sqrt(p * p + q * q)  # the arc's largest contribution; starts and ends
            bins[blo, _SLACK_IN] += amp  # inside this bin (rare: an arc under a bin wide)
            bins[blo, _SLACK_ALL] += amp
            continue
        # In view at the upper edge of its start bin and from the lower edge of its end bin;
        # the bins between are covered (counter-clockwise, through bin 0 when wrapped).
        bins[blo, _SP] += p
        bins[blo, _SQ] += q
        bins[bhi, _EP] += p
        bins[bhi, _EQ] += q
        if not tight:
            amp = math.sqrt(p * p + q * q)
            bins[blo, _SLACK_ALL] += amp
            bins[bhi, _SLACK_ALL] += amp
        if bhi <= blo:
            base_x += p
            base_y += q
    if first < 0:
        return 0.0, 0.0
    # Per bin: L, the sum over the arcs in view at its lower edge, F = L - E the covering sum
    # and U = F + S at its upper edge. L and U give exact values at the edges (lower bounds).
    # With `tight` every arc adds a non-negative amount over the whole bin, so max (L + S) . u
    # over the bin plus the amplitudes of the arcs inside it bounds the bin; else max F . u plus
    # every partial arc's amplitude.
    rx = base_x
    ry = base_y
    best = 0.0
    best_x = rows[_LOX, first]
    best_y = rows[_LOY, first]
    for b in range(nb_):
        lx = rx
        ly = ry
        rx = lx - bins[b, _EP] + bins[b, _SP]
        ry = ly - bins[b, _EQ] + bins[b, _SQ]
        edge_sums[b, 0] = lx
        edge_sums[b, 1] = ly
        v0 = lx * EDGES[b, 0] + ly * EDGES[b, 1]
        v1 = rx * EDGES[b + 1, 0] + ry * EDGES[b + 1, 1]
        if v0 > best:
            best, best_x, best_y = v0, EDGES[b, 0], EDGES[b, 1]
        if v1 > best:
            best, best_x, best_y = v1, EDGES[b + 1, 0], EDGES[b + 1, 1]
    # Candidates: the bins whose bound beats the best edge value, highest bound first. Most
    # bins fail already on |sum| + slack, which needs no square root.
    limit = best * (1.0 + tol)
    m = 0
    for b in range(nb_):
        lx = edge_sums[b, 0]
        ly = edge_sums[b, 1]
        if tight:
            # Every arc with an end in the bin, counted over the whole bin: L + S = U + E.
            tx = lx + bins[b, _SP]
            ty = ly + bins[b, _SQ]
            r = limit - bins[b, _SLACK_IN]
            if r >= 0.0 and tx * tx + ty * ty <= r * r:
                continue
            bound = _top(tx, ty, b) + bins[b, _SLACK_IN]
        else:
            fx = lx - bins[b, _EP]
            fy = ly - bins[b, _EQ]
            bound = _top(fx, fy, b) + bins[b, _SLACK_ALL]
        if bound <= limit:
            continue
        ub[b] = bound
        k = m
        while k > 0 and ub[order[k - 1]] < bound:
            order[k] = order[k - 1]
            k -= 1
        order[k] = b
        m += 1
    for i in range(m):
        b = order[i]
        if ub[b] <= best * (1.0 + tol):
            break
        v, dx, dy = _solve(b, rows, head, nxt, edge_sums[b, 0], edge_sums[b, 1], ev_key, ev_idx)
        if v > best:
            best, best_x, best_y = v, dx, dy
    return best, math.atan2(best_y, best_x)


@nb.njit(cache=True, parallel=True)
def level_surface_kernel(walks, weight, xs, ys, mask, vz, tan_h, tol):
    """Best level-camera value and yaw at every unmasked cell (ny, nx), within `tol`."""
    cols = np.ascontiguousarray(walks.T)
    tight = tight_bounds(tan_h)
    ce = 1.0 / math.sqrt(1.0 + tan_h * tan_h)
    se = tan_h * ce
    cos_h = (1.0 - tan_h * tan_h) / (1.0 + tan_h * tan_h)
    nyc = ys.shape[0]
    nxc = xs.shape[0]
    value = np.zeros((nyc, nxc))
    yaw = np.zeros((nyc, nxc))
    for iy in nb.prange(nyc):
        work = make_level_work(cols.shape[1])
        for ix in range(nxc):
            if mask[iy, ix]:
                v, a = level_best_yaw(
                    cols, weight, xs[ix], ys[iy], vz, ce, se, cos_h, tight, tol, work
                )
                value[iy, ix] = v
                yaw[iy, ix] = a
    return value, yaw


@nb.njit(cache=True, parallel=True)
def level_points_kernel(walks, weight, px, py, vz, tan_h):
    """Exact best level-camera value and yaw at each position (px[i], py[i])."""
    cols = np.ascontiguousarray(walks.T)
    tight = tight_bounds(tan_h)
    ce = 1.0 / math.sqrt(1.0 + tan_h * tan_h)
    se = tan_h * ce
    cos_h = (1.0 - tan_h * tan_h) / (1.0 + tan_h * tan_h)
    m = px.shape[0]
    value = np.zeros(m)
    yaw = np.zeros(m)
    for i in nb.prange(m):
        work = make_level_work(cols.shape[1])
        value[i], yaw[i] = level_best_yaw(
            cols, weight, px[i], py[i], vz, ce, se, cos_h, tight, 0.0, work
        )
    return value, yaw
