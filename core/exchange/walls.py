"""Wall lines as drawn turned into wall segments: double lines to centre lines, caps dropped,
collinear pieces joined, T-junctions closed, and the floor's outer boundary found.

Plans draw a wall either as one line (its centre or a face) or as two parallel lines a wall's
thickness apart, broken at openings and closed there by short caps (jambs). Every importer
(DXF, an image's dark lines, a mesh's cross-sections) hands its lines here as numpy arrays of
segment ends, in metres, with a `group` per segment (0 opaque, 1 glazing: lines pair only within
their group).

**Double lines.** Two segments are a wall's faces when they are parallel (within `angle_tol_deg`),
`min_thickness_m`..`max_thickness_m` apart along their common normal and overlap, seen along
their direction, by at least their spacing (so the two jambs of a narrow door, a wall's
thickness long and a door's width apart, are not taken for a wall across the doorway); their
spacing may not vary along them by more than a quarter (two lines meeting in a V are no wall).
Pairs are taken nearest first; a stretch of a line belongs to one pair only, so a long outer
face pairs with each inner piece between the junctions along it. The centre line is the midline over
the overlap. Then each centre line is carried on past the overlap along a face that goes on
unpaired, by up to `max_thickness_m`: at a T-junction the outer face continues across the
joining wall's end and the centre line follows it; at a corner the outer face runs on by the
other wall's thickness, and the centre line half as far, to the other wall's centre line.
An opening breaks both faces, so no centre line crosses it: gaps stay openings.

**Caps.** What is left of the lines is single-line walls, except caps: short pieces (at most
1.5 wall thicknesses) that cross a centre line at its end, which only close the wall's outline.

**Junctions.** A wall that ends within `snap_m` of another wall it points at is extended to meet
it (an interior wall's centre line stops at the outer wall's face, half a thickness short of
its centre line). Never along its own line: that would close an opening.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import Polygon

__all__ = [
    "MergedWalls",
    "enclosed_share",
    "merge_collinear",
    "merge_wall_lines",
    "outline_from_walls",
    "polygon_points",
    "snap_junctions",
]

EPS_M = 1e-3  # pieces shorter than a millimetre are drawing noise


@dataclass(frozen=True)
class MergedWalls:
    """Wall segments after merging.

    Attributes:
        a, b: (N, 2) segment ends, metres.
        group: (N,) the group of the lines they came from (0 opaque, 1 glazing).
        thickness: (N,) the spacing of the two faces of a double-line wall, 0 for single lines.
        pairs: Double-line pairs found.
        caps: Cap pieces dropped.
        short: Pieces shorter than a millimetre dropped.
    """

    a: np.ndarray
    b: np.ndarray
    group: np.ndarray
    thickness: np.ndarray
    pairs: int
    caps: int
    short: int

    @property
    def count(self) -> int:
        return len(self.a)


def _unit(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    d = b - a
    length = np.hypot(d[:, 0], d[:, 1])
    return d / np.maximum(length, 1e-300)[:, None], length


def _tree(a: np.ndarray, b: np.ndarray) -> shapely.STRtree:
    return shapely.STRtree(shapely.linestrings(np.stack([a, b], axis=1)))


def _near_pairs(a: np.ndarray, b: np.ndarray, distance: float) -> tuple[np.ndarray, np.ndarray]:
    """Index pairs (i < j) of segments whose bounding boxes, grown by `distance`, meet: every
    pair within `distance` and some more, which the callers' exact tests drop (an R-tree of
    boxes is three times faster than shapely's exact `dwithin` here)."""
    if len(a) < 2:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    tree = shapely.STRtree(shapely.box(lo[:, 0], lo[:, 1], hi[:, 0], hi[:, 1]))
    grown = shapely.box(lo[:, 0] - distance, lo[:, 1] - distance, hi[:, 0] + distance,
                        hi[:, 1] + distance)  # fmt: skip
    i, j = tree.query(grown)
    keep = i < j
    return i[keep], j[keep]


