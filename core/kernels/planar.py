"""The paper's planar model at many positions: a level camera, paths checked end to end.

Same problem as `vantage.core.kernels.best_yaw.best_yaw` with pitch 0 and `view_check` "path", laid
out for speed because the objective surface solves it at every floor cell: one branch-free pass over
all walks, vectorised by LLVM (`error_model="numpy"` drops the zero-division branch that would stop
it), gives each walk's in-view yaw arc (end directions turned by half the field of view,
pseudo-angle keys, no trigonometry, one division) and its coefficients `p cos(yaw) + q sin(yaw)`;
`vantage.core.kernels.arc_search` then finds the best yaw on those arcs.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from vantage.core.kernels.arc_search import best_on_arcs, make_bnb_work
from vantage.core.kernels.arc_search import tight_bounds as _tight_bounds
from vantage.core.kernels.pair_factor import pair_factor, pair_work
from vantage.core.kernels.walk_layout import CX, CY, D0, D0_TOLERANCE, EX, EY, NX, NY, SX, SY

__all__ = [
    "fits_and_ends",
    "level_best_yaw",
    "level_lens",
    "level_points_kernel",
    "level_rows",
    "level_surface_kernel",
    "lens_terms",
    "make_level_work",
]

# Arc rows, the layout of vantage.core.kernels.arc_search (C is 0 here; KLO < 0 marks a walk never
# in view).
_LOX, _LOY, _HIX, _HIY, _P, _Q, _C, _KLO, _KHI = range(9)
_ROWS = 9


@nb.njit(cache=True)
def tight_bounds(tan_h: float) -> bool:
    """`arc_bnb.tight_bounds` for a level camera and the path check: every point in view is
    within half the horizontal field of view of the optical axis."""
    return _tight_bounds(math.atan(tan_h))


@nb.njit(cache=True)
def lens_terms(tan_h):
    """(cos, sin) of half the horizontal field of view and the cosine of the whole, from
    tan_h = tan(hfov / 2): the constants `level_rows` takes."""
    ce = 1.0 / math.sqrt(1.0 + tan_h * tan_h)
    return ce, tan_h * ce, (1.0 - tan_h * tan_h) / (1.0 + tan_h * tan_h)


@nb.njit(cache=True)
def level_lens(tan_h):
    """The lens as `level_best_yaw` takes it: (cos, sin) of half the horizontal field of view,
    the cosine of the whole, and `tight_bounds`."""
    ce, se, cos_h = lens_terms(tan_h)
    return ce, se, cos_h, tight_bounds(tan_h)


@nb.njit(cache=True)
def make_level_work(n: int):
    """Scratch for one thread: per-walk arc rows and the branch and bound's buffers."""
    return np.empty((_ROWS, n)), make_bnb_work(n)


@nb.njit(cache=True, inline="always")
def fits_and_ends(sx, sy, ex, ey, ce, se, cos_h):
    """A level walk's test and arc, from its end vectors (sx, sy), (ex, ey) seen from the camera
    and the lens's half angle (ce, se = its cos, sin; cos_h the whole angle's cosine): whether
    its span fits the field of view (the paper's test), and the arc's end directions (lo, hi,
    not normalised) with their pseudo-angle key parts (base, numerator, denominator: the key is
    base + numerator / denominator, see kernels._diamond). Branch-free, for vectorised loops."""
    dot = sx * ex + sy * ey
    rr = cos_h * cos_h * (sx * sx + sy * sy) * (ex * ex + ey * ey)
    narrow_ok = (dot >= 0.0) & (dot * dot >= rr)
    wide_ok = (dot >= 0.0) | (dot * dot <= rr)
    fits = wide_ok if cos_h < 0.0 else narrow_ok
    later = sx * ey - sy * ex > 0.0
    lx = ex if later else sx
    ly = ey if later else sy
    hx = sx if later else ex
    hy = sy if later else ey
    lox = lx * ce + ly * se
    loy = ly * ce - lx * se
    hix = hx * ce - hy * se
    hiy = hy * ce + hx * se
    al = abs(lox) + abs(loy)
    al = al if al > 0.0 else 1.0
    ah = abs(hix) + abs(hiy)
    ah = ah if ah > 0.0 else 1.0
    l_up = loy >= 0.0
    l_right = lox >= 0.0
    l_base = (0.0 if l_right else 1.0) if l_up else (3.0 if l_right else 2.0)
    l_num = (loy if l_right else -lox) if l_up else (lox if l_right else -loy)
    h_up = hiy >= 0.0
    h_right = hix >= 0.0
    h_base = (0.0 if h_right else 1.0) if h_up else (3.0 if h_right else 2.0)
    h_num = (hiy if h_right else -hix) if h_up else (hix if h_right else -hiy)
    return fits, lox, loy, hix, hiy, l_base, l_num, al, h_base, h_num, ah


