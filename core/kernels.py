"""Fast numba kernels: the exact best yaw of one camera at a position, without trigonometry.

Same problem as `vantage.core.sweep` (which sorts every arc end point and is kept as the plain
reference and for pitch): at a fixed position and pitch each walk adds `p cos(yaw) + q sin(yaw) + c`
on the arc of yaws that keeps it in view. Here:

1. Arcs are built from direction vectors (rotations by the half field of view), not angles, so a
   pair costs a few multiplications and square roots and no atan2/asin.
2. Yaw is split into `BINS` bins of a pseudo-angle (monotone in the angle, one division). Arcs that
   cover a whole bin are summed into it through a difference array; the few arcs that end inside
   a bin are listed there. A bin's upper bound is the exact maximum of its covering sum plus the
   amplitudes of its partial arcs.
3. Bins are solved exactly (an ordered sweep of their few end points) best bound first, until no
   bound can beat the best value found: branch and bound, exact to rounding.

In-view arcs use the corner tests of DESIGN.md section 3. Two simplifications keep arcs single
and unwrapped, both conservative (an arc can only shrink, so a claimed value is always real): a
corner's yaw half-width is capped at 90 degrees, and a corner visible only when looking past it
sideways (vertical window excluding straight-on) counts as out of view.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from vantage.core.sweep import (
    CX,
    CY,
    D0,
    D0_TOLERANCE,
    EX,
    NX,
    NY,
    SX,
    SY,
    WALK_FIELDS,
    _pitch_terms,
    _sweep,
    pack_walks,
)

__all__ = [
    "WALK_FIELDS",
    "BINS",
    "pack_walks",
    "best_yaw",
    "best_orientation",
    "surface_kernel",
    "points_kernel",
]
_ = EX  # packed layout: start (SX, SY), end (EX, EY) = start + 2

BINS = 64
# Arc record columns in the work buffer.
LOX, LOY, HIX, HIY, P, Q, C, KLO, KHI = range(9)
ARC_FIELDS = 9


def _bin_edges(bins: int) -> np.ndarray:
    """Unit vectors at the pseudo-angle bin edges 4k/bins (inverse of `_diamond`)."""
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


@nb.njit(cache=True, inline="always")
def _diamond(x, y):
    """Pseudo-angle in [0, 4): monotone in atan2(y, x) taken in [0, 2 pi). Branch-free."""
    a = abs(x) + abs(y)
    a = a if a > 0.0 else 1.0
    up = y >= 0.0
    right = x >= 0.0
    base = (0.0 if right else 1.0) if up else (3.0 if right else 2.0)
    num = (y if right else -x) if up else (x if right else -y)
    return base + num / a


@nb.njit(cache=True, inline="always")
def _relative(c, s):
    """Pseudo-angle in (-2, 2]: monotone in the angle in (-pi, pi] of (c, s). Branch-free."""
    a = abs(c) + abs(s)
    a = a if a > 0.0 else 1.0
    t = s / a
    return t if c >= 0.0 else math.copysign(2.0, s) - t


@nb.njit(cache=True)
def _arcs(cols, weight, vis, x, y, h, ct, st, aim_h, subj_h, tan_h, tan_v, body, arcs, tmp):
    """Each live walk's yaw arc (unit end directions, pseudo-angle keys) and coefficients.

    `cols` is the packed walk array transposed (fields x walks). Returns the number of arcs
    written to the columns of `arcs`; dead walks (inside d0, out of view at any yaw) are skipped
    early, which on a real floor is most of them near any one cell.
    """
    n = cols.shape[1]
    ce = 1.0 / math.sqrt(1.0 + tan_h * tan_h * ct * ct)  # cos(eps), tan(eps) = tan_h ct
    se = tan_h * ct * ce
    a1 = tan_v * ct + st
    a2 = tan_v * ct - st
    b1f = tan_v * st - ct
    b2f = tan_v * st + ct
    vz = aim_h - h
    lim_f = (1.0 - D0_TOLERANCE) ** 2
    nh = 2 if body else 1
    count = 0
    for j in range(n):
        wj = weight[j] * vis[j]
        if wj <= 0.0:
            continue
        vx = cols[CX, j] - x
        vy = cols[CY, j] - y
        rho2 = vx * vx + vy * vy
        d2 = rho2 + vz * vz
        d0 = cols[D0, j]
        if d2 < d0 * d0 * lim_f or rho2 <= 0.0:
            continue
        inv_rc = 1.0 / math.sqrt(rho2)
        bx = vx * inv_rc
        by = vy * inv_rc
        # Running intersection, as directions relative to the centre bearing, and their keys.
        lo_c = 0.0
        lo_s = -1.0
        lo_k = -2.0
        hi_c = 0.0
        hi_s = 1.0
        hi_k = 2.0
        alive = True
        for e in range(2):
            ux = cols[SX + 2 * e, j] - x
            uy = cols[SY + 2 * e, j] - y
            r2 = ux * ux + uy * uy
            if r2 <= 0.0:
                alive = False
                break
            inv_r = 1.0 / math.sqrt(r2)
            cr = (bx * ux + by * uy) * inv_r
            sr = (bx * uy - by * ux) * inv_r
            for hk in range(nh):
                if body:
                    uz = (0.0 if hk == 0 else subj_h) - h
                else:
                    uz = aim_h - h
                # Horizontal half-width D = eps + asin(s) as (cos D, sin D), capped at 90 deg.
                s = tan_h * st * uz * inv_r * ce
                if s <= -1.0:
                    alive = False
                    break
                if s >= 1.0:
                    cd = 0.0
                    sd = 1.0
                else:
                    cs = math.sqrt(1.0 - s * s)
                    cd = ce * cs - se * s
                    sd = se * cs + ce * s
                    if sd < 0.0:
                        alive = False
                        break
                    if cd < 0.0:
                        cd = 0.0
                        sd = 1.0
                if body:
                    # cos(yaw offset) must lie in [c_lo, c_hi]; c_hi < 1 (visible only when
                    # looking past the corner) counts as out of view: conservative.
                    rho = r2 * inv_r
                    c_lo = -1.0
                    c_hi = 1.0
                    for cond in range(2):
                        a = (a1 if cond == 0 else a2) * rho
                        b = (b1f if cond == 0 else b2f) * uz
                        if a > 0.0:
                            c_lo = max(c_lo, -b / a)
                        elif a < 0.0:
                            c_hi = min(c_hi, -b / a)
                        elif b < 0.0:
                            c_hi = -2.0
                    if c_hi < 1.0 or c_lo > 1.0:
                        alive = False
                        break
                    if c_lo > cd:
                        cd = c_lo
                        sd = math.sqrt(max(0.0, 1.0 - c_lo * c_lo))
                l_c = cr * cd + sr * sd
                l_s = sr * cd - cr * sd
                k = _relative(l_c, l_s)
                if k > lo_k:
                    lo_k = k
                    lo_c = l_c
                    lo_s = l_s
                h_c = cr * cd - sr * sd
                h_s = sr * cd + cr * sd
                k = _relative(h_c, h_s)
                if k < hi_k:
                    hi_k = k
                    hi_c = h_c
                    hi_s = h_s
                if lo_k > hi_k:
                    alive = False
                    break
            if not alive:
                break
        if not alive:
            continue
        inv_d = 1.0 / math.sqrt(d2)
        cos_theta = abs(cols[NX, j] * vx + cols[NY, j] * vy) * inv_d
        ratio = min(1.0, d0 * inv_d)
        amp = wj * ratio * ratio * cos_theta * inv_d
        r = count
        lx = bx * lo_c - by * lo_s
        ly = by * lo_c + bx * lo_s
        hx = bx * hi_c - by * hi_s
        hy = by * hi_c + bx * hi_s
        arcs[LOX, r] = lx
        arcs[LOY, r] = ly
        arcs[HIX, r] = hx
        arcs[HIY, r] = hy
        arcs[P, r] = amp * ct * vx
        arcs[Q, r] = amp * ct * vy
        arcs[C, r] = amp * st * vz
        arcs[KLO, r] = _diamond(lx, ly)
        arcs[KHI, r] = _diamond(hx, hy)
        count += 1
    return count


@nb.njit(cache=True, inline="always")
def _bin_of(key):
    b = int(key * (BINS / 4.0))
    return BINS - 1 if b >= BINS else b


@nb.njit(cache=True)
def _solve_bin(b, arcs, entry_arc, entry_kind, start, stop, fx, fy, fc, edges, ev_key, ev_idx):
    """Exact maximum over bin b: sweep its few partial-arc end points in order.

    Entry kinds: 0 the arc starts in the bin, 1 it ends in the bin (active from the bin's lower
    edge), 2 both. Returns (value, direction x, direction y).
    """
    sx = fx
    sy = fy
    sc = fc
    m = 0
    for t in range(start, stop):
        r = entry_arc[t]
        kind = entry_kind[t]
        if kind == 1:
            sx += arcs[P, r]
            sy += arcs[Q, r]
            sc += arcs[C, r]
        if kind == 0 or kind == 2:
            ev_key[m] = arcs[KLO, r]
            ev_idx[m] = r  # add
            m += 1
        if kind == 1 or kind == 2:
            ev_key[m] = arcs[KHI, r]
            ev_idx[m] = -r - 1  # remove
            m += 1
    # Insertion sort by key; at equal keys additions first (closed arcs: both count there).
    for i in range(1, m):
        kk = ev_key[i]
        ii = ev_idx[i]
        j = i - 1
        while j >= 0 and (ev_key[j] > kk or (ev_key[j] == kk and ev_idx[j] < 0 and ii >= 0)):
            ev_key[j + 1] = ev_key[j]
            ev_idx[j + 1] = ev_idx[j]
            j -= 1
        ev_key[j + 1] = kk
        ev_idx[j + 1] = ii
    ax = edges[b, 0]
    ay = edges[b, 1]
    best = sx * ax + sy * ay + sc
    bx_ = ax
    by_ = ay
    i = 0
    while True:
        # Segment from (ax, ay) to the next event (or the bin's upper edge).
        if i < m:
            r = ev_idx[i]
            rr = r if r >= 0 else -r - 1
            if r >= 0:
                nx_ = arcs[LOX, rr]
                ny_ = arcs[LOY, rr]
            else:
                nx_ = arcs[HIX, rr]
                ny_ = arcs[HIY, rr]
        else:
            nx_ = edges[b + 1, 0]
            ny_ = edges[b + 1, 1]
        rad = math.hypot(sx, sy)
        if rad > 0.0 and ax * sy - ay * sx > 0.0 and sx * ny_ - sy * nx_ > 0.0:
            v = rad + sc
            if v > best:
                best = v
                bx_ = sx / rad
                by_ = sy / rad
        if i >= m:
            v = sx * nx_ + sy * ny_ + sc
            if v > best:
                best = v
                bx_ = nx_
                by_ = ny_
            break
        # Apply every event at this key: additions, evaluate at the point, then removals.
        key = ev_key[i]
        j = i
        while j < m and ev_key[j] == key and ev_idx[j] >= 0:
            r = ev_idx[j]
            sx += arcs[P, r]
            sy += arcs[Q, r]
            sc += arcs[C, r]
            j += 1
        v = sx * nx_ + sy * ny_ + sc
        if v > best:
            best = v
            bx_ = nx_
            by_ = ny_
        while j < m and ev_key[j] == key:
            r = ev_idx[j]
            if r >= 0:
                sx += arcs[P, r]
                sy += arcs[Q, r]
                sc += arcs[C, r]
            else:
                r = -r - 1
                sx -= arcs[P, r]
                sy -= arcs[Q, r]
                sc -= arcs[C, r]
            j += 1
        i = j
        ax = nx_
        ay = ny_
    return best, bx_, by_


@nb.njit(cache=True)
def best_yaw(walks, weight, vis, x, y, h, pitch, aim_h, subj_h, tan_h, tan_v, body, work):
    """Exact best (value, yaw) at a position for a fixed pitch. `work` from `make_work`."""
    arcs, entry_arc, entry_kind, entry_bin, ev_key, ev_idx, bins_f, tmp, cols = work
    ct = math.cos(pitch)
    st = math.sin(pitch)
    n = _arcs(cols, weight, vis, x, y, h, ct, st, aim_h, subj_h, tan_h, tan_v, body, arcs, tmp)
    # bins_f rows: 0..2 difference arrays of p, q, c; 3 partial bound; 4 entry counts.
    for b in range(BINS + 1):
        for r in range(5):
            bins_f[r, b] = 0.0
    m = 0
    first_live = -1
    for r in range(n):
        if arcs[KLO, r] < 0.0:
            continue
        if first_live < 0:
            first_live = r
        blo = _bin_of(arcs[KLO, r])
        bhi = _bin_of(arcs[KHI, r])
        bound = max(0.0, math.hypot(arcs[P, r], arcs[Q, r]) + arcs[C, r])
        wrapped = arcs[KHI, r] < arcs[KLO, r]
        if blo == bhi and not wrapped:
            entry_arc[m] = r
            entry_kind[m] = 2
            entry_bin[m] = blo
            m += 1
            bins_f[3, blo] += bound
            continue
        entry_arc[m] = r
        entry_kind[m] = 0
        entry_bin[m] = blo
        m += 1
        entry_arc[m] = r
        entry_kind[m] = 1
        entry_bin[m] = bhi
        m += 1
        bins_f[3, blo] += bound
        bins_f[3, bhi] += bound
        # Whole bins strictly between blo and bhi (going counter-clockwise, maybe through 0).
        first = blo + 1
        for part in range(2):
            if wrapped:
                lo_b = first if part == 0 else 0
                hi_b = BINS if part == 0 else bhi
            else:
                if part == 1:
                    break
                lo_b = first
                hi_b = bhi
            if hi_b > lo_b:
                bins_f[0, lo_b] += arcs[P, r]
                bins_f[1, lo_b] += arcs[Q, r]
                bins_f[2, lo_b] += arcs[C, r]
                bins_f[0, hi_b] -= arcs[P, r]
                bins_f[1, hi_b] -= arcs[Q, r]
                bins_f[2, hi_b] -= arcs[C, r]
    # Counting sort of the entries by bin (entry_bin reused as the sorted order's offsets).
    counts = np.zeros(BINS + 1, dtype=np.int64)
    for t in range(m):
        counts[entry_bin[t] + 1] += 1
    for b in range(BINS):
        counts[b + 1] += counts[b]
    order_arc = np.empty(m, dtype=np.int64)
    order_kind = np.empty(m, dtype=np.int64)
    fill = counts.copy()
    for t in range(m):
        b = entry_bin[t]
        order_arc[fill[b]] = entry_arc[t]
        order_kind[fill[b]] = entry_kind[t]
        fill[b] += 1
    # Covering sums per bin and their bounds.
    ub = np.empty(BINS)
    fx = np.empty(BINS)
    fy = np.empty(BINS)
    fc = np.empty(BINS)
    sx = 0.0
    sy = 0.0
    sc = 0.0
    for b in range(BINS):
        sx += bins_f[0, b]
        sy += bins_f[1, b]
        sc += bins_f[2, b]
        fx[b] = sx
        fy[b] = sy
        fc[b] = sc
        e0x = EDGES[b, 0]
        e0y = EDGES[b, 1]
        e1x = EDGES[b + 1, 0]
        e1y = EDGES[b + 1, 1]
        rad = math.hypot(sx, sy)
        if rad > 0.0 and e0x * sy - e0y * sx >= 0.0 and sx * e1y - sy * e1x >= 0.0:
            top = rad
        else:
            top = max(sx * e0x + sy * e0y, sx * e1x + sy * e1y)
        ub[b] = top + sc + bins_f[3, b]
    if first_live < 0:
        return 0.0, 0.0
    best = 0.0
    best_x = arcs[LOX, first_live]
    best_y = arcs[LOY, first_live]
    while True:
        b = int(np.argmax(ub))
        if ub[b] <= best * (1.0 + 1e-12) + 1e-300:
            break
        ub[b] = -1.0
        v, dx, dy = _solve_bin(
            b,
            arcs,
            order_arc,
            order_kind,
            counts[b],
            counts[b + 1],
            fx[b],
            fy[b],
            fc[b],
            EDGES,
            ev_key,
            ev_idx,
        )
        if v > best:
            best = v
            best_x = dx
            best_y = dy
    return best, math.atan2(best_y, best_x)


@nb.njit(cache=True)
def make_work(walks):
    """Scratch buffers for `best_yaw` (one set per thread), with the walks transposed."""
    n = walks.shape[0]
    cols = np.ascontiguousarray(walks.T)
    tmp = np.empty((5, n + 1))
    arcs = np.empty((ARC_FIELDS, n + 1))
    entry_arc = np.empty(2 * n + 2, dtype=np.int64)
    entry_kind = np.empty(2 * n + 2, dtype=np.int64)
    entry_bin = np.empty(2 * n + 2, dtype=np.int64)
    ev_key = np.empty(2 * n + 2)
    ev_idx = np.empty(2 * n + 2, dtype=np.int64)
    bins_f = np.empty((5, BINS + 1))
    return arcs, entry_arc, entry_kind, entry_bin, ev_key, ev_idx, bins_f, tmp, cols


@nb.njit(cache=True)
def _ascend(
    walks,
    weight,
    vis,
    x,
    y,
    h,
    pitch0,
    aim_h,
    subj_h,
    tan_h,
    tan_v,
    body,
    fit_pitch,
    rounds,
    pitch_lim,
    work,
    buf,
):
    """Exact yaw for the pitch, then (with fit_pitch) exact pitch for the yaw, alternating."""
    pitch = pitch0
    best, yaw = best_yaw(
        walks, weight, vis, x, y, h, pitch, aim_h, subj_h, tan_h, tan_v, body, work
    )
    if not fit_pitch:
        return best, yaw, pitch
    for _ in range(rounds):
        cnt = _pitch_terms(
            walks, weight, vis, x, y, h, yaw, aim_h, subj_h, tan_h, tan_v, body, pitch_lim, buf
        )
        v2, p2 = _sweep(
            buf[:cnt, 0], buf[:cnt, 1], buf[:cnt, 2], buf[:cnt, 3], buf[:cnt, 4], cnt, False
        )
        if v2 <= best * (1.0 + 1e-12):
            break
        best = v2
        pitch = p2
        v3, y3 = best_yaw(
            walks, weight, vis, x, y, h, pitch, aim_h, subj_h, tan_h, tan_v, body, work
        )
        if v3 <= best * (1.0 + 1e-12):
            break
        best = v3
        yaw = y3
    return best, yaw, pitch


@nb.njit(cache=True)
def best_orientation(
    walks,
    weight,
    vis,
    x,
    y,
    h,
    pitch_starts,
    aim_h,
    subj_h,
    tan_h,
    tan_v,
    body,
    fit_pitch,
    rounds,
    pitch_lim,
    work,
    buf,
):
    """Best (value, yaw, pitch) at (x, y, h): coordinate ascent from each pitch start."""
    best = -1.0
    best_yaw_ = 0.0
    best_pitch = pitch_starts[0]
    m = pitch_starts.shape[0] if fit_pitch else 1
    for k in range(m):
        v, a, t = _ascend(
            walks,
            weight,
            vis,
            x,
            y,
            h,
            pitch_starts[k],
            aim_h,
            subj_h,
            tan_h,
            tan_v,
            body,
            fit_pitch,
            rounds,
            pitch_lim,
            work,
            buf,
        )
        if v > best:
            best = v
            best_yaw_ = a
            best_pitch = t
    return best, best_yaw_, best_pitch


@nb.njit(cache=True, parallel=True)
def surface_kernel(
    walks,
    weight,
    vis,
    xs,
    ys,
    mask,
    h,
    pitch_starts,
    aim_h,
    subj_h,
    tan_h,
    tan_v,
    body,
    fit_pitch,
    rounds,
    pitch_lim,
):
    """Best single-camera objective and orientation at every unmasked cell (ny, nx).

    With pitch fitted, each cell also starts from its left neighbour's best pitch: the best
    pitch varies slowly over the floor, so this start usually lands on the optimum at once.
    """
    nyc = ys.shape[0]
    nxc = xs.shape[0]
    value = np.zeros((nyc, nxc))
    yaw = np.zeros((nyc, nxc))
    pitch = np.zeros((nyc, nxc))
    n = walks.shape[0]
    ns = pitch_starts.shape[0]
    for iy in nb.prange(nyc):
        work = make_work(walks)
        buf = np.empty((2 * n + 1, 5))
        starts = np.empty(ns + 1)
        starts[1:] = pitch_starts
        have_prev = False
        for ix in range(nxc):
            if not mask[iy, ix]:
                continue
            if fit_pitch and have_prev:
                starts[0] = pitch[iy, ix - 1] if mask[iy, ix - 1] else pitch_starts[0]
                s = starts
            else:
                s = pitch_starts
            v, a, t = best_orientation(
                walks,
                weight,
                vis,
                xs[ix],
                ys[iy],
                h,
                s,
                aim_h,
                subj_h,
                tan_h,
                tan_v,
                body,
                fit_pitch,
                rounds,
                pitch_lim,
                work,
                buf,
            )
            value[iy, ix] = v
            yaw[iy, ix] = a
            pitch[iy, ix] = t
            have_prev = True
    return value, yaw, pitch


@nb.njit(cache=True, parallel=True)
def points_kernel(
    walks,
    weight,
    vis,
    px,
    py,
    h,
    pitch_starts,
    aim_h,
    subj_h,
    tan_h,
    tan_v,
    body,
    fit_pitch,
    rounds,
    pitch_lim,
):
    """`best_orientation` at a list of positions (the optimizer's pattern-search probes)."""
    m = px.shape[0]
    value = np.zeros(m)
    yaw = np.zeros(m)
    pitch = np.zeros(m)
    n = walks.shape[0]
    for i in nb.prange(m):
        work = make_work(walks)
        buf = np.empty((2 * n + 1, 5))
        v, a, t = best_orientation(
            walks,
            weight,
            vis,
            px[i],
            py[i],
            h,
            pitch_starts,
            aim_h,
            subj_h,
            tan_h,
            tan_v,
            body,
            fit_pitch,
            rounds,
            pitch_lim,
            work,
            buf,
        )
        value[i] = v
        yaw[i] = a
        pitch[i] = t
    return value, yaw, pitch
