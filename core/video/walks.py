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
0.5 s so that single-point jitter does not split), and a cut between two pieces that together are
straight (under 10 degrees apart, within half the tolerance) is undone. Each piece is fitted by
total least squares (PCA; y-on-x regression fails on walks along y), its endpoints are the
projections of its extreme points, and pieces shorter than `min_length_m` are dropped. Pieces
that are really the same walk merge into one walk whose weight is how many pieces it stands for:
complete linkage on the segments' undirected Hausdorff distance, so every two members are within
the accuracy target (0.3 m) and no merged walk averages different routes (`merge_groups`).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, replace

import numpy as np
from scipy.ndimage import gaussian_filter1d

from vantage.core.model.limits import WALK_WEIGHT
from vantage.core.model.scene import Walk

from .tracks import Track

__all__ = [
    "DEFAULT_MIN_LENGTH_M",
    "DEFAULT_TOLERANCE_M",
    "Piece",
    "DEFAULT_MERGE_SPREAD_M",
    "fit_piece",
    "group_spread",
    "merge_groups",
    "merge_pieces",
    "pieces_from_tracks",
    "segment_distances",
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
    split further by `split_points`; consecutive pieces that are one straight walk after all are
    joined again (`_rejoin_straight`). O(N^2) per track (vectorised over the piece start).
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
    return _rejoin_straight(pts, out, tolerance_m)


REJOIN_MAX_DEG = 10.0  # consecutive pieces closer than this in direction may be one walk


def _rejoin_straight(
    pts: np.ndarray, ranges: list[tuple[int, int]], tolerance_m: float
) -> list[tuple[int, int]]:
    """Undo cuts between consecutive pieces that are one straight walk: at most `REJOIN_MAX_DEG`
    apart in direction, and 90 % of the joined points within half the tolerance of the joined
    line (the other 10 % may be farther: a wobble, not a turn).

    The optimal split cuts wherever a cut saves more than the penalty, and a local wobble of the
    foot point (a partner's blob, a moment of occlusion) can do that in the middle of a straight
    walk. On a short walk both halves then fell under the minimum length and the walk was lost
    (issue 18's suite: a 2.9 m leg cut into 1.5 + 1.3 m at a 4 degree kink)."""
    out: list[tuple[int, int]] = []
    for a, b in ranges:
        if out and out[-1][1] == a and b > a and a > out[-1][0]:
            prev = fit_piece(pts[out[-1][0] : a + 1])
            this = fit_piece(pts[a : b + 1])
            cos = float(np.clip(prev.direction @ this.direction, -1.0, 1.0))
            if math.degrees(math.acos(cos)) <= REJOIN_MAX_DEG:
                xy = pts[out[-1][0] : b + 1, 1:3]
                joined = fit_piece(pts[out[-1][0] : b + 1])
                d = joined.direction
                off = np.abs((xy - joined.centre) @ np.array([-d[1], d[0]]))
                if float(np.percentile(off, 90)) <= 0.5 * tolerance_m:
                    out[-1] = (out[-1][0], b)
                    continue
        out.append((a, b))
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
    corners: bool = True,
) -> list[Piece]:
    """All straight pieces >= `min_length_m` of all tracks, unmerged (see `segment_track`).

    Tracks are cut and fitted on their measured points (`Track.raw_points`), not the smoothed
    ones: a smoother with a constant-velocity model rounds every turn, and the pieces' ends then
    come from the rounded corner. With `corners`, two consecutive pieces that meet at a turn of
    `CORNER_MIN_DEG`..`CORNER_MAX_DEG` end where their fitted lines cross (`_meet_at_corner`).
    """
    out: list[Piece] = []
    for tr in tracks:
        pts = np.asarray(tr.raw_points, dtype=float)
        fitted: list[tuple[int, int, Piece]] = []
        for i0, i1 in segment_track(pts, tolerance_m=tolerance_m, split_penalty=split_penalty):
            if i1 - i0 < 1:
                continue
            fitted.append((i0, i1, fit_piece(pts[i0 : i1 + 1], tr.id)))
        if corners:
            for k in range(len(fitted) - 1):
                (a0, a1, p), (b0, b1, q) = fitted[k], fitted[k + 1]
                if a1 == b0:  # they share the breakpoint: one corner
                    near = np.abs(pts[:, 0] - pts[a1, 0]) <= REVERSAL_WINDOW_S
                    p, q = _meet_at_corner(p, q, pts[a1, 1:3], pts[near, 1:3])
                    fitted[k], fitted[k + 1] = (a0, a1, p), (b0, b1, q)
        if fitted and pts is not tr.points:
            # The track's own two ends are no turn: there the smoothed track is the better
            # estimate (an extreme of noisy points lies beyond the true end).
            i0, i1, p = fitted[0]
            fitted[0] = (i0, i1, replace(p, start=_ends_from(p, tr.points).start))
            i0, i1, p = fitted[-1]
            fitted[-1] = (i0, i1, replace(p, end=_ends_from(p, tr.points).end))
        out.extend(p for _, _, p in fitted if p.length >= min_length_m)
    return out