# error_model="numpy": no zero-division branch, so LLVM vectorises the loop.
@nb.njit(cache=True, error_model="numpy")
def level_rows(cols, weight, x, y, vz, ce, se, cos_h, rows):
    """Every walk's arc and coefficients (KLO < 0: never in view from here). Branch-free."""
    n = cols.shape[1]
    vz2 = vz * vz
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
        r2s = sx * sx + sy * sy
        r2e = ex * ex + ey * ey
        # End directions, not normalised: divisions and square roots dominate this loop.
        fits, lox, loy, hix, hiy, l_base, l_num, al, h_base, h_num, ah = fits_and_ends(
            sx, sy, ex, ey, ce, se, cos_h
        )
        live = fits & (d2 >= d0 * d0 * lim_f) & (rho2 > 0.0) & (r2s > 0.0) & (r2e > 0.0)
        # 1 / d2 and the keys' 1 / (al ah) from one division: the divider limits this loop.
        inv = 1.0 / (d2 * al * ah)
        inv_d2 = inv * al * ah
        inv_a = inv * d2
        ratio2 = d0 * d0 * inv_d2
        ratio2 = ratio2 if ratio2 < 1.0 else 1.0  # min() would stop LLVM vectorising
        amp = weight[j] * ratio2 * abs(cols[NX, j] * vx + cols[NY, j] * vy) * inv_d2
        amp = amp if live else 0.0  # after the division: a dead walk's 0/0 must not leak
        rows[_LOX, j] = lox
        rows[_LOY, j] = loy
        rows[_HIX, j] = hix
        rows[_HIY, j] = hiy
        rows[_P, j] = amp * vx
        rows[_Q, j] = amp * vy
        rows[_C, j] = 0.0
        klo = l_base + l_num * ah * inv_a
        rows[_KLO, j] = klo if amp > 0.0 else -1.0  # unused: never in view here
        rows[_KHI, j] = h_base + h_num * al * inv_a


@nb.njit(cache=True)
def level_best_yaw(cols, wv, x, y, vz, lens, tol, work):
    """(value, yaw) of the best level camera at (x, y), within `tol` (relative) of the optimum.

    `cols` is the packed walk array transposed, `wv` the pair factor at (x, y); `lens` from
    `level_lens`; vz = aim height - camera height.
    """
    rows, bnb = work
    ce, se, cos_h, tight = lens
    level_rows(cols, wv, x, y, vz, ce, se, cos_h, rows)
    value, dx, dy = best_on_arcs(rows, cols.shape[1], True, tight, tol, bnb)
    return value, math.atan2(dy, dx)


@nb.njit(cache=True, parallel=True)
def level_surface_kernel(walks, base, sight, xs, ys, mask, cm, tol):
    """Best level-camera value and yaw at every unmasked cell (ny, nx), within `tol`: `base`
    and `sight` give the pair factor at each cell (`vantage.core.kernels.pair_factor`)."""
    cols = np.ascontiguousarray(walks.T)
    lens = level_lens(cm.tan_h)
    vz = cm.aim_h - cm.h
    nyc = ys.shape[0]
    nxc = xs.shape[0]
    value = np.zeros((nyc, nxc))
    yaw = np.zeros((nyc, nxc))
    for iy in nb.prange(nyc):
        work = make_level_work(cols.shape[1])
        factor = pair_work(sight, cols.shape[1])
        for ix in range(nxc):
            if mask[iy, ix]:
                wv = pair_factor(base, sight, cols, xs[ix], ys[iy], cm, factor)
                v, a = level_best_yaw(cols, wv, xs[ix], ys[iy], vz, lens, tol, work)
                value[iy, ix] = v
                yaw[iy, ix] = a
    return value, yaw


@nb.njit(cache=True, parallel=True)
def level_points_kernel(walks, base, sight, px, py, cm):
    """Exact best level-camera value and yaw at each position (px[i], py[i])."""
    cols = np.ascontiguousarray(walks.T)
    lens = level_lens(cm.tan_h)
    vz = cm.aim_h - cm.h
    m = px.shape[0]
    value = np.zeros(m)
    yaw = np.zeros(m)
    for i in nb.prange(m):
        work = make_level_work(cols.shape[1])
        factor = pair_work(sight, cols.shape[1])
        wv = pair_factor(base, sight, cols, px[i], py[i], cm, factor)
        value[i], yaw[i] = level_best_yaw(cols, wv, px[i], py[i], vz, lens, 0.0, work)
    return value, yaw
