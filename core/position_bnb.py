"""The single-camera optimum, certified: branch and bound over position boxes (and pitch).

The compass search of `vantage.core.optimize` finds a very good pose but proves nothing: on a
busy floor the optimum can be a narrow spike (several walks on their d0 cliffs at once) between
the seed map's cells. Here every node, a square of camera positions (centre c, circumradius r)
times, for a pitched camera, a pitch interval tc +- D, gets an upper bound from one relaxed yaw
sweep at (c, tc):

1. View. Moving the camera by up to r turns the direction to a point at distance R from c by at
   most delta = asin(r / R), so whatever is in view from p is in view from c with a lens
   widened by delta, each walk by its own (R its nearest corner or centre): exactly H + delta
   for the planar path check; for the body check, as the image angles, longitude and latitude
   about the image axes, move by at most delta / cos of the other angle, the lens (H + delta /
   cos(V + delta), V + delta / cos(H + delta)), bounded in tangents (`_box_walks`). The pitch
   interval is relaxed on top of that as in `vantage.core.pitch_bnb`.
2. Score. A walk scores w (d0 / d)^2 cos(theta) cos(phi) for d >= d0 (theta off its normal,
   phi off the optical axis). Over the box it counts only if d_max >= d0, (d0 / d)^2 <= (d0 /
   max(d0, d_min))^2, cos(theta) <= cos(theta_c) + sin(dc) and cos(phi) <= cos(phi_c) (cos(dc)
   + tan(T) sin(dc)), dc = asin(r / d_c) the centre's turn, T the widened lens's largest angle
   off the axis (the centre is in view, so within T). These per-walk factors reach the
   unchanged kernels through a modified copy of the walk columns (d0 := d_c, normal := the
   bearing, weight := the bound), so the bound is the kernels' own exact sweep of a relaxed
   problem (planar: the same arithmetic in `_level_box_rows`).
3. A walk too near the box for a useful delta (nearer than r / sin(`MAX_DELTA`)) counts as a
   constant, its score bound with cos(phi) <= 1, whatever the orientation.

Every factor tends to 1 as r and D shrink, so the bounds converge. Nodes are split best bound
first, in batches over both cores: a box into four (or, pitched, the pitch interval in two when
it is the looser of the two relaxations), each child's centre scored exactly (level: the best
yaw; pitched: a yaw-pitch ascent from tc) as a lower bound, until no bound is more than `tol`
above the best pose found. That pose is within `tol` of the optimum over every allowed position
(and yaw, pitch): the certificate is relative to the kernels' in-view arcs, like the pitch
search's. Planar model and the body check only (the mounted path check has no vertical limit,
so 1. and 2. do not bound it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba as nb
import numpy as np

from vantage.core.arc_bnb import BINS, best_on_arcs, tight_bounds
from vantage.core.floorplan import MountRegion, boxes_may_be_allowed
from vantage.core.kernels import best_yaw, make_work
from vantage.core.level_kernel import fits_and_ends
from vantage.core.orientation import _ascend
from vantage.core.pitch_bnb import MAX_DILATED, relaxed_sweep
from vantage.core.sweep import CX, CY, D0, D0_TOLERANCE, EX, EY, NX, NY, SX, SY

__all__ = [
    "PositionCertificate",
    "certify_single_camera",
    "max_nodes_for",
    "node_bounds",
    "node_values",
]

MAX_DELTA = math.radians(30.0)  # walks nearer than r / sin(MAX_DELTA): a constant bound
MAX_DELTA_LEVEL = math.radians(45.0)  # the same, planar (each walk widened by its own delta)
INITIAL_BOXES = 16  # boxes along the floor's longer side at the start
INITIAL_PITCH_WIDTH = math.radians(36.0)
BATCH = 256  # nodes split per round (both cores share a round's children)
# Nodes bounded before giving up (the gap is then reported), from the measured cost of a node
# on the 2-core machine: planar ~0.25 us + 0.014 us per walk, pitched ~2 us + 0.07 us per walk.
# The planar search is cheap and almost always finishes; the pitched one finishes on busy
# floors (80 walks on 40 x 40 m: 20-80k nodes) but a big floor (200 walks over 120 x 110 m)
# needs far more than its budget; the give-up checks below bound the time it wastes there.
PLANAR_BUDGET_US = 500_000.0
PITCHED_BUDGET_US = 600_000.0
# A search whose gap is still above these at an eighth, a quarter, half of its budget gives up: the
# gap shrinks about geometrically with the nodes spent (busy mounted floors: 2.7 -> 0.28 ->
# 0.025 at 10k, 17k, 30k nodes), so it would not reach the tolerance; stopping saves the rest.
HOPELESS_GAPS = ((0.125, 2.0), (0.25, 1.0), (0.5, 0.25))  # (share of the budget spent, gap)
MIN_HALF_M = 1e-6  # boxes are not split below this half-side (the gap is then reported)
MIN_PITCH_HALF = math.radians(0.005)


@nb.njit(cache=True, inline="always", error_model="numpy")
def _in_range(w, d0, rho, r, vz2, lim_f):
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
def _box_walks(cols, weight, x, y, r, h, aim_h, subj_h, tan_h, tan_v, half, cols2, w2, th, tv,
               kc, spare):  # fmt: skip
    """Body check: fill `cols2` (d0, normal) and `w2` so that the kernels' sweep at c scores
    each walk's bound (module doc, 2.), and each walk's lens (th, tv, kc): widened by its own
    delta (1.), then relaxed for the pitch interval (`pitch_bnb.relaxed_lens`). Returns (the
    constant of the walks counted as constants (3.), the largest delta: the split hint).

    The widening is bounded algebraically, in tangents (each step an upper bound): delta <=
    s (1 + s^2 / 5) for s = sin(delta) <= 1/2, cos(delta) >= 1 - s^2, tan(x) <= x / (1 - x^2 / 2)
    for x < sqrt(2), and tan(A + x) = (tan A + tan x) / (1 - tan A tan x)."""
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
        in_range, de2 = _in_range(weight[j], d0, rho, r, vz * vz, lim_f)
        d_c2 = rho2 + vz * vz
        d_c = math.sqrt(d_c2)
        inv_dc = 1.0 / d_c
        # Resolution over the box; foreshortening |n . v / d| turned by the centre's delta.
        s_c = r * inv_dc
        s_c = s_c if s_c < 1.0 else 1.0
        fore = abs(cols[NX, j] * vx + cols[NY, j] * vy) * inv_dc + s_c
        fore = fore if fore < 1.0 else 1.0
        amp = weight[j] * d0 * d0 / de2 * fore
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
def _level_box_rows(cols, weight, x, y, r, vz, hh, d_cap, rows):
    """`level_kernel.level_rows` for a box (planar model): each walk's arc for the lens widened
    by its own delta = asin(r / R), R its nearest point, and its score bound (module doc, 2.).
    Returns the constant of the walks too near for a widening up to `d_cap` (3.)."""
    n = cols.shape[1]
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
        in_range, de2 = _in_range(weight[j], d0, rho, r, vz2, lim_f)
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
        amp = weight[j] * d0 * d0 * fore * (ce * c_c + se * s_c) * al * ah * inv2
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


@nb.njit(cache=True)
def _node_bound(walks, cols, weight, x, y, r, tc, half, h, aim_h, subj_h, tan_h, tan_v, level,
                work, cols2, w2, lens, ones):  # fmt: skip
    """(bound, delta): no pose in the node scores more; delta, the position relaxation's
    angle, tells the caller which way to split."""
    arcs, tmp, _, bnb = work
    if level:
        # Each walk widened by its own delta, up to where the bins' bound stays tight.
        hh = math.atan(tan_h)
        d_cap = max(0.05, min(MAX_DELTA_LEVEL, 0.5 * math.pi - 8.0 / BINS - hh - 0.01))
        constant = _level_box_rows(cols, weight, x, y, r, aim_h - h, hh, d_cap, arcs)
        v, _, _ = best_on_arcs(arcs, cols.shape[1], True, tight_bounds(hh + d_cap), 0.0, bnb)
        return v + constant, r
    th, tv, kc = lens
    constant, delta = _box_walks(cols, weight, x, y, r, h, aim_h, subj_h, tan_h, tan_v, half,
                                 cols2, w2, th, tv, kc, tmp)  # fmt: skip
    v, _ = relaxed_sweep(walks, w2, ones, x, y, h, tc, half, aim_h, subj_h, th, tv, kc,
                         (arcs, tmp, cols2, bnb))  # fmt: skip
    return v + constant, delta


@nb.njit(cache=True, parallel=True)
def node_bounds(walks, weight, vis, xs, ys, rs, tcs, halves, h, aim_h, subj_h, tan_h, tan_v,
                body, level):  # fmt: skip
    """Upper bounds (and split hints) of nodes: boxes (xs, ys, circumradius rs) times pitch
    intervals tcs +- halves (ignored when `level`)."""
    m = xs.shape[0]
    ub = np.empty(m)
    delta = np.empty(m)
    chunks = min(m, 8)
    n = walks.shape[0]
    wv = weight * vis
    for c in nb.prange(chunks):
        work = make_work(walks)
        cols2 = work[2].copy()
        w2 = np.empty(n)
        lens = (np.empty(n), np.empty(n), np.empty(n))
        ones = np.ones(n)
        for i in range(c * m // chunks, (c + 1) * m // chunks):
            ub[i], delta[i] = _node_bound(walks, work[2], wv, xs[i], ys[i], rs[i], tcs[i],
                                          halves[i], h, aim_h, subj_h, tan_h, tan_v, level,
                                          work, cols2, w2, lens, ones)  # fmt: skip
    return ub, delta


@nb.njit(cache=True, parallel=True)
def node_values(walks, weight, vis, xs, ys, tcs, ok, h, aim_h, subj_h, tan_h, tan_v, body, level,
                pitch_lim):  # fmt: skip
    """A pose's exact score at each node centre (lower bounds): level, the best yaw; pitched,
    one yaw-pitch-yaw ascent from the interval's centre. 0 where not `ok` (not allowed)."""
    m = xs.shape[0]
    value = np.zeros(m)
    yaw = np.zeros(m)
    pitch = np.zeros(m)
    chunks = min(m, 8)
    for c in nb.prange(chunks):
        work = make_work(walks)
        for i in range(c * m // chunks, (c + 1) * m // chunks):
            if not ok[i]:
                continue
            if level:
                value[i], yaw[i] = best_yaw(walks, weight, vis, xs[i], ys[i], h, 0.0, aim_h,
                                            subj_h, tan_h, tan_v, body, work)  # fmt: skip
                pitch[i] = 0.0
            else:
                value[i], yaw[i], pitch[i] = _ascend(walks, weight, vis, xs[i], ys[i], h, tcs[i],
                                                     0.0, False, aim_h, subj_h, tan_h, tan_v,
                                                     body, 1, pitch_lim, work)  # fmt: skip
    return value, yaw, pitch


@dataclass(frozen=True)
class PositionCertificate:
    """The best pose the search found and what it proved: no allowed pose scores more than
    value * (1 + gap). `nodes` counts bounded nodes (the work done); `peaks` are the best
    scored node centres, at least a box apart (seeds for restarts)."""

    x: float
    y: float
    yaw: float
    pitch: float
    value: float
    gap: float
    nodes: int
    improved: bool  # the search found a pose better than the one it started from
    peaks: tuple[tuple[float, float], ...] = ()


# Columns of the node table: box centre and half-side, pitch interval centre and half-width,
# upper bound, the position relaxation's angle (the split hint).
_X, _Y, _HALF, _TC, _DT, _UB, _DELTA = range(7)


def max_nodes_for(walks: int, level: bool) -> int:
    """The default node budget (deterministic, unlike a time limit, so that a result does not
    depend on the machine's speed)."""
    if level:
        return int(PLANAR_BUDGET_US / (0.25 + 0.014 * walks))
    return int(PITCHED_BUDGET_US / (2.0 + 0.07 * walks))


def _initial_nodes(region: MountRegion, pitched: bool, lim: float) -> np.ndarray:
    """Squares over the outline's bounding box (times pitch intervals over [-lim, lim])."""
    lo = region.outline.min(axis=0)
    hi = region.outline.max(axis=0)
    side = float(max(hi - lo)) / INITIAL_BOXES
    side = side if side > 0 else 1.0
    nx = max(1, math.ceil((hi[0] - lo[0]) / side))
    ny = max(1, math.ceil((hi[1] - lo[1]) / side))
    gx, gy = np.meshgrid(lo[0] + side * (np.arange(nx) + 0.5), lo[1] + side * (np.arange(ny) + 0.5))
    boxes = np.stack([gx.ravel(), gy.ravel(), np.full(gx.size, side / 2.0)], axis=1)
    if pitched:
        count = max(1, math.ceil(2.0 * lim / INITIAL_PITCH_WIDTH))
        width = 2.0 * lim / count
        centres = -lim + width * (np.arange(count) + 0.5)
        intervals = np.stack([centres, np.full(count, width / 2.0)], axis=1)
    else:
        intervals = np.zeros((1, 2))
    nodes = np.zeros((len(boxes) * len(intervals), 7))
    nodes[:, _X : _HALF + 1] = np.tile(boxes, (len(intervals), 1))
    nodes[:, _TC : _DT + 1] = np.repeat(intervals, len(boxes), axis=0)
    return nodes


def _split(parents: np.ndarray, pitched: bool) -> tuple[np.ndarray, np.ndarray]:
    """Children of the parents (bounds inherited) and the parents too small to split: a box
    into four, or, pitched, the pitch interval in two when it is the looser relaxation."""
    by_pitch = (parents[:, _DT] > parents[:, _DELTA]) & (parents[:, _DT] > MIN_PITCH_HALF)
    by_pitch &= pitched
    by_box = ~by_pitch & (parents[:, _HALF] > MIN_HALF_M)
    boxes = parents[by_box]
    quarter = boxes[:, _HALF] / 2.0
    children = []
    for sx in (-1.0, 1.0):
        for sy in (-1.0, 1.0):
            c = boxes.copy()
            c[:, _X] += sx * quarter
            c[:, _Y] += sy * quarter
            c[:, _HALF] = quarter
            children.append(c)
    pitches = parents[by_pitch]
    for side in (-1.0, 1.0):
        c = pitches.copy()
        c[:, _DT] /= 2.0
        c[:, _TC] += side * c[:, _DT]
        children.append(c)
    return np.concatenate(children), parents[~by_pitch & ~by_box]


def _distinct_peaks(points: np.ndarray, values: np.ndarray, count: int, apart: float):
    """Up to `count` of the best-valued points, each at least `apart` from those before."""
    out: list[tuple[float, float]] = []
    for k in np.argsort(-values, kind="stable"):
        if values[k] <= 0.0 or len(out) >= count:
            break
        p = points[k]
        if all(math.hypot(p[0] - q[0], p[1] - q[1]) >= apart for q in out):
            out.append((float(p[0]), float(p[1])))
    return tuple(out)


def certify_single_camera(
    problem,
    region: MountRegion,
    weight: np.ndarray,
    start: tuple[float, float, float, float, float],
    *,
    tol: float,
    pitch_lim: float,
    max_nodes: int | None = None,
    peaks: int = 0,
    target: float | None = None,
    check=lambda: None,
) -> PositionCertificate:
    """Prove `start` = (x, y, yaw, pitch, value) within `tol` of the single-camera optimum for
    `weight`, or find a better pose and prove that. Planar model or body check (module doc).
    With `max_nodes` reached the search stops and `gap` says how far it got.

    With `target` it answers a cheaper question: does any single pose score more than
    `target`? Nodes whose bound is at most `target` are dropped too, and the search stops at
    the first pose above it (`value > target`: yes; else no pose scores more than
    max(target, value * (1 + tol)), as `gap` says)."""
    level = bool(problem.level)
    if max_nodes is None:
        max_nodes = max_nodes_for(problem.count, level)
    if not level and not problem.body:
        raise ValueError("the position certificate needs the planar model or the body check")
    best = [float(v) for v in start]
    v_start = best[4]
    w = np.ascontiguousarray(weight, dtype=np.float64)
    vis = np.ascontiguousarray(problem.visibility, dtype=np.float64)
    consts = (problem.height, problem.aim_height, problem.subject_height, problem.tan_h,
              problem.tan_v, problem.body, level)  # fmt: skip
    seen_pts: list[np.ndarray] = []
    seen_val: list[np.ndarray] = []

    def bound(nodes: np.ndarray) -> None:
        c = np.ascontiguousarray(nodes.T)
        ub, delta = node_bounds(problem.walks, w, vis, c[_X], c[_Y], c[_HALF] * math.sqrt(2.0),
                                c[_TC], c[_DT], *consts)  # fmt: skip
        nodes[:, _UB] = np.minimum(nodes[:, _UB], ub)  # a child is inside its parent
        nodes[:, _DELTA] = delta

    def score(nodes: np.ndarray) -> None:
        pts = np.ascontiguousarray(region.project(nodes[:, _X : _Y + 1]))
        ok = region.contains(pts)
        px, py, tcs = (np.ascontiguousarray(a) for a in (pts[:, 0], pts[:, 1], nodes[:, _TC]))
        v, a, t = node_values(problem.walks, w, vis, px, py, tcs, ok, *consts, pitch_lim)
        k = int(np.argmax(v))
        if v[k] > best[4]:
            best[:] = [float(pts[k, 0]), float(pts[k, 1]), float(a[k]), float(t[k]), float(v[k])]
        if peaks:
            seen_pts.append(pts)
            seen_val.append(v)

    def allowed(nodes: np.ndarray) -> np.ndarray:
        return nodes[boxes_may_be_allowed(region, nodes[:, _X], nodes[:, _Y],
                                          nodes[:, _HALF] * math.sqrt(2.0))]  # fmt: skip

    open_ = allowed(_initial_nodes(region, not level, pitch_lim))
    open_[:, _UB] = np.inf
    bound(open_)
    score(open_)
    count = len(open_)
    dropped = 0.0  # the highest bound of a node given up on (too small to split)
    pruned = 0.0  # the highest bound of a node pruned (within tol of the best when pruned)
    checkpoint = 0  # the next of HOPELESS_GAPS
    while True:
        check()
        limit = max(best[4] * (1.0 + tol), target if target is not None else 0.0)
        if target is not None and best[4] > target:
            break
        live = open_[:, _UB] > limit
        if not live.all():
            pruned = max(pruned, float(open_[~live, _UB].max()))
            open_ = open_[live]
        if len(open_) == 0 or count >= max_nodes:
            break
        hopeless_check = target is None and checkpoint < len(HOPELESS_GAPS)
        if hopeless_check and count >= HOPELESS_GAPS[checkpoint][0] * max_nodes:
            top = max(dropped, pruned, float(open_[:, _UB].max()))
            if best[4] <= 0.0 or top > best[4] * (1.0 + HOPELESS_GAPS[checkpoint][1]):
                break
            checkpoint += 1
        order = np.argsort(-open_[:, _UB], kind="stable")
        parents, open_ = open_[order[:BATCH]], open_[order[BATCH:]]
        children, stuck = _split(parents, not level)
        if len(stuck):
            dropped = max(dropped, float(stuck[:, _UB].max()))
        children = allowed(children)
        if len(children) == 0:
            continue
        bound(children)
        count += len(children)
        # Only a child that survives can raise the best pose by more than `tol`: score those.
        alive = children[:, _UB] > limit
        if not alive.all():
            pruned = max(pruned, float(children[~alive, _UB].max()))
            children = children[alive]
        if len(children):
            score(children)
            open_ = np.concatenate([open_, children])
    top = max(dropped, pruned, float(open_[:, _UB].max()) if len(open_) else 0.0)
    value = best[4]
    if value > 0.0:
        gap = max(0.0, top / value - 1.0)
    else:
        gap = 0.0 if top <= 0.0 else math.inf
    found = ()
    if peaks and seen_pts:
        apart = 2.0 * float(np.min(open_[:, _HALF])) if len(open_) else 0.0
        found = _distinct_peaks(np.concatenate(seen_pts), np.concatenate(seen_val), peaks,
                                max(apart, 1.0))  # fmt: skip
    return PositionCertificate(*best, gap=gap, nodes=count, improved=value > v_start, peaks=found)
