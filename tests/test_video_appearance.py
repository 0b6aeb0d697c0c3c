"""Appearance (colour histograms) and identities through crossings: extractor, cost, gap merging."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import linear_sum_assignment

from vantage.core.video import Calibration, FloorTracker, TrackerSettings, analyze_frames
from vantage.core.video.appearance import DIM, AppearanceExtractor, Appearances, hellinger
from vantage.core.video.synthetic import BOX_FOOT_RADIUS_M, Walker, make_synthetic_video

RED, BLUE = (40, 40, 170), (160, 90, 30)  # BGR


def _scene(colours: list[tuple[int, int, int]], size: tuple[int, int] = (320, 240)) -> np.ndarray:
    """A grey noisy floor with one 40 x 100 px upright box of each colour, side by side."""
    rng = np.random.default_rng(1)
    img = np.full((size[1], size[0], 3), 120.0) + rng.normal(0, 3, (size[1], size[0], 3))
    for k, c in enumerate(colours):
        img[60:160, 20 + 60 * k : 60 + 60 * k] = c
    return np.clip(img, 0, 255).astype(np.uint8)


def _boxes(n: int) -> np.ndarray:
    return np.array([[20 + 60 * k, 60, 40, 100] for k in range(n)], float)


def test_same_colour_close_different_colour_far() -> None:
    img = _scene([RED, RED, BLUE])
    a = AppearanceExtractor()(img, _boxes(3))
    assert a.features.shape == (3, DIM) and a.valid.all() and a.isolated.all()
    d = hellinger(a.features, a.features)
    assert d[0, 1] < 0.1  # same clothes, different noise
    assert d[0, 2] > 0.5 and d[1, 2] > 0.5
    np.testing.assert_allclose(np.diag(d), 0.0, atol=1e-6)


def test_grey_frames_and_tiny_boxes() -> None:
    img = _scene([(60, 60, 60), (200, 200, 200)])
    grey = img[:, :, 0].copy()
    a = AppearanceExtractor()(grey, _boxes(2))
    assert a.valid.all()
    assert hellinger(a.features[:1], a.features[1:])[0, 0] > 0.5  # lightness alone tells
    tiny = AppearanceExtractor()(img, np.array([[30, 70, 4, 8], [0, 0, 0, 0.0]]))
    assert not tiny.valid.any()
    assert np.all(tiny.features == 0)


def test_overlapping_boxes_are_not_isolated() -> None:
    boxes = np.array([[20, 60, 40, 100], [50, 70, 40, 100], [200, 60, 40, 100]], float)
    a = AppearanceExtractor()(_scene([RED]), boxes)
    assert a.isolated.tolist() == [False, False, True]


@settings(max_examples=30, deadline=None)
@given(
    st.lists(
        st.tuples(st.floats(-20, 300), st.floats(-20, 220), st.floats(10, 80), st.floats(30, 150)),
        min_size=1,
        max_size=5,
    ),
    st.integers(0, 2**31 - 1),
)
def test_features_are_unit_and_distances_bounded(boxes, seed) -> None:
    """Any boxes (partly outside the image too): valid features have unit norm, H in [0, 1]."""
    rng = np.random.default_rng(seed)
    img = rng.integers(0, 256, (240, 320, 3), dtype=np.uint8)
    a = AppearanceExtractor()(img, np.array(boxes))
    f = a.features[a.valid]
    np.testing.assert_allclose(np.einsum("ij,ij->i", f, f), 1.0, atol=1e-9)
    d = hellinger(a.features, a.features)
    assert np.all((d >= 0) & (d <= 1))
    np.testing.assert_allclose(d, d.T, atol=1e-12)


def _feature(colour: tuple[int, int, int]) -> np.ndarray:
    return AppearanceExtractor()(_scene([colour]), _boxes(1)).features[0]


def _run(tracker: FloorTracker, frames: list[tuple[np.ndarray, Appearances | None]]) -> list:
    R = np.tile(np.eye(2) * 0.05**2, (2, 1, 1))
    for k, (z, looks) in enumerate(frames):
        tracker.step(k, z, R[: len(z)], looks)
    return tracker.finish()


def test_unavailable_appearance_leaves_the_kinematic_assignment() -> None:
    """All looks invalid: the same tracks as with no looks at all (the term is 0, not a bias)."""
    rng = np.random.default_rng(0)
    frames = []
    for k in range(30):
        z = np.array([[0.1 * k, 0.0], [3.0 - 0.1 * k, 0.4]]) + rng.normal(0, 0.03, (2, 2))
        frames.append(z)
    none = _run(FloorTracker(10.0), [(z, None) for z in frames])
    invalid = _run(FloorTracker(10.0), [(z, Appearances.empty(2)) for z in frames])
    assert len(none) == len(invalid) == 2
    for a, b in zip(none, invalid, strict=True):
        np.testing.assert_array_equal(a.points, b.points)


@pytest.mark.parametrize("same", [True, False])
def test_gap_merge_joins_only_alike_looks(same: bool) -> None:
    """A walker lost for 1.5 s (the live track ends) and found on the predicted line: joined
    offline only if dressed alike."""
    red, blue = _feature(RED), _feature(BLUE)
    frames: list[tuple[np.ndarray, Appearances | None]] = []
    for k in range(50):
        if 15 <= k < 30:
            frames.append((np.zeros((0, 2)), Appearances.empty()))
            continue
        f = red if (k < 15 or same) else blue
        look = Appearances(f[None], np.array([True]), np.array([True]))
        frames.append((np.array([[0.12 * k, 1.0]]), look))
    tracks = _run(FloorTracker(10.0), frames)
    assert len(tracks) == (1 if same else 2)


def _identities(v, res, gate: float = 1.0) -> tuple[int, list[float], list[str]]:
    """MOT-style: per frame, walkers <-> tracks by the Hungarian method (gate `gate` m).

    Returns (ID switches, each walker's share of its visible frames on its main track, the main
    tracks' ids).
    """
    last: dict[int, str] = {}
    seen: dict[int, list[str]] = {i: [] for i in range(len(v.walkers))}
    visible = dict.fromkeys(range(len(v.walkers)), 0)
    switches = 0
    for k in range(v.n_frames):
        wp = [(i, w.position(k / v.fps)) for i, w in enumerate(v.walkers)]
        wp = [(i, p) for i, p in wp if p is not None]
        for i, _ in wp:
            visible[i] += 1
        tp = [(t.id, t.points[t.frames == k][0, 1:]) for t in res.tracks if (t.frames == k).any()]
        if not wp or not tp:
            continue
        D = np.array([[np.hypot(*(p - q)) for _, q in tp] for _, p in wp])
        for r, c in zip(*linear_sum_assignment(np.where(gate >= D, D, 1e6)), strict=True):
            if D[r, c] <= gate:
                i, tid = wp[r][0], tp[c][0]
                switches += i in last and last[i] != tid
                last[i] = tid
                seen[i].append(tid)
    main = [max(set(s), key=s.count) if s else "" for s in seen.values()]
    share = [s.count(m) / max(1, visible[i]) for (i, s), m in zip(seen.items(), main, strict=True)]
    return switches, share, main


CROSSING = [
    Walker((0.5, 2.5), (6.5, 7.5), 1.3, 0.5, RED),
    Walker((0.5, 7.5), (6.5, 2.5), 1.3, 0.5, BLUE),
]
SIDE_BY_SIDE = [
    Walker((2.0, 1.5), (2.0, 8.0), 1.2, 0.5, (40, 140, 40)),
    Walker((2.7, 1.5), (2.7, 8.0), 1.2, 0.5, (60, 40, 150)),
]


@pytest.fixture(scope="module")
def crossing():
    v = make_synthetic_video(seed=0, walkers=CROSSING)
    return v, list(v.frames())


def _analyse(v, frames, weight: float, **detector):
    cal = Calibration(homography=v.camera.homography)
    return analyze_frames(
        frames,
        cal,
        fps=v.fps,
        tracker=TrackerSettings(appearance_weight=weight),
        detector_options={"foot_offset_m": BOX_FOOT_RADIUS_M, **detector},
    )


def test_crossing_keeps_identities_with_appearance(crossing) -> None:
    """An X: two differently dressed walkers cross at the same point at the same time."""
    v, frames = crossing
    switches, share, main = _identities(v, _analyse(v, frames, 10.0))
    assert len(set(main)) == 2, main  # each true walk has its own track ...
    assert min(share) >= 0.9, share  # ... which follows it from start to end
    assert switches == 0


def test_crossing_swaps_without_appearance(crossing) -> None:
    """Where the two are one blob at the crossing, kinematics alone swap them and appearance
    keeps them (so the test above can fail). The two-heads split (`detection._head_valley`) now
    keeps them apart here even without appearance: switched off to make the blob one again."""
    v, frames = crossing
    on = _identities(v, _analyse(v, frames, 10.0, two_heads=False))
    off = _identities(v, _analyse(v, frames, 0.0, two_heads=False))
    assert min(off[1]) < 0.7, off
    assert off[0] > on[0] and min(off[1]) < min(on[1])
    assert on[0] == 0 and min(on[1]) >= 0.9, on
    # With the split, kinematics alone keep the identities through this X too.
    split = _identities(v, _analyse(v, frames, 0.0))
    assert split[0] == 0 and min(split[1]) >= 0.9, split


def test_side_by_side_one_track_each() -> None:
    """Two walkers 0.7 m apart, side by side, in step: one whole track each."""
    v = make_synthetic_video(seed=1, walkers=SIDE_BY_SIDE)
    switches, share, main = _identities(v, _analyse(v, list(v.frames()), 10.0))
    assert len(set(main)) == 2 and min(share) >= 0.9 and switches == 0, (switches, share, main)
