"""Every walk's in-view yaw arc for a pitched camera, in one vectorised pass over the walks.

The same arcs as the scalar general path of `vantage.core.kernels.best_yaw._arcs` (corner tests of
DESIGN.md section 3, with its two conservative simplifications), written branch-free so that LLVM
vectorises the loop over walks: every corner is evaluated (a walk found dead stays dead) and the
per-corner choices are selects. The body check's four corners dominate the mounted model's cost.

Output: walk j's arc in column j of an arc array in `vantage.core.kernels.arc_search`'s layout (KLO
    < 0: not in view). The rare walk that needs more (a corner seen only when looking past it, which
    gives two arcs, or a corner needing over 90 degrees of yaw half-width) gets KHI = `REDO` and is
    left to the scalar path.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
from numba.core import types
from numba.extending import overload

from vantage.core.kernels.walk_layout import (
    CX,
    CY,
    D0,
    D0_TOLERANCE,
    EX,
    EY,
    NX,
    NY,
    SX,
    SY,
)

__all__ = ["REDO", "corner_pass", "lens_at", "lens_max"]

_LOX, _LOY, _HIX, _HIY, _P, _Q, _C, _KLO, _KHI = range(9)
REDO = -2.0  # KHI of a walk's column: hand this walk back to the scalar path


def lens_at(a, j):
    """Walk j's value of a lens constant given as a number (every walk) or per walk."""
    return a[j] if isinstance(a, np.ndarray) else a


def lens_max(a):
    """The largest value of a lens constant given as a number or per walk."""
    return float(np.max(a)) if isinstance(a, np.ndarray) else a


@overload(lens_at, inline="always")
def _lens_at_impl(a, j):
    if isinstance(a, types.Array):
        return lambda a, j: a[j]
    return lambda a, j: a


@overload(lens_max, inline="always")
def _lens_max_impl(a):
    if isinstance(a, types.Array):
        return lambda a: np.max(a)
    return lambda a: a


_R2 = math.sqrt(2.0)
KEY_MAX = 2.0 * _R2  # the key of angle pi; every key lies in (-KEY_MAX, KEY_MAX]


@nb.njit(cache=True, inline="always", error_model="numpy")
def _unit_key(c, s):
    """A key monotone in the angle in (-pi, pi] of the unit vector (c, s), without division:
    per octant the coordinate that varies fastest there (slope >= 1/sqrt(2)), shifted to join
    up. Same sign as the angle. (Divisions limit these vectorised loops.)"""
    ac = abs(c)
    as_ = abs(s)
    k_side = (2.0 * _R2 - s) if s >= 0.0 else (-2.0 * _R2 - s)
    k = (c - _R2) if -s > ac else k_side
    k = (_R2 - c) if s > ac else k
    return s if c >= as_ else k


@nb.njit(cache=True, inline="always", error_model="numpy")
def _diamond(x, y):
    """Pseudo-angle in [0, 4): monotone in atan2(y, x) taken in [0, 2 pi)."""
    a = abs(x) + abs(y)
    a = a if a > 0.0 else 1.0
    up = y >= 0.0
    right = x >= 0.0
    base = (0.0 if right else 1.0) if up else (3.0 if right else 2.0)
    num = (y if right else -x) if up else (x if right else -y)
    return base + num / a


