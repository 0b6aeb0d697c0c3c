"""The best orientation of one camera at a position, and at many: the search over yaw and pitch.

A level camera needs one exact yaw sweep (`vantage.core.kernels.best_yaw.best_yaw`). A pitched one
alternates exact yaw and pitch sweeps (coordinate ascent) from a few starts: the fast search, used
by the map and by the optimizer's probes. The full search (`SearchPlan.mode` FULL) with the body
check is certified by `vantage.core.kernels.pitch_search` (within `CERTIFY_TOL` of the optimum over
yaw and pitch); with the path check it scans a dense pitch grid and looks straight at the strongest
walks, a heuristic (see docs/decisions.md).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from vantage.core.kernels.best_yaw import best_pitch, best_yaw, make_work
from vantage.core.kernels.camera_model import FULL, MAP
from vantage.core.kernels.pair_factor import pair_factor, pair_work
from vantage.core.kernels.pitch_search import certified_orientation
from vantage.core.kernels.walk_layout import CX, CY, D0, D0_TOLERANCE, NX, NY

__all__ = ["CERTIFY_TOL", "ascend", "best_orientation", "points_kernel", "surface_kernel"]

CERTIFY_TOL = 1e-3  # the full search's proven distance to the optimum (relative)
LOOK_PITCH_STEP = math.radians(4.0)  # pitch offsets of the look-at-a-walk starts


@nb.njit(cache=True)
def ascend(walks, wv, x, y, pitch0, yaw0, pitch_first, cm, rounds, pitch_lim, work):
    """Coordinate ascent at (x, y): exact yaw for the pitch, exact pitch for the yaw, alternating.

    Starts with the yaw sweep at `pitch0`, or with `pitch_first` with the pitch sweep at `yaw0`.
    Each step keeps its value or raises it.
    """
    pitch = pitch0
    yaw = yaw0
    best = -1.0
    do_pitch = pitch_first
    for _ in range(2 * rounds + 1):
        if do_pitch:
            v, a = best_pitch(walks, wv, x, y, yaw, cm, pitch_lim, work)
            if v <= best * (1.0 + 1e-12) and best >= 0.0:
                break
            best = v
            pitch = a
        else:
            v, a = best_yaw(walks, wv, x, y, pitch, cm, work)
            if v <= best * (1.0 + 1e-12) and best >= 0.0:
                break
            best = v
            yaw = a
        do_pitch = not do_pitch
    return best, yaw, pitch


@nb.njit(cache=True)
def _strongest_walks(walks, wv, x, y, cm, out):
    """Indices of the (up to len(out)) walks with the largest amplitude w (d0/d)^2 cos(theta).

    Their bearings seed pitch-first ascents: whatever the best pose is, it usually looks at one
    of the walks that could contribute most.
    """
    m = out.shape[0]
    best = np.full(m, -1.0)
    count = 0
    vz = cm.aim_h - cm.h
    for j in range(walks.shape[0]):
        vx = walks[j, CX] - x
        vy = walks[j, CY] - y
        d2 = vx * vx + vy * vy + vz * vz
        d0 = walks[j, D0]
        if d2 < d0 * d0 * (1.0 - D0_TOLERANCE) ** 2 or d2 <= 0.0:
            continue
        amp = wv[j] * d0 * d0 * abs(walks[j, NX] * vx + walks[j, NY] * vy) / (d2 * math.sqrt(d2))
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
def best_orientation(walks, wv, x, y, pitch_starts, cm, plan, work):
    """Best (value, yaw, pitch) at (x, y) for the pair factor `wv` there.

    Without `plan.fit_pitch` the pitch is `pitch_starts[0]` and the yaw exact. With it,
    `plan.mode` picks the search: `FULL` (body check: certified within `CERTIFY_TOL`; path
    check: a dense pitch scan, then looks at the `plan.looks` strongest walks), `ASCENT`
    (coordinate ascents from the pitch starts: the optimizer's probes) or `MAP` (those plus
    one look at the strongest walk: the fast map).
    """
    rounds = plan.rounds
    pitch_lim = plan.pitch_lim
    if not plan.fit_pitch:
        v, a = best_yaw(walks, wv, x, y, pitch_starts[0], cm, work)
        return v, a, pitch_starts[0]
    best = -1.0
    best_yaw_ = 0.0
    best_pitch = pitch_starts[0]
    ascend_from = pitch_starts
    full = plan.mode == FULL
    if full and cm.body:
        # Full search, body check: ascents from the typical pitches give a good first pose,
        # the pitch branch and bound proves (or improves) it, an ascent from there polishes.
        for k in range(min(2, pitch_starts.shape[0])):
            v, a, t = ascend(walks, wv, x, y, pitch_starts[k], 0.0, False, cm, rounds, pitch_lim,
                             work)  # fmt: skip
            if v > best:
                best, best_yaw_, best_pitch = v, a, t
        best, best_yaw_, best_pitch, _ = certified_orientation(
            walks, wv, x, y, max(best, 0.0), best_yaw_, best_pitch, cm, pitch_lim, CERTIFY_TOL,
            work,
        )  # fmt: skip
        v, a, t = ascend(walks, wv, x, y, best_pitch, best_yaw_, True, cm, rounds, pitch_lim, work)
        if v > best:
            best, best_yaw_, best_pitch = v, a, t
        return best, best_yaw_, best_pitch
    if full:
        # Full search: scan the pitch starts (a dense grid) with exact yaw sweeps, then ascend
        # from the best of them. A pose that keeps several walks in view at once may exist only
        # in a pitch window a degree wide; the scan finds the window, the ascent its optimum.
        scan_pitch = pitch_starts[0]
        for k in range(pitch_starts.shape[0]):
            v, a = best_yaw(walks, wv, x, y, pitch_starts[k], cm, work)
            if v > best:
                best = v
                best_yaw_ = a
                best_pitch = pitch_starts[k]
                scan_pitch = pitch_starts[k]
        ascend_from = np.array([scan_pitch])
    for k in range(ascend_from.shape[0]):
        v, a, t = ascend(walks, wv, x, y, ascend_from[k], 0.0, False, cm, rounds, pitch_lim, work)
        if v > best:
            best = v
            best_yaw_ = a
            best_pitch = t
    if not full:
        if plan.mode == MAP:
            # The map's look: straight at the strongest walk, pitch first, so that its pitch
            # window (often narrow) is found exactly. Where a near walk dominates, the best pose
            # looks down at it, which ascents from the typical pitches miss (on the benchmark's
            # map this cut the 99th-percentile shortfall from 26 % to 12 %).
            strongest = np.empty(1, dtype=np.int64)
            if _strongest_walks(walks, wv, x, y, cm, strongest) > 0:
                j = strongest[0]
                dx = walks[j, CX] - x
                dy = walks[j, CY] - y
                mid = 0.5 * cm.subj_h if cm.body else cm.aim_h
                look = math.atan2(mid - cm.h, math.hypot(dx, dy))
                bearing = math.atan2(dy, dx)
                v, a, t = ascend(walks, wv, x, y, look, bearing, True, cm, rounds, pitch_lim, work)
                if v > best:
                    best, best_yaw_, best_pitch = v, a, t
        return best, best_yaw_, best_pitch
    # A walk that barely fits the image is in view only in a narrow window of (yaw, pitch)
    # that coordinate ascent from elsewhere does not reach: look at the strongest walks
    # directly, from a few yaws around their bearing (pitch first) and a few pitches around
    # the one that centres their body (yaw first).
    strongest = np.empty(plan.looks, dtype=np.int64)
    m = _strongest_walks(walks, wv, x, y, cm, strongest)
    mid = 0.5 * cm.subj_h if cm.body else cm.aim_h
    quarter = 0.5 * math.atan(cm.tan_h)
    for k in range(m):
        j = strongest[k]
        dx = walks[j, CX] - x
        dy = walks[j, CY] - y
        bearing = math.atan2(dy, dx)
        look = math.atan2(mid - cm.h, math.hypot(dx, dy))
        for variant in range(6):
            if variant < 3:
                yaw0 = bearing + (variant - 1) * quarter
                pitch0 = look
                first = True
            else:
                yaw0 = bearing
                pitch0 = look + (variant - 4) * LOOK_PITCH_STEP
                first = False
            v, a, t = ascend(walks, wv, x, y, pitch0, yaw0, first, cm, rounds, pitch_lim, work)
            if v > best:
                best = v
                best_yaw_ = a
                best_pitch = t
    return best, best_yaw_, best_pitch


@nb.njit(cache=True, parallel=True)
def surface_kernel(walks, base, sight, xs, ys, mask, pitch_starts, cm, plan):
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
        factor = pair_work(sight, walks.shape[0])
        starts = np.empty(ns + 1)
        starts[1:] = pitch_starts
        have_prev = False
        for ix in range(nxc):
            if not mask[iy, ix]:
                continue
            # The left neighbour's best pitch joins the starts: the best pitch varies slowly.
            warm = have_prev and mask[iy, ix - 1]
            starts[0] = pitch[iy, ix - 1] if warm else pitch_starts[0]
            # The fast map trusts the neighbour's pitch and the typical one once it has one.
            s = starts[:2] if (warm and plan.mode != FULL) else starts
            wv = pair_factor(base, sight, work[2], xs[ix], ys[iy], cm, factor)
            v, a, t = best_orientation(walks, wv, xs[ix], ys[iy], s, cm, plan, work)
            value[iy, ix] = v
            yaw[iy, ix] = a
            pitch[iy, ix] = t
            have_prev = True
    return value, yaw, pitch


@nb.njit(cache=True, parallel=True)
def points_kernel(walks, base, sight, px, py, pitch_starts, cm, plan):
    """`best_orientation` at a list of positions (the optimizer's pattern-search probes)."""
    m = px.shape[0]
    value = np.zeros(m)
    yaw = np.zeros(m)
    pitch = np.zeros(m)
    for i in nb.prange(m):
        work = make_work(walks)
        factor = pair_work(sight, walks.shape[0])
        wv = pair_factor(base, sight, work[2], px[i], py[i], cm, factor)
        v, a, t = best_orientation(walks, wv, px[i], py[i], pitch_starts, cm, plan, work)
        value[i] = v
        yaw[i] = a
        pitch[i] = t
    return value, yaw, pitch
