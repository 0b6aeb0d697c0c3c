"""The single-camera optimum, certified: branch and bound over position boxes (and pitch).

The compass search of `vantage.core.optimize.placement` finds a very good pose but proves nothing:
on a busy floor the optimum can be a narrow spike (several walks on their d0 cliffs at once) between
the seed map's cells. Here every node, a square of camera positions (centre c, circumradius r)
times, for a pitched camera, a pitch interval tc +- D, gets an upper bound from one relaxed yaw
sweep at (c, tc):

1. View. Moving the camera by up to r turns the direction to a point at distance R from c by at
   most delta = asin(r / R), so whatever is in view from p is in view from c with a lens
   widened by delta, each walk by its own (R its nearest corner or centre): exactly H + delta
   for the planar path check; for the body check, as the image angles, longitude and latitude
   about the image axes, move by at most delta / cos of the other angle, the lens (H + delta /
   cos(V + delta), V + delta / cos(H + delta)), bounded in tangents (`body_box_walks`). The pitch
   interval is relaxed on top of that as in `vantage.core.kernels.pitch_search`.
2. Score. A walk scores w (d0 / d)^2 cos(theta) cos(phi) for d >= d0 (theta off its normal,
   phi off the optical axis). Over the box it counts only if d_max >= d0, (d0 / d)^2 <= (d0 /
   max(d0, d_min))^2, cos(theta) <= cos(theta_c) + sin(dc) and cos(phi) <= cos(phi_c) (cos(dc) +
   tan(T) sin(dc)), dc = asin(r / d_c) the centre's turn, T the widened lens's largest angle off the
   axis (the centre is in view, so within T). These per-walk factors reach the unchanged kernels
   through a modified copy of the walk columns (d0 := d_c, normal := the bearing, weight := the
   bound), so the bound is the kernels' own exact sweep of a relaxed problem (planar: the same
   arithmetic in `level_box_rows`; both in `vantage.core.kernels.box_bounds`).
3. A walk too near the box for a useful delta (nearer than r / sin(`box_rows.MAX_DELTA`))
   counts as a constant, its score bound with cos(phi) <= 1, whatever the orientation.

Every factor tends to 1 as r and D shrink, so the bounds converge. Nodes are split best bound
first, in batches over both cores: a box into four (or, pitched, the pitch interval in two when
it is the looser of the two relaxations), the centres of the `SCORED` children of highest bound
per round scored exactly (level: the best yaw; pitched: a yaw-pitch ascent from tc) as lower
bounds, until no bound is more than `tol` above the best pose found. Planar, a parent's four
children are bounded together, its far walks relaxed over the parent and filed once
(`vantage.core.kernels.box_children`); the sweeps get the pruning limit as a floor (bins that
cannot beat it are not solved). That pose is within `tol` of the optimum over every allowed position
(and yaw, pitch): the certificate is relative to the kernels' in-view arcs, like the pitch
search's. Planar model and the body check only (the mounted path check has no vertical limit,
so 1. and 2. do not bound it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba as nb
import numpy as np

from vantage.core.floorplan.mounting import MountRegion, boxes_may_be_allowed
from vantage.core.kernels.arc_search import best_on_arcs, tight_bounds
from vantage.core.kernels.best_yaw import best_yaw, make_work
from vantage.core.kernels.box_bounds import body_box_walks, level_box_rows, level_delta_cap
from vantage.core.kernels.box_children import children_bounds, reach_floor, reach_of
from vantage.core.kernels.camera_model import CameraModel
from vantage.core.kernels.orientation import ascend
from vantage.core.kernels.pair_factor import pair_factor, pair_factor_bound, pair_work
from vantage.core.kernels.pitch_search import relaxed_sweep

__all__ = [
    "PositionCertificate",
    "certify_single_camera",
    "max_nodes_for",
    "node_bounds",
    "node_values",
]

INITIAL_BOXES = 16  # boxes along the floor's longer side at the start (planar)
# Pitched: fewer, as each box has five pitch intervals and a node costs ~10x a planar one; a
# hopeless search (a big floor) then gives up after 320 nodes, not 1280 (1000 walks: 72 ms).
INITIAL_BOXES_PITCHED = 8
INITIAL_PITCH_WIDTH = math.radians(36.0)
BATCH = 256  # nodes split per round (both cores share a round's children)
# Nodes bounded before giving up (the gap is then reported), from the measured cost of a node
# on the 2-core machine: planar ~0.25 us + 0.014 us per walk, pitched ~2 us + 0.07 us per walk.
# The planar search is cheap and almost always finishes; the pitched one finishes on busy
# floors (80 walks on 40 x 40 m: 20-80k nodes) but a big floor (200 walks over 120 x 110 m)
# needs far more than its budget; the give-up checks below bound the time it wastes there.
PLANAR_BUDGET_US = 500_000.0
PITCHED_BUDGET_US = 600_000.0
# A search gives up when its gap shrinks too slowly to reach the tolerance within its budget:
# checked every round, from the initial nodes on, against `hopeless_gap(share)` for the share
# of the budget spent (4.0 at a 16th, 2.0 at an 8th, 1.0 at a quarter, 0.25 at half). The gap
# falls about as the inverse of the nodes spent: busy mounted floors 2.7, 1.2, 0.5, 0.13 at 2k,
# 4k, 8k, 16k nodes of a 79k budget (gap x share 0.03-0.07); the big mounted floor, 200 walks
# on 120 x 110 m, 10.2 after its 1200 initial nodes, then 6.0, 3.1, 1.8, 0.7 at 2k-16k of 37.5k
# (gap x share 0.3-0.4); stopping saves the rest for the map-and-refine search.
HOPELESS_PRODUCT = 0.25  # the largest gap x budget share while under a quarter of the budget


def hopeless_gap(share: float) -> float:
    """The largest gap a search that has spent `share` of its node budget may still have."""
    if share <= 0.25:
        return HOPELESS_PRODUCT / max(share, 1e-12)
    return HOPELESS_PRODUCT / 4.0 / (share * share)  # 1.0 at a quarter, 0.25 at half


# Children scored per round (lower bounds), the highest bounds first: the best pose is found
# early and the rest only cost time (1000 walks: 7800 scored of 27k bounded, 20 % of the time).
SCORED = 64
MIN_HALF_M = 1e-6  # boxes are not split below this half-side (the gap is then reported)
MIN_PITCH_HALF = math.radians(0.005)


@nb.njit(cache=True)
def _node_bound(walks, cols, wv, x, y, r, tc, half, cm, level, floor, work, cols2, w2, lens):
    """(bound, delta): no pose in the node scores more (`wv`: an upper bound of the pair
    factor over the box); delta, the position relaxation's angle, tells the caller which way
    to split. Planar: a bound at most `floor` may be `floor` itself (the sweep stops refining
    there)."""
    arcs, tmp, _, bnb = work
    if level:
        hh = math.atan(cm.tan_h)
        d_cap = level_delta_cap(hh)
        n = cols.shape[1]
        constant = level_box_rows(cols, wv, n, x, y, r, cm.aim_h - cm.h, hh, d_cap, arcs)
        v, _, _ = best_on_arcs(arcs, n, True, tight_bounds(hh + d_cap), 0.0, bnb, floor - constant)
        return max(v + constant, floor), r
    th, tv, kc = lens
    constant, delta = body_box_walks(cols, wv, x, y, r, cm, half, cols2, w2, th, tv, kc, tmp)
    relaxed = CameraModel(cm.h, cm.aim_h, cm.subj_h, th, tv, cm.body)
    v, _ = relaxed_sweep(walks, w2, x, y, tc, half, relaxed, kc, (arcs, tmp, cols2, bnb))
    return v + constant, delta


@nb.njit(cache=True, parallel=True)
def node_bounds(walks, base, sight, xs, ys, rs, tcs, halves, cm, level, floor=0.0):
    """Upper bounds (and split hints) of nodes: boxes (xs, ys, circumradius rs) times pitch
    intervals tcs +- halves (ignored when `level`). Planar, a caller pruning at `floor` may
    pass it: bounds at most `floor` then come out as `floor`, sooner."""
    m = xs.shape[0]
    ub = np.empty(m)
    delta = np.empty(m)
    chunks = min(m, 8)
    n = walks.shape[0]
    for c in nb.prange(chunks):
        work = make_work(walks)
        cols2 = work[2].copy()
        w2 = np.empty(n)
        lens = (np.empty(n), np.empty(n), np.empty(n))
        factor = pair_work(sight, n)
        for i in range(c * m // chunks, (c + 1) * m // chunks):
            wv = pair_factor_bound(base, sight, work[2], xs[i], ys[i], rs[i], cm, factor)
            ub[i], delta[i] = _node_bound(walks, work[2], wv, xs[i], ys[i], rs[i], tcs[i],
                                          halves[i], cm, level, floor, work, cols2, w2,
                                          lens)  # fmt: skip
    return ub, delta


@nb.njit(cache=True, parallel=True)
def node_values(walks, base, sight, xs, ys, tcs, ok, cm, level, pitch_lim):
    """A pose's exact score at each node centre (lower bounds): level, the best yaw; pitched,
    one yaw-pitch-yaw ascent from the interval's centre. 0 where not `ok` (not allowed)."""
    m = xs.shape[0]
    value = np.zeros(m)
    yaw = np.zeros(m)
    pitch = np.zeros(m)
    chunks = min(m, 8)
    for c in nb.prange(chunks):
        work = make_work(walks)
        factor = pair_work(sight, walks.shape[0])
        for i in range(c * m // chunks, (c + 1) * m // chunks):
            if not ok[i]:
                continue
            wv = pair_factor(base, sight, work[2], xs[i], ys[i], cm, factor)
            if level:
                value[i], yaw[i] = best_yaw(walks, wv, xs[i], ys[i], 0.0, cm, work)
                pitch[i] = 0.0
            else:
                value[i], yaw[i], pitch[i] = ascend(walks, wv, xs[i], ys[i], tcs[i], 0.0, False,
                                                     cm, 1, pitch_lim, work)  # fmt: skip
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


def _initial_grid(region: MountRegion, boxes: int) -> tuple[np.ndarray, float]:
    """The initial squares' origin and side: `boxes` along the longer side."""
    lo = region.outline.min(axis=0)
    hi = region.outline.max(axis=0)
    side = float(max(hi - lo)) / boxes
    return lo, side if side > 0 else 1.0


def _initial_nodes(region: MountRegion, pitched: bool, lim: float) -> np.ndarray:
    """Squares over the outline's bounding box (times pitch intervals over [-lim, lim])."""
    lo, side = _initial_grid(region, INITIAL_BOXES_PITCHED if pitched else INITIAL_BOXES)
    hi = region.outline.max(axis=0)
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


def _split(parents: np.ndarray, pitched: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Children of the parents (bounds inherited), each child's parent (row of `parents`) and
    the parents too small to split: a box into four, or, pitched, the pitch interval in two
    when it is the looser relaxation."""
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
    parent = np.concatenate(
        [np.tile(np.flatnonzero(by_box), 4), np.tile(np.flatnonzero(by_pitch), 2)]
    )
    return np.concatenate(children), parent, parents[~by_pitch & ~by_box]


def _highest(nodes: np.ndarray, count: int) -> np.ndarray:
    """The `count` nodes of highest bound (all of them if fewer)."""
    if len(nodes) <= count:
        return nodes
    return nodes[np.argsort(-nodes[:, _UB], kind="stable")[:count]]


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
    base = problem.base(w)
    sight = problem.sight
    cm = problem.camera
    seen_pts: list[np.ndarray] = []
    seen_val: list[np.ndarray] = []
    least_reach = reach_floor(problem.walks, w) if level else 0.0

    def bound(nodes: np.ndarray, floor: float = 0.0) -> None:
        """Bound nodes; a bound at most `floor` (the caller prunes there) may be `floor`."""
        c = np.ascontiguousarray(nodes.T)
        ub, delta = node_bounds(problem.walks, base, sight, c[_X], c[_Y],
                                c[_HALF] * math.sqrt(2.0), c[_TC], c[_DT], cm, level,
                                floor)  # fmt: skip
        nodes[:, _UB] = np.minimum(nodes[:, _UB], ub)  # a child is inside its parent
        nodes[:, _DELTA] = delta

    def bound_children(children: np.ndarray, parents: np.ndarray, parent: np.ndarray,
                       floor: float) -> np.ndarray:  # fmt: skip
        """Bound children (planar: with their parents' far walks shared, `position_children`),
        returned grouped by parent."""
        order = np.argsort(parent, kind="stable")
        children, parent = children[order], parent[order]
        rows, first = np.unique(parent, return_index=True)
        first = np.append(first, len(parent)).astype(np.int64)
        p = np.ascontiguousarray(parents[rows].T)
        pr = p[_HALF] * math.sqrt(2.0)
        c = np.ascontiguousarray(children.T)
        ub = children_bounds(problem.walks, base, sight, p[_X], p[_Y], pr,
                             reach_of(pr, least_reach), c[_X], c[_Y], c[_HALF] * math.sqrt(2.0),
                             first, cm, floor)  # fmt: skip
        children[:, _UB] = np.minimum(children[:, _UB], ub)
        children[:, _DELTA] = c[_HALF] * math.sqrt(2.0)
        return children

    def score(nodes: np.ndarray) -> None:
        pts = np.ascontiguousarray(region.project(nodes[:, _X : _Y + 1]))
        ok = region.contains(pts)
        px, py, tcs = (np.ascontiguousarray(a) for a in (pts[:, 0], pts[:, 1], nodes[:, _TC]))
        v, a, t = node_values(problem.walks, base, sight, px, py, tcs, ok, cm, level, pitch_lim)
        k = int(np.argmax(v))
        if v[k] > best[4]:
            best[:] = [float(pts[k, 0]), float(pts[k, 1]), float(a[k]), float(t[k]), float(v[k])]
        if peaks:
            seen_pts.append(pts)
            seen_val.append(v)

    def allowed(nodes: np.ndarray) -> np.ndarray:
        return boxes_may_be_allowed(region, nodes[:, _X], nodes[:, _Y],
                                    nodes[:, _HALF] * math.sqrt(2.0))  # fmt: skip

    open_ = _initial_nodes(region, not level, pitch_lim)
    open_ = open_[allowed(open_)]
    open_[:, _UB] = np.inf
    bound(open_)
    score(_highest(open_, SCORED))
    count = len(open_)
    dropped = 0.0  # the highest bound of a node given up on (too small to split)
    pruned = 0.0  # the highest bound of a node pruned (within tol of the best when pruned)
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
        if target is None:
            top = max(dropped, pruned, float(open_[:, _UB].max()))
            share = count / max_nodes
            if best[4] > 0.0:
                hopeless = top > best[4] * (1.0 + hopeless_gap(share))
            else:  # nothing scored yet: give the search a 16th of its budget to find a pose
                hopeless = share >= 1 / 16
            if hopeless:
                break
        order = np.argsort(-open_[:, _UB], kind="stable")
        parents, open_ = open_[order[:BATCH]], open_[order[BATCH:]]
        children, parent, stuck = _split(parents, not level)
        if len(stuck):
            dropped = max(dropped, float(stuck[:, _UB].max()))
        keep = allowed(children)
        children, parent = children[keep], parent[keep]
        if len(children) == 0:
            continue
        if level:
            children = bound_children(children, parents, parent, limit)
        else:
            bound(children, limit)
        count += len(children)
        # Only a child that survives can raise the best pose by more than `tol`: score those.
        alive = children[:, _UB] > limit
        if not alive.all():
            pruned = max(pruned, float(children[~alive, _UB].max()))
            children = children[alive]
        if len(children):
            score(_highest(children, SCORED))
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
    x, y, yaw, pitch, _ = best
    return PositionCertificate(x, y, yaw, pitch, value, gap=gap, nodes=count,
                               improved=value > v_start, peaks=found)  # fmt: skip
