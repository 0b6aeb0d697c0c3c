"""The issue-18 suite generator (routes, clothes, hard shadows, pairs, mp4) and its yardstick.

The generator's truth is checked against what it renders (axis over the truth point, shadows
away from the light, legs meeting at vertices, mp4 readable), the suite is checked to contain the
hard cases, and one test runs the pipeline on the suite against the issue's targets.
"""

from __future__ import annotations

import math
from dataclasses import replace
from types import SimpleNamespace

import cv2
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vantage.core.video import Calibration, analyze_video
from vantage.core.video.evaluation import (
    SUITE_TARGETS,
    meets_suite_targets,
    score_clip,
    segment_hausdorff,
    summarize_suite,
    walk_spread,
)
from vantage.core.video.synthetic import (
    SUITE_SEEDS,
    RouteVideo,
    RouteWalker,
    make_suite_clip,
    write_video,
)


@pytest.fixture(scope="module")
def suite() -> dict[int, RouteVideo]:
    return {s: make_suite_clip(s) for s in SUITE_SEEDS}


def _alone(v: RouteVideo, i: int) -> RouteVideo:
    return replace(v, routes=[v.routes[i]])


def _frame_with(v: RouteVideo, i: int) -> int:
    r = v.routes[i]
    return int(math.ceil((r.t0_s + 0.4 * r.duration_s) * v.fps))


def _poly_dist(p: np.ndarray, V: np.ndarray) -> float:
    best = math.inf
    for a, b in zip(V[:-1], V[1:], strict=True):
        ab = b - a
        s = np.clip((p - a) @ ab / (ab @ ab), 0, 1)
        best = min(best, float(np.linalg.norm(p - a - s * ab)))
    return best


# ---- truth vs rendering -------------------------------------------------------------------


@pytest.mark.parametrize("seed", [0, 3, 8])
def test_the_rendered_head_sits_on_the_vertical_through_the_truth_position(suite, seed) -> None:
    v = suite[seed]
    for i in range(len(v.routes)):
        one = _alone(v, i)
        k = _frame_with(v, i)
        img = one.render(k, noise=False, shadows=False).astype(int)
        bg = (one.background.astype(np.float32) * one.gain(k / v.fps)).astype(int)
        mask = np.abs(img - bg).sum(axis=2) > 12
        (_, x, y), r = one.truth_positions(k)[0], one.routes[0]
        zk = r.height_m / 1.75
        # Head rows only (no arms): their mean column is the image of the body's axis there.
        top, bot = one.camera.project(np.array([[x, y, 1.63 * zk], [x, y, 1.53 * zk]]))
        rows = np.arange(int(math.ceil(top[1])) + 1, int(bot[1]))
        assert len(rows) >= 2
        errs = []
        for row in rows:
            cols = np.flatnonzero(mask[row])
            f = (row - bot[1]) / (top[1] - bot[1])
            axis_u = bot[0] + f * (top[0] - bot[0])
            errs.append(cols.mean() - axis_u)
        assert abs(float(np.median(errs))) <= 1.0, (seed, i, errs)


@settings(max_examples=40, deadline=None)
@given(
    lengths=st.lists(st.floats(2.5, 5.0), min_size=2, max_size=4),
    turns=st.lists(st.floats(30.0, 180.0), min_size=3, max_size=3),
    signs=st.lists(st.sampled_from([-1.0, 1.0]), min_size=3, max_size=3),
    speed=st.floats(0.9, 1.5),
)
def test_a_route_passes_its_vertices_and_keeps_to_its_legs(lengths, turns, signs, speed) -> None:
    h, pts = 0.3, [np.array([1.0, 2.0])]
    for j, L in enumerate(lengths):
        if j:
            h += math.radians(turns[j - 1] * signs[j - 1])
        pts.append(pts[-1] + L * np.array([math.cos(h), math.sin(h)]))
    V = np.array(pts)
    w = RouteWalker(vertices=tuple(map(tuple, V)), speed_mps=speed)
    tl = w.timeline
    P = np.column_stack([tl["x"], tl["y"]])
    r = w.corner_radius_m
    # Legs meet at the vertices, and the walked path keeps within the corner rounding of them.
    legs = w.legs
    for (_, b), (c, _) in zip(legs[:-1], legs[1:], strict=True):
        assert b == c
    for j, turn in enumerate(w.turns_deg, start=1):
        bound = 0.0 if turn > w.spot_turn_deg else r * (1 / math.cos(math.radians(turn) / 2) - 1)
        assert bound <= 0.15
        assert np.min(np.linalg.norm(P - V[j], axis=1)) <= bound + 0.011  # 2 cm samples
    assert max(_poly_dist(p, V) for p in P[::5]) <= 0.15
    assert np.allclose(P[0], V[0]) and np.allclose(P[-1], V[-1])
    # Away from the corners the path lies on the legs' lines; never faster than walking pace.
    s0 = 0.0
    for a, b in legs:
        a, b = np.asarray(a), np.asarray(b)
        L = float(np.linalg.norm(b - a))
        d = (b - a) / L
        # This leg's samples well away from its corners (rounding shortens each corner < 0.5 m).
        on = P[(tl["s"] > s0 + 0.7) & (tl["s"] < s0 + L - 0.7)]
        assert len(on) > 10
        assert np.allclose((on - a) @ np.array([-d[1], d[0]]), 0.0, atol=1e-9)
        s0 += L
    assert tl["speed"].max() <= speed + 1e-9
    assert np.all(np.diff(tl["t"]) >= 0)


