"""Fast numba kernels: the exact best yaw of one camera at a position, without trigonometry.

Same problem as `vantage.core.sweep` (which sorts every arc end point and is kept as the plain
reference and for pitch): at a fixed position and pitch each walk adds `p cos(yaw) + q sin(yaw) + c`
on the arc of yaws that keeps it in view. Here:

1. Arcs are built from direction vectors (rotations by the half field of view), not angles, so a
   pair costs a few multiplications and square roots and no atan2/asin.
2. Each arc's ends get pseudo-angle keys (monotone in the angle, one division), and
   `vantage.core.arc_bnb` finds the best angle on the arcs by branch and bound over angle bins,
   exact to rounding. Pitch at a fixed yaw is solved the same way.

In-view arcs use the corner tests of DESIGN.md section 3. Two simplifications keep arcs single
and unwrapped, both conservative (an arc can only shrink, so a claimed value is always real): a
corner's yaw half-width is capped at 90 degrees, and a corner visible only when looking past it
sideways (vertical window excluding straight-on) counts as out of view.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from vantage.core.arc_bnb import best_on_arcs, make_bnb_work, tight_bounds
from vantage.core.corner_arcs import REDO, corner_pass, pitch_pass
from vantage.core.level_kernel import lens_terms, level_rows
from vantage.core.sweep import (
    CX,
    CY,
    D0,
    D0_TOLERANCE,
    NX,
    NY,
    SX,
    SY,
    TWO_PI,
    WALK_FIELDS,
    pack_walks,
    walk_yaw_interval,
)

__all__ = [
    "make_work",
    "WALK_FIELDS",
    "pack_walks",
    "best_yaw",
    "best_orientation",
    "surface_kernel",
    "points_kernel",
]

IN_VIEW_TOL = 1e-9  # as vantage.core.model.IN_VIEW_TOLERANCE
LOOK_PITCH_STEP = math.radians(4.0)  # pitch offsets of the look-at-a-walk starts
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


@nb.njit(cache=True)
def _arcs(walks, cols, weight, vis, x, y, h, ct, st, aim_h, subj_h, tan_h, tan_v, body, arcs,
          j0, j1, count):  # fmt: skip
    """The yaw arcs (end directions, pseudo-angle keys) and coefficients of walks j0 .. j1-1.

    `cols` is the packed walk array transposed (fields x walks). Arcs are written to the columns
    of `arcs` from `count` on; returns the new count. Dead walks (inside d0, out of view at any
    yaw) are skipped early. The scalar reference of `vantage.core.corner_arcs`, which hands it
    the rare walks that need it.
    """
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
    for j in range(j0, j1):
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
        # Running intersections, as directions relative to the centre bearing, and their keys.
        # Side 0 / 1 collect the arcs to the left / right of each corner: a corner that is
        # visible only when looking past it (steep pitch: straight on it is above the image)
        # allows two arcs, [rel + Dmin, rel + D] and [rel - D, rel - Dmin]. The walk's set is
        # taken as (all lefts) | (all rights), a subset of the exact intersection of unions.
        lo_c0 = 0.0
        lo_s0 = -1.0
        lo_k0 = -2.0
        hi_c0 = 0.0
        hi_s0 = 1.0
        hi_k0 = 2.0
        lo_c1 = 0.0
        lo_s1 = -1.0
        lo_k1 = -2.0
        hi_c1 = 0.0
        hi_s1 = 1.0
        hi_k1 = 2.0
        alive0 = True
        alive1 = True
        any_hole = False
        wide = False  # a corner's half-width beyond 90 degrees: solved by angles below
        for e in range(2):
            ux = cols[SX + 2 * e, j] - x
            uy = cols[SY + 2 * e, j] - y
            r2 = ux * ux + uy * uy
            if r2 <= 0.0:
                alive0 = False
                alive1 = False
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
                    alive0 = False
                    alive1 = False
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
                        alive0 = False
                        alive1 = False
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
                    if c_lo > cd:
                        cd = c_lo
                        sd = math.sqrt(max(0.0, 1.0 - c_lo * c_lo))
                    if c_hi < cd or c_lo > 1.0:
                        alive0 = False
                        alive1 = False
                        break
                    if c_hi < 1.0:
                        hole = True
                        any_hole = True
                        cm = c_hi
                        sm = math.sqrt(max(0.0, 1.0 - c_hi * c_hi))
                # Side 0 (left): [rel + Dmin, rel + D] with a hole, else [rel - D, rel + D].
                if hole:
                    l_c = cr * cm - sr * sm
                    l_s = sr * cm + cr * sm
                else:
                    l_c = cr * cd + sr * sd
                    l_s = sr * cd - cr * sd
                h_c = cr * cd - sr * sd
                h_s = sr * cd + cr * sd
                k = _relative(l_c, l_s)
                if k > lo_k0:
                    lo_k0 = k
                    lo_c0 = l_c
                    lo_s0 = l_s
                k = _relative(h_c, h_s)
                if k < hi_k0:
                    hi_k0 = k
                    hi_c0 = h_c
                    hi_s0 = h_s
                # Side 1 (right): [rel - D, rel - Dmin] with a hole, else the whole arc.
                l_c = cr * cd + sr * sd
                l_s = sr * cd - cr * sd
                if hole:
                    h_c = cr * cm + sr * sm
                    h_s = sr * cm - cr * sm
                k = _relative(l_c, l_s)
                if k > lo_k1:
                    lo_k1 = k
                    lo_c1 = l_c
                    lo_s1 = l_s
                k = _relative(h_c, h_s)
                if k < hi_k1:
                    hi_k1 = k
                    hi_c1 = h_c
                    hi_s1 = h_s
                alive0 = alive0 and lo_k0 <= hi_k0
                alive1 = alive1 and lo_k1 <= hi_k1
                if not (alive0 or alive1):
                    break
            if not (alive0 or alive1):
                break
        if not any_hole:
            alive1 = False  # both sides hold the same single arc
        if wide and not any_hole:
            # Wide lens or steep view: a corner's arc exceeds 90 degrees and the direction-vector
            # intersection above (capped at 90) would lose yaws. Redo this walk with angles.
            ok, lo, hi = walk_yaw_interval(
                walks, j, x, y, h, st, eps, mh, a1, a2, b1f, b2f, tan_h, aim_h, subj_h, body
            )
            alive0 = ok
            if ok:
                hi = min(hi, lo + TWO_PI - 1e-9)  # a full turn stays a (wrapped) arc
                lo_c0 = math.cos(lo)
                lo_s0 = math.sin(lo)
                hi_c0 = math.cos(hi)
                hi_s0 = math.sin(hi)
        if not (alive0 or alive1):
            continue
        inv_d = 1.0 / math.sqrt(d2)
        cos_theta = abs(cols[NX, j] * vx + cols[NY, j] * vy) * inv_d
        ratio = min(1.0, d0 * inv_d)
        amp = wj * ratio * ratio * cos_theta * inv_d
        for side in range(2):
            if side == 0:
                if not alive0:
                    continue
                lo_c, lo_s, hi_c, hi_s = lo_c0, lo_s0, hi_c0, hi_s0
            else:
                if not alive1:
                    continue
                lo_c, lo_s, hi_c, hi_s = lo_c1, lo_s1, hi_c1, hi_s1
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
def _pitched_arcs(walks, cols, weight, vis, x, y, h, ct, st, aim_h, subj_h, tan_h, tan_v, body,
                  arcs, tmp):  # fmt: skip
    """All walks' yaw arcs for a pitched camera: `corner_arcs.corner_pass` (vectorised) in
    columns 0 .. n-1, then `_arcs` for the few walks it hands back, from column n on."""
    n = cols.shape[1]
    wv = tmp[0]
    for j in range(n):
        wv[j] = weight[j] * vis[j]
    corner_pass(cols, wv, x, y, h, ct, st, aim_h, subj_h, tan_h, tan_v, body, arcs)
    count = n
    for j in range(n):
        if arcs[KHI, j] == REDO:
            count = _arcs(walks, cols, weight, vis, x, y, h, ct, st, aim_h, subj_h, tan_h, tan_v,
                          body, arcs, j, j + 1, count)  # fmt: skip
    return count


@nb.njit(cache=True, inline="always")
def _tight(tan_h, tan_v):
    """`arc_bnb.tight_bounds` for a pinhole camera: nothing in view is farther from the optical
    axis than the image's corner, atan of the half-diagonal."""
    return tight_bounds(math.atan(math.sqrt(tan_h * tan_h + tan_v * tan_v)))


