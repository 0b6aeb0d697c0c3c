"""A parent box's children bounded together (planar model): far walks relaxed and filed once.

A node's bound (`vantage.core.optimize.certify`) relaxes every walk over the box and sweeps them
all, but most walks are far from the box: their relaxation barely depends on which child of
a parent is bounded. So, per parent:

- the walks farther than `reach` from the parent's centre (centre and both ends) are relaxed
  over the whole parent box (`box_rows.level_box_rows`; valid over every child inside it) and
  filed into the yaw bins once (`arc_bnb.file_arcs`);
- each child restores that filing, adds its near walks relaxed over itself, and finishes the
  sweep (`arc_bnb.finish_arcs`): an exact sweep of a relaxed problem, hence an upper bound.

Far walks are relaxed over a box twice the child's side, which loosens their part of the bound
by about r / reach; `reach` is at least `REACH_RATIO` parent radii (and `REACH_D0` times the
walks' median d0, their scale), so bounds still converge as boxes shrink. A child then costs
its near walks plus restoring the bins; the parent, one pass over all walks.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from vantage.core.kernels.arc_search import clear_bins, file_arcs, finish_arcs, tight_bounds
from vantage.core.kernels.best_yaw import make_work
from vantage.core.kernels.box_bounds import level_box_rows, level_delta_cap
from vantage.core.kernels.pair_factor import pair_factor_bound, pair_work
from vantage.core.kernels.walk_layout import CX, CY, D0, EX, EY, SX, SY

__all__ = ["REACH_D0", "REACH_RATIO", "children_bounds", "reach_floor", "reach_of"]

REACH_RATIO = 8.0  # a parent's reach: at least this many times its circumradius ...
REACH_D0 = 6.0  # ... and this many times the walks' median d0
# A child's bound well above the floor is split anyway: its sweep stops early, within half its
# margin over the floor (`arc_bnb.finish_arcs`' coarse), since only the order of nodes uses it.
COARSE = 0.5


@nb.njit(cache=True, inline="always")
def _nearest2(cols, j, x, y):
    """Squared distance from (x, y) to walk j's nearest of centre and ends."""
    dx = cols[CX, j] - x
    dy = cols[CY, j] - y
    near2 = dx * dx + dy * dy
    dx = cols[SX, j] - x
    dy = cols[SY, j] - y
    near2 = min(near2, dx * dx + dy * dy)
    dx = cols[EX, j] - x
    dy = cols[EY, j] - y
    return min(near2, dx * dx + dy * dy)


def reach_floor(walks: np.ndarray, weight: np.ndarray) -> float:
    """The least reach of any parent (`REACH_D0` times the weighted walks' median d0)."""
    live = weight > 0.0
    d0 = walks[live, D0] if live.any() else walks[:, D0]
    return REACH_D0 * float(np.median(d0)) if len(d0) else 0.0


def reach_of(radius: np.ndarray, floor: float) -> np.ndarray:
    """Each parent's reach, from its circumradius and `reach_floor`: see the module doc."""
    return np.maximum(REACH_RATIO * radius, floor)


@nb.njit(cache=True, parallel=True)
def children_bounds(walks, base, sight, px, py, pr, reach, cx, cy, cr, first, cm, floor):
    """Upper bounds of boxes (cx, cy, circumradius cr); boxes first[k]..first[k+1]-1 lie in
    parent k (px, py, circumradius pr). A bound at most `floor` may come out as `floor` (the
    caller prunes there; the sweep stops refining). The far walks' pair factor is bounded over
    the parent, the near walks' over each child (`pair_factor.pair_factor_bound`)."""
    n_par = px.shape[0]
    n = walks.shape[0]
    ub = np.empty(cx.shape[0])
    vz = cm.aim_h - cm.h
    hh = math.atan(cm.tan_h)
    d_cap = level_delta_cap(hh)
    tight = tight_bounds(hh + d_cap)
    chunks = min(n_par, 8)
    for c in nb.prange(chunks):
        work = make_work(walks)
        arcs, _, cols, bnb = work
        bins = bnb[0]
        head = bnb[3]
        near_cols = np.empty_like(cols)
        near_idx = np.empty(n, dtype=np.int64)
        near_w = np.empty(n)
        far_w = np.empty(n)
        parent_scratch = pair_work(sight, n)
        child_scratch = pair_work(sight, n)
        masked = np.empty(n)
        near_rows = np.empty((arcs.shape[0], n))
        saved_bins = np.empty_like(bins)
        saved_head = np.empty_like(head)
        for k in range(c * n_par // chunks, (c + 1) * n_par // chunks):
            x = px[k]
            y = py[k]
            reach2 = reach[k] * reach[k]
            wv_parent = pair_factor_bound(base, sight, cols, x, y, pr[k], cm, parent_scratch)
            # A walk hidden from the whole parent is hidden from each child inside it.
            for j in range(n):
                masked[j] = base[j] if wv_parent[j] > 0.0 else 0.0
            far = 0
            for j in range(n):
                far += _nearest2(cols, j, x, y) > reach2
            # Sharing pays when a quarter of the walks or more are far; else every walk is
            # relaxed per child (each child's own bound, as `position_bnb.node_bounds`).
            shared = 4 * far >= n
            a = 0
            fx = fy = fc = far_const = 0.0
            far_first = -1
            if shared:
                # The near walks gathered; the far ones, every walk with the near ones weighed
                # 0, relaxed over the parent in one vectorised pass and filed.
                for j in range(n):
                    near = _nearest2(cols, j, x, y) <= reach2
                    far_w[j] = 0.0 if near else wv_parent[j]
                    if near:
                        for row in range(cols.shape[0]):
                            near_cols[row, a] = cols[row, j]
                        near_idx[a] = j
                        a += 1
                far_const = level_box_rows(cols, far_w, n, x, y, pr[k], vz, hh, d_cap, arcs)
                clear_bins(bnb)
                fx, fy, fc, far_first = file_arcs(arcs, 0, n, True, tight, bnb)
                saved_bins[:] = bins
                saved_head[:] = head
            for i in range(first[k], first[k + 1]):
                wv_child = pair_factor_bound(masked, sight, cols, cx[i], cy[i], cr[i], cm,
                                             child_scratch)  # fmt: skip
                if shared:
                    for b in range(a):
                        near_w[b] = wv_child[near_idx[b]]
                    if i > first[k]:
                        bins[:] = saved_bins
                        head[:] = saved_head
                    const = far_const + level_box_rows(near_cols, near_w, a, cx[i], cy[i], cr[i],
                                                       vz, hh, d_cap, near_rows)  # fmt: skip
                    for row in range(arcs.shape[0]):
                        for j in range(a):
                            arcs[row, n + j] = near_rows[row, j]
                    nx, ny, nc, near_first = file_arcs(arcs, n, n + a, True, tight, bnb)
                else:
                    const = level_box_rows(cols, wv_child, n, cx[i], cy[i], cr[i], vz, hh, d_cap,
                                           arcs)  # fmt: skip
                    clear_bins(bnb)
                    nx, ny, nc, near_first = file_arcs(arcs, 0, n, True, tight, bnb)
                top = far_first if far_first >= 0 else near_first
                v, _, _ = finish_arcs(arcs, fx + nx, fy + ny, fc + nc, top, True, tight, 0.0, bnb,
                                      floor - const, COARSE)  # fmt: skip
                ub[i] = max(v + const, floor)
    return ub
