"""Fast numba kernels: the exact best yaw of one camera at a position, without trigonometry.

Same problem as `vantage.core.kernels.reference_sweep` (which sorts every arc end point and is kept
as the plain reference and for pitch): at a fixed position and pitch each walk adds `p cos(yaw) + q
sin(yaw) + c` on the arc of yaws that keeps it in view. Here:

1. Arcs are built from direction vectors (rotations by the half field of view), not angles, so a
   pair costs a few multiplications and square roots and no atan2/asin.
2. Each arc's ends get pseudo-angle keys (monotone in the angle, one division), and
   `vantage.core.kernels.arc_search` finds the best angle on the arcs by branch and bound over angle
   bins, exact to rounding. Pitch at a fixed yaw is solved the same way.

In-view arcs use the corner tests of DESIGN.md section 3. A corner seen only when looking past
it sideways (steep pitch: straight on it is above the image) allows two arcs, and a walk's set is
the exact intersection of its corners' sets, up to `MAX_ARCS` arcs. Direction vectors serve
corners whose yaw half-width is at most 90 degrees; a walk with a wider one is redone with
angles (`_wide_walk_set`).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from vantage.core.kernels.arc_search import best_on_arcs, make_bnb_work, tight_bounds
from vantage.core.kernels.camera_model import CameraModel
from vantage.core.kernels.planar import lens_terms, level_rows
from vantage.core.kernels.view_arcs import REDO, corner_pass, lens_at, pitch_pass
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

__all__ = [
    "make_work",
    "best_yaw",
    "best_pitch",
    "lens_is_tight",
    "pitched_arcs",
    "pose_scores",
]

IN_VIEW_TOL = 1e-9  # as vantage.core.model.observability.IN_VIEW_TOLERANCE
# Yaw arcs of one walk: four corners, each adding at most two (two arcs, one cut at +-pi).
MAX_ARCS = 9
MAX_PIECES = 2 * MAX_ARCS + 4  # scratch of `_wide_walk_set`
# Arc record columns in the work buffer.
LOX, LOY, HIX, HIY, P, Q, C, KLO, KHI = range(9)
ARC_FIELDS = 9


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


@nb.njit(cache=True, inline="always")
def _add_piece(out, m, lo, hi):
    """Append [lo, hi] (radians) cut into pieces inside [-pi, pi]; returns the new count."""
    if hi - lo >= TWO_PI:
        out[m, 0] = -math.pi
        out[m, 1] = math.pi
        return m + 1
    shift = TWO_PI * math.floor((lo + math.pi) / TWO_PI)
    lo -= shift
    hi -= shift
    if hi <= math.pi:
        out[m, 0] = lo
        out[m, 1] = hi
        return m + 1
    out[m, 0] = lo
    out[m, 1] = math.pi
    out[m + 1, 0] = -math.pi
    out[m + 1, 1] = hi - TWO_PI
    return m + 2


@nb.njit(cache=True)
def _wide_walk_set(walks, j, x, y, h, st, eps, mh, a1, a2, b1f, b2f, tan_h, aim_h, subj_h, body,
                   run, tmp):  # fmt: skip
    """Walk j's exact in-view yaw set, relative to its centre bearing, by angles: rows of `run`
    (lo, hi), counter-clockwise, at most MAX_ARCS; returns their count. For the rare walk with a
    corner needing over 90 degrees of yaw half-width (the direction-vector path caps it).

    Each corner allows |dl - rel| <= D (horizontal) and cos(dl - rel) in [c_lo, c_hi] (body
    check, vertical): one arc, or two when the corner is seen only past its side. Sets are kept
    as disjoint pieces of [-pi, pi] and intersected; pieces meeting at +-pi are joined last so
    that no direction counts twice.
    """
    vx = walks[j, CX] - x
    vy = walks[j, CY] - y
    m = 1
    run[0, 0] = -math.pi
    run[0, 1] = math.pi
    corner = np.empty((4, 2))
    for e in range(2):
        ux = walks[j, SX + 2 * e] - x
        uy = walks[j, SY + 2 * e] - y
        rho = math.hypot(ux, uy)
        rel = math.atan2(vx * uy - vy * ux, vx * ux + vy * uy) if rho > 0.0 else 0.0
        for hk in range(2 if body else 1):
            uz = ((0.0 if hk == 0 else subj_h) if body else aim_h) - h
            # Horizontal: rho |sin dl| <= tan_h (ct rho cos dl + st uz), |dl| <= half.
            if rho > 0.0:
                s = tan_h * st * uz / (rho * mh)
                if s <= -1.0:
                    return 0
                half = math.pi if s >= 1.0 else eps + math.asin(s)
                if half < 0.0:
                    return 0
            else:
                if st * uz < 0.0:
                    return 0
                half = math.pi
            inner = 0.0  # with a hole: |dl - rel| >= inner
            if body:
                c_lo, c_hi = cos_window(a1, a2, b1f, b2f, rho, uz)
                if c_lo > c_hi or c_lo > 1.0 or c_hi < -1.0:
                    return 0
                if c_lo > -1.0:
                    half = min(half, math.acos(c_lo))
                if c_hi < 1.0:
                    inner = math.acos(c_hi)
                if inner > half:
                    return 0
            k = 0
            if inner <= 0.0:
                k = _add_piece(corner, k, rel - half, rel + half)
            elif half >= math.pi:
                k = _add_piece(corner, k, rel + inner, rel + TWO_PI - inner)  # one arc round
            else:
                k = _add_piece(corner, k, rel - half, rel - inner)
                k = _add_piece(corner, k, rel + inner, rel + half)
            n = 0
            for i in range(m):
                for c in range(k):
                    lo = max(run[i, 0], corner[c, 0])
                    hi = min(run[i, 1], corner[c, 1])
                    if lo <= hi and n < tmp.shape[0]:
                        tmp[n, 0] = lo
                        tmp[n, 1] = hi
                        n += 1
            for i in range(n):
                run[i, 0] = tmp[i, 0]
                run[i, 1] = tmp[i, 1]
            m = n
            if m == 0:
                return 0
    # Join a piece ending at pi with one starting at -pi (one arc through the back).
    end = -1
    start = -1
    for i in range(m):
        if run[i, 1] >= math.pi:
            end = i
        if run[i, 0] <= -math.pi:
            start = i
    if end >= 0 and start >= 0 and end != start:
        run[end, 1] = run[start, 1] + TWO_PI
        m -= 1
        run[start, 0] = run[m, 0]
        run[start, 1] = run[m, 1]
    elif end >= 0 and end == start:
        run[end, 1] = run[end, 0] + TWO_PI - 1e-9  # the whole turn: a (wrapped) arc
    return min(m, MAX_ARCS)


@nb.njit(cache=True)
def _arcs(walks, cols, wv, x, y, cm, ct, st, arcs, j0, j1, count):
    """The yaw arcs (end directions, pseudo-angle keys) and coefficients of walks j0 .. j1-1.

    `cols` is the packed walk array transposed (fields x walks), `wv` the pair factor at (x, y),
    `cm` the camera model with one lens (numbers). Arcs are written to the columns of `arcs`
    from `count` on (up to MAX_ARCS per walk); returns the new count. Dead walks (inside d0,
    out of view at any yaw) are skipped early. The scalar reference of
    `vantage.core.kernels.view_arcs`, which hands it the rare walks that need it.
    """
    h, aim_h, subj_h, tan_h, tan_v, body = cm
    ce = 1.0 / math.sqrt(1.0 + tan_h * tan_h * ct * ct)  # cos(eps), tan(eps) = tan_h ct
    se = tan_h * ct * ce
    eps = math.atan(tan_h * ct)
    mh = 1.0 / ce
    a1 = tan_v * ct + st
    a2 = tan_v * ct - st
    b1f = tan_v * st - ct
    b2f = tan_v * st + ct
    vz = aim_h - h
    lim_f = (1.0 - D0_TOLERANCE) ** 2
    nh = 2 if body else 1
    run = np.empty((MAX_ARCS, 6))
    nxt_run = np.empty((MAX_ARCS, 6))
    corner = np.empty((2, 6))
    pieces_a = np.empty((MAX_PIECES, 2))
    pieces_b = np.empty((MAX_PIECES, 2))
    for j in range(j0, j1):
        wj = wv[j]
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
        # The walk's yaw set, relative to its centre bearing: the intersection over its corners
        # of each corner's set, one arc [rel - D, rel + D], or two, [rel - D, rel - Dmin] and
        # [rel + Dmin, rel + D], when the corner is seen only past its side (steep pitch:
        # straight on it is above the image). Kept exactly as a list of disjoint arcs (rows of
        # `run`: lo key, lo cos, lo sin, hi key, hi cos, hi sin); each corner's gap splits at
        # most one arc, so there are at most MAX_ARCS.
        run[0, 0] = -2.0
        run[0, 1] = 0.0
        run[0, 2] = -1.0
        run[0, 3] = 2.0
        run[0, 4] = 0.0
        run[0, 5] = 1.0
        m = 1
        wide = False  # a corner's half-width beyond 90 degrees: solved by angles below
        for e in range(2):
            ux = cols[SX + 2 * e, j] - x
            uy = cols[SY + 2 * e, j] - y
            r2 = ux * ux + uy * uy
            if r2 <= 0.0:
                m = 0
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
                    m = 0
                    break
                if s >= 1.0:
                    cd = 0.0
                    sd = 1.0
                    wide = True
                else:
                    cs = math.sqrt(1.0 - s * s)
                    cd = ce * cs - se * s
                    sd = se * cs + ce * s
                    if sd < 0.0:
                        m = 0
                        break
                    if cd < 0.0:
                        cd = 0.0
                        sd = 1.0
                        wide = True
                hole = False
                cm = 1.0
                sm = 0.0
                if body:
                    # cos(yaw offset) must lie in [c_lo, c_hi].
                    rho = r2 * inv_r
                    c_lo, c_hi = cos_window(a1, a2, b1f, b2f, rho, uz)
                    if c_lo > cd:
                        cd = c_lo
                        sd = math.sqrt(max(0.0, 1.0 - c_lo * c_lo))
                    if c_hi < cd or c_lo > 1.0:
                        m = 0
                        break
                    if c_hi < 1.0:
                        hole = True
                        cm = c_hi
                        sm = math.sqrt(max(0.0, 1.0 - c_hi * c_hi))
                # This corner's arcs: [rel - D, rel + D], or with a hole [rel - D, rel - Dmin]
                # and [rel + Dmin, rel + D].
                pieces = 2 if hole else 1
                for piece in range(pieces):
                    if hole and piece == 1:
                        l_c = cr * cm - sr * sm
                        l_s = sr * cm + cr * sm
                    else:
                        l_c = cr * cd + sr * sd
                        l_s = sr * cd - cr * sd
                    if hole and piece == 0:
                        h_c = cr * cm + sr * sm
                        h_s = sr * cm - cr * sm
                    else:
                        h_c = cr * cd - sr * sd
                        h_s = sr * cd + cr * sd
                    corner[piece, 0] = _relative(l_c, l_s)
                    corner[piece, 1] = l_c
                    corner[piece, 2] = l_s
                    corner[piece, 3] = _relative(h_c, h_s)
                    corner[piece, 4] = h_c
                    corner[piece, 5] = h_s
                # Intersect: every running arc with every piece (disjoint stays disjoint).
                m_new = 0
                for i in range(m):
                    for piece in range(pieces):
                        if m_new >= MAX_ARCS:
                            break  # cannot happen (see above); never overflow
                        lo_from_run = run[i, 0] > corner[piece, 0]
                        hi_from_run = run[i, 3] < corner[piece, 3]
                        lk = run[i, 0] if lo_from_run else corner[piece, 0]
                        hk_ = run[i, 3] if hi_from_run else corner[piece, 3]
                        if lk > hk_:
                            continue
                        out = nxt_run[m_new]
                        for f in range(3):
                            out[f] = run[i, f] if lo_from_run else corner[piece, f]
                            out[3 + f] = run[i, 3 + f] if hi_from_run else corner[piece, 3 + f]
                        m_new += 1
                for i in range(m_new):
                    for f in range(6):
                        run[i, f] = nxt_run[i, f]
                m = m_new
                if m == 0:
                    break
            if m == 0:
                break
        if wide:
            # Wide lens or steep view: a corner's arc exceeds 90 degrees and the direction-vector
            # intersection above (capped at 90) would lose yaws. Redo this walk with angles.
            m = _wide_walk_set(walks, j, x, y, h, st, eps, mh, a1, a2, b1f, b2f, tan_h, aim_h,
                               subj_h, body, pieces_a, pieces_b)  # fmt: skip
            for i in range(m):
                # Relative to the centre bearing, as the arcs above.
                run[i, 1] = math.cos(pieces_a[i, 0])
                run[i, 2] = math.sin(pieces_a[i, 0])
                run[i, 4] = math.cos(pieces_a[i, 1])
                run[i, 5] = math.sin(pieces_a[i, 1])
        if m == 0:
            continue
        inv_d = 1.0 / math.sqrt(d2)
        cos_theta = abs(cols[NX, j] * vx + cols[NY, j] * vy) * inv_d
        ratio = min(1.0, d0 * inv_d)
        amp = wj * ratio * ratio * cos_theta * inv_d
        for i in range(m):
            lo_c = run[i, 1]
            lo_s = run[i, 2]
            hi_c = run[i, 4]
            hi_s = run[i, 5]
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


@nb.njit(cache=True)
def pitched_arcs(walks, cols, wv, x, y, cm, ct, st, arcs):
    """All walks' yaw arcs for a pitched camera: `view_arcs.corner_pass` (vectorised) in
    columns 0 .. n-1, then `_arcs` for the few walks it hands back, from column n on. The lens
    of `cm` is one for all walks or one per walk (see `corner_pass`)."""
    n = cols.shape[1]
    corner_pass(cols, wv, x, y, cm, ct, st, arcs)
    count = n
    for j in range(n):
        if arcs[KHI, j] == REDO:
            walk_lens = CameraModel(cm.h, cm.aim_h, cm.subj_h, lens_at(cm.tan_h, j),
                                    lens_at(cm.tan_v, j), cm.body)  # fmt: skip
            count = _arcs(walks, cols, wv, x, y, walk_lens, ct, st, arcs, j, j + 1, count)
    return count


@nb.njit(cache=True, inline="always")
def lens_is_tight(tan_h, tan_v):
    """`arc_bnb.tight_bounds` for a pinhole camera: nothing in view is farther from the optical
    axis than the image's corner, atan of the half-diagonal."""
    return tight_bounds(math.atan(math.sqrt(tan_h * tan_h + tan_v * tan_v)))