def _ends_from(p: Piece, smooth: np.ndarray) -> Piece:
    """`p` with its ends at the extreme projections of the smoothed track over its time span."""
    sel = smooth[(smooth[:, 0] >= p.t0 - 1e-9) & (smooth[:, 0] <= p.t1 + 1e-9), 1:3]
    if len(sel) < 2:
        return p
    c, d = p.centre, p.direction
    s = (sel - c) @ d
    a, b = c + s.min() * d, c + s.max() * d
    return replace(p, start=(float(a[0]), float(a[1])), end=(float(b[0]), float(b[1])))


CORNER_MIN_DEG = 20.0  # below this the lines cross far away, badly conditioned
CORNER_MAX_DEG = 160.0  # above this it is a reversal: the extreme point is the turn
CORNER_REACH_M = 0.75  # a crossing farther than this from the breakpoint is not this corner


REVERSAL_WINDOW_S = 1.0  # the tip of an out-and-back is looked for this close to the cut


def _meet_at_corner(
    p: Piece, q: Piece, breakpoint: np.ndarray, near: np.ndarray
) -> tuple[Piece, Piece]:
    """`p` ends and `q` starts at their corner: where their lines cross at a turn, or at the tip
    of a reversal (the point `near` the cut furthest along `p`'s direction).

    At a reversal the two lines are nearly parallel and the cut may fall a sample or two before
    or after the tip, leaving one piece short of it by up to half a metre."""
    d1, d2 = p.direction, q.direction
    turn = math.degrees(math.acos(float(np.clip(d1 @ d2, -1.0, 1.0))))
    if turn > CORNER_MAX_DEG and len(near) >= 3:
        s = near @ d1
        tip = near[int(np.argmax(s))]
        c1, c2 = p.centre, q.centre
        e1 = c1 + float((tip - c1) @ d1) * d1
        e2 = c2 + float((tip - c2) @ d2) * d2
        return (
            replace(p, end=(float(e1[0]), float(e1[1]))),
            replace(q, start=(float(e2[0]), float(e2[1]))),
        )
    if not CORNER_MIN_DEG <= turn <= CORNER_MAX_DEG:
        return p, q
    a, c = np.asarray(p.start), np.asarray(q.start)
    s = np.linalg.solve(np.column_stack([d1, -d2]), c - a)
    x = a + s[0] * d1
    if np.linalg.norm(x - breakpoint) > CORNER_REACH_M:
        return p, q
    # The corner replaces the ends nearest it; the far ends stay.
    xy = (float(x[0]), float(x[1]))
    return replace(p, end=xy), replace(q, start=xy)


DEFAULT_MERGE_SPREAD_M = 0.3  # the accuracy target: pieces merge only when this close everywhere


def segment_distances(pieces: Sequence[Piece]) -> np.ndarray:
    """(n, n) undirected Hausdorff distances between the pieces as segments (metres).

    The distance from a segment to a convex set is convex along the segment, so its largest value
    is at an endpoint: four point-to-segment distances per pair. Direction plays no part, so one
    route walked both ways is near zero, and two routes side by side are their offset apart.
    """
    a = np.array([p.start for p in pieces], dtype=float).reshape(-1, 2)
    b = np.array([p.end for p in pieces], dtype=float).reshape(-1, 2)
    ab = b - a
    L2 = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-18)

    def to_segments(q: np.ndarray) -> np.ndarray:  # (n points, n segments)
        s = np.clip(np.einsum("pkj,kj->pk", q[:, None] - a[None], ab) / L2, 0.0, 1.0)
        return np.linalg.norm(q[:, None] - (a[None] + s[..., None] * ab[None]), axis=2)

    one_way = np.maximum(to_segments(a), to_segments(b))  # [i, j]: piece i's ends to segment j
    return np.maximum(one_way, one_way.T)


