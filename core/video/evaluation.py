"""Compare found walks (or pieces) with true ones: matching, endpoint, centre and angle errors.

Used by the tests and `bench/bench_video.py`; kept in core so the numbers in docs/video.md can be
reproduced from a Python prompt.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

__all__ = [
    "SUITE_TARGETS",
    "ClipScore",
    "FootPointErrors",
    "WalkMatch",
    "foot_point_errors",
    "match_segments",
    "meets_suite_targets",
    "score_clip",
    "segment_hausdorff",
    "suite_ratios",
    "summarize_suite",
    "walk_spread",
]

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


# --- the issue-18 suite: pieces found, endpoint / angle error, spread of merged walks ----------

SUITE_TARGETS = {
    "found_share": 0.95,  # >= : truth pieces matched by a found piece
    "median_endpoint_err_m": 0.10,  # <=
    "median_angle_err_deg": 1.0,  # <=
    "worst_spread_m": 0.30,  # <= : no merged walk whose members differ by more
}


def _point_segment_dist(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    ab = b - a
    L2 = float(ab @ ab)
    s = 0.0 if L2 <= 1e-18 else float(np.clip((p - a) @ ab / L2, 0.0, 1.0))
    return float(np.linalg.norm(p - (a + s * ab)))


def segment_hausdorff(s1: Segment, s2: Segment) -> float:
    """Hausdorff distance between two segments (undirected): the distance from a point of one
    segment to the other is convex along it, so the largest is at an endpoint."""
    a0, a1 = np.asarray(s1[0], float), np.asarray(s1[1], float)
    b0, b1 = np.asarray(s2[0], float), np.asarray(s2[1], float)
    return max(
        _point_segment_dist(a0, b0, b1),
        _point_segment_dist(a1, b0, b1),
        _point_segment_dist(b0, a0, a1),
        _point_segment_dist(b1, a0, a1),
    )


def walk_spread(members: Sequence[Segment]) -> float:
    """The largest Hausdorff distance between two of a merged walk's member pieces (0 if < 2)."""
    return max(
        (
            segment_hausdorff(members[i], members[j])
            for i in range(len(members))
            for j in range(i + 1, len(members))
        ),
        default=0.0,
    )


@dataclass(frozen=True)
class ClipScore:
    """One clip scored against its truth pieces (see `score_clip`).

    Attributes:
        truth: number of true pieces; found: how many were matched by a found piece.
        endpoint_err_m, angle_err_deg, centre_err_m: per match.
        spreads_m: per merged walk of >= 2 pieces, its spread (`walk_spread`); empty when the
            analysis does not say which pieces each walk merges.
        pieces, walks: counts found; frames_per_s: the pipeline's own rate (nan if unknown).
    """

    truth: int
    found: int
    endpoint_err_m: np.ndarray
    angle_err_deg: np.ndarray
    centre_err_m: np.ndarray
    spreads_m: np.ndarray
    pieces: int
    walks: int
    frames_per_s: float = math.nan
    spreads_known: bool = True

    def summary(self) -> dict[str, float]:
        return summarize_suite([self])


def score_clip(truth_pieces: Sequence[Sequence], analysis: object) -> ClipScore:
    """Truth pieces ((start, end[, walker]) rows) vs a `VideoAnalysis`'s unmerged `pieces`
    (`match_segments`, its gates), and the spread of each merged walk, whose member pieces are
    `analysis.walk_pieces[k]` (indices into `analysis.pieces`, one list per walk)."""
    pieces = list(getattr(analysis, "pieces", []))
    walks = list(getattr(analysis, "walks", []))
    m = match_segments([(t[0], t[1]) for t in truth_pieces], [(p.start, p.end) for p in pieces])
    segs = [(p.start, p.end) for p in pieces]
    spreads = []
    members = getattr(analysis, "walk_pieces", None)
    known = (members is not None and len(members) == len(walks)) or not walks
    if known and members is not None:
        for idx in members:
            if len(idx) >= 2:
                spreads.append(walk_spread([segs[i] for i in idx]))
    fps = getattr(analysis, "frames_per_second", math.nan)
    return ClipScore(
        truth=len(truth_pieces),
        found=len(m.pairs),
        endpoint_err_m=m.endpoint_err_m,
        angle_err_deg=m.angle_err_deg,
        centre_err_m=m.centre_err_m,
        spreads_m=np.array(spreads, dtype=float),
        pieces=len(pieces),
        walks=len(walks),
        frames_per_s=float(fps),
        spreads_known=known,
    )