@nb.njit(cache=True)
def best_yaw(walks, wv, x, y, pitch, cm, work):
    """Exact best (value, yaw) at (x, y) for a fixed pitch: the pair factor `wv` at (x, y), the
    camera model `cm` (one lens), `work` from `make_work`."""
    arcs, _, cols, bnb = work
    ct = math.cos(pitch)
    st = math.sin(pitch)
    level = (not cm.body) and st == 0.0  # then every C is 0 (see _arcs)
    if level:
        # The paper's level-camera test (`vantage.core.kernels.planar`), camera at any height.
        n = cols.shape[1]
        ce, se, cos_h = lens_terms(cm.tan_h)
        level_rows(cols, wv, x, y, cm.aim_h - cm.h, ce, se, cos_h, arcs)
    else:
        n = pitched_arcs(walks, cols, wv, x, y, cm, ct, st, arcs)
    value, dx, dy = best_on_arcs(arcs, n, level, lens_is_tight(cm.tan_h, cm.tan_v), 0.0, bnb)
    return value, math.atan2(dy, dx)


@nb.njit(cache=True)
def best_pitch(walks, wv, x, y, yaw, cm, lim, work):
    """Exact best (value, pitch) in [-lim, lim] at (x, y) for a fixed yaw."""
    arcs, _, cols, bnb = work
    pitch_pass(cols, wv, x, y, cm, yaw, lim, arcs)
    tight = lens_is_tight(cm.tan_h, cm.tan_v)
    value, dx, dy = best_on_arcs(arcs, cols.shape[1], True, tight, 0.0, bnb)
    return value, math.atan2(dy, dx)


