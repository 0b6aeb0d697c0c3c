"""Tracks -> straight walks: split, fit, merge.

People turn, stop and walk back, so a track is first split into nearly straight pieces. The split
(`segment_track`) is the optimal piecewise-line fit: it minimises the pieces' total least-squares
error (squared distance to each piece's own line, weighted by time) plus `split_penalty` per piece,
by dynamic programming over all breakpoints. Being a global optimum of a smooth cost, it puts
breakpoints where the walk really turns and moves them little when the track moves a little.
Douglas-Peucker's first split (farthest point from the chord of the whole track) jumps along a
gently curving walk with a few centimetres of noise, so two tracks of the same walk were split at
different places. Then any piece still farther than `tolerance_m` from the chord *segment* of its
ends is split by Douglas-Peucker (`split_points`; a walk out and back fits one line perfectly, but
its far end is far from the short chord, so reversals split; the check runs on points smoothed over
0.5 s so that single-point jitter does not split). Each piece is fitted by total least squares (PCA;
y-on-x regression fails on walks along y), its endpoints are the projections of its extreme points,
and pieces shorter than `min_length_m` are dropped. Pieces that are really the same walk (close
centres, similar undirected direction, similar length) merge into one walk whose weight is how many
pieces it stands for.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.ndimage import gaussian_filter1d

from vantage.core.model.limits import WALK_WEIGHT
from vantage.core.model.scene import Walk

from .tracks import Track

__all__ = [
    "DEFAULT_MIN_LENGTH_M",
    "DEFAULT_TOLERANCE_M",
    "Piece",
    "fit_piece",
    "merge_pieces",
    "pieces_from_tracks",
    "segment_track",
    "split_points",
    "walks_from_tracks",
]

DEFAULT_MIN_LENGTH_M = 2.0
DEFAULT_TOLERANCE_M = 0.3
DEFAULT_SPLIT_PENALTY = 0.15  # m^2 s: a breakpoint must save this much time-weighted squared error


@dataclass(frozen=True)
class Piece:
    """A straight piece of one track, oriented in the walking direction."""

    track_id: str
    start: tuple[float, float]
    end: tuple[float, float]
    points: int
    t0: float
    t1: float
    rms_m: float

    @property
    def centre(self) -> np.ndarray:
        return (np.asarray(self.start) + np.asarray(self.end)) / 2

    @property
    def length(self) -> float:
        return math.dist(self.start, self.end)

    @property
    def direction(self) -> np.ndarray:
        d = np.asarray(self.end) - np.asarray(self.start)
        n = np.linalg.norm(d)
        return d / n if n > 0 else np.array([1.0, 0.0])


def _seg_dist(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ab = b - a
    L2 = float(ab @ ab)
    if L2 <= 1e-18:
        return np.linalg.norm(p - a, axis=1)
    s = np.clip((p - a) @ ab / L2, 0.0, 1.0)
    return np.linalg.norm(p - (a + s[:, None] * ab), axis=1)


def split_points(xy: np.ndarray, tolerance_m: float = DEFAULT_TOLERANCE_M) -> list[tuple[int, int]]:
    """Break a polyline into pieces no point of which is farther than `tolerance_m` from the
    segment joining the piece's ends. Returns inclusive index ranges (i0, i1), in order."""
    xy = np.asarray(xy, dtype=float)
    n = len(xy)
    if n < 2:
        return []
    keep = np.zeros(n, dtype=bool)
    keep[[0, n - 1]] = True
    stack = [(0, n - 1)]
    while stack:
        i, j = stack.pop()
        if j - i < 2:
            continue
        d = _seg_dist(xy[i + 1 : j], xy[i], xy[j])
        k = int(np.argmax(d))
        if d[k] > tolerance_m:
            m = i + 1 + k
            keep[m] = True
            stack.append((i, m))
            stack.append((m, j))
    idx = np.flatnonzero(keep)
    return [(int(a), int(b)) for a, b in zip(idx[:-1], idx[1:], strict=True)]


def _line_sse(C: list[np.ndarray], i: np.ndarray, j: np.ndarray) -> np.ndarray:
    """Weighted total-least-squares error of points i..j (inclusive) from cumulative moments."""
    w, sx, sy, sxx, sxy, syy = (c[j + 1] - c[i] for c in C)
    w = np.maximum(w, 1e-12)
    mx, my = sx / w, sy / w
    a, b, c = sxx / w - mx * mx, sxy / w - mx * my, syy / w - my * my
    lam = (a + c) / 2 - np.sqrt(((a - c) / 2) ** 2 + b * b)
    return w * np.maximum(lam, 0.0)


