"""The packed walk array every compiled kernel reads: one row per walk, nine columns.

Rows (N, WALK_FIELDS) for loops over walks that read a whole walk; kernels that vectorise over
walks take the transpose (WALK_FIELDS, N), one column per field, so that LLVM loads each field
contiguously. `cos_window` is the body check's vertical condition on a corner, shared by the
reference sweep and the fast yaw kernel.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from vantage.core.model.observability import WalkArrays

# Columns of the packed walk array.
SX, SY, EX, EY, CX, CY, NX, NY, D0 = range(9)
WALK_FIELDS = 9

TWO_PI = 2.0 * math.pi
D0_TOLERANCE = 1e-12  # d >= d0 * (1 - tol): the optimum sits exactly on the d = d0 circle


def pack_walks(walks: WalkArrays) -> np.ndarray:
    out = np.empty((walks.count, WALK_FIELDS), dtype=np.float64)
    out[:, SX : SY + 1] = walks.start
    out[:, EX : EY + 1] = walks.end
    out[:, CX : CY + 1] = walks.centre
    out[:, NX : NY + 1] = walks.normal
    out[:, D0] = walks.d0
    return out


@nb.njit(cache=True, inline="always")
def cos_window(a1, a2, b1f, b2f, rho, uz):
    """(c_lo, c_hi): the cosines c of a yaw offset from a corner's bearing for which the body
    check's two vertical conditions a c + b >= 0 hold (a = a1 rho or a2 rho, b = b1f uz or b2f
    uz; see walk_yaw_interval). c_hi = -2 when one can never hold."""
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
    return c_lo, c_hi