@nb.njit(cache=True)
def best_yaw(walks, weight, vis, x, y, h, pitch, aim_h, subj_h, tan_h, tan_v, body, work):
    """Exact best (value, yaw) at a position for a fixed pitch. `work` from `make_work`."""
    arcs, tmp, cols, bnb = work
    ct = math.cos(pitch)
    st = math.sin(pitch)
    level = (not body) and st == 0.0  # then every C is 0 (see _arcs)
    args = (x, y, h, ct, st, aim_h, subj_h, tan_h, tan_v, body)
    if level:
        # The paper's level-camera test (`vantage.core.level_kernel`), camera at any height.
        n = cols.shape[1]
        wv = tmp[0]
        for j in range(n):
            wv[j] = weight[j] * vis[j]
        ce, se, cos_h = lens_terms(tan_h)
        level_rows(cols, wv, x, y, aim_h - h, ce, se, cos_h, arcs)
    else:
        n = _pitched_arcs(walks, cols, weight, vis, *args, arcs, tmp)
    value, dx, dy = best_on_arcs(arcs, n, level, _tight(tan_h, tan_v), 0.0, bnb)
    return value, math.atan2(dy, dx)


@nb.njit(cache=True)
def best_pitch(walks, weight, vis, x, y, h, yaw, aim_h, subj_h, tan_h, tan_v, body, lim, work):
    """Exact best (value, pitch) in [-lim, lim] at a position for a fixed yaw."""
    arcs, tmp, cols, bnb = work
    wv = tmp[0]
    for j in range(cols.shape[1]):
        wv[j] = weight[j] * vis[j]
    pitch_pass(cols, wv, x, y, h, yaw, aim_h, subj_h, tan_h, tan_v, body, lim, arcs)
    value, dx, dy = best_on_arcs(arcs, cols.shape[1], True, _tight(tan_h, tan_v), 0.0, bnb)
    return value, math.atan2(dy, dx)