def segment_track(
    points: np.ndarray,
    *,
    tolerance_m: float = DEFAULT_TOLERANCE_M,
    split_penalty: float = DEFAULT_SPLIT_PENALTY,
    smooth_s: float = 0.5,
) -> list[tuple[int, int]]:
    """Split (N, 3) rows (t, x, y) into nearly straight pieces; inclusive index ranges, in order.

    Optimal partition minimising sum over pieces of (time-weighted squared distance of the points
    to the piece's total-least-squares line) + `split_penalty` (m^2 s) per piece; adjacent pieces
    share their breakpoint. Pieces still farther than `tolerance_m` from their chord segment are
    split further by `split_points`. O(N^2) per track (vectorised over the piece start).
    """
    pts = np.asarray(points, dtype=float)
    n = len(pts)
    if n < 2:
        return []
    xy = pts[:, 1:3]
    t = pts[:, 0]
    # Each point stands for the time around it (rate-independent cost).
    dt = np.gradient(t) if n > 1 and t[-1] > t[0] else np.ones(n)
    dt = np.clip(dt, 1e-6, None)
    x, y = xy[:, 0], xy[:, 1]
    z = np.zeros(1)
    C = [
        np.concatenate([z, np.cumsum(v)])
        for v in (dt, dt * x, dt * y, dt * x * x, dt * x * y, dt * y * y)
    ]
    best = np.full(n, np.inf)
    best[0] = 0.0
    arg = np.zeros(n, dtype=int)
    for j in range(1, n):
        i = np.arange(j)
        c = best[i] + _line_sse(C, i, np.full(j, j)) + split_penalty
        k = int(np.argmin(c))
        best[j], arg[j] = c[k], k
    bps = [n - 1]
    while bps[-1] > 0:
        bps.append(int(arg[bps[-1]]))
    bps.reverse()
    # The straightness check runs on a lightly smoothed copy (Gaussian, `smooth_s`): a few
    # centimetres of jitter on single points must not decide where a walk splits.
    sm = xy
    if smooth_s > 0 and n > 2:
        step = float(np.median(np.diff(t))) if t[-1] > t[0] else 0.0
        if step > 0:
            sm = gaussian_filter1d(xy, smooth_s / step, axis=0, mode="nearest")
    out: list[tuple[int, int]] = []
    for a, b in zip(bps[:-1], bps[1:], strict=True):
        out.extend((a + i, a + j) for i, j in split_points(sm[a : b + 1], tolerance_m))
    return out


def fit_piece(points: np.ndarray, track_id: str = "") -> Piece:
    """Total-least-squares line through (N, 3) rows (t, x, y); endpoints from the extreme points."""
    xy = points[:, 1:3]
    c = xy.mean(axis=0)
    _, _, Vt = np.linalg.svd(xy - c, full_matrices=False)
    d = Vt[0]
    s = (xy - c) @ d
    if s[-1] < s[0]:  # orient along the walking direction
        d, s = -d, -s
    off = (xy - c) @ np.array([-d[1], d[0]])
    a, b = c + s.min() * d, c + s.max() * d
    return Piece(
        track_id=track_id,
        start=(float(a[0]), float(a[1])),
        end=(float(b[0]), float(b[1])),
        points=len(points),
        t0=float(points[0, 0]),
        t1=float(points[-1, 0]),
        rms_m=float(np.sqrt(np.mean(off**2))),
    )


def pieces_from_tracks(
    tracks: Iterable[Track],
    *,
    min_length_m: float = DEFAULT_MIN_LENGTH_M,
    tolerance_m: float = DEFAULT_TOLERANCE_M,
    split_penalty: float = DEFAULT_SPLIT_PENALTY,
) -> list[Piece]:
    """All straight pieces >= `min_length_m` of all tracks, unmerged (see `segment_track`)."""
    out: list[Piece] = []
    for tr in tracks:
        pts = np.asarray(tr.points, dtype=float)
        for i0, i1 in segment_track(pts, tolerance_m=tolerance_m, split_penalty=split_penalty):
            if i1 - i0 < 1:
                continue
            p = fit_piece(pts[i0 : i1 + 1], tr.id)
            if p.length >= min_length_m:
                out.append(p)
    return out