@pytest.mark.parametrize("seed", [1, 4, 9])
def test_shadows_are_hard_and_fall_away_from_the_light(suite, seed) -> None:
    v = suite[seed]
    one = _alone(v, 0)
    k = _frame_with(v, 0)
    lit = one.render(k, noise=False, shadows=False).astype(float)
    dark = one.render(k, noise=False, shadows=True).astype(float)
    ratio = (dark.sum(axis=2) + 1) / (lit.sum(axis=2) + 1)
    shade = ratio < 0.98
    assert shade.sum() > 50
    assert abs(float(np.median(ratio[shade])) - one.shadow_gain) < 0.02
    # A hard edge: few pixels in between lit and shadowed.
    between = (ratio < 0.95) & (ratio > one.shadow_gain + 0.05)
    assert between.sum() < 0.25 * shade.sum()
    vv, uu = np.nonzero(shade)
    H = one.camera.homography
    q = np.column_stack([uu, vv, np.ones(len(uu))]) @ H.T
    centroid = (q[:, :2] / q[:, 2:3]).mean(axis=0)
    (_, x, y) = one.truth_positions(k)[0]
    p, light = np.array([x, y]), np.array(one.light[:2])
    away, cast = p - light, centroid - p
    assert np.linalg.norm(centroid - light) > np.linalg.norm(away)
    cos = float(away @ cast / (np.linalg.norm(away) * np.linalg.norm(cast)))
    assert cos > math.cos(math.radians(25)), (seed, cos)


def test_mp4_round_trip_is_readable_and_close(tmp_path, suite) -> None:
    v = replace(suite[2], n_frames=12)
    path, codec = write_video(v, tmp_path / "clip.mp4")
    assert codec in ("mp4v", "MJPG") and path.exists()
    cap = cv2.VideoCapture(str(path))
    got = []
    while True:
        ok, f = cap.read()
        if not ok:
            break
        got.append(f)
    cap.release()
    assert len(got) == 12
    assert got[0].shape == (v.camera.image_size[1], v.camera.image_size[0], 3)
    err = [np.abs(g.astype(int) - v.frame(k).astype(int)).mean() for k, g in enumerate(got)]
    assert max(err) < 6.0  # lossy, but the same pictures


def test_true_positions_as_detections_give_the_truth_pieces(suite) -> None:
    """The truth is what the frames show: fed the true positions, tracking and piece fitting give
    the truth pieces' ends (route ends cut to the first and last frame a walker is in; before
    that cut they were 6 cm short, median, a frame's walk the camera never saw)."""
    from vantage.core.video.tracking import FloorTracker, TrackerSettings
    from vantage.core.video.walks import pieces_from_tracks

    errs = []
    for seed in (0, 1, 2, 3):
        v = suite[seed]
        trk = FloorTracker(v.fps, TrackerSettings(appearance_weight=0))
        for k in range(v.n_frames):
            z = np.array([[x, y] for _, x, y in v.truth_positions(k)]).reshape(-1, 2)
            trk.step(k, z, np.repeat(1e-4 * np.eye(2)[None], len(z), 0), None)
        pieces = pieces_from_tracks(trk.finish())
        from vantage.core.video.evaluation import match_segments

        m = match_segments(
            [(a, b) for a, b, _ in v.truth_pieces], [(p.start, p.end) for p in pieces]
        )
        assert m.matched_share >= 0.9
        errs += m.endpoint_err_m.tolist()
    assert float(np.median(errs)) < 0.02, np.median(errs)