@nb.njit(cache=True)
def make_work(walks):
    """Scratch buffers for `best_yaw` / `best_pitch` (one set per thread): the arc columns,
    the walks transposed and the branch and bound's buffers."""
    n = walks.shape[0]
    cols = np.ascontiguousarray(walks.T)
    tmp = np.empty((5, n + 1))
    # One column per walk, and at most two more for each walk `corner_pass` hands back.
    arcs = np.empty((ARC_FIELDS, 3 * n + 1))
    return arcs, tmp, cols, make_bnb_work(3 * n + 1)


@nb.njit(cache=True)
def _ascend(
    walks,
    weight,
    vis,
    x,
    y,
    h,
    pitch0,
    yaw0,
    pitch_first,
    aim_h,
    subj_h,
    tan_h,
    tan_v,
    body,
    rounds,
    pitch_lim,
    work,
):
    """Coordinate ascent: exact yaw for the pitch, exact pitch for the yaw, alternating.

    Starts with the yaw sweep at `pitch0`, or with `pitch_first` with the pitch sweep at `yaw0`.
    Each step keeps its value or raises it.
    """
    pitch = pitch0
    yaw = yaw0
    best = -1.0
    do_pitch = pitch_first
    for _ in range(2 * rounds + 1):
        if do_pitch:
            v, a = best_pitch(
                walks, weight, vis, x, y, h, yaw, aim_h, subj_h, tan_h, tan_v, body, pitch_lim, work
            )
            if v <= best * (1.0 + 1e-12) and best >= 0.0:
                break
            best = v
            pitch = a
        else:
            v, a = best_yaw(
                walks, weight, vis, x, y, h, pitch, aim_h, subj_h, tan_h, tan_v, body, work
            )
            if v <= best * (1.0 + 1e-12) and best >= 0.0:
                break
            best = v
            yaw = a
        do_pitch = not do_pitch
    return best, yaw, pitch


