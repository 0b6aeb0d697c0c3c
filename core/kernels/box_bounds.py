"""Per-walk relaxations over a box of camera positions: the bounds `position_bnb` sweeps.

`vantage.core.optimize.certify`'s module doc derives them (1.-3. there): each walk's lens widened by
its own turn delta = asin(r / R), its score bounded over the box, walks too near for a useful
delta counted as constants. Planar model (`level_box_rows`, arc rows for `arc_bnb`) and body
check (`body_box_walks`, modified walk columns for `pitch_bnb.relaxed_sweep`).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from vantage.core.kernels.arc_search import BINS
from vantage.core.kernels.pitch_search import MAX_DILATED
from vantage.core.kernels.planar import fits_and_ends
from vantage.core.kernels.walk_layout import CX, CY, D0, D0_TOLERANCE, EX, EY, NX, NY, SX, SY

__all__ = ["MAX_DELTA", "body_box_walks", "level_box_rows", "level_delta_cap", "range_bound"]

MAX_DELTA = math.radians(30.0)  # walks nearer than r / sin(MAX_DELTA): a constant bound
MAX_DELTA_LEVEL = math.radians(45.0)  # the same, planar (each walk widened by its own delta)


@nb.njit(cache=True)
def level_delta_cap(hh):
    """The planar widening's cap for a lens of half angle hh: up to `MAX_DELTA_LEVEL`, and
    where `arc_bnb`'s whole-bin bounds stay tight (`tight_bounds(hh + cap)`)."""
    return max(0.05, min(MAX_DELTA_LEVEL, 0.5 * math.pi - 8.0 / BINS - hh - 0.01))


@nb.njit(cache=True, inline="always", error_model="numpy")
def range_bound(w, d0, rho, r, vz2, lim_f):
    """(counts, d_eff^2): a walk counts in a box only if some position there is at d >= d0
    from it, and its resolution (d0 / d)^2 there is at most (d0 / d_eff)^2 with d_eff =
    max(d0, d_min). Branch-free, for the vectorised box loops."""
    d_max2 = (rho + r) * (rho + r) + vz2
    rho_min = rho - r
    rho_min = rho_min if rho_min > 0.0 else 0.0
    de2 = rho_min * rho_min + vz2
    de2 = de2 if de2 > d0 * d0 else d0 * d0
    return (w > 0.0) & (d_max2 >= d0 * d0 * lim_f), de2