def merge_wall_lines(
    a: np.ndarray,
    b: np.ndarray,
    group: np.ndarray | None = None,
    *,
    min_thickness_m: float = 0.005,
    max_thickness_m: float = 0.6,
    angle_tol_deg: float = 1.0,
    snap_m: float | None = None,
) -> MergedWalls:
    """Wall segments from drawn wall lines (see the module docstring).

    Args:
        a, b: (N, 2) segment ends in metres.
        group: (N,) ints; lines pair only within a group (default all 0).
        min_thickness_m, max_thickness_m: the range of wall thicknesses to pair.
        angle_tol_deg: how far from parallel two faces may be.
        snap_m: how far a wall end is extended to meet the wall it points at (default half the
            largest thickness; 0 turns it off).

    Returns:
        The merged segments with counts of what was paired and dropped.
    """
    a = np.asarray(a, dtype=np.float64).reshape(-1, 2)
    b = np.asarray(b, dtype=np.float64).reshape(-1, 2)
    group = np.zeros(len(a), dtype=np.int64) if group is None else np.asarray(group).astype(int)
    empty = np.zeros((0, 2))
    if len(a) == 0:
        return MergedWalls(empty, empty, np.zeros(0, int), np.zeros(0), 0, 0, 0)
    # Relative coordinates: plans in map coordinates sit 1e5 m from the origin.
    ref = a.mean(axis=0)
    a, b = a - ref, b - ref
    _, length = _unit(a, b)
    short = int(np.count_nonzero(length < EPS_M))
    keep = length >= EPS_M
    a, b, group = a[keep], b[keep], group[keep]
    a, b, group, _ = merge_collinear(a, b, group)
    centres, pieces, pairs = _pair_faces(
        a, b, group, min_thickness_m, max_thickness_m, math.radians(angle_tol_deg)
    )
    ca, cb, cg, ct = centres
    la, lb, lg = pieces
    cap = _caps(la, lb, ca, cb, ct)
    caps = int(cap.sum())
    la, lb, lg = la[~cap], lb[~cap], lg[~cap]
    _, piece_length = _unit(la, lb)
    tiny = piece_length < 10 * EPS_M  # slivers left between claimed stretches
    short += int(tiny.sum())
    la, lb, lg = la[~tiny], lb[~tiny], lg[~tiny]
    all_a = np.concatenate([ca, la])
    all_b = np.concatenate([cb, lb])
    all_g = np.concatenate([cg, lg])
    all_t = np.concatenate([ct, np.zeros(len(la))])
    all_a, all_b, all_g, all_t = merge_collinear(all_a, all_b, all_g, all_t, offset_tol_m=5e-3)
    reach = 0.5 * max_thickness_m if snap_m is None else snap_m
    if reach > 0:
        all_a, all_b = snap_junctions(all_a, all_b, reach_m=reach)
    all_a, all_b = all_a + ref, all_b + ref
    # A stable order (by the lower-left end, to the millimetre), whatever order pairs came in.
    key_a = np.round(all_a, 3)
    key_b = np.round(all_b, 3)
    swap = (key_b[:, 0] < key_a[:, 0]) | (
        (key_b[:, 0] == key_a[:, 0]) & (key_b[:, 1] < key_a[:, 1])
    )
    all_a[swap], all_b[swap] = all_b[swap].copy(), all_a[swap].copy()
    key_a[swap], key_b[swap] = key_b[swap].copy(), key_a[swap].copy()
    order = np.lexsort((key_b[:, 1], key_b[:, 0], key_a[:, 1], key_a[:, 0], all_g))
    return MergedWalls(all_a[order], all_b[order], all_g[order], all_t[order], pairs, caps, short)