def _undirected_angle_deg(d1: np.ndarray, d2: np.ndarray) -> float:
    c = abs(float(np.clip(d1 @ d2, -1.0, 1.0)))
    return math.degrees(math.acos(min(1.0, c)))


def merge_pieces(
    pieces: Sequence[Piece],
    *,
    centre_tol_m: float = 1.0,
    angle_tol_deg: float = 15.0,
    length_ratio: float = 0.7,
    id_prefix: str = "v",
    source: str = "video",
) -> list[Walk]:
    """Merge near-duplicate pieces into weighted walks (weight = number of pieces merged).

    Two pieces are the same walk when their centres are within `centre_tol_m`, their undirected
    directions within `angle_tol_deg` and the shorter is at least `length_ratio` of the longer.
    Greedy, longest first, against each group's running mean; the merged walk has the mean centre,
    the mean undirected direction (angle doubling) and the mean length.
    """
    groups: list[list[Piece]] = []
    means: list[tuple[np.ndarray, np.ndarray, float]] = []
    for p in sorted(pieces, key=lambda q: -q.length):
        best, best_d = -1, math.inf
        for g, (c, d, L) in enumerate(means):
            dist = float(np.linalg.norm(p.centre - c))
            if (
                dist <= centre_tol_m
                and _undirected_angle_deg(p.direction, d) <= angle_tol_deg
                and min(p.length, L) >= length_ratio * max(p.length, L)
                and dist < best_d
            ):
                best, best_d = g, dist
        if best < 0:
            groups.append([p])
            means.append((p.centre, p.direction, p.length))
        else:
            groups[best].append(p)
            means[best] = _mean_line(groups[best])
    walks = []
    for k, (grp, (c, d, L)) in enumerate(zip(groups, means, strict=True), start=1):
        a, b = c - d * L / 2, c + d * L / 2
        walks.append(
            Walk(
                id=f"{id_prefix}{k}",
                start=(round(float(a[0]), 3), round(float(a[1]), 3)),
                end=(round(float(b[0]), 3), round(float(b[1]), 3)),
                # Capped at the largest weight a scene file takes (limits.WALK_WEIGHT).
                weight=float(min(len(grp), WALK_WEIGHT.high)),
                source=source,
                extra={"tracks": sorted({g.track_id for g in grp})},
            )
        )
    return walks


def _mean_line(grp: Sequence[Piece]) -> tuple[np.ndarray, np.ndarray, float]:
    c = np.mean([g.centre for g in grp], axis=0)
    ang = np.array([math.atan2(g.direction[1], g.direction[0]) for g in grp])
    w = np.array([g.length for g in grp])
    a2 = math.atan2(float(w @ np.sin(2 * ang)), float(w @ np.cos(2 * ang))) / 2
    d = np.array([math.cos(a2), math.sin(a2)])
    if d @ grp[0].direction < 0:  # keep the longest piece's walking direction
        d = -d
    return c, d, float(np.mean(w))


def walks_from_tracks(
    tracks: Iterable[Track],
    *,
    min_length_m: float = DEFAULT_MIN_LENGTH_M,
    tolerance_m: float = DEFAULT_TOLERANCE_M,
    merge: bool = True,
    centre_tol_m: float = 1.0,
    angle_tol_deg: float = 15.0,
    length_ratio: float = 0.7,
    id_prefix: str = "v",
    source: str = "video",
) -> list[Walk]:
    """The walks a set of tracks stands for (see the module docstring)."""
    pieces = pieces_from_tracks(tracks, min_length_m=min_length_m, tolerance_m=tolerance_m)
    if merge:
        return merge_pieces(
            pieces,
            centre_tol_m=centre_tol_m,
            angle_tol_deg=angle_tol_deg,
            length_ratio=length_ratio,
            id_prefix=id_prefix,
            source=source,
        )
    return [
        Walk(
            id=f"{id_prefix}{k}",
            start=(round(p.start[0], 3), round(p.start[1], 3)),
            end=(round(p.end[0], 3), round(p.end[1], 3)),
            weight=1.0,
            source=source,
            extra={"tracks": [p.track_id]},
        )
        for k, p in enumerate(pieces, start=1)
    ]
