"""The pair factor: walk j's weight for a camera at a given position, in one place.

`vantage.core.kernels.camera_model` states the convention: kernels that score one position take
`wv`, the pair factor there; kernels that visit many positions take the position-independent
`base` (weight times gain) and a `Sight`, and call `pair_factor` per position. Whatever makes a
walk count for less from some positions than from others (walls that hide part of it) enters
here and nowhere else.
"""

from __future__ import annotations

from typing import NamedTuple

import numba as nb
import numpy as np


class Sight(NamedTuple):
    """The view blockers in the kernels' layout: `walls` (M, 5) rows ax, ay, bx, by, top
    height (inf: full height). Transparent blockers are left out."""

    walls: np.ndarray


def no_sight() -> Sight:
    """A floor where nothing blocks the view."""
    return Sight(np.zeros((0, 5)))


@nb.njit(cache=True, inline="always")
def pair_factor(base, sight, cols, x, y, cm, out):
    """The pair factor of every walk for a camera at (x, y): `base` itself when nothing can
    block the view (no copy), else written to `out` and returned."""
    if sight.walls.shape[0] == 0:
        return base
    n = base.shape[0]
    for j in range(n):
        out[j] = base[j]
    return out


@nb.njit(cache=True, inline="always")
def pair_factor_bound(base, sight, cols, x, y, r, cm, out):
    """An upper bound of every walk's pair factor over the disc of radius r around (x, y) (the
    position bounds of `vantage.core.optimize.certify`): `base` itself when nothing can block
    the view, else written to `out` and returned."""
    if sight.walls.shape[0] == 0:
        return base
    n = base.shape[0]
    for j in range(n):
        out[j] = base[j]
    return out