def test_seeds_are_deterministic_and_differ() -> None:
    a, b, c = make_suite_clip(4), make_suite_clip(4), make_suite_clip(5)
    assert a.truth_pieces == b.truth_pieces and a.light == b.light and a.fps == b.fps
    assert np.array_equal(a.frame(20), b.frame(20))
    assert a.truth_pieces != c.truth_pieces


# ---- the suite holds the hard cases -----------------------------------------------------------


def _positions(v: RouteVideo) -> np.ndarray:
    """(frames, walkers, 2) truth positions, nan where absent."""
    P = np.full((v.n_frames, len(v.routes), 2), np.nan)
    for k in range(v.n_frames):
        for i, x, y in v.truth_positions(k):
            P[k, i] = (x, y)
    return P


def _side_by_side(v: RouteVideo) -> bool:
    P = _positions(v)
    for i in range(len(v.routes)):
        for j in range(i + 1, len(v.routes)):
            d = np.linalg.norm(P[:, i] - P[:, j], axis=1)
            vel = np.gradient(P[:, i], axis=0) * v.fps
            gap = P[:, j] - P[:, i]
            along = np.abs(np.sum(vel * gap, axis=1)) / (np.linalg.norm(vel, axis=1) + 1e-9)
            abreast = (d >= 0.45) & (d <= 0.85) & (along < 0.25)
            if abreast.sum() / v.fps >= 3.0:
                return True
    return False


def _crossing(v: RouteVideo) -> bool:
    P = _positions(v)
    for i in range(len(v.routes)):
        for j in range(i + 1, len(v.routes)):
            for a0, a1 in v.routes[i].legs:
                for b0, b1 in v.routes[j].legs:
                    a0, a1, b0, b1 = map(np.asarray, (a0, a1, b0, b1))
                    da, db = a1 - a0, b1 - b0
                    den = da[0] * db[1] - da[1] * db[0]
                    cos = abs(da @ db) / (np.linalg.norm(da) * np.linalg.norm(db))
                    if abs(den) < 1e-9 or cos > math.cos(math.radians(30)):
                        continue
                    s = ((b0 - a0)[0] * db[1] - (b0 - a0)[1] * db[0]) / den
                    u = ((b0 - a0)[0] * da[1] - (b0 - a0)[1] * da[0]) / den
                    if not (0.1 < s < 0.9 and 0.1 < u < 0.9):
                        continue
                    x = a0 + s * da
                    ti = np.nanargmin(np.linalg.norm(P[:, i] - x, axis=1))
                    tj = np.nanargmin(np.linalg.norm(P[:, j] - x, axis=1))
                    if abs(ti - tj) / v.fps <= 1.0:
                        return True
    return False


def _floor_like(c: tuple[int, int, int]) -> bool:
    hsv = cv2.cvtColor(np.uint8([[c]]), cv2.COLOR_BGR2HSV)[0, 0]
    return int(hsv[1]) < 45 and 60 <= int(hsv[2]) <= 175


def test_the_suite_holds_turns_grey_clothes_side_by_side_and_crossing(suite) -> None:
    assert len(suite) >= 10
    reversals = grey = pairs = crossings = 0
    for seed, v in suite.items():
        assert v.camera.image_size == (768, 576) and 7 <= v.fps <= 12
        assert v.n_frames / v.fps <= 25.0
        assert 2.5 <= v.camera.position[2] <= 7.0
        for r in v.routes:
            assert 2 <= len(r.legs) <= 4
            assert min(math.dist(a, b) for a, b in r.legs) >= 2.5
            assert all(30.0 - 1e-6 <= t <= 180.0 for t in r.turns_deg)
        turns = [t for r in v.routes for t in r.turns_deg]
        reversals += any(t >= 150 for t in turns)
        grey_here = any(
            _floor_like(c) for r in v.routes for c in (r.clothing.top, r.clothing.trousers)
        )
        grey += grey_here
        sbs, cx = _side_by_side(v), _crossing(v)
        pairs += sbs
        crossings += cx
        assert grey_here and (sbs or cx), seed  # every clip: grey clothes and a pair
    n = len(suite)
    assert reversals >= n // 2 and grey == n and pairs >= n // 2 and crossings >= n // 2


