"""Camera placement: the search for poses, and the proof of the single-camera optimum.

- `placement`: one camera and several cameras (greedy seeding, alternating re-placement,
  restarts), fixed cameras kept;
- `certify`: branch and bound over position boxes (and pitch) proving the single-camera optimum.
"""

from __future__ import annotations

from vantage.core.optimize.certify import PositionCertificate, certify_single_camera
from vantage.core.optimize.placement import (
    Cancelled,
    Candidate,
    best_single_camera,
    optimize,
)

__all__ = [
    "Cancelled",
    "Candidate",
    "PositionCertificate",
    "best_single_camera",
    "certify_single_camera",
    "optimize",
]
