"""Compare found walks (or pieces) with true ones: matching, endpoint, centre and angle errors.

Used by the tests and `bench/bench_video.py`; kept in core so the numbers in docs/video.md can be
reproduced from a Python prompt.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

__all__ = ["WalkMatch", "match_segments"]

Segment = tuple[Sequence[float], Sequence[float]]


@dataclass(frozen=True)
class WalkMatch:
    """Result of matching true segments to found ones (one-to-one).

    Attributes:
        pairs: (true index, found index) of matched segments.
        centre_err_m, angle_err_deg, endpoint_err_m: per matched pair (endpoint: the mean of the
            two endpoint distances, taking the endpoint order that fits best: walks are undirected).
        matched_share: matched true segments / all true segments.
    """

    pairs: list[tuple[int, int]]
    centre_err_m: np.ndarray
    angle_err_deg: np.ndarray
    endpoint_err_m: np.ndarray
    matched_share: float

    def summary(self) -> dict[str, float]:
        med = lambda a: float(np.median(a)) if len(a) else math.nan  # noqa: E731
        return {
            "matched_share": self.matched_share,
            "median_centre_err_m": med(self.centre_err_m),
            "median_angle_err_deg": med(self.angle_err_deg),
            "median_endpoint_err_m": med(self.endpoint_err_m),
            "matched": float(len(self.pairs)),
        }


def _arr(segs: Sequence[Segment]) -> tuple[np.ndarray, np.ndarray]:
    a = np.array([s[0] for s in segs], dtype=float).reshape(-1, 2)
    b = np.array([s[1] for s in segs], dtype=float).reshape(-1, 2)
    return a, b


def match_segments(
    truth: Sequence[Segment],
    found: Sequence[Segment],
    *,
    max_centre_m: float = 1.5,
    max_angle_deg: float = 30.0,
) -> WalkMatch:
    """Hungarian matching on centre distance + angle (1 m ~ 10 degrees), gated by both."""
    ta, tb = _arr(truth)
    fa, fb = _arr(found)
    nt, nf = len(ta), len(fa)
    if nt == 0 or nf == 0:
        e = np.zeros(0)
        return WalkMatch([], e, e, e, 0.0 if nt else math.nan)
    tc, fc = (ta + tb) / 2, (fa + fb) / 2
    td = tb - ta
    fd = fb - fa
    td /= np.linalg.norm(td, axis=1, keepdims=True)
    fd /= np.linalg.norm(fd, axis=1, keepdims=True)
    dc = np.linalg.norm(tc[:, None] - fc[None], axis=2)
    ang = np.degrees(np.arccos(np.clip(np.abs(td @ fd.T), 0, 1)))
    cost = dc + ang / 10.0
    ok = (dc <= max_centre_m) & (ang <= max_angle_deg)
    cost = np.where(ok, cost, 1e9)
    rows, cols = linear_sum_assignment(cost)
    pairs = [(int(r), int(c)) for r, c in zip(rows, cols, strict=True) if ok[r, c]]
    ce = np.array([dc[r, c] for r, c in pairs])
    ae = np.array([ang[r, c] for r, c in pairs])
    ee = []
    for r, c in pairs:
        same = (np.linalg.norm(ta[r] - fa[c]) + np.linalg.norm(tb[r] - fb[c])) / 2
        flip = (np.linalg.norm(ta[r] - fb[c]) + np.linalg.norm(tb[r] - fa[c])) / 2
        ee.append(min(same, flip))
    return WalkMatch(pairs, ce, ae, np.array(ee), len(pairs) / nt)