def merge_groups(
    pieces: Sequence[Piece], *, max_spread_m: float = DEFAULT_MERGE_SPREAD_M
) -> list[list[int]]:
    """Groups of piece indices that are one walk: complete linkage on `segment_distances`.

    Complete linkage: every two members of a group are within `max_spread_m` of each other (as
    segments), so no group averages pieces further apart than the accuracy target. A running
    mean (the former rule) let pieces 18 degrees apart pairwise chain into one group through a
    mean that moved with each addition. Groups are ordered by their longest piece, longest first.
    """
    n = len(pieces)
    if n == 0:
        return []
    if n == 1:
        return [[0]]
    from scipy.cluster.hierarchy import fcluster, linkage
    from scipy.spatial.distance import squareform

    D = segment_distances(pieces)
    Z = linkage(squareform(D, checks=False), method="complete")
    labels = fcluster(Z, t=max_spread_m, criterion="distance")
    groups: dict[int, list[int]] = {}
    for i, g in enumerate(labels):
        groups.setdefault(int(g), []).append(i)
    out = [sorted(g, key=lambda i: -pieces[i].length) for g in groups.values()]
    out.sort(key=lambda g: -pieces[g[0]].length)
    return out


def group_spread(pieces: Sequence[Piece], group: Sequence[int]) -> float:
    """Largest segment distance between two members of a group (0 for one piece), metres."""
    if len(group) < 2:
        return 0.0
    D = segment_distances([pieces[i] for i in group])
    return float(D.max())


def merge_pieces(
    pieces: Sequence[Piece],
    *,
    max_spread_m: float = DEFAULT_MERGE_SPREAD_M,
    groups: Sequence[Sequence[int]] | None = None,
    id_prefix: str = "v",
    source: str = "video",
) -> list[Walk]:
    """Merge repeated walks into weighted walks (weight = number of pieces merged).

    Pieces are one walk when every two of them are within `max_spread_m` as segments
    (`merge_groups`); the merged walk has the mean centre, the mean undirected direction (angle
    doubling, length-weighted, in the longest piece's walking direction) and the mean length.
    Each walk's `extra` names its tracks and, when it merges several pieces, `spread_m`: how far
    apart its members were (at most `max_spread_m`). `groups` (from `merge_groups`) skips the
    clustering when the caller has it already.
    """
    if groups is None:
        groups = merge_groups(pieces, max_spread_m=max_spread_m)
    walks = []
    for k, grp in enumerate(groups, start=1):
        members = [pieces[i] for i in grp]
        c, d, L = _mean_line(members)
        a, b = c - d * L / 2, c + d * L / 2
        extra: dict[str, object] = {"tracks": sorted({g.track_id for g in members})}
        if len(members) > 1:
            extra["spread_m"] = round(group_spread(pieces, grp), 3)
        walks.append(
            Walk(
                id=f"{id_prefix}{k}",
                start=(round(float(a[0]), 3), round(float(a[1]), 3)),
                end=(round(float(b[0]), 3), round(float(b[1]), 3)),
                # Capped at the largest weight a scene file takes (limits.WALK_WEIGHT).
                weight=float(min(len(members), WALK_WEIGHT.high)),
                source=source,
                extra=extra,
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
    max_spread_m: float = DEFAULT_MERGE_SPREAD_M,
    id_prefix: str = "v",
    source: str = "video",
) -> list[Walk]:
    """The walks a set of tracks stands for (see the module docstring)."""
    pieces = pieces_from_tracks(tracks, min_length_m=min_length_m, tolerance_m=tolerance_m)
    if merge:
        return merge_pieces(
            pieces,
            max_spread_m=max_spread_m,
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