@nb.njit(cache=True)
def _strongest_walks(walks, weight, vis, x, y, h, aim_h, out):
    """Indices of the (up to len(out)) walks with the largest amplitude w (d0/d)^2 cos(theta).

    Their bearings seed pitch-first ascents: whatever the best pose is, it usually looks at one
    of the walks that could contribute most.
    """
    m = out.shape[0]
    best = np.full(m, -1.0)
    count = 0
    vz = aim_h - h
    for j in range(walks.shape[0]):
        vx = walks[j, CX] - x
        vy = walks[j, CY] - y
        d2 = vx * vx + vy * vy + vz * vz
        d0 = walks[j, D0]
        if d2 < d0 * d0 * (1.0 - D0_TOLERANCE) ** 2 or d2 <= 0.0:
            continue
        amp = (
            weight[j]
            * vis[j]
            * d0
            * d0
            * abs(walks[j, NX] * vx + walks[j, NY] * vy)
            / (d2 * math.sqrt(d2))
        )
        if amp <= best[m - 1]:
            continue
        k = m - 1
        while k > 0 and best[k - 1] < amp:
            best[k] = best[k - 1]
            out[k] = out[k - 1]
            k -= 1
        best[k] = amp
        out[k] = j
        count = min(m, count + 1)
    return count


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
    explore=2,
):
    """Best (value, yaw, pitch) at (x, y, h).

    Without `fit_pitch` the pitch is `pitch_starts[0]` and the yaw exact. With it, coordinate
    ascents run from each pitch start (yaw first) and from the bearings of the strongest walks
    (pitch first); the best end point wins.
    """
    if not fit_pitch:
        v, a = best_yaw(
            walks, weight, vis, x, y, h, pitch_starts[0], aim_h, subj_h, tan_h, tan_v, body, work
        )
        return v, a, pitch_starts[0]
    best = -1.0
    best_yaw_ = 0.0
    best_pitch = pitch_starts[0]
    ascend_from = pitch_starts
    if explore > 0:
        # Full search: scan the pitch starts (a dense grid) with exact yaw sweeps, then ascend
        # from the best of them. A pose that keeps several walks in view at once may exist only
        # in a pitch window a degree wide; the scan finds the window, the ascent its optimum.
        scan_pitch = pitch_starts[0]
        for k in range(pitch_starts.shape[0]):
            v, a = best_yaw(walks, weight, vis, x, y, h, pitch_starts[k], aim_h, subj_h, tan_h,
                            tan_v, body, work)  # fmt: skip
            if v > best:
                best = v
                best_yaw_ = a
                best_pitch = pitch_starts[k]
                scan_pitch = pitch_starts[k]
        ascend_from = np.array([scan_pitch])
    for k in range(ascend_from.shape[0]):
        v, a, t = _ascend(walks, weight, vis, x, y, h, ascend_from[k], 0.0, False, aim_h, subj_h,
                          tan_h, tan_v, body, rounds, pitch_lim, work)  # fmt: skip
        if v > best:
            best = v
            best_yaw_ = a
            best_pitch = t
    if explore <= 0:
        return best, best_yaw_, best_pitch
    # A walk that barely fits the image is in view only in a narrow window of (yaw, pitch)
    # that coordinate ascent from elsewhere does not reach: look at the strongest walks
    # directly, from a few yaws around their bearing (pitch first) and a few pitches around
    # the one that centres their body (yaw first).
    strongest = np.empty(explore, dtype=np.int64)
    m = _strongest_walks(walks, weight, vis, x, y, h, aim_h, strongest)
    mid = 0.5 * subj_h if body else aim_h
    quarter = 0.5 * math.atan(tan_h)
    for k in range(m):
        j = strongest[k]
        dx = walks[j, CX] - x
        dy = walks[j, CY] - y
        bearing = math.atan2(dy, dx)
        look = math.atan2(mid - h, math.hypot(dx, dy))
        for variant in range(6):
            if variant < 3:
                yaw0 = bearing + (variant - 1) * quarter
                pitch0 = look
                first = True
            else:
                yaw0 = bearing
                pitch0 = look + (variant - 4) * LOOK_PITCH_STEP
                first = False
            v, a, t = _ascend(
                walks,
                weight,
                vis,
                x,
                y,
                h,
                pitch0,
                yaw0,
                first,
                aim_h,
                subj_h,
                tan_h,
                tan_v,
                body,
                rounds,
                pitch_lim,
                work,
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
    explore,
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
    ns = pitch_starts.shape[0]
    for iy in nb.prange(nyc):
        work = make_work(walks)
        starts = np.empty(ns + 1)
        starts[1:] = pitch_starts
        have_prev = False
        for ix in range(nxc):
            if not mask[iy, ix]:
                continue
            # The left neighbour's best pitch joins the starts: the best pitch varies slowly.
            warm = have_prev and mask[iy, ix - 1]
            starts[0] = pitch[iy, ix - 1] if warm else pitch_starts[0]
            # The fast map (explore == 0) trusts the neighbour's pitch alone once it has one.
            s = starts[:2] if (warm and explore == 0) else starts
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
                explore,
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
    explore,
):
    """`best_orientation` at a list of positions (the optimizer's pattern-search probes)."""
    m = px.shape[0]
    value = np.zeros(m)
    yaw = np.zeros(m)
    pitch = np.zeros(m)
    for i in nb.prange(m):
        work = make_work(walks)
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
            explore,
        )
        value[i] = v
        yaw[i] = a
        pitch[i] = t
    return value, yaw, pitch


@nb.njit(cache=True)
def pose_scores(walks, x, y, h, yaw, pitch, aim_h, subj_h, tan_h, tan_v, body):
    """q of every walk for one camera pose: the reference model's pinhole test, compiled.

    The optimizer's inner loops need per-walk scores of a pose many times; the numpy reference
    (`vantage.core.model.pair_terms`) gives the same numbers with more overhead per call.
    """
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