# error_model="numpy" and selects, no min/max builtins, no transcendental calls: LLVM vectorises
# this loop.
@nb.njit(cache=True, error_model="numpy")
def body_box_walks(cols, wv, x, y, r, cm, half, cols2, w2, th, tv, kc, spare):
    """Body check, camera model `cm`, `wv` an upper bound of each walk's pair factor over the
    box: fill `cols2` (d0, normal) and `w2` so that the kernels' sweep at c scores
    each walk's bound (module doc, 2.), and each walk's lens (th, tv, kc): widened by its own
    delta (1.), then relaxed for the pitch interval (`pitch_bnb.relaxed_lens`). Returns (the
    constant of the walks counted as constants (3.), the largest delta: the split hint).

    The widening is bounded algebraically, in tangents (each step an upper bound): delta <=
    s (1 + s^2 / 5) for s = sin(delta) <= 1/2, cos(delta) >= 1 - s^2, tan(x) <= x / (1 - x^2 / 2)
    for x < sqrt(2), and tan(A + x) = (tan A + tan x) / (1 - tan A tan x)."""
    h, aim_h, subj_h, tan_h, tan_v, _ = cm
    n = cols.shape[1]
    vz = aim_h - h
    lim_f = (1.0 - D0_TOLERANCE) ** 2
    sin_cap = math.sin(MAX_DELTA)
    z0 = -h
    z1 = subj_h - h
    zz = min(z0 * z0, z1 * z1) if z0 * z1 > 0.0 else 0.0  # nearest corner height offset^2
    hh = math.atan(tan_h)
    vv = math.atan(tan_v)
    c_h = math.cos(hh)
    s_h = math.sin(hh)
    c_v = math.cos(vv)
    s_v = math.sin(vv)
    t_d = math.tan(half)
    ch = math.cos(half)
    sh = math.sin(half)
    t_max = math.tan(MAX_DILATED)
    for j in range(n):
        vx = cols[CX, j] - x
        vy = cols[CY, j] - y
        rho2 = vx * vx + vy * vy
        rho = math.sqrt(rho2)
        d0 = cols[D0, j]
        in_range, de2 = range_bound(wv[j], d0, rho, r, vz * vz, lim_f)
        d_c2 = rho2 + vz * vz
        d_c = math.sqrt(d_c2)
        inv_dc = 1.0 / d_c
        # Resolution over the box; foreshortening |n . v / d| turned by the centre's delta.
        s_c = r * inv_dc
        s_c = s_c if s_c < 1.0 else 1.0
        fore = abs(cols[NX, j] * vx + cols[NY, j] * vy) * inv_dc + s_c
        fore = fore if fore < 1.0 else 1.0
        amp = wv[j] * d0 * d0 / de2 * fore
        amp = amp if in_range else 0.0
        # The nearest point that must be in view: the corners, and the centre (for T below).
        ux = cols[SX, j] - x
        uy = cols[SY, j] - y
        near2 = ux * ux + uy * uy + zz
        ux = cols[EX, j] - x
        uy = cols[EY, j] - y
        e2 = ux * ux + uy * uy + zz
        near2 = near2 if near2 < e2 else e2
        near2 = near2 if near2 < d_c2 else d_c2
        s = r / math.sqrt(near2)
        ok = (s < sin_cap) & (rho > 0.0)
        s = s if ok else 0.0
        delta = s * (1.0 + 0.2 * s * s)
        cd = 1.0 - s * s
        cos_v = c_v * cd - s_v * s  # <= cos(V + delta) ... from below
        cos_h = c_h * cd - s_h * s
        ok = ok & (cos_v > 0.0) & (cos_h > 0.0)
        a = delta / cos_v  # horizontal widening (longitude: delta / cos(latitude))
        b = delta / cos_h  # vertical widening
        ok = ok & (a < 1.4) & (b < 1.4)
        ta = a / (1.0 - 0.5 * a * a)
        tb = b / (1.0 - 0.5 * b * b)
        den_h = 1.0 - tan_h * ta
        den_v = 1.0 - tan_v * tb
        ok = ok & (den_h > 0.0) & (den_v > 0.0)
        t_h = (tan_h + ta) / den_h
        t_v = (tan_v + tb) / den_v
        den_d = 1.0 - t_v * t_d
        ok = ok & (den_d > 0.0)
        t_vd = (t_v + t_d) / den_d  # tan(V' + D), the pitch relaxation on top
        ok = ok & (t_h < t_max) & (t_vd < t_max)
        k = ch + t_vd * sh
        tan_t = math.sqrt(t_h * t_h + t_v * t_v)  # the widened lens's half-diagonal T
        counted = ok & in_range
        # The kernels score w2 (min(1, d0 / d))^2 (|n . v| / d) (a . v) / d at c, which with
        # d0 := d_c and n := the bearing is w2 rho / d_c^2 (a . v). Wanted: the bound above
        # times cos(phi_c) (1 + tan(T) sin(dc)) >= cos(phi_p), phi the angle off the axis,
        # sin(dc) = r / d_c the centre's turn, cos(phi_c) = (a . v) / d_c.
        inv_rho = 1.0 / rho
        w2[j] = amp * (1.0 + tan_t * s_c) * d_c * inv_rho if counted else 0.0
        cols2[D0, j] = d_c if counted else np.inf
        cols2[NX, j] = vx * inv_rho if counted else 0.0
        cols2[NY, j] = vy * inv_rho if counted else 0.0
        th[j] = t_h * k if counted else tan_h  # not counted: the plain lens (sets tightness)
        tv[j] = t_vd if counted else tan_v
        kc[j] = k if counted else 1.0
        spare[0, j] = amp if (in_range & (not ok)) else 0.0  # a constant (3.)
        spare[1, j] = a if counted else 0.0  # the horizontal widening, as the split hint
    constant = 0.0
    widest = 0.0
    for j in range(n):
        constant += spare[0, j]
        widest = widest if widest > spare[1, j] else spare[1, j]
    return constant, widest