@nb.njit(cache=True, inline="always", error_model="numpy")
def _corner(cr, sr, rho, inv_r, uz, k, state):
    """One corner's yaw window intersected into both sides' running arcs (branch-free).

    (cr, sr): the corner's direction relative to the walk's centre bearing; rho, inv_r: its
    horizontal distance and inverse; uz: its height above the camera; `k` the camera's
    constants; `state` the running arcs and flags, returned updated. Written as a function
    called four times, not a loop, so that the loop over walks is innermost and vectorises.
    """
    k_s, ce, se, a1, a2, b1f, b2f, inv_a1, inv_a2, body = k
    (lo_c0, lo_s0, lo_k0, hi_c0, hi_s0, hi_k0, lo_c1, lo_s1, lo_k1, hi_c1, hi_s1, hi_k1,
     dead, any_hole, wide) = state  # fmt: skip
    # Horizontal half-width D = eps + asin(s) as (cos D, sin D), capped at 90 deg.
    s = k_s * uz * inv_r
    dead = dead | (s <= -1.0)
    s_in = s if s < 1.0 else 1.0
    s_in = s_in if s_in > -1.0 else -1.0
    cs = math.sqrt(1.0 - s_in * s_in)
    cd = ce * cs - se * s_in
    sd = se * cs + ce * s_in
    dead = dead | ((s < 1.0) & (sd < 0.0))
    capped = (s >= 1.0) | (cd < 0.0)
    wide = wide | capped
    cd = 0.0 if capped else cd
    sd = 1.0 if capped else sd
    # Body check: cos(yaw offset) within [c_lo, c_hi].
    aa1 = a1 * rho
    bb1 = b1f * uz
    aa2 = a2 * rho
    bb2 = b2f * uz
    # -bb / aa without a division: 1 / rho is inv_r and 1 / a the camera's constant (used only
    # where aa != 0).
    q1 = -bb1 * inv_r * inv_a1
    q2 = -bb2 * inv_r * inv_a2
    c_lo = -1.0
    c_hi = 1.0
    c_lo = q1 if (aa1 > 0.0) & (q1 > c_lo) else c_lo
    c_hi = q1 if (aa1 < 0.0) & (q1 < c_hi) else c_hi
    c_hi = -2.0 if ((aa1 == 0.0) & (bb1 < 0.0)) else c_hi
    c_lo = q2 if (aa2 > 0.0) & (q2 > c_lo) else c_lo
    c_hi = q2 if (aa2 < 0.0) & (q2 < c_hi) else c_hi
    c_hi = -2.0 if ((aa2 == 0.0) & (bb2 < 0.0)) else c_hi
    c_lo = c_lo if body else -1.0
    c_hi = c_hi if body else 1.0
    raise_cd = c_lo > cd
    cd = c_lo if raise_cd else cd
    t_lo = 1.0 - c_lo * c_lo
    sd = math.sqrt(t_lo if t_lo > 0.0 else 0.0) if raise_cd else sd
    dead = dead | (c_hi < cd) | (c_lo > 1.0)
    hole = c_hi < 1.0
    any_hole = any_hole | hole
    cm = c_hi if hole else 1.0
    t_m = 1.0 - cm * cm
    sm = math.sqrt(t_m if t_m > 0.0 else 0.0)
    # Side 0 (left): [rel + Dmin, rel + D] with a hole, else [rel - D, rel + D].
    wl_c = cr * cd + sr * sd  # rel - D
    wl_s = sr * cd - cr * sd
    wh_c = cr * cd - sr * sd  # rel + D
    wh_s = sr * cd + cr * sd
    l_c = (cr * cm - sr * sm) if hole else wl_c
    l_s = (sr * cm + cr * sm) if hole else wl_s
    k = _unit_key(l_c, l_s)
    up = k > lo_k0
    lo_k0 = k if up else lo_k0
    lo_c0 = l_c if up else lo_c0
    lo_s0 = l_s if up else lo_s0
    k = _unit_key(wh_c, wh_s)
    dn = k < hi_k0
    hi_k0 = k if dn else hi_k0
    hi_c0 = wh_c if dn else hi_c0
    hi_s0 = wh_s if dn else hi_s0
    # Side 1 (right): [rel - D, rel - Dmin] with a hole, else the whole arc.
    h_c = (cr * cm + sr * sm) if hole else wh_c
    h_s = (sr * cm - cr * sm) if hole else wh_s
    k = _unit_key(wl_c, wl_s)
    up = k > lo_k1
    lo_k1 = k if up else lo_k1
    lo_c1 = wl_c if up else lo_c1
    lo_s1 = wl_s if up else lo_s1
    k = _unit_key(h_c, h_s)
    dn = k < hi_k1
    hi_k1 = k if dn else hi_k1
    hi_c1 = h_c if dn else hi_c1
    hi_s1 = h_s if dn else hi_s1
    return (
        lo_c0, lo_s0, lo_k0, hi_c0, hi_s0, hi_k0, lo_c1, lo_s1, lo_k1, hi_c1, hi_s1, hi_k1,
        dead, any_hole, wide,
    )  # fmt: skip