# ---- the yardstick ------------------------------------------------------------------------


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-5, 5), min_size=8, max_size=8))
def test_segment_hausdorff_is_the_sampled_one(c) -> None:
    s1, s2 = ((c[0], c[1]), (c[2], c[3])), ((c[4], c[5]), (c[6], c[7]))
    t = np.linspace(0, 1, 801)[:, None]
    A = np.asarray(s1[0]) + t * (np.asarray(s1[1]) - s1[0])
    B = np.asarray(s2[0]) + t * (np.asarray(s2[1]) - s2[0])
    D = np.linalg.norm(A[:, None] - B[None], axis=2)
    sampled = max(D.min(axis=1).max(), D.min(axis=0).max())
    h = segment_hausdorff(s1, s2)
    step = max(math.dist(*s1), math.dist(*s2)) / 800
    assert sampled - step - 1e-9 <= h <= sampled + 1e-9
    assert h == pytest.approx(segment_hausdorff(s2, (s1[1], s1[0])), abs=1e-12)


def test_score_clip_counts_found_pieces_errors_and_spreads() -> None:
    truth = [((0.0, 0.0), (4.0, 0.0), 0), ((4.0, 0.0), (4.0, 3.0), 0), ((9.0, 9.0), (12.0, 9.0), 1)]
    piece = lambda a, b: SimpleNamespace(start=a, end=b)  # noqa: E731
    pieces = [piece((0.0, 0.1), (4.0, 0.1)), piece((4.0, 0.0), (4.0, 3.0)),
              piece((0.0, 0.5), (4.0, 0.5))]  # fmt: skip
    walks = [SimpleNamespace(extra={}), SimpleNamespace(extra={})]
    an = SimpleNamespace(
        pieces=pieces, walks=walks, walk_pieces=[[0, 2], [1]], frames_per_second=123.0
    )
    sc = score_clip(truth, an)
    assert (sc.truth, sc.found) == (3, 2)
    assert sorted(np.round(sc.endpoint_err_m, 9)) == [0.0, 0.1]
    assert sc.spreads_m.tolist() == pytest.approx([0.4])
    s = summarize_suite([sc, sc])
    assert s["found_share"] == pytest.approx(2 / 3)
    assert s["worst_spread_m"] == pytest.approx(0.4) and s["merged_over_spread"] == 2
    assert meets_suite_targets(s) == {
        "found_share": False,
        "median_endpoint_err_m": True,
        "median_angle_err_deg": True,
        "worst_spread_m": False,
    }
    assert walk_spread([((0, 0), (1, 0))]) == 0.0


# What the pipeline reaches on the suite today (docs/video.md "Issue 18"), with a margin for the
# noise between machines: issue 18's targets are 95 %, 0.10 m and 1 deg, NOT met yet (seeds 0-9
# reach 88.8 %, 0.170 m, 1.02 deg; the per-frame foot point is 8-18 cm off, a few cm of it the
# gait beyond the two-shoe footprint: the lowest row is the foot nearest the camera, not the
# body's axis). The merge target (no merged walk wider than 0.3 m) is met and asserted as such.
REACHED = {"found_share": 0.82, "median_endpoint_err_m": 0.20, "median_angle_err_deg": 1.4}


def test_suite_levels_and_the_merge_target(tmp_path, suite) -> None:
    """Seeds 0-9 (true homography, mp4): no merged walk spread over 0.3 m (issue 18's target),
    and found share / endpoint / angle no worse than reached so far (`REACHED`)."""
    seeds = list(SUITE_SEEDS)[:10]
    scores = []
    for seed in seeds:
        v = suite[seed]
        path, _ = write_video(v, tmp_path / f"s{seed}.mp4")
        res = analyze_video(path, Calibration(homography=v.camera.homography), fps=v.fps)
        scores.append(score_clip(v.truth_pieces, res))
    s = summarize_suite(scores)
    ok = meets_suite_targets(s)
    shown = {k: (round(s[k], 4), SUITE_TARGETS[k]) for k in ok}
    assert ok["worst_spread_m"] and s["merged_over_spread"] == 0, shown
    assert s["found_share"] >= REACHED["found_share"], shown
    assert s["median_endpoint_err_m"] <= REACHED["median_endpoint_err_m"], shown
    assert s["median_angle_err_deg"] <= REACHED["median_angle_err_deg"], shown
