"""The compiled engine (numba): the best orientation of one camera at a position, fast, and the
bounds the proofs use. Everything here works on a `Problem`, the scene packed into arrays.

Layers, bottom up:
- `walk_layout`: the packed walk array (one row per walk) every kernel reads;
- `reference_sweep`: the plain sort-and-sweep kernel, the reference the fast ones are tested
  against and the benchmark's baseline;
- `arc_search`: the best angle on a set of arcs (branch and bound over angle bins);
- `planar` (the paper's level camera), `view_arcs` (a pitched camera's in-view yaw arcs, one
  vectorised pass) and `best_yaw` (the exact best yaw, or pitch, at a position);
- `pitch_search` (certified best pitch) and `orientation` (yaw and pitch together, at one
  position or a grid of them: the surface);
- `box_bounds` and `box_children`: upper bounds over a box of positions, for the proof in
  `vantage.core.optimize.certify`;
- `compass`: the optimizer's position search, compiled;
- `problem`: `Problem` and `build_problem`, the face the objective and optimizer use.
"""

from __future__ import annotations

from vantage.core.kernels.orientation import CERTIFY_TOL
from vantage.core.kernels.problem import (
    PITCH_LIMIT_RAD,
    PROBE_ROUNDS,
    Problem,
    build_problem,
    is_planar,
)

__all__ = [
    "CERTIFY_TOL",
    "PITCH_LIMIT_RAD",
    "PROBE_ROUNDS",
    "Problem",
    "build_problem",
    "is_planar",
]