# error_model="numpy": no zero-division branch, so LLVM vectorises the loop.
@nb.njit(cache=True, error_model="numpy")
def level_box_rows(cols, wv, n, x, y, r, vz, hh, d_cap, rows):
    """`planar.level_rows` for a box (planar model), `wv` an upper bound of each walk's pair
    factor over the box: each walk's arc for the lens widened
    by its own delta = asin(r / R), R its nearest point, and its score bound (module doc, 2.).
    Returns the constant of the walks too near for a widening up to `d_cap` (3.). Walks: the
    first n columns of `cols` (a subset: `vantage.core.kernels.box_children`)."""
    vz2 = vz * vz
    lim_f = (1.0 - D0_TOLERANCE) ** 2
    s_cap = math.sin(d_cap)
    ch = math.cos(hh)
    sh = math.sin(hh)
    for j in range(n):
        vx = cols[CX, j] - x
        vy = cols[CY, j] - y
        rho2 = vx * vx + vy * vy
        rho = math.sqrt(rho2)
        d2 = rho2 + vz2
        d_c = math.sqrt(d2)
        d0 = cols[D0, j]
        sx = cols[SX, j] - x
        sy = cols[SY, j] - y
        ex = cols[EX, j] - x
        ey = cols[EY, j] - y
        r2s = sx * sx + sy * sy
        r2e = ex * ex + ey * ey
        near2 = r2s if r2s < r2e else r2e
        near2 = near2 if near2 < rho2 else rho2
        near = math.sqrt(near2)
        # One division for 1 / rho and 1 / near (the divider limits this loop).
        inv = 1.0 / (rho * near)
        inv_rho = near * inv
        in_range, de2 = range_bound(wv[j], d0, rho, r, vz2, lim_f)
        # Resolution over the box; the foreshortening |n . v / d| turned by the centre's delta
        # (sin = r / rho) at most. (rho = 0 or near = 0 make NaNs here that the selects turn
        # into the caps, and the walk a constant.)
        s_c = r * inv_rho
        s_c = s_c if s_c < 1.0 else 1.0
        fore = abs(cols[NX, j] * vx + cols[NY, j] * vy) * inv_rho + s_c
        fore = fore if fore < 1.0 else 1.0
        # This walk's widening: sin(delta) = r / near, counted as a constant beyond d_cap.
        sd = r * rho * inv
        crude = (sd > s_cap) | (near2 <= 0.0)
        sd = 0.0 if crude else sd
        cd = math.sqrt(1.0 - sd * sd)
        ce = ch * cd - sh * sd  # cos, sin of H + delta
        se = sh * cd + ch * sd
        fits, lox, loy, hix, hiy, l_base, l_num, al, h_base, h_num, ah = fits_and_ends(
            sx, sy, ex, ey, ce, se, ce * ce - se * se
        )
        fits_live = fits & (rho2 > 0.0) & (r2s > 0.0) & (r2e > 0.0)
        # amp = w d0^2 fore k / (de2 d_c) with cos(phi_p) <= cos(phi_c) k, k = cos(dc) +
        # tan(H + delta) sin(dc), phi the angle off the axis, dc the centre's turn, a . v_c / d_c
        # being cos(phi_c); and the keys' 1 / (al ah): all from one division.
        d_cs = d_c if d_c > 0.0 else 1.0
        den = ce * de2 * d_cs
        inv2 = 1.0 / (den * al * ah)
        c_c = math.sqrt(1.0 - s_c * s_c)
        amp = wv[j] * d0 * d0 * fore * (ce * c_c + se * s_c) * al * ah * inv2
        amp = amp if in_range else 0.0
        # A constant walk: amp d_c, at least its score whatever the orientation (summed below:
        # a reduction here would stop LLVM vectorising).
        rows[6, j] = amp * d_cs if crude else 0.0
        amp = 0.0 if crude else amp
        inv_a = den * inv2
        rows[0, j] = lox
        rows[1, j] = loy
        rows[2, j] = hix
        rows[3, j] = hiy
        rows[4, j] = amp * vx
        rows[5, j] = amp * vy
        klo = l_base + l_num * ah * inv_a
        rows[7, j] = klo if (amp > 0.0) & fits_live else -1.0
        rows[8, j] = h_base + h_num * al * inv_a
    constant = 0.0
    for j in range(n):
        constant += rows[6, j]
        rows[6, j] = 0.0
    return constant
