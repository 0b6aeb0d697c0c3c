"""Tracks -> straight pieces -> merged, weighted walks."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vantage.core.video import walks as walks_module
from vantage.core.video.tracks import Track
from vantage.core.video.walks import (
    Piece,
    _rejoin_straight,
    fit_piece,
    merge_groups,
    merge_pieces,
    pieces_from_tracks,
    segment_distances,
    segment_track,
    split_points,
    walks_from_tracks,
)


def _track(xy: np.ndarray, tid: str = "a", dt: float = 0.1) -> Track:
    return Track(id=tid, points=np.column_stack([np.arange(len(xy)) * dt, xy]))


def _line(a, b, n: int) -> np.ndarray:
    return np.linspace(a, b, n)


def test_l_shape_splits_at_the_corner() -> None:
    xy = np.vstack([_line((0, 0), (5, 0), 51), _line((5, 0), (5, 4), 41)[1:]])
    assert split_points(xy, 0.3) == [(0, 50), (50, 90)]


def test_out_and_back_splits_at_the_reversal() -> None:
    xy = np.vstack([_line((0, 0), (6, 0), 61), _line((6, 0), (1, 0), 51)[1:]])
    pieces = pieces_from_tracks([_track(xy)])
    assert len(pieces) == 2
    assert np.allclose(pieces[0].end, (6, 0), atol=1e-9)
    assert pieces[1].direction[0] < -0.99  # the way back is walked towards -x


def test_vertical_walk_fit_is_total_least_squares() -> None:
    rng = np.random.default_rng(0)
    y = np.linspace(1, 7, 60)
    xy = np.column_stack([3 + rng.normal(0, 0.03, 60), y])
    p = fit_piece(np.column_stack([np.arange(60.0), xy]))
    # y-on-x regression would give a nearly horizontal line here.
    assert abs(p.start[0] - 3) < 0.05 and abs(p.end[0] - 3) < 0.05
    assert abs(p.start[1] - 1) < 0.05 and abs(p.end[1] - 7) < 0.05
    assert math.degrees(math.acos(abs(p.direction[1]))) < 1.5


def test_short_pieces_are_dropped() -> None:
    xy = _line((0, 0), (1.5, 0), 20)
    assert pieces_from_tracks([_track(xy)], min_length_m=2.0) == []
    assert len(pieces_from_tracks([_track(xy)], min_length_m=1.0)) == 1


def test_near_duplicates_merge_with_weight() -> None:
    rng = np.random.default_rng(2)
    tracks = []
    for k in range(3):
        a, b = (
            np.array([0.0, 2.0]) + rng.normal(0, 0.04, 2),
            np.array([6.0, 2.5]) + rng.normal(0, 0.04, 2),
        )
        if k == 1:
            a, b = b, a  # walked the other way: same walk for placement purposes
        tracks.append(_track(_line(a, b, 40), f"p{k}"))
    tracks.append(_track(_line((2, -3), (2, 3), 40), "cross"))
    tracks.append(_track(_line((1, 2.2), (3.5, 2.3), 20), "short"))  # same line, much shorter
    walks = walks_from_tracks(tracks)
    by_weight = sorted(walks, key=lambda w: -w.weight)
    assert [w.weight for w in by_weight] == [3.0, 1.0, 1.0]
    w = by_weight[0]
    assert set(w.extra["tracks"]) == {"p0", "p1", "p2"}
    assert abs(w.length - math.dist((0, 2), (6, 2.5))) < 0.3
    c = np.array(w.centre)
    assert np.linalg.norm(c - (3, 2.25)) < 0.15
    assert all(x.source == "video" for x in walks)
    unmerged = walks_from_tracks(tracks, merge=False)
    assert len(unmerged) == 5


def test_merge_rejects_crossing_lines() -> None:
    p1 = fit_piece(np.column_stack([np.arange(30.0), _line((0, 0), (4, 0), 30)]), "a")
    p2 = fit_piece(np.column_stack([np.arange(30.0), _line((2, -2), (2, 2), 30)]), "b")
    assert len(merge_pieces([p1, p2])) == 2  # same centre, perpendicular


def _piece(a, b, tid: str = "p") -> Piece:
    return Piece(tid, (float(a[0]), float(a[1])), (float(b[0]), float(b[1])), 2, 0.0, 1.0, 0.0)


def _sampled_hausdorff(p: Piece, q: Piece, n: int = 201) -> float:
    """Brute force: dense points on each segment, nearest dense point on the other."""
    s = np.linspace(0, 1, n)[:, None]
    P = np.asarray(p.start) + s * (np.asarray(p.end) - np.asarray(p.start))
    Q = np.asarray(q.start) + s * (np.asarray(q.end) - np.asarray(q.start))
    d = np.linalg.norm(P[:, None] - Q[None], axis=2)
    return float(max(d.min(axis=1).max(), d.min(axis=0).max()))


def test_pieces_fanning_out_do_not_chain_into_one_walk() -> None:
    # Seven 6 m pieces about one centre, 6 degrees apart: neighbours are 0.31 m apart at the
    # ends, the fan's outer pair 1.9 m. A running mean absorbed them all into one walk.
    pieces = []
    for k in range(7):
        a = math.radians(6 * k)
        d = np.array([math.cos(a), math.sin(a)]) * 3
        pieces.append(_piece(-d, d, f"p{k}"))
    for g in merge_groups(pieces, max_spread_m=0.3):
        for i in g:
            for j in g:
                assert _sampled_hausdorff(pieces[i], pieces[j]) <= 0.3 + 6 / 200 / 2


def test_side_by_side_routes_stay_apart_and_one_route_both_ways_merges() -> None:
    there = _piece((0, 0), (6, 0), "a")
    back = _piece((6, 0.05), (0, 0.05), "b")  # the same route walked the other way
    beside = _piece((0, 0.6), (6, 0.6), "c")  # someone walking beside, 0.6 m off
    groups = merge_groups([there, back, beside])
    assert sorted(map(sorted, groups)) == [[0, 1], [2]]
    w = merge_pieces([there, back, beside])
    assert sorted(x.weight for x in w) == [1.0, 2.0]
    two = next(x for x in w if x.weight == 2.0)
    assert two.extra["spread_m"] == pytest.approx(0.05, abs=1e-3)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(*[st.floats(-5, 5)] * 4), min_size=1, max_size=12))
def test_segment_distances_are_the_hausdorff_distance(ends) -> None:
    pieces = [_piece((x0, y0), (x1, y1)) for x0, y0, x1, y1 in ends]
    D = segment_distances(pieces)
    for i, p in enumerate(pieces):
        for j, q in enumerate(pieces):
            # Dense sampling lands within half a sample step of the true value.
            step = max(p.length, q.length) / 200
            assert abs(D[i, j] - _sampled_hausdorff(p, q)) <= step / 2 + 1e-9


@settings(max_examples=25, deadline=None)
@given(
    st.lists(st.tuples(*[st.floats(-3, 3)] * 4), min_size=1, max_size=15),
    st.floats(0.05, 1.0),
)
def test_no_group_is_wider_than_the_spread(ends, spread) -> None:
    pieces = [_piece((x0, y0), (x1, y1)) for x0, y0, x1, y1 in ends]
    groups = merge_groups(pieces, max_spread_m=spread)
    assert sorted(i for g in groups for i in g) == list(range(len(pieces)))
    for g in groups:
        for i in g:
            for j in g:
                p, q = pieces[i], pieces[j]
                slack = max(p.length, q.length) / 200 / 2  # the sampling's own error
                assert _sampled_hausdorff(p, q) <= spread + slack + 1e-9


def test_segment_track_puts_the_break_at_a_noisy_corner() -> None:
    from vantage.core.video.walks import segment_track

    xy = np.vstack([_line((0, 0), (6, 0), 43), _line((6, 0), (6, 5), 36)[1:]])
    for seed in range(3):
        noisy = xy + np.random.default_rng(seed).normal(0, 0.05, xy.shape)
        pts = np.column_stack([np.arange(len(xy)) / 7.0, noisy])
        segs = segment_track(pts)
        assert len(segs) == 2, segs
        assert np.linalg.norm(xy[segs[0][1]] - (6, 0)) <= 0.4


def test_segment_track_still_splits_out_and_back() -> None:
    from vantage.core.video.walks import segment_track

    xy = np.vstack([_line((0, 0), (6, 0), 61), _line((6, 0), (1, 0), 51)[1:]])
    segs = segment_track(np.column_stack([np.arange(len(xy)) * 0.1, xy]))
    assert len(segs) == 2 and segs[0][1] == 60


def _walk_route(verts, speed: float, fps: float) -> np.ndarray:
    """Positions at `fps` along a polyline at a constant `speed` (no slowing at turns)."""
    out = []
    for a, b in zip(verts[:-1], verts[1:], strict=True):
        a, b = np.asarray(a, float), np.asarray(b, float)
        L = float(np.linalg.norm(b - a))
        out.extend(a + (b - a) * s / L for s in np.arange(0.0, L, speed / fps))
    out.append(np.asarray(verts[-1], float))
    return np.array(out)


@pytest.mark.parametrize("turn_deg", [90.0, 135.0, 171.0])
def test_tracked_turns_keep_their_corner(turn_deg: float) -> None:
    """Noisy foot points through the tracker: the cut and the fit use the measurements, so the
    constant-velocity smoother's rounded corner does not move the walk's end (it did: 11-13 cm
    at 135-171 deg at walking speed; now 2-5 cm)."""
    from vantage.core.video.tracking import FloorTracker

    errs = []
    for seed in range(12):
        rng = np.random.default_rng(seed)
        a = rng.uniform(0, 2 * math.pi)
        b = a + math.radians(turn_deg) * rng.choice([-1, 1])
        v0 = np.zeros(2)
        v1 = v0 + rng.uniform(3, 6) * np.array([math.cos(a), math.sin(a)])
        v2 = v1 + rng.uniform(3, 6) * np.array([math.cos(b), math.sin(b)])
        trk = FloorTracker(7.0)
        for k, p in enumerate(_walk_route([v0, v1, v2], 1.3, 7.0)):
            trk.step(k, (p + rng.normal(0, 0.05, 2))[None], (0.05**2 * np.eye(2))[None])
        pieces = pieces_from_tracks(trk.finish())
        assert len(pieces) == 2, (seed, pieces)
        errs.append(max(np.linalg.norm(np.asarray(pieces[0].end) - v1),
                        np.linalg.norm(np.asarray(pieces[1].start) - v1)))  # fmt: skip
    assert float(np.median(errs)) <= 0.07, errs


# --- a cut in the middle of a straight walk is undone (walks._rejoin_straight) -----------------


def _kinked(kink_deg: float, n_each: int = 21, leg_m: float = 1.45) -> np.ndarray:
    """(t, x, y) rows: two legs of `leg_m` sharing point n_each - 1, the second turned by
    `kink_deg`, 10 samples a second."""
    a = math.radians(kink_deg)
    first = _line((0.0, 0.0), (leg_m, 0.0), n_each)
    second = first[-1] + _line((0.0, 0.0), (leg_m * math.cos(a), leg_m * math.sin(a)), n_each)
    xy = np.vstack([first, second[1:]])
    return np.column_stack([np.arange(len(xy)) * 0.1, xy])


@pytest.mark.parametrize("kink_deg", [0.0, 2.0, 4.0, 8.0])
def test_two_halves_of_a_straight_walk_become_one(kink_deg):
    # Both halves are under the 2 m minimum: kept apart, the 2.9 m walk would be lost.
    pts = _kinked(kink_deg)
    assert _rejoin_straight(pts, [(0, 20), (20, 40)], 0.3) == [(0, 40)]
    (piece,) = pieces_from_tracks([Track("a", pts)])
    assert piece.length == pytest.approx(2.9, abs=0.02)


def test_segment_track_joins_what_its_optimal_split_cut(monkeypatch):
    # A penalty this small makes the optimal split cut at a 3 degree kink; the rejoin in
    # segment_track undoes it. Without the rejoin the two 1.45 m halves stay apart.
    pts = _kinked(3.0)
    assert segment_track(pts, split_penalty=1e-6) == [(0, 40)]
    monkeypatch.setattr(walks_module, "REJOIN_MAX_DEG", -1.0)
    assert len(segment_track(pts, split_penalty=1e-6)) >= 2


@pytest.mark.parametrize("kink_deg", [15.0, 30.0, 90.0, 180.0])
def test_a_real_turn_is_not_rejoined(kink_deg):
    pts = _kinked(kink_deg)
    assert _rejoin_straight(pts, [(0, 20), (20, 40)], 0.3) == [(0, 20), (20, 40)]


def test_a_gentle_bend_is_rejoined_only_while_it_stays_straight():
    # 8 degrees over 2 x 1.45 m bows 0.05 m from the joined line; over 2 x 6 m, 0.21 m: more
    # than half the 0.3 m tolerance, so the long walk keeps its turn.
    assert _rejoin_straight(_kinked(8.0), [(0, 20), (20, 40)], 0.3) == [(0, 40)]
    long = _kinked(8.0, n_each=61, leg_m=6.0)
    assert _rejoin_straight(long, [(0, 60), (60, 120)], 0.3) == [(0, 60), (60, 120)]


def test_pieces_that_do_not_share_a_point_stay_apart():
    pts = _kinked(0.0)
    assert _rejoin_straight(pts, [(0, 18), (22, 40)], 0.3) == [(0, 18), (22, 40)]


def test_three_collinear_pieces_become_one():
    pts = _kinked(0.0, n_each=31)
    assert _rejoin_straight(pts, [(0, 20), (20, 40), (40, 60)], 0.3) == [(0, 60)]