@nb.njit(cache=True)
def make_work(walks):
    """Scratch buffers for `best_yaw` / `best_pitch` (one set per thread): the arc columns,
    the walks transposed and the branch and bound's buffers."""
    n = walks.shape[0]
    cols = np.ascontiguousarray(walks.T)
    tmp = np.empty((5, n + 1))
    # One column per walk, and up to MAX_ARCS more for each walk `corner_pass` hands back.
    size = (MAX_ARCS + 1) * n + 1
    return np.empty((ARC_FIELDS, size)), tmp, cols, make_bnb_work(size)


@nb.njit(cache=True)
def pose_scores(walks, x, y, yaw, pitch, cm):
    """q of every walk for one camera pose: the reference model's pinhole test, compiled.

    The optimizer's inner loops need per-walk scores of a pose many times; the numpy reference
    (`vantage.core.model.observability.pair_terms`) gives the same numbers with more overhead per
    call.
    """
    h, aim_h, subj_h, tan_h, tan_v, body = cm
    n = walks.shape[0]
    q = np.zeros(n)
    cy = math.cos(yaw)
    sy = math.sin(yaw)
    cp = math.cos(pitch)
    sp = math.sin(pitch)
    ax, ay, az = cp * cy, cp * sy, sp
    rx, ry = sy, -cy
    upx, upy, upz = -sp * cy, -sp * sy, cp
    vz = aim_h - h
    for j in range(n):
        vx = walks[j, CX] - x
        vy = walks[j, CY] - y
        d2 = vx * vx + vy * vy + vz * vz
        d0 = walks[j, D0]
        if d2 <= 0.0 or d2 < (d0 * (1.0 - D0_TOLERANCE)) ** 2:
            continue
        inside = True
        for e in range(2):
            px = walks[j, SX + 2 * e] - x
            py = walks[j, SY + 2 * e] - y
            for hk in range(2 if body else 1):
                pz = ((0.0 if hk == 0 else subj_h) if body else aim_h) - h
                z = ax * px + ay * py + az * pz
                tol = IN_VIEW_TOL * (1.0 + abs(z))
                xr = rx * px + ry * py
                if z <= 0.0 or abs(xr) > tan_h * z + tol:
                    inside = False
                    break
                if body:
                    yu = upx * px + upy * py + upz * pz
                    if abs(yu) > tan_v * z + tol:
                        inside = False
                        break
            if not inside:
                break
        if not inside:
            continue
        d = math.sqrt(d2)
        cos_theta = abs(walks[j, NX] * vx + walks[j, NY] * vy) / d
        cos_phi = (ax * vx + ay * vy + az * vz) / d
        ratio = min(1.0, d0 / d)
        q[j] = ratio * ratio * cos_theta * cos_phi
    return q


@nb.njit(cache=True)
def push_out_of_circles(points, centres, radii):
    """Each point moved radially onto the circle it is deepest inside; two passes for overlaps."""
    out = points.copy()
    for _ in range(2):
        moved = False
        for r in range(out.shape[0]):
            deepest = 0.0
            best = -1
            for j in range(centres.shape[0]):
                dx = out[r, 0] - centres[j, 0]
                dy = out[r, 1] - centres[j, 1]
                depth = radii[j] - math.sqrt(dx * dx + dy * dy)
                if depth > deepest:
                    deepest = depth
                    best = j
            if best >= 0:
                dx = out[r, 0] - centres[best, 0]
                dy = out[r, 1] - centres[best, 1]
                d = math.sqrt(dx * dx + dy * dy)
                ux, uy = (dx / d, dy / d) if d > 0.0 else (1.0, 0.0)
                out[r, 0] = centres[best, 0] + ux * radii[best]
                out[r, 1] = centres[best, 1] + uy * radii[best]
                moved = True
        if not moved:
            break
    return out