def merge_collinear(
    a: np.ndarray,
    b: np.ndarray,
    group: np.ndarray,
    thickness: np.ndarray | None = None,
    *,
    offset_tol_m: float = 1e-3,
    gap_tol_m: float = 1e-3,
    angle_tol_deg: float = 0.2,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Join segments of one group that lie on one line and overlap or touch (a face drawn in
    pieces, a line drawn twice). Returns (a, b, group, thickness), thickness the largest of the
    joined pieces'."""
    n = len(a)
    thickness = np.zeros(n) if thickness is None else np.asarray(thickness, dtype=np.float64)
    if n < 2:
        return a, b, group, thickness
    u, length = _unit(a, b)
    i, j = _near_pairs(a, b, gap_tol_m)
    if len(i):
        same = group[i] == group[j]
        cross = np.abs(u[i, 0] * u[j, 1] - u[i, 1] * u[j, 0])
        normal = np.stack([-u[i, 1], u[i, 0]], axis=1)
        off_a = np.abs(np.einsum("ij,ij->i", a[j] - a[i], normal))
        off_b = np.abs(np.einsum("ij,ij->i", b[j] - a[i], normal))
        # Touching or overlapping along the line (the candidates are only boxes that meet).
        tj0 = np.einsum("ij,ij->i", a[j] - a[i], u[i])
        tj1 = np.einsum("ij,ij->i", b[j] - a[i], u[i])
        touch = (np.maximum(tj0, tj1) >= -gap_tol_m) & (
            np.minimum(tj0, tj1) <= length[i] + gap_tol_m
        )
        ok = (
            same
            & touch
            & (cross <= math.sin(math.radians(angle_tol_deg)))
            & (off_a <= offset_tol_m)
            & (off_b <= offset_tol_m)
        )
        i, j = i[ok], j[ok]
    labels = _components(n, i, j)
    counts = np.bincount(labels)
    single = counts[labels] == 1
    idx = np.flatnonzero(single)
    multi = np.flatnonzero(~single)
    if len(multi) == 0:
        return a[idx], b[idx], group[idx], thickness[idx]
    # Per component: the longest member's direction, the length-weighted mean of midpoints.
    lab = labels[multi]
    order = np.lexsort((-length[multi], lab))
    multi, lab = multi[order], lab[order]
    first = np.flatnonzero(np.r_[True, lab[1:] != lab[:-1]])
    comp_of = np.cumsum(np.r_[True, lab[1:] != lab[:-1]]) - 1
    direction = u[multi[first]][comp_of]
    mids = (a[multi] + b[multi]) / 2.0
    w = length[multi]
    wsum = np.bincount(comp_of, weights=w)
    centre = np.stack(
        [np.bincount(comp_of, weights=mids[:, k] * w) / wsum for k in (0, 1)], axis=1
    )[comp_of]
    ta = np.einsum("ij,ij->i", a[multi] - centre, direction)
    tb = np.einsum("ij,ij->i", b[multi] - centre, direction)
    lo, hi = np.minimum(ta, tb), np.maximum(ta, tb)
    # Union of intervals within each component: sort by start, a new run where a start lies
    # beyond every end before it (offsets keep the components apart).
    offset = comp_of * (2.0 * (np.abs(np.r_[lo, hi]).max() + 1.0) + 10 * gap_tol_m)
    order = np.lexsort((lo, comp_of))
    klo, khi = (lo + offset)[order], (hi + offset)[order]
    comp_sorted = comp_of[order]
    reach = np.maximum.accumulate(khi)
    new_run = np.r_[
        True, (klo[1:] > reach[:-1] + gap_tol_m) | (comp_sorted[1:] != comp_sorted[:-1])
    ]
    starts = np.flatnonzero(new_run)
    run_lo = np.minimum.reduceat(lo[order], starts)
    run_hi = np.maximum.reduceat(hi[order], starts)
    members = multi[order]
    run_t = np.maximum.reduceat(thickness[members], starts)
    run_g = group[members[starts]]
    c = centre[order][starts]
    dvec = direction[order][starts]
    return (
        np.concatenate([a[idx], c + run_lo[:, None] * dvec]),
        np.concatenate([b[idx], c + run_hi[:, None] * dvec]),
        np.concatenate([group[idx], run_g]),
        np.concatenate([thickness[idx], run_t]),
    )


def _components(n: int, i: np.ndarray, j: np.ndarray) -> np.ndarray:
    """Connected-component labels of n nodes joined by edges (i, j)."""
    if len(i) == 0:
        return np.arange(n)
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    graph = coo_matrix((np.ones(len(i)), (i, j)), shape=(n, n))
    _, labels = connected_components(graph, directed=False)
    return labels


# --- double lines -------------------------------------------------------------------------------


def _free(claims: list[tuple[float, float]], lo: float, hi: float) -> list[tuple[float, float]]:
    """Parts of [lo, hi] (fractions along a segment) not covered by `claims`."""
    pieces = [(lo, hi)]
    for c0, c1 in claims:
        nxt = []
        for p0, p1 in pieces:
            if c1 <= p0 or c0 >= p1:
                nxt.append((p0, p1))
                continue
            if c0 > p0:
                nxt.append((p0, c0))
            if c1 < p1:
                nxt.append((c1, p1))
        pieces = nxt
    return pieces


def _pair_faces(
    a: np.ndarray,
    b: np.ndarray,
    group: np.ndarray,
    t_min: float,
    t_max: float,
    angle_tol: float,
) -> tuple[tuple[np.ndarray, ...], tuple[np.ndarray, ...], int]:
    """Centre lines of double-line walls, and the pieces of lines that no pair claimed."""
    n = len(a)
    u, length = _unit(a, b)
    i, j = _near_pairs(a, b, t_max * 1.001)
    if len(i):
        dot = np.einsum("ij,ij->i", u[i], u[j])
        cross = np.abs(u[i, 0] * u[j, 1] - u[i, 1] * u[j, 0])
        ok = (group[i] == group[j]) & (cross <= math.sin(angle_tol))
        i, j, dot = i[ok], j[ok], dot[ok]
    if len(i):
        sign = np.where(dot < 0, -1.0, 1.0)
        d = u[i] + sign[:, None] * u[j]
        d /= np.linalg.norm(d, axis=1)[:, None]
        nrm = np.stack([-d[:, 1], d[:, 0]], axis=1)
        # Both ends of j on one side of line i, within the thickness range (exact, per pair).
        e1 = np.einsum("ij,ij->i", a[j] - a[i], nrm)
        e2 = np.einsum("ij,ij->i", b[j] - a[i], nrm)
        spacing = (e1 + e2) / 2.0
        ti = np.stack([np.einsum("ij,ij->i", a[i], d), np.einsum("ij,ij->i", b[i], d)], 1)
        tj = np.stack([np.einsum("ij,ij->i", a[j], d), np.einsum("ij,ij->i", b[j], d)], 1)
        lo = np.maximum(ti.min(axis=1), tj.min(axis=1))
        hi = np.minimum(ti.max(axis=1), tj.max(axis=1))
        gap = np.abs(spacing)
        ok = (
            (np.sign(e1) == np.sign(e2))
            & (np.minimum(np.abs(e1), np.abs(e2)) >= t_min * 0.999)
            & (np.maximum(np.abs(e1), np.abs(e2)) <= t_max * 1.001)
            # Parallel for a wall: the spacing may not vary by more than a quarter along it (a
            # V of two lines meeting at a corner is no wall).
            & (np.abs(e1 - e2) <= 0.25 * gap + 2 * EPS_M)
            & (hi - lo >= np.maximum(gap, EPS_M))
        )
        keep = np.flatnonzero(ok)
        order = keep[np.lexsort((-(hi - lo)[keep], gap[keep]))]
    else:
        order = np.zeros(0, dtype=np.int64)
        d = lo = hi = gap = np.zeros(0)

    claims: list[list[tuple[float, float]]] = [[] for _ in range(n)]
    centre_pieces: list[tuple[int, int, float, float, float, float, float]] = []
    # Plain floats in the loop: it runs once per candidate pair, and numpy's per-call cost on
    # 2-vectors is most of the time otherwise.
    ax, ay = a[:, 0].tolist(), a[:, 1].tolist()
    sx, sy = (b - a)[:, 0].tolist(), (b - a)[:, 1].tolist()
    pair_i, pair_j = i.tolist(), j.tolist()
    dxs, dys = (d[:, 0].tolist(), d[:, 1].tolist()) if len(order) else ([], [])
    los, his, gaps = lo.tolist(), hi.tolist(), gap.tolist()

    def frac(k: int, t: float, dx: float, dy: float) -> float:
        return (t - (ax[k] * dx + ay[k] * dy)) / (sx[k] * dx + sy[k] * dy)

    def along(k: int, f: float, dx: float, dy: float) -> float:
        return (ax[k] + f * sx[k]) * dx + (ay[k] + f * sy[k]) * dy

    for p in order.tolist():
        ii, jj = pair_i[p], pair_j[p]
        dx, dy = dxs[p], dys[p]
        f0, f1 = frac(ii, los[p], dx, dy), frac(ii, his[p], dx, dy)
        free_i = _free(claims[ii], min(f0, f1), max(f0, f1)) if claims[ii] else [
            (min(f0, f1), max(f0, f1))
        ]  # fmt: skip
        for q0, q1 in free_i:
            # The same stretch seen on j, cut to what is still free there.
            g0 = frac(jj, along(ii, q0, dx, dy), dx, dy)
            g1 = frac(jj, along(ii, q1, dx, dy), dx, dy)
            lo_j, hi_j = min(g0, g1), max(g0, g1)
            free_j = _free(claims[jj], lo_j, hi_j) if claims[jj] else [(lo_j, hi_j)]
            for h0, h1 in free_j:
                s0, s1 = along(jj, h0, dx, dy), along(jj, h1, dx, dy)
                lo_t, hi_t = min(s0, s1), max(s0, s1)
                if hi_t - lo_t < 10 * EPS_M:
                    continue
                c0, c1 = frac(ii, lo_t, dx, dy), frac(ii, hi_t, dx, dy)
                claims[ii].append((min(c0, c1), max(c0, c1)))
                claims[jj].append((min(h0, h1), max(h0, h1)))
                centre_pieces.append((ii, jj, lo_t, hi_t, gaps[p], dx, dy))
    pairs = len({(c[0], c[1]) for c in centre_pieces})

    # Carry each centre line on along a face that continues unpaired: across a junction (the
    # face is paired again after the gap) all the way, to a face's free end (a corner: the
    # other wall's thickness) half way, which is where the other wall's centre line runs.
    centres_a: list[tuple[float, float]] = []
    centres_b: list[tuple[float, float]] = []
    centres_g: list[int] = []
    centres_t: list[float] = []
    for ii, jj, lo_t, hi_t, t, dx, dy in centre_pieces:
        ends = [lo_t, hi_t]
        for side, sgn in ((0, -1.0), (1, 1.0)):
            best = 0.0
            claim_k, claim = ii, (0.0, 0.0)
            for k in (ii, jj):
                edge = frac(k, ends[side], dx, dy)
                beyond = frac(k, ends[side] + sgn * t_max, dx, dy)
                lo_f, hi_f = max(min(edge, beyond), 0.0), min(max(edge, beyond), 1.0)
                if hi_f <= lo_f:
                    continue
                for q0, q1 in _free(claims[k], lo_f, hi_f):
                    # Only a free run that starts right at the centre line's end.
                    if min(abs(q0 - edge), abs(q1 - edge)) > 1e-9:
                        continue
                    far = q1 if abs(q0 - edge) <= 1e-9 else q0
                    at_end = far <= 1e-9 or far >= 1.0 - 1e-9
                    scale = abs(sx[k] * dx + sy[k] * dy)
                    run = (q1 - q0) * scale * (0.5 if at_end else 1.0)
                    if run > best:
                        best = run
                        claim_k, claim = k, (q0, q1)
            if best > 0:
                claims[claim_k].append(claim)
                ends[side] = ends[side] + sgn * best
        for t_, out in ((ends[0], centres_a), (ends[1], centres_b)):
            fi, fj = frac(ii, t_, dx, dy), frac(jj, t_, dx, dy)
            out.append(
                (
                    0.5 * (ax[ii] + fi * sx[ii] + ax[jj] + fj * sx[jj]),
                    0.5 * (ay[ii] + fi * sy[ii] + ay[jj] + fj * sy[jj]),
                )
            )
        centres_g.append(group[ii])
        centres_t.append(t)

    claimed = np.array([bool(c) for c in claims], dtype=bool)
    pieces_a: list[tuple[float, float]] = []
    pieces_b: list[tuple[float, float]] = []
    pieces_g = []
    for k in np.flatnonzero(claimed).tolist():
        for f0, f1 in _free(claims[k], 0.0, 1.0):
            if (f1 - f0) * length[k] < EPS_M:
                continue
            pieces_a.append((ax[k] + f0 * sx[k], ay[k] + f0 * sy[k]))
            pieces_b.append((ax[k] + f1 * sx[k], ay[k] + f1 * sy[k]))
            pieces_g.append(group[k])
    centres = (
        np.array(centres_a).reshape(-1, 2),
        np.array(centres_b).reshape(-1, 2),
        np.array(centres_g, dtype=np.int64),
        np.array(centres_t, dtype=np.float64),
    )
    pieces = (
        np.concatenate([a[~claimed], np.array(pieces_a).reshape(-1, 2)]),
        np.concatenate([b[~claimed], np.array(pieces_b).reshape(-1, 2)]),
        np.concatenate([group[~claimed], np.array(pieces_g, dtype=np.int64)]).astype(np.int64),
    )
    return centres, pieces, pairs


def _caps(
    la: np.ndarray, lb: np.ndarray, ca: np.ndarray, cb: np.ndarray, ct: np.ndarray
) -> np.ndarray:
    """Which leftover pieces are caps: at most 1.5 thicknesses long, crossing a centre line at
    an angle of 30 degrees or more, their middle on it."""
    cap = np.zeros(len(la), dtype=bool)
    if len(la) == 0 or len(ca) == 0:
        return cap
    lu, ll = _unit(la, lb)
    cu, _ = _unit(ca, cb)
    candidates = np.flatnonzero(ll <= 1.5 * ct.max() + EPS_M)
    if len(candidates) == 0:
        return cap
    mids = shapely.points((la[candidates] + lb[candidates]) / 2.0)
    tree = _tree(ca, cb)
    pi, ci = tree.query(mids, predicate="dwithin", distance=10 * EPS_M)
    k = candidates[pi]
    cross = np.abs(lu[k, 0] * cu[ci, 1] - lu[k, 1] * cu[ci, 0])
    hit = (ll[k] <= 1.5 * ct[ci] + EPS_M) & (cross >= 0.5)
    cap[k[hit]] = True
    return cap


# --- junctions ----------------------------------------------------------------------------------


def snap_junctions(
    a: np.ndarray, b: np.ndarray, *, reach_m: float, min_angle_deg: float = 20.0
) -> tuple[np.ndarray, np.ndarray]:
    """Extend each wall end that points at another wall within `reach_m` to meet it.

    Only walls crossing at `min_angle_deg` or more are met: a wall is never carried along its
    own line, which would close an opening. Ends that already touch a wall stay.
    """
    a, b = a.copy(), b.copy()
    n = len(a)
    if n < 2 or reach_m <= 0:
        return a, b
    u, _ = _unit(a, b)
    lines = shapely.linestrings(np.stack([a, b], axis=1))
    tree = shapely.STRtree(lines)
    sin_min = math.sin(math.radians(min_angle_deg))
    for end, sign in ((a, -1.0), (b, 1.0)):
        w = sign * u  # outward direction at this end
        rays = shapely.linestrings(np.stack([end, end + reach_m * w], axis=1))
        ri, ti = tree.query(rays, predicate="intersects")
        mask = ri != ti
        ri, ti = ri[mask], ti[mask]
        if len(ri) == 0:
            continue
        # Ray E + s w meets target P + r v: solve [w, -v] [s, r] = P - E.
        v = b[ti] - a[ti]
        rhs = a[ti] - end[ri]
        det = w[ri, 0] * (-v[:, 1]) - w[ri, 1] * (-v[:, 0])
        vlen = np.linalg.norm(v, axis=1)
        crossing = np.abs(det) >= sin_min * vlen
        det = np.where(crossing, det, 1.0)
        s = (rhs[:, 0] * (-v[:, 1]) - rhs[:, 1] * (-v[:, 0])) / det
        r = (w[ri, 0] * rhs[:, 1] - w[ri, 1] * rhs[:, 0]) / det
        valid = crossing & (s >= -EPS_M) & (s <= reach_m) & (r >= -1e-9) & (r <= 1 + 1e-9)
        ri, s = ri[valid], s[valid]
        if len(ri) == 0:
            continue
        best = np.full(n, np.inf)
        np.minimum.at(best, ri, s)
        touching = best <= EPS_M
        move = np.isfinite(best) & ~touching
        end[move] = end[move] + best[move, None] * w[move]
    return a, b


# --- outline ------------------------------------------------------------------------------------


def enclosed_share(polygon: Polygon, a: np.ndarray, b: np.ndarray, margin: float) -> float:
    """Share of the segments' length whose midpoints lie within `margin` of `polygon`."""
    if len(a) == 0:
        return 1.0
    mids = (a + b) / 2.0
    _, length = _unit(a, b)
    grown = polygon.buffer(margin)
    inside = shapely.contains_xy(grown, mids[:, 0], mids[:, 1])
    total = float(length.sum())
    return float(length[inside].sum() / total) if total > 0 else 1.0


def _largest(geometry: shapely.Geometry) -> Polygon | None:
    polygons = [g for g in getattr(geometry, "geoms", [geometry]) if isinstance(g, Polygon)]
    polygons = [p for p in polygons if not p.is_empty]
    return max(polygons, key=lambda p: p.area) if polygons else None


def outline_from_walls(
    a: np.ndarray,
    b: np.ndarray,
    *,
    closing_m: float = 1.0,
    enclose_share: float = 0.9,
    margin_m: float = 0.6,
) -> tuple[Polygon | None, str]:
    """The outer boundary of the walls, and how it was found.

    First the faces that the walls enclose (shapely's polygonize of the noded segments), their
    union's outer ring; failing that (an entrance leaves the outer wall open, so the room behind
    it is no face) a morphological closing that bridges gaps up to `2 * closing_m`. A result
    counts only when it encloses `enclose_share` of the walls' length (within `margin_m`). None
    when neither does.
    """
    if len(a) < 3:
        return None, ""
    lines = shapely.linestrings(np.stack([a, b], axis=1))
    closed: Polygon | None = None
    # A morphological closing, round joins (they restore convex corners exactly; mitred offsets
    # of slanted plans leave notches) and square caps (two wall ends facing across a doorway
    # close flat).
    grown = _largest(shapely.unary_union(shapely.buffer(lines, closing_m, cap_style="square")))
    if grown is not None:
        shrunk = _largest(Polygon(grown.exterior).buffer(-closing_m))
        if shrunk is not None:
            # An opening by a centimetre: the closing leaves slivers along wall stubs.
            shrunk = _largest(
                Polygon(shrunk.exterior)
                .buffer(-0.01, join_style="mitre")
                .buffer(0.01, join_style="mitre")
            )
        if shrunk is not None and enclosed_share(shrunk, a, b, margin_m) >= enclose_share:
            closed = Polygon(shrunk.exterior)
    noded = shapely.unary_union(lines)
    faces = shapely.polygonize(shapely.get_parts(noded))
    union = shapely.unary_union(shapely.get_parts(faces)) if not faces.is_empty else None
    best = _largest(union) if union is not None else None
    if best is not None:
        # Exact where the outer wall is closed. An entrance joins the room behind it to the
        # outside, and the faces then miss that room: the closing below does not.
        filled = Polygon(best.exterior)
        if (closed is None or filled.area >= 0.98 * closed.area) and enclosed_share(
            filled, a, b, margin_m
        ) >= enclose_share:
            return filled, "outer boundary of the walls (polygonize)"
    if closed is not None:
        return closed, f"outer boundary of the walls (gaps up to {2 * closing_m:g} m closed)"
    return None, ""


def polygon_points(
    polygon: Polygon, *, tolerance_m: float = 0.005
) -> tuple[tuple[float, float], ...]:
    """A polygon's outer ring as a counter-clockwise tuple of points, simplified within
    `tolerance_m`, without the closing repeat (the scene's polygon shape)."""
    ring = shapely.simplify(polygon, tolerance_m, preserve_topology=True)
    ring = shapely.geometry.polygon.orient(Polygon(ring.exterior), sign=1.0)
    coords = np.asarray(ring.exterior.coords)[:-1]
    # Start at the lowest-left corner (to the millimetre), so the same ring reads the same.
    key = np.round(coords, 3)
    first = int(np.lexsort((key[:, 0], key[:, 1]))[0])
    coords = np.roll(coords, -first, axis=0)
    # Micrometres: below any drawing's precision, and the files read without float noise.
    return tuple((round(float(x), 6) + 0.0, round(float(y), 6) + 0.0) for x, y in coords)