@nb.njit(cache=True, error_model="numpy")
def corner_pass(cols, wv, x, y, cm, ct, st, arcs):
    """Walk j's arc in column j (KLO < 0: none), or KHI = `REDO`: hand walk j back.

    `cm`: the camera model (`vantage.core.kernels.camera_model`), its lens as numbers or per
    walk (arrays: the position search widens each walk's lens by its own angle); `wv` the pair
    factor at (x, y). No min/max builtins: numba's versions, like more than about ten arrays
    streamed per iteration, stop LLVM vectorising this loop.
    """
    h, aim_h, subj_h, tan_h, tan_v, body = cm
    n = cols.shape[1]
    vz = aim_h - h
    lim_f = (1.0 - D0_TOLERANCE) ** 2
    z_foot = (0.0 if body else aim_h) - h
    z_head = (subj_h if body else aim_h) - h
    for j in range(n):
        # The lens: one for all walks (LLVM hoists these out of the loop) or one per walk.
        th = lens_at(tan_h, j)
        tv = lens_at(tan_v, j)
        ce = 1.0 / math.sqrt(1.0 + th * th * ct * ct)  # cos(eps), tan(eps) = tan_h ct
        se = th * ct * ce
        a1 = tv * ct + st
        a2 = tv * ct - st
        b1f = tv * st - ct
        b2f = tv * st + ct
        inv_a1 = 1.0 / a1 if a1 != 0.0 else 0.0
        inv_a2 = 1.0 / a2 if a2 != 0.0 else 0.0
        k_s = th * st * ce
        wj = wv[j]
        vx = cols[CX, j] - x
        vy = cols[CY, j] - y
        rho2 = vx * vx + vy * vy
        d2 = rho2 + vz * vz
        d0 = cols[D0, j]
        live = (wj > 0.0) & (d2 >= d0 * d0 * lim_f) & (rho2 > 0.0)
        inv_rc = 1.0 / math.sqrt(rho2)
        bx = vx * inv_rc
        by = vy * inv_rc
        # Running intersections relative to the centre bearing: side 0 (left) and 1 (right).
        lo_c0 = 0.0
        lo_s0 = -1.0
        lo_k0 = -KEY_MAX
        hi_c0 = 0.0
        hi_s0 = 1.0
        hi_k0 = KEY_MAX
        lo_c1 = 0.0
        lo_s1 = -1.0
        lo_k1 = -KEY_MAX
        hi_c1 = 0.0
        hi_s1 = 1.0
        hi_k1 = KEY_MAX
        dead = not live
        any_hole = False
        wide = False
        # The four corners (path check: the aim-height pair twice, which changes nothing).
        ux = cols[SX, j] - x
        uy = cols[SY, j] - y
        r2 = ux * ux + uy * uy
        inv_r = 1.0 / math.sqrt(r2)
        cr_s = (bx * ux + by * uy) * inv_r
        sr_s = (bx * uy - by * ux) * inv_r
        rho_s = r2 * inv_r
        inv_s = inv_r
        dead = dead | (r2 <= 0.0)
        ux = cols[EX, j] - x
        uy = cols[EY, j] - y
        r2 = ux * ux + uy * uy
        inv_r = 1.0 / math.sqrt(r2)
        cr_e = (bx * ux + by * uy) * inv_r
        sr_e = (bx * uy - by * ux) * inv_r
        rho_e = r2 * inv_r
        inv_e = inv_r
        dead = dead | (r2 <= 0.0)
        state = (lo_c0, lo_s0, lo_k0, hi_c0, hi_s0, hi_k0, lo_c1, lo_s1, lo_k1, hi_c1, hi_s1,
                 hi_k1, dead, any_hole, wide)  # fmt: skip
        k = (k_s, ce, se, a1, a2, b1f, b2f, inv_a1, inv_a2, body)
        state = _corner(cr_s, sr_s, rho_s, inv_s, z_foot, k, state)
        state = _corner(cr_s, sr_s, rho_s, inv_s, z_head, k, state)
        state = _corner(cr_e, sr_e, rho_e, inv_e, z_foot, k, state)
        state = _corner(cr_e, sr_e, rho_e, inv_e, z_head, k, state)
        (lo_c0, lo_s0, lo_k0, hi_c0, hi_s0, hi_k0, lo_c1, lo_s1, lo_k1, hi_c1, hi_s1, hi_k1,
         dead, any_hole, wide) = state  # fmt: skip
        alive0 = (not dead) & (lo_k0 <= hi_k0)
        # Handed back: a corner seen only past its side (two arcs), or one needing more than
        # 90 degrees of yaw half-width (the capped intersection would lose yaws).
        redo = (not dead) & (any_hole | wide)
        inv_d = 1.0 / math.sqrt(d2)
        cos_theta = abs(cols[NX, j] * vx + cols[NY, j] * vy) * inv_d
        ratio = d0 * inv_d
        ratio = ratio if ratio < 1.0 else 1.0
        amp = wj * ratio * ratio * cos_theta * inv_d
        lx = bx * lo_c0 - by * lo_s0
        ly = by * lo_c0 + bx * lo_s0
        hx = bx * hi_c0 - by * hi_s0
        hy = by * hi_c0 + bx * hi_s0
        arcs[_LOX, j] = lx
        arcs[_LOY, j] = ly
        arcs[_HIX, j] = hx
        arcs[_HIY, j] = hy
        arcs[_P, j] = amp * ct * vx
        arcs[_Q, j] = amp * ct * vy
        arcs[_C, j] = amp * st * vz
        arcs[_KLO, j] = _diamond(lx, ly) if (alive0 & (not redo)) else -1.0
        arcs[_KHI, j] = REDO if redo else _diamond(hx, hy)


