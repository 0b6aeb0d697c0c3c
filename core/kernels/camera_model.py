"""What every kernel takes: the camera model, the search plan and the per-pair factor.

Kernels used to take the camera's height, the subject's heights, the lens tangents and the
view check as 6 positional scalars (13-18 arguments in all), and the per-walk factor in three
conventions. They now take three things, the same way everywhere:

- `CameraModel` (a numba-friendly named tuple): camera height `h`, aim height `aim_h`, subject
  height `subj_h`, the lens as tangents of the half fields of view `tan_h`, `tan_v` (numbers,
  or one per walk where a bound widens each walk's lens by its own angle), and `body` (the
  four-corner view check of DESIGN.md section 3, else the paper's endpoint test).
- `wv`, the pair factor: walk j's weight in the objective for a camera *at the position being
  scored*, `weight_j * gain_j * share_j(position)`. `gain_j` is position-independent (an
  installation tolerance's score restoration, `vantage.core.kernels.problem`); `share_j` is
  the walk's visible share from the camera's position, which depends on the position only
  (never on yaw or pitch), so at a fixed position it is a per-walk constant like the weight.
  Every kernel that scores one position takes `wv`; every kernel that visits many positions
  takes the position-independent `base = weight * gain` and a `Sight` (the blockers) and gets
  `wv` at each position from `vantage.core.kernels.pair_factor` - the one place that knows how
  visibility enters the score.
- `SearchPlan`: how hard the orientation search works at a position (see `orientation`).

Named tuples compile to plain structs: passing one costs what passing its fields did.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

# `SearchPlan.mode`: what `orientation.best_orientation` does with a pitched camera.
ASCENT = 0  # coordinate ascents from the pitch starts (the optimizer's probes)
MAP = 1  # ascents plus one look straight at the strongest walk (the fast map)
FULL = 2  # the full search: certified (body check) or a dense pitch scan (path check)


class CameraModel(NamedTuple):
    """A mounted camera's fixed parameters and the subject it looks for (metres; the lens as
    tangents of half the horizontal and vertical fields of view)."""

    h: float
    aim_h: float
    subj_h: float
    tan_h: float | np.ndarray
    tan_v: float | np.ndarray
    body: bool


class SearchPlan(NamedTuple):
    """How the orientation at a position is searched: pitch fitted or held, ascent rounds, the
    pitch limit (radians), the mode (`ASCENT`, `MAP`, `FULL`) and how many of the strongest
    walks the full search looks straight at."""

    fit_pitch: bool
    rounds: int
    pitch_lim: float
    mode: int
    looks: int