def summarize_suite(scores: Sequence[ClipScore], *, max_spread_m: float = 0.3) -> dict[str, float]:
    """Pooled over clips: share of truth pieces found, median endpoint / angle / centre error over
    all matches, worst spread of a merged walk and how many exceed `max_spread_m` (nan when no
    clip says which pieces its walks merge), median frames/s."""
    cat = lambda name: np.concatenate([getattr(s, name) for s in scores]) if scores else np.zeros(0)  # noqa: E731
    med = lambda a: float(np.median(a)) if len(a) else math.nan  # noqa: E731
    truth = sum(s.truth for s in scores)
    spreads = cat("spreads_m")
    known = any(s.spreads_known for s in scores)
    fps = [s.frames_per_s for s in scores if not math.isnan(s.frames_per_s)]
    return {
        "found_share": sum(s.found for s in scores) / truth if truth else math.nan,
        "truth_pieces": float(truth),
        "found": float(sum(s.found for s in scores)),
        "median_endpoint_err_m": med(cat("endpoint_err_m")),
        "median_angle_err_deg": med(cat("angle_err_deg")),
        "median_centre_err_m": med(cat("centre_err_m")),
        "worst_spread_m": (float(spreads.max()) if len(spreads) else 0.0) if known else math.nan,
        "merged_over_spread": float((spreads > max_spread_m).sum()) if known else math.nan,
        "pieces": float(sum(s.pieces for s in scores)),
        "walks": float(sum(s.walks for s in scores)),
        "frames_per_s": med(np.array(fps)),
    }


def suite_ratios(summary: dict[str, float]) -> dict[str, float]:
    """Each figure over its target (`SUITE_TARGETS`): >= 1 is good for found, <= 1 for the rest."""
    return {k: summary[k] / v for k, v in SUITE_TARGETS.items()}


def meets_suite_targets(summary: dict[str, float]) -> dict[str, bool]:
    """Which of the issue's targets a suite summary meets (a spread of nan is not met)."""
    t = SUITE_TARGETS
    return {
        "found_share": summary["found_share"] >= t["found_share"],
        "median_endpoint_err_m": summary["median_endpoint_err_m"] <= t["median_endpoint_err_m"],
        "median_angle_err_deg": summary["median_angle_err_deg"] <= t["median_angle_err_deg"],
        "worst_spread_m": summary["worst_spread_m"] <= t["worst_spread_m"],
    }


# --- per frame: the foot points the tracks measured against the true floor positions ----------


@dataclass(frozen=True)
class FootPointErrors:
    """Per-frame foot points against the truth (see `foot_point_errors`).

    Attributes:
        error_m: per matched true position, the distance to its measured foot point.
        towards_camera_m: the same error's component towards the camera's floor point (+ =
            nearer the camera than the truth: the silhouette's lowest row is the nearer foot).
        missed: true positions with no measured point within the gate; truth: all of them.
    """

    error_m: np.ndarray
    towards_camera_m: np.ndarray
    missed: int
    truth: int

    @property
    def missed_share(self) -> float:
        return self.missed / self.truth if self.truth else math.nan

    @property
    def median_error_m(self) -> float:
        return float(np.median(self.error_m)) if len(self.error_m) else math.nan

    @property
    def median_towards_camera_m(self) -> float:
        return float(np.median(self.towards_camera_m)) if len(self.towards_camera_m) else math.nan


def foot_point_errors(
    truth_at: Callable[[int], Sequence[tuple[int, float, float]]],
    tracks: Sequence[object],
    n_frames: int,
    fps: float,
    camera_xy: Sequence[float],
    *,
    gate_m: float = 1.0,
) -> FootPointErrors:
    """Each frame's true positions (`truth_at(k)`: rows (person, x, y)) matched one-to-one to the
    foot points the tracks measured in that frame (`Track.measured`, before any smoothing;
    Hungarian on distance, `gate_m`). The foot point before the tracker's smoothing and the walk
    fit, the figure the suite's endpoint error is built on; a detection on no kept track counts
    as missed, and points of false tracks are not penalised (MOTA counts those)."""
    by_frame: dict[int, list[tuple[float, float]]] = {}
    for tr in tracks:
        rows = getattr(tr, "measured", None)
        if rows is None:
            rows = getattr(tr, "points", np.zeros((0, 3)))
        for t, x, y in np.asarray(rows, dtype=float).reshape(-1, 3):
            by_frame.setdefault(int(round(t * fps)), []).append((x, y))
    cam = np.asarray(camera_xy, dtype=float)[:2]
    errors: list[float] = []
    towards: list[float] = []
    missed = total = 0
    for k in range(n_frames):
        truth = truth_at(k)
        if not truth:
            continue
        gx = np.array([[x, y] for _, x, y in truth], dtype=float)
        ox = np.array(by_frame.get(k, []), dtype=float).reshape(-1, 2)
        total += len(gx)
        if not len(ox):
            missed += len(gx)
            continue
        d = np.linalg.norm(gx[:, None, :] - ox[None, :, :], axis=2)
        rows_i, cols_j = linear_sum_assignment(np.where(d <= gate_m, d, 1e6))
        ok = d[rows_i, cols_j] <= gate_m
        missed += len(gx) - int(ok.sum())
        for i, j in zip(rows_i[ok], cols_j[ok], strict=True):
            err = ox[j] - gx[i]
            radial = cam - gx[i]
            norm = float(np.linalg.norm(radial))
            errors.append(float(np.linalg.norm(err)))
            towards.append(float(err @ radial) / norm if norm > 1e-9 else 0.0)
    return FootPointErrors(np.array(errors), np.array(towards), missed, total)