@nb.njit(cache=True, inline="always", error_model="numpy")
def _arc_keys(lx, ly, hx, hy, cx, cy):
    """Keys of a pitch arc's ends, unwrapped towards its centre (cx, cy): an arc is at most half
    a turn, and the part beyond +-pi lies outside the pitch range, so a crossing end is pinned
    at +-pi."""
    klo = _unit_key(lx, ly)
    khi = _unit_key(hx, hy)
    crossed = klo > khi
    up = _unit_key(cx, cy) > 0.0
    khi = KEY_MAX if (crossed & up) else khi
    klo = -KEY_MAX if (crossed & (not up)) else klo
    return klo, khi


@nb.njit(cache=True, inline="always", error_model="numpy")
def _pitch_corner(along, across, uz, tan_v, body, state):
    """One corner's pitch window intersected into the running arc (branch-free): the
    horizontal condition, and with the body check the two vertical half-turns."""
    lo_k, lo_c, lo_s, hi_k, hi_c, hi_s, inv_tan_h, inv_kappa, dead = state
    # Horizontal: (along, uz) . (cos p, sin p) >= |across| / tan_h.
    m = math.sqrt(along * along + uz * uz)
    need = abs(across) * inv_tan_h
    dead = dead | (m <= 0.0) | (m < need)
    # The vertical half-turns' centres (pa, pb): (along, uz) turned and scaled, so both radii are
    # kappa m with kappa = sqrt(1 + tan_v^2): one division for everything.
    pa0 = tan_v * along - uz
    pb0 = tan_v * uz + along
    pa1 = tan_v * along + uz
    pb1 = tan_v * uz - along
    inv_m = 1.0 / m
    inv_r = inv_m * inv_kappa
    gc = along * inv_m
    gs = uz * inv_m
    ch = need * inv_m
    t = 1.0 - ch * ch
    sh = math.sqrt(t if t > 0.0 else 0.0)
    lx = gc * ch + gs * sh
    ly = gs * ch - gc * sh
    hx = gc * ch - gs * sh
    hy = gs * ch + gc * sh
    klo, khi = _arc_keys(lx, ly, hx, hy, gc, gs)
    up = klo > lo_k
    lo_k = klo if up else lo_k
    lo_c = lx if up else lo_c
    lo_s = ly if up else lo_s
    dn = khi < hi_k
    hi_k = khi if dn else hi_k
    hi_c = hx if dn else hi_c
    hi_s = hy if dn else hi_s
    # Body check: tan_v z -/+ y >= 0, each a half-turn arc around (pa, pb).
    for cond in range(2):
        pa = pa0 if cond == 0 else pa1
        pb = pb0 if cond == 0 else pb1
        use = body & (m > 0.0)
        gc = pa * inv_r
        gs = pb * inv_r
        klo, khi = _arc_keys(gs, -gc, -gs, gc, gc, gs)
        up = use & (klo > lo_k)
        lo_k = klo if up else lo_k
        lo_c = gs if up else lo_c
        lo_s = -gc if up else lo_s
        dn = use & (khi < hi_k)
        hi_k = khi if dn else hi_k
        hi_c = -gs if dn else hi_c
        hi_s = gc if dn else hi_s
    dead = dead | (lo_k > hi_k)
    return lo_k, lo_c, lo_s, hi_k, hi_c, hi_s, inv_tan_h, inv_kappa, dead


