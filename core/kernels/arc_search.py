"""The best direction on a set of arcs: branch and bound over angle bins, shared by the kernels.

At a fixed camera position (and pitch, or yaw) each walk adds `p cos(a) + q sin(a) + c` on the arc
of angles `a` that keeps it in view and nothing elsewhere; the best angle maximises the sum. Arcs
come as columns of a (9, m) array in `vantage.core.kernels.best_yaw`' layout (LOX, LOY, HIX, HIY:
end directions; P, Q, C: coefficients; KLO, KHI: pseudo-angle keys in [0, 4)); a negative KLO marks
an unused column.

1. Each arc's two ends are filed into `BINS` bins (and per `SUB` sub-bins, into event lists), and
   each bin sums the coefficients of the arcs starting and of those ending in it. Running sums
   of those give, per bin, the arcs in view at its edges, hence exact values there.
2. A walk in view lies inside the field of view, whose half-diagonal is under 90 degrees from the
   optical axis, so it adds a non-negative amount: the edge values are lower bounds. Turning the
   camera by a bin moves the axis by at most a bin, so when the half-diagonal plus a bin stays
   under 90 degrees (`tight_bounds`) every arc that touches a bin adds a non-negative amount over
   the whole bin, and their sum, maximised over the bin, bounds it from above (else the covering
   arcs' maximum plus each partial arc's amplitude does).
3. Bins whose bound beats the best edge value are solved exactly, highest bound first, by an
   ordered sweep of their few events, until no bound is more than `tol` (relative) above the best
   value found: the result is within `tol` of the optimum, and exact for `tol=0`. A caller
   that prunes at some floor passes it: bins that cannot beat it are never solved.

Filing (1.) and the rest (2., 3.) are separate steps (`file_arcs`, `finish_arcs`) so that
arcs shared by several sweeps can be filed once and the filing restored for each.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

__all__ = [
    "BINS",
    "SUB",
    "best_on_arcs",
    "clear_bins",
    "file_arcs",
    "finish_arcs",
    "make_bnb_work",
    "tight_bounds",
]

BINS = 64
SUB = 4  # event lists per bin: a solved bin's events arrive almost sorted
# Arc rows (as vantage.core.kernels.best_yaw; an arc's end is its start's row + 1 for keys, + 2 for
# directions).
_LOX, _LOY, _HIX, _HIY, _P, _Q, _C, _KLO, _KHI = range(9)
# Per-bin sums: (p, q, c) of the arcs that start in the bin and stay in view past its upper edge,
# of those that end in it having been in view at its lower edge, then the amplitudes of the arcs
# that start and end inside it, and of every arc with an end in it.
_SP, _SQ, _SC, _EP, _EQ, _EC, _SLACK_IN, _SLACK_ALL = range(8)
_BIN_ROWS = 8


def _bin_edges(bins: int) -> np.ndarray:
    """Unit vectors at the pseudo-angle bin edges 4k/bins (inverse of the pseudo-angle)."""
    out = np.empty((bins + 1, 2))
    for k in range(bins + 1):
        p = 4.0 * k / bins
        if p < 1.0:
            v = (1.0 - p, p)
        elif p < 2.0:
            v = (1.0 - p, 2.0 - p)
        elif p < 3.0:
            v = (p - 3.0, 2.0 - p)
        else:
            v = (p - 3.0, p - 4.0)
        n = math.hypot(*v)
        out[k] = (v[0] / n, v[1] / n)
    return out


EDGES = _bin_edges(BINS)


@nb.njit(cache=True)
def tight_bounds(half_angle: float) -> bool:
    """The whole-bin upper bound holds: `half_angle` (radians, the largest angle between the
    optical axis and a point in view) plus the widest bin stays under 90 degrees. A pseudo-angle
    step dp spans at most 2 dp radians and a bin is 4 / BINS wide."""
    return half_angle + 8.0 / BINS < 0.5 * math.pi


@nb.njit(cache=True)
def make_bnb_work(max_arcs: int):
    """Scratch for `best_on_arcs` with up to `max_arcs` arcs (one set per thread)."""
    bins = np.empty((BINS, _BIN_ROWS))
    edge_sums = np.empty((BINS, 3))  # sum over the arcs in view at each bin's lower edge
    ub = np.empty(BINS)
    head = np.empty(BINS * SUB, dtype=np.int64)
    nxt = np.empty(2 * max_arcs, dtype=np.int64)  # event 2r: arc r starts, 2r + 1: it ends
    ev_key = np.empty(2 * max_arcs + 2)
    ev_idx = np.empty(2 * max_arcs + 2, dtype=np.int64)
    order = np.empty(BINS, dtype=np.int64)
    return bins, edge_sums, ub, head, nxt, ev_key, ev_idx, order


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


@nb.njit(cache=True, inline="always")
def _solve(b, arcs, head, nxt, sx, sy, sc, c_free, ev_key, ev_idx):
    """Exact maximum over bin b: an ordered sweep of the arc ends listed in it.

    (sx, sy, sc): the sum over the arcs in view at the bin's lower edge. Events are 2r (arc r
    starts) and 2r + 1 (it ends); the loops are branch-free where the branch is a coin flip.
    With `c_free` (every c is 0) directions may be unnormalised and squares are compared; else
    directions are unit vectors.
    """
    # Events come listed per sub-bin, in order; each sub-bin's few are insertion-sorted by
    # (key, start before end): closed arcs, both count where they touch.
    m = 0
    for sub in range(b * SUB, (b + 1) * SUB):
        m0 = m
        e = head[sub]
        while e >= 0:
            kk = arcs[_KLO + (e & 1), e >> 1]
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
    best = sx * ax + sy * ay + sc
    bx = ax
    by = ay
    for i in range(m + 1):
        if i < m:
            e = ev_idx[i]
            r = e >> 1
            end = e & 1
            nx_ = arcs[_LOX + 2 * end, r]
            ny_ = arcs[_LOY + 2 * end, r]
            p = arcs[_P, r]
            q = arcs[_Q, r]
            c = arcs[_C, r]
        else:
            end = 0
            nx_ = EDGES[b + 1, 0]
            ny_ = EDGES[b + 1, 1]
            p = 0.0
            q = 0.0
            c = 0.0
        # The sum's peak inside the segment from the previous event to this one.
        if ax * sy - ay * sx > 0.0 and sx * ny_ - sy * nx_ > 0.0:
            rad2 = sx * sx + sy * sy
            if c_free:
                if rad2 > best * best:
                    rad = math.sqrt(rad2)
                    best, bx, by = rad, sx / rad, sy / rad
            else:
                rad = math.sqrt(rad2)
                if rad + sc > best:
                    best, bx, by = rad + sc, sx / rad, sy / rad
        # At the event: a start counts there, an end still counts there.
        add = 1.0 - end
        sx += add * p
        sy += add * q
        sc += add * c
        v = sx * nx_ + sy * ny_
        if c_free:
            n2 = nx_ * nx_ + ny_ * ny_
            if v > 0.0 and v * v > best * best * n2:
                inv = 1.0 / math.sqrt(n2)
                best, bx, by = v * inv, nx_ * inv, ny_ * inv
        elif v + sc > best:
            best, bx, by = v + sc, nx_, ny_
        sx -= end * p
        sy -= end * q
        sc -= end * c
        ax = nx_
        ay = ny_
    return best, bx, by


@nb.njit(cache=True, inline="always")
def clear_bins(work):
    """Empty the bins and event lists of `work` (before `file_arcs`)."""
    bins = work[0]
    head = work[3]
    for b in range(BINS):
        for k in range(_BIN_ROWS):
            bins[b, k] = 0.0
    for b in range(BINS * SUB):
        head[b] = -1


@nb.njit(cache=True, inline="always")
def file_arcs(arcs, lo, n, c_free, tight, work):
    """Step 1 of the module doc: file the ends of arcs lo..n-1 into the bins and their event
    lists, on top of what is filed already (so arcs shared by several sweeps are filed once).
    Returns the sum over these arcs in view at angle 0 (those that wrap through bin 0) and
    their first used column (-1: none)."""
    # The flags as constants in each copy of the loop (no branch on them inside it); the four
    # copies compiled once each, not inlined into every caller (compile time).
    bins, _, _, head, nxt, _, ev_idx, _ = work
    if c_free:
        if tight:
            return _file_free_tight(arcs, lo, n, bins, head, nxt, ev_idx)
        return _file_free_loose(arcs, lo, n, bins, head, nxt, ev_idx)
    if tight:
        return _file_tight(arcs, lo, n, bins, head, nxt, ev_idx)
    return _file_loose(arcs, lo, n, bins, head, nxt, ev_idx)


@nb.njit(cache=True)
def _file_free_tight(arcs, lo, n, bins, head, nxt, ev_idx):
    return _file(arcs, lo, n, True, True, bins, head, nxt, ev_idx)


@nb.njit(cache=True)
def _file_free_loose(arcs, lo, n, bins, head, nxt, ev_idx):
    return _file(arcs, lo, n, True, False, bins, head, nxt, ev_idx)


@nb.njit(cache=True)
def _file_tight(arcs, lo, n, bins, head, nxt, ev_idx):
    return _file(arcs, lo, n, False, True, bins, head, nxt, ev_idx)


@nb.njit(cache=True)
def _file_loose(arcs, lo, n, bins, head, nxt, ev_idx):
    return _file(arcs, lo, n, False, False, bins, head, nxt, ev_idx)


@nb.njit(cache=True, inline="always")
def _file(arcs, lo, n, c_free, tight, bins, head, nxt, ev_idx):
    """`file_arcs` for constant flags."""
    # Sub-bins first, in a branch-free (vectorised) pass, parked in ev_idx (free until a bin
    # is solved): the filing pass below then has only the scattered updates left.
    top = BINS * SUB - 1
    for r in range(lo, n):
        klo = arcs[_KLO, r]
        live = klo >= 0.0
        slo = int(klo * (BINS * SUB / 4.0)) if live else -1
        shi = int(arcs[_KHI, r] * (BINS * SUB / 4.0)) if live else 0
        ev_idx[2 * r] = slo if slo < top else top
        ev_idx[2 * r + 1] = shi if shi < top else top
    base_x = 0.0
    base_y = 0.0
    base_c = 0.0
    first = -1
    for r in range(lo, n):
        slo = ev_idx[2 * r]
        if slo < 0:
            continue
        if first < 0:
            first = r
        shi = ev_idx[2 * r + 1]
        nxt[2 * r] = head[slo]
        head[slo] = 2 * r
        nxt[2 * r + 1] = head[shi]
        head[shi] = 2 * r + 1
        blo = slo // SUB
        bhi = shi // SUB
        p = arcs[_P, r]
        q = arcs[_Q, r]
        c = arcs[_C, r]
        if bhi == blo and arcs[_KHI, r] >= arcs[_KLO, r]:
            # Starts and ends inside this bin (rare: an arc narrower than a bin).
            amp = max(0.0, math.sqrt(p * p + q * q) + c)
            bins[blo, _SLACK_IN] += amp
            bins[blo, _SLACK_ALL] += amp
            continue
        # In view at the upper edge of its start bin and from the lower edge of its end bin;
        # the bins between are covered (counter-clockwise, through bin 0 when wrapped).
        bins[blo, _SP] += p
        bins[blo, _SQ] += q
        bins[bhi, _EP] += p
        bins[bhi, _EQ] += q
        if not c_free:
            bins[blo, _SC] += c
            bins[bhi, _EC] += c
        if not tight:
            amp = max(0.0, math.sqrt(p * p + q * q) + c)
            bins[blo, _SLACK_ALL] += amp
            bins[bhi, _SLACK_ALL] += amp
        if bhi <= blo:
            base_x += p
            base_y += q
            base_c += c
    return base_x, base_y, base_c, first


# Inlined: a caller passing constant flags gets the branches on them compiled away.
@nb.njit(cache=True, inline="always")
def best_on_arcs(arcs, n, c_free, tight, tol, work, floor=0.0):
    """(value, dx, dy): the best sum and its direction over the first n columns of `arcs`.

    `c_free`: every C is 0 (directions may then be unnormalised). `tight`: see `tight_bounds`.
    Value 0 (direction of some arc, or +x) when nothing is in view. `floor`: only a value
    above it matters (a caller pruning there): bins that cannot beat it are not solved, and a
    value at most `floor` only says that the best is at most `floor`.
    """
    clear_bins(work)
    base_x, base_y, base_c, first = file_arcs(arcs, 0, n, c_free, tight, work)
    return finish_arcs(arcs, base_x, base_y, base_c, first, c_free, tight, tol, work, floor)


@nb.njit(cache=True, inline="always")
def finish_arcs(arcs, base_x, base_y, base_c, first, c_free, tight, tol, work, floor=0.0,
                coarse=0.0):  # fmt: skip
    """Steps 2 and 3 of the module doc on the arcs filed in `work` (`file_arcs`' sums and
    first column, summed over its calls): `best_on_arcs`' result.

    `coarse` > 0 (with `floor` > 0) trades exactness for time where the caller needs none:
    once the best found beats the floor by a ratio 1 + e, the sweep stops when no bin can beat
    it by more than a ratio 1 + coarse * e, and the value returned is then an upper bound (the
    best found or the highest bin bound left), not a direction's value."""
    bins, edge_sums, ub, head, nxt, ev_key, ev_idx, order = work
    if first < 0:
        return 0.0, 1.0, 0.0
    # Per bin: L, the sum over the arcs in view at its lower edge, F = L - E the covering sum
    # and U = F + S at its upper edge; L and U give exact values at the edges.
    rx = base_x
    ry = base_y
    rc = base_c
    best = 0.0
    best_x = arcs[_LOX, first]
    best_y = arcs[_LOY, first]
    for b in range(BINS):
        lx = rx
        ly = ry
        lc = rc
        rx = lx - bins[b, _EP] + bins[b, _SP]
        ry = ly - bins[b, _EQ] + bins[b, _SQ]
        rc = lc - bins[b, _EC] + bins[b, _SC]
        edge_sums[b, 0] = lx
        edge_sums[b, 1] = ly
        edge_sums[b, 2] = lc
        v0 = lx * EDGES[b, 0] + ly * EDGES[b, 1] + lc
        v1 = rx * EDGES[b + 1, 0] + ry * EDGES[b + 1, 1] + rc
        if v0 > best:
            best, best_x, best_y = v0, EDGES[b, 0], EDGES[b, 1]
        if v1 > best:
            best, best_x, best_y = v1, EDGES[b + 1, 0], EDGES[b + 1, 1]
    # Candidates: the bins whose bound beats the best edge value, highest bound first. Most
    # bins fail already on |sum| + slack, which needs no square root.
    limit = best * (1.0 + tol)
    limit = limit if limit > floor else floor
    m = 0
    for b in range(BINS):
        lx = edge_sums[b, 0]
        ly = edge_sums[b, 1]
        lc = edge_sums[b, 2]
        if tight:
            # Every arc with an end in the bin, counted over the whole bin: L + S = U + E.
            tx = lx + bins[b, _SP]
            ty = ly + bins[b, _SQ]
            rest = lc + bins[b, _SC] + bins[b, _SLACK_IN]
            r_ = limit - rest
            if r_ >= 0.0 and tx * tx + ty * ty <= r_ * r_:
                continue
            bound = _top(tx, ty, b) + rest
        else:
            fx = lx - bins[b, _EP]
            fy = ly - bins[b, _EQ]
            bound = _top(fx, fy, b) + lc - bins[b, _EC] + bins[b, _SLACK_ALL]
        if bound <= limit:
            continue
        ub[b] = bound
        k = m
        while k > 0 and ub[order[k - 1]] < bound:
            order[k] = order[k - 1]
            k -= 1
        order[k] = b
        m += 1
    rest = 0.0
    for i in range(m):
        b = order[i]
        if ub[b] <= best * (1.0 + tol) or ub[b] <= floor:
            break
        if coarse > 0.0 and best > floor > 0.0 and ub[b] <= best + coarse * (best - floor):
            rest = ub[b]
            break
        v, dx, dy = _solve(
            b,
            arcs,
            head,
            nxt,
            edge_sums[b, 0],
            edge_sums[b, 1],
            edge_sums[b, 2],
            c_free,
            ev_key,
            ev_idx,
        )
        if v > best:
            best, best_x, best_y = v, dx, dy
    if rest > best:
        best = rest
    return best, best_x, best_y
