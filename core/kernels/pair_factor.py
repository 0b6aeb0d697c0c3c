"""The pair factor: walk j's weight for a camera at a given position, in one place.

`vantage.core.kernels.camera_model` states the convention: kernels that score one position take
`wv`, the pair factor there; kernels that visit many positions take the position-independent
`base` (weight times gain) and a `Sight` (the opaque walls and obstacles,
`vantage.core.floorplan.line_of_sight`), and call `pair_factor` per position, or
`pair_factor_bound` per box of positions, with a per-thread scratch from `pair_work`. The walls
enter the score here and nowhere else: `pair_factor` multiplies each walk's base by its visible
share from the position; on a floor with nothing opaque it returns `base` itself, so those
scenes score bit for bit as before.

Shares come from the visibility polygon (`vantage.core.floorplan.visibility`) once the floor
has more than `FEW_WALLS` walls, else from clipping each walk against each wall directly.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from vantage.core.floorplan.line_of_sight import Sight, box_share_bound, no_sight, visible_share
from vantage.core.floorplan.visibility import (
    FEW_WALLS,
    build_horizon,
    horizon_box_bounds,
    horizon_shares,
    reach_from,
    visibility_work,
)
from vantage.core.kernels.walk_layout import EX, EY, SX, SY

__all__ = ["FEW_WALLS", "Sight", "no_sight", "pair_factor", "pair_factor_bound", "pair_work"]


@nb.njit(cache=True)
def pair_work(sight, n):
    """Per-thread scratch of `pair_factor` for n walks: (out, interval rows, horizon work)."""
    rows = sight.walls.shape[0] + sight.inside.shape[0] + 1
    walls = sight.walls.shape[0] if sight.walls.shape[0] > FEW_WALLS else 0
    return np.empty(n), np.empty((rows, 2)), visibility_work(walls, n)


@nb.njit(cache=True, inline="always")
def _blocked(sight):
    return sight.walls.shape[0] > 0 or sight.inside.shape[0] > 0


@nb.njit(cache=True)
def _shares_into(base, sight, cols, x, y, cm, work):
    out, buf, horizon = work
    m = -1
    n_partial = 0
    if sight.walls.shape[0] > FEW_WALLS:
        m, n_partial = build_horizon(sight, horizon, x, y, cm.h, cm.aim_h, reach_from(sight, x, y))
    if m > 0:
        horizon_shares(sight, horizon, m, n_partial, base, cols[SX], cols[SY], cols[EX],
                       cols[EY], x, y, cm.h, cm.aim_h, out)  # fmt: skip
    for j in range(base.shape[0]):
        if m > 0 and out[j] >= 0.0:
            continue
        if base[j] <= 0.0:
            out[j] = base[j]
            continue
        share = visible_share(sight, cols[SX, j], cols[SY, j], cols[EX, j], cols[EY, j], j,
                              x, y, cm.h, cm.aim_h, buf)  # fmt: skip
        out[j] = base[j] * share
    return out


@nb.njit(cache=True)
def _bounds_into(base, sight, cols, x, y, r, cm, work):
    out, buf, horizon = work
    half = r / np.sqrt(2.0)  # the square whose circumradius is r
    if sight.walls.shape[0] > FEW_WALLS:
        m, n_partial = build_horizon(
            sight, horizon, x, y, cm.h, cm.aim_h, reach_from(sight, x, y) + r
        )
        if m > 0:
            return horizon_box_bounds(sight, horizon, m, n_partial, base, cols[SX], cols[SY],
                                      cols[EX], cols[EY], x, y, half, cm.h, cm.aim_h,
                                      out)  # fmt: skip
    for j in range(base.shape[0]):
        if base[j] > 0.0:
            share = box_share_bound(sight, cols[SX, j], cols[SY, j], cols[EX, j], cols[EY, j],
                                    j, x, y, half, cm.h, cm.aim_h, buf)  # fmt: skip
            out[j] = base[j] * share
        else:
            out[j] = base[j]
    return out


@nb.njit(cache=True, inline="always")
def pair_factor(base, sight, cols, x, y, cm, work):
    """Every walk's pair factor for a camera at (x, y): base times its visible share, in
    work[0]; `base` itself (no copy) when nothing opaque stands on the floor."""
    if not _blocked(sight):
        return base
    return _shares_into(base, sight, cols, x, y, cm, work)


@nb.njit(cache=True, inline="always")
def pair_factor_bound(base, sight, cols, x, y, r, cm, work):
    """An upper bound of every walk's pair factor over the square of circumradius r around
    (x, y) (the position bounds of `vantage.core.optimize.certify`); `base` itself when nothing
    opaque stands on the floor."""
    if not _blocked(sight):
        return base
    return _bounds_into(base, sight, cols, x, y, r, cm, work)