@nb.njit(cache=True, error_model="numpy")
def pitch_pass(cols, wv, x, y, cm, yaw, lim, arcs):
    """Every walk's pitch arc (within [-lim, lim]) at a fixed yaw in column j (KLO < 0: none),
    for the pair factor `wv` at (x, y) and the camera model `cm` (one lens for all walks)."""
    h, aim_h, subj_h, tan_h, tan_v, body = cm
    n = cols.shape[1]
    cyaw = math.cos(yaw)
    syaw = math.sin(yaw)
    cl = math.cos(lim)
    sl = math.sin(lim)
    k_lim = _unit_key(cl, sl)
    inv_kappa = 1.0 / math.sqrt(1.0 + tan_v * tan_v)
    vz = aim_h - h
    lim_f = (1.0 - D0_TOLERANCE) ** 2
    z_foot = (0.0 if body else aim_h) - h
    z_head = (subj_h if body else aim_h) - h
    for j in range(n):
        wj = wv[j]
        vx = cols[CX, j] - x
        vy = cols[CY, j] - y
        d2 = vx * vx + vy * vy + vz * vz
        d0 = cols[D0, j]
        dead = (wj <= 0.0) | (d2 <= 0.0) | (d2 < d0 * d0 * lim_f)
        state = (-k_lim, cl, -sl, k_lim, cl, sl, 1.0 / tan_h, inv_kappa, dead)
        ux = cols[SX, j] - x
        uy = cols[SY, j] - y
        along = cyaw * ux + syaw * uy
        across = syaw * ux - cyaw * uy
        state = _pitch_corner(along, across, z_foot, tan_v, body, state)
        state = _pitch_corner(along, across, z_head, tan_v, body, state)
        ux = cols[EX, j] - x
        uy = cols[EY, j] - y
        along = cyaw * ux + syaw * uy
        across = syaw * ux - cyaw * uy
        state = _pitch_corner(along, across, z_foot, tan_v, body, state)
        state = _pitch_corner(along, across, z_head, tan_v, body, state)
        lo_k, lo_c, lo_s, hi_k, hi_c, hi_s, _, _, dead = state
        inv_d = 1.0 / math.sqrt(d2)
        cos_theta = abs(cols[NX, j] * vx + cols[NY, j] * vy) * inv_d
        ratio = d0 * inv_d
        ratio = ratio if ratio < 1.0 else 1.0
        amp = wj * ratio * ratio * cos_theta * inv_d
        arcs[_LOX, j] = lo_c
        arcs[_LOY, j] = lo_s
        arcs[_HIX, j] = hi_c
        arcs[_HIY, j] = hi_s
        arcs[_P, j] = amp * (cyaw * vx + syaw * vy)
        arcs[_Q, j] = amp * vz
        arcs[_C, j] = 0.0
        arcs[_KLO, j] = -1.0 if dead else _diamond(lo_c, lo_s)
        arcs[_KHI, j] = _diamond(hi_c, hi_s)
