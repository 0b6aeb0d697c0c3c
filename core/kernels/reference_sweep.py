"""The straightforward exact kernel: sort every in-view arc end point, sweep (reference, baseline).

Kept beside the fast kernels of `vantage.core.kernels.best_yaw` as the plain implementation they are
tested against (tests/test_kernels_vs_sweep.py) and as the benchmark's baseline surface.

For a camera at a fixed position and pitch, a walk's contribution to the single-camera objective is
`P cos(yaw) + Q sin(yaw) + C` on the arc of yaws that keeps the walk in view, and zero elsewhere
(DESIGN.md section 3, "useful structure"). The best yaw is found exactly by sweeping the arcs'
end points in order while keeping running sums; the best pitch at a fixed yaw likewise.

Walk data are passed as a (N, WALK_FIELDS) float64 array (`vantage.core.kernels.walk_layout`).

The plain numpy model in `vantage.core.model.observability` is the reference these are tested
against.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from vantage.core.kernels.pair_factor import pair_factor, pair_work
from vantage.core.kernels.walk_layout import (
    CX,
    CY,
    D0,
    D0_TOLERANCE,
    NX,
    NY,
    SX,
    SY,
    TWO_PI,
    cos_window,
)


@nb.njit(cache=True, inline="always")
def _wrap(a: float) -> float:
    """Angle into [-pi, pi)."""
    return (a + math.pi) % TWO_PI - math.pi


@nb.njit(cache=True)
def sweep_intervals(lo, hi, p, q, c, n, wrap):
    """Maximise sum of (p cos a + q sin a + c) over the intervals [lo, hi] that contain a.

    Intervals are closed. Returns (best value, best angle); value 0 (nothing in view) when no
    interval gives more. With `wrap` the angle is periodic and intervals lie in [-pi, pi].
    """
    m = 2 * n
    keys = np.empty(m)
    for i in range(n):
        keys[i] = lo[i]
        keys[n + i] = hi[i]
    order = np.argsort(keys, kind="mergesort")
    # mergesort is stable and starts (index < n) were placed first: at equal angles every
    # interval that starts there is added before any that ends there, so the closed end point
    # sees both — the optimum often sits exactly where one walk leaves view and another enters.
    sx = 0.0
    sy = 0.0
    sc = 0.0
    best = 0.0
    best_angle = 0.0 if n == 0 else 0.5 * (lo[0] + hi[0])
    i = 0
    while i < m:
        a = keys[order[i]]
        j = i
        while j < m and keys[order[j]] == a and order[j] < n:
            k = order[j]
            sx += p[k]
            sy += q[k]
            sc += c[k]
            j += 1
        value = sx * math.cos(a) + sy * math.sin(a) + sc
        if value > best:
            best = value
            best_angle = a
        while j < m and keys[order[j]] == a:
            k = order[j]
            if k < n:
                sx += p[k]
                sy += q[k]
                sc += c[k]
            else:
                k -= n
                sx -= p[k]
                sy -= q[k]
                sc -= c[k]
            j += 1
        i = j
        if i < m:
            b = keys[order[i]]
            r = math.hypot(sx, sy)
            if r > 0.0 and b > a:
                peak = math.atan2(sy, sx)
                if wrap:
                    peak = a + (peak - a) % TWO_PI
                if a < peak < b and r + sc > best:
                    best = r + sc
                    best_angle = peak
    return best, best_angle


@nb.njit(cache=True)
def walk_yaw_interval(walks, j, x, y, h, st, eps, mh, a1, a2, b1f, b2f, tan_h, aim_h, subj_h, body):
    """Walk j's in-view yaw interval (alive, lo, hi), in radians relative to its centre bearing.

    Corners visible only when looking past them count as out of view, and the interval is cut
    to (-pi, pi): both conservative.
    """
    vx = walks[j, CX] - x
    vy = walks[j, CY] - y
    rho_c = math.hypot(vx, vy)
    lo = -math.pi
    hi = math.pi
    alive = True
    for e in range(2):
        ux = walks[j, SX + 2 * e] - x
        uy = walks[j, SY + 2 * e] - y
        rho = math.hypot(ux, uy)
        if rho > 0.0 and rho_c > 0.0:
            rel = math.atan2(vx * uy - vy * ux, vx * ux + vy * uy)
        else:
            rel = 0.0
        nh = 2 if body else 1
        for hk in range(nh):
            if body:
                uz = (0.0 if hk == 0 else subj_h) - h
            else:
                uz = aim_h - h
            # Horizontal: rho |sin dl| <= tan_h (ct rho cos dl + st uz), |dl| <= half.
            if rho > 0.0:
                s = tan_h * st * uz / (rho * mh)
                if s >= 1.0:
                    half = math.pi
                elif s <= -1.0:
                    alive = False
                    break
                else:
                    half = eps + math.asin(s)
                    if half < 0.0:
                        alive = False
                        break
            else:
                if st * uz < 0.0:
                    alive = False
                    break
                half = math.pi
            if body:
                # cos(dl) must lie in [c_lo, c_hi]; a window that excludes cos = 1 (the point
                # visible only when looking past it) is treated as out of view: conservative.
                c_lo, c_hi = cos_window(a1, a2, b1f, b2f, rho, uz)
                if c_hi < 1.0 or c_lo > 1.0:
                    alive = False
                    break
                if c_lo > -1.0:
                    half = min(half, math.acos(c_lo))
            lo = max(lo, rel - half)
            hi = min(hi, rel + half)
            if lo > hi:
                alive = False
                break
        if not alive:
            break
    return alive, lo, hi


@nb.njit(cache=True)
def yaw_terms(walks, wv, x, y, pitch, cm, out):
    """Fill `out` (N, 5: lo, hi, p, q, c) with each walk's yaw arc and cosine coefficients, for
    the pair factor `wv` at (x, y) and the camera model `cm`.

    Returns the number of arcs written (a walk may give two arcs when it straddles yaw = pi).
    """
    h, aim_h, subj_h, tan_h, tan_v, body = cm
    n = walks.shape[0]
    ct = math.cos(pitch)
    st = math.sin(pitch)
    eps = math.atan(tan_h * ct)
    mh = math.sqrt(1.0 + tan_h * tan_h * ct * ct)
    # Vertical in-view conditions are linear in c = cos(yaw - corner bearing): a*c + b >= 0.
    a1 = tan_v * ct + st
    a2 = tan_v * ct - st
    b1f = tan_v * st - ct
    b2f = tan_v * st + ct
    vz = aim_h - h
    count = 0
    for j in range(n):
        if wv[j] <= 0.0:
            continue
        vx = walks[j, CX] - x
        vy = walks[j, CY] - y
        d2 = vx * vx + vy * vy + vz * vz
        d0 = walks[j, D0]
        if d2 < (d0 * (1.0 - D0_TOLERANCE)) ** 2 or d2 <= 0.0:
            continue
        d = math.sqrt(d2)
        rho_c = math.hypot(vx, vy)
        beta_c = math.atan2(vy, vx) if rho_c > 0.0 else 0.0
        alive, lo, hi = walk_yaw_interval(
            walks, j, x, y, h, st, eps, mh, a1, a2, b1f, b2f, tan_h, aim_h, subj_h, body
        )
        if not alive:
            continue
        cos_theta = abs(walks[j, NX] * vx + walks[j, NY] * vy) / d
        ratio = min(1.0, d0 / d)
        amp = wv[j] * ratio * ratio * cos_theta
        p = amp * ct * vx / d
        q = amp * ct * vy / d
        cc = amp * st * vz / d
        width = hi - lo
        if width >= TWO_PI:
            start = -math.pi
            width = TWO_PI
        else:
            start = _wrap(beta_c + lo)
        end = start + width
        if end > math.pi:
            out[count, 0] = start
            out[count, 1] = math.pi
            out[count, 2] = p
            out[count, 3] = q
            out[count, 4] = cc
            count += 1
            out[count, 0] = -math.pi
            out[count, 1] = end - TWO_PI
        else:
            out[count, 0] = start
            out[count, 1] = end
        out[count, 2] = p
        out[count, 3] = q
        out[count, 4] = cc
        count += 1
    return count


@nb.njit(cache=True)
def pitch_terms(walks, wv, x, y, yaw, cm, lim, out):
    """Fill `out` with each walk's pitch interval (within [-lim, lim]) and cosine coefficients."""
    h, aim_h, subj_h, tan_h, tan_v, body = cm
    n = walks.shape[0]
    cy = math.cos(yaw)
    sy = math.sin(yaw)
    vz = aim_h - h
    count = 0
    for j in range(n):
        if wv[j] <= 0.0:
            continue
        vx = walks[j, CX] - x
        vy = walks[j, CY] - y
        d2 = vx * vx + vy * vy + vz * vz
        d0 = walks[j, D0]
        if d2 < (d0 * (1.0 - D0_TOLERANCE)) ** 2 or d2 <= 0.0:
            continue
        d = math.sqrt(d2)
        lo = -lim
        hi = lim
        alive = True
        for e in range(2):
            ux = walks[j, SX + 2 * e] - x
            uy = walks[j, SY + 2 * e] - y
            along = cy * ux + sy * uy  # horizontal component along the yaw
            across = sy * ux - cy * uy  # image-right component, independent of pitch
            nh = 2 if body else 1
            for hk in range(nh):
                if body:
                    uz = (0.0 if hk == 0 else subj_h) - h
                else:
                    uz = aim_h - h
                # Horizontal: along*ct + uz*st >= |across| / tan_h.
                m = math.hypot(along, uz)
                need = abs(across) / tan_h
                if m < need or m == 0.0:
                    if not (m == 0.0 and need == 0.0):
                        alive = False
                        break
                    continue
                g = math.atan2(uz, along)
                half = math.acos(min(1.0, need / m))
                lo = max(lo, g - half)
                hi = min(hi, g + half)
                if body:
                    # tan_v z -/+ y >= 0, each M cos(pitch - g) >= 0: a half-turn arc.
                    for cond in range(2):
                        if cond == 0:
                            pa = tan_v * along - uz
                            pb = tan_v * uz + along
                        else:
                            pa = tan_v * along + uz
                            pb = tan_v * uz - along
                        g2 = math.atan2(pb, pa)
                        lo = max(lo, g2 - 0.5 * math.pi)
                        hi = min(hi, g2 + 0.5 * math.pi)
                if lo > hi:
                    alive = False
                    break
            if not alive:
                break
        if not alive:
            continue
        cos_theta = abs(walks[j, NX] * vx + walks[j, NY] * vy) / d
        ratio = min(1.0, d0 / d)
        amp = wv[j] * ratio * ratio * cos_theta
        out[count, 0] = lo
        out[count, 1] = hi
        out[count, 2] = amp * (cy * vx + sy * vy) / d
        out[count, 3] = amp * vz / d
        out[count, 4] = 0.0
        count += 1
    return count


@nb.njit(cache=True, parallel=True)
def yaw_surface_kernel(walks, base, sight, xs, ys, pitch, cm):
    """Best single-camera value at every cell for a fixed pitch: the benchmark's baseline.

    Exact per cell (the planar model keeps pitch 0); one sort of all arc end points per cell.
    """
    value = np.zeros((ys.shape[0], xs.shape[0]))
    n = walks.shape[0]
    cols = np.ascontiguousarray(walks.T)
    for iy in nb.prange(ys.shape[0]):
        buf = np.empty((2 * n + 1, 5))
        factor = pair_work(sight, n)
        for ix in range(xs.shape[0]):
            wv = pair_factor(base, sight, cols, xs[ix], ys[iy], cm, factor)
            cnt = yaw_terms(walks, wv, xs[ix], ys[iy], pitch, cm, buf)
            value[iy, ix] = sweep_intervals(buf[:cnt, 0], buf[:cnt, 1], buf[:cnt, 2], buf[:cnt, 3],
                                   buf[:cnt, 4], cnt, True)[0]  # fmt: skip
    return value
