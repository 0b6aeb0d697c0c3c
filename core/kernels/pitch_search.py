"""The best (yaw, pitch) at a position, certified: branch and bound over pitch intervals.

At a fixed pitch the best yaw is exact (`vantage.core.kernels.best_yaw.best_yaw`); pitch is the hard
direction, because a walk may be in view only inside a pitch window a degree wide. Here every
pitch interval [tc - D, tc + D] gets an upper bound from one relaxed yaw sweep at its centre:

1. Turning a zero-roll camera from pitch tc by d (|d| <= D) rotates it about its own right axis,
   which shifts every point's vertical image angle by exactly d and multiplies its depth by
   cos(d) + tan(psi) sin(d) <= cos(D) + tan(beta + D) sin(D) = k (psi its vertical angle at tc,
   beta half the vertical field of view). So whatever is in view at some pitch of the interval
   is in view at tc for a lens with tan(beta + D) vertically and k tan_h horizontally: the
   relaxed sweep counts every walk that could count.
2. A walk's score is its amplitude times its centre's depth (the cosine of the angle off the
   optical axis); over the interval that depth grows by at most the same factor, taken per walk
   from the vertical angle its centre can have on its relaxed arc (near the image centre the
   factor is ~1 + D^2 / 2, at the image edge ~1 + tan(beta) D). The relaxed sweep's best value
   is then an upper bound of the interval's.

Intervals are split, best bound first, each split scoring the exact best yaw at the centre pitch (a
lower bound), until no interval's bound is more than `tol` above the best pose found: that pose is
within `tol` of the optimum over yaw and pitch in [-lim, lim]. Body check only (the path check has
no vertical limit, so 1. does not apply). The certificate is relative to the kernels' in-view arcs,
whose two documented simplifications (see `vantage.core.kernels.best_yaw`) can only drop yaws in
rare steep views.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from vantage.core.kernels.arc_search import best_on_arcs
from vantage.core.kernels.best_yaw import HIX, HIY, LOX, LOY, best_yaw, lens_is_tight, pitched_arcs
from vantage.core.kernels.best_yaw import C as _C
from vantage.core.kernels.best_yaw import P as _P
from vantage.core.kernels.best_yaw import Q as _Q
from vantage.core.kernels.camera_model import CameraModel
from vantage.core.kernels.view_arcs import lens_at, lens_max
from vantage.core.kernels.walk_layout import CX, CY

__all__ = ["certified_orientation", "relaxed_bound", "relaxed_lens", "relaxed_sweep"]

INITIAL_WIDTH = math.radians(36.0)  # the first partition (24: 355, 36: 240, 60: 245 us)
MIN_WIDTH = math.radians(0.01)  # intervals are not split below this (gap reported)
MAX_NODES = 256  # open intervals kept at once (gap reported when full)
MAX_DILATED = math.radians(80.0)  # beta + D stays below this (far from the 90 degree pole)


@nb.njit(cache=True)
def relaxed_lens(tan_h: float, tan_v: float, half: float):
    """(tan_h', tan_v', k): the lens whose view at pitch tc holds every view of the interval
    tc +- half, and the largest depth factor k over it."""
    tv = math.tan(math.atan(tan_v) + half)
    k = math.cos(half) + tv * math.sin(half)
    return tan_h * k, tv, k


@nb.njit(cache=True, error_model="numpy")
def _walk_factors(cols, arcs, x, y, vz, ct, st, half, tan_cap, k_cap):
    """Scale each walk's coefficients by the largest growth of its centre's depth over the
    interval: from the largest vertical angle |psi| its centre has at pitch tc on its relaxed
    arc (found at the arc's end farthest from its bearing, or straight at it), capped by the
    relaxed lens's edge. Branch-free; a dead or odd column gets the cap."""
    th = math.tan(half)
    ch = math.cos(half)
    sh = math.sin(half)
    for j in range(cols.shape[1]):
        vx = cols[CX, j] - x
        vy = cols[CY, j] - y
        rho = math.sqrt(vx * vx + vy * vy)
        inv = 1.0 / rho
        c_lo = (arcs[LOX, j] * vx + arcs[LOY, j] * vy) * inv
        c_hi = (arcs[HIX, j] * vx + arcs[HIY, j] * vy) * inv
        f0 = rho * (c_lo if c_lo < c_hi else c_hi)  # the centre's least forward distance
        z0 = f0 * ct + vz * st
        z1 = rho * ct + vz * st
        t0 = abs(vz * ct - f0 * st) / z0
        t1 = abs(vz * ct - rho * st) / z1
        t = t0 if t0 > t1 else t1  # tan |psi| is monotone in the forward distance
        cap = lens_at(tan_cap, j)
        ok = (f0 > 0.0) & (z0 > 0.0) & (z1 > 0.0) & (t < cap)
        t = t if ok else cap
        k = math.sqrt(1.0 + t * t) if t <= th else ch + t * sh
        kc = lens_at(k_cap, j)
        k = k if k < kc else kc
        arcs[_P, j] *= k
        arcs[_Q, j] *= k
        arcs[_C, j] *= k


@nb.njit(cache=True)
def relaxed_bound(walks, wv, x, y, tc, half, cm, work):
    """(bound, yaw): no pose at (x, y) with pitch in tc +- half scores more than `bound` (body
    check: `cm.body` must be True, see `relaxed_sweep`)."""
    th, tv, k_cap = relaxed_lens(cm.tan_h, cm.tan_v, half)
    relaxed = CameraModel(cm.h, cm.aim_h, cm.subj_h, th, tv, cm.body)
    return relaxed_sweep(walks, wv, x, y, tc, half, relaxed, k_cap, work)


@nb.njit(cache=True)
def relaxed_sweep(walks, wv, x, y, tc, half, relaxed, k_cap, work):
    """`relaxed_bound` for a camera model whose lens is already relaxed (`relaxed.tan_h`,
    `relaxed.tan_v` and `k_cap`: numbers, or one per walk: the position search widens each
    walk's lens by its own angle).

    `relaxed.body` is always True (the body check) but comes in as a runtime value: passed as
    the literal True, numba compiles the corner pass a second time specialised on it, 40 of
    the demo's 150 s of cold compile, for no measurable speed."""
    arcs, _, cols, bnb = work
    ct = math.cos(tc)
    st = math.sin(tc)
    n = pitched_arcs(walks, cols, wv, x, y, relaxed, ct, st, arcs)
    th = relaxed.tan_h
    tv = relaxed.tan_v
    _walk_factors(cols, arcs, x, y, relaxed.aim_h - relaxed.h, ct, st, half, tv, k_cap)
    top = lens_max(k_cap)
    for j in range(cols.shape[1], n):  # walks the vectorised pass handed back: the cap
        arcs[_P, j] *= top
        arcs[_Q, j] *= top
        arcs[_C, j] *= top
    tight = lens_is_tight(lens_max(th), lens_max(tv))
    value, dx, dy = best_on_arcs(arcs, n, False, tight, 0.0, bnb)
    return value, math.atan2(dy, dx)


@nb.njit(cache=True)
def certified_orientation(walks, wv, x, y, value, yaw, pitch, cm, lim, tol, work):
    """(value, yaw, pitch, gap): the best pose at (x, y) with pitch in [-lim, lim], starting
    from a known pose (value, yaw, pitch). `gap` is proven: no pose scores more than
    value * (1 + gap). It is at most `tol` unless an interval reached `MIN_WIDTH` or the node
    store filled up. Body check only: `cm.body` must be True (a runtime value, see
    `relaxed_sweep`)."""
    beta = math.atan(cm.tan_v)
    if beta >= MAX_DILATED:
        return value, yaw, pitch, np.inf  # a lens this tall: no useful relaxation
    width = min(INITIAL_WIDTH, 2.0 * (MAX_DILATED - beta))
    count = int(math.ceil(2.0 * lim / width))
    width = 2.0 * lim / count
    lo = np.empty(MAX_NODES)
    hi = np.empty(MAX_NODES)
    ub = np.empty(MAX_NODES)
    n = 0
    dropped = 0.0  # the highest bound of an interval discarded (pruned or given up on)
    for i in range(count):
        t0 = -lim + i * width
        b, _ = relaxed_bound(walks, wv, x, y, t0 + 0.5 * width, 0.5 * width, cm, work)
        if b > value * (1.0 + tol):
            lo[n] = t0
            hi[n] = t0 + width
            ub[n] = b
            n += 1
        else:
            dropped = max(dropped, b)
    while n > 0:
        m = 0
        for i in range(1, n):
            if ub[i] > ub[m]:
                m = i
        if ub[m] <= value * (1.0 + tol):
            break
        t0 = lo[m]
        t1 = hi[m]
        top = ub[m]
        n -= 1
        lo[m] = lo[n]
        hi[m] = hi[n]
        ub[m] = ub[n]
        tc = 0.5 * (t0 + t1)
        v, a = best_yaw(walks, wv, x, y, tc, cm, work)
        if v > value:
            value, yaw, pitch = v, a, tc
        if t1 - t0 <= MIN_WIDTH or n + 2 > MAX_NODES:
            dropped = max(dropped, top)
            continue
        for side in range(2):
            c0 = t0 if side == 0 else tc
            c1 = tc if side == 0 else t1
            b, _ = relaxed_bound(walks, wv, x, y, 0.5 * (c0 + c1), 0.5 * (c1 - c0), cm, work)
            if b > value * (1.0 + tol):
                lo[n] = c0
                hi[n] = c1
                ub[n] = b
                n += 1
            else:
                dropped = max(dropped, b)
    top = dropped
    for i in range(n):
        top = max(top, ub[i])
    if value > 0.0:
        gap = max(0.0, top / value - 1.0)
    else:
        gap = 0.0 if top <= 0.0 else np.inf
    return value, yaw, pitch, gap
