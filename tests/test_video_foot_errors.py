"""`evaluation.foot_point_errors`: the per-frame figure of the suite bench (issue 18)."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from vantage.core.video.evaluation import foot_point_errors
from vantage.core.video.tracks import Track

FPS = 10.0


def _walker(k: int, person: int) -> tuple[float, float]:
    return (0.1 * k + 2.0 * person, 3.0 + person)


def _truth(n_frames: int, people: int):
    return lambda k: [(p, *_walker(k, p)) for p in range(people)] if k < n_frames else []


def _track(person: int, frames: range, offset: tuple[float, float]) -> Track:
    rows = np.array([(k / FPS, *np.add(_walker(k, person), offset)) for k in frames])
    return Track(id=str(person), points=rows, measured=rows)


def test_offsets_towards_the_camera_and_misses_are_counted():
    # Camera at the origin. Person 0 is measured 0.1 m straight towards it every frame; person 1
    # 0.2 m across, and is not measured in the last 5 of 20 frames.
    n = 20
    tracks = []
    for person, shift in ((0, -0.1), (1, 0.2)):
        rows = []
        for k in range(n if person == 0 else n - 5):
            x, y = _walker(k, person)
            r = np.array([x, y]) / math.hypot(x, y)
            d = shift * r if person == 0 else shift * np.array([-r[1], r[0]])
            rows.append((k / FPS, x + d[0], y + d[1]))
        rows_a = np.array(rows)
        tracks.append(Track(id=str(person), points=rows_a, measured=rows_a))
    f = foot_point_errors(_truth(n, 2), tracks, n, FPS, (0.0, 0.0))
    assert f.truth == 40 and f.missed == 5
    assert math.isclose(f.missed_share, 5 / 40)
    assert len(f.error_m) == 35
    np.testing.assert_allclose(np.sort(f.error_m), [0.1] * 20 + [0.2] * 15, atol=1e-9)
    # 0.1 m nearer the camera for person 0, nothing radial for person 1.
    np.testing.assert_allclose(np.sort(f.towards_camera_m), [0.0] * 15 + [0.1] * 20, atol=1e-9)


def test_points_beyond_the_gate_are_missed_not_matched():
    n = 10
    tracks = [_track(0, range(n), (1.5, 0.0))]
    f = foot_point_errors(_truth(n, 1), tracks, n, FPS, (0.0, 0.0), gate_m=1.0)
    assert f.missed == n and len(f.error_m) == 0 and math.isnan(f.median_error_m)


def test_measured_points_are_used_not_the_smoothed_ones():
    n = 10
    good = np.array([(k / FPS, *_walker(k, 0)) for k in range(n)])
    smoothed = good.copy()
    smoothed[:, 1] += 0.5
    tracks = [Track(id="0", points=smoothed, measured=good)]
    f = foot_point_errors(_truth(n, 1), tracks, n, FPS, (0.0, 0.0))
    assert f.median_error_m < 1e-12


@settings(max_examples=40, deadline=None)
@given(
    st.floats(-0.6, 0.6), st.floats(-0.6, 0.6), st.floats(-20, 20), st.floats(-20, 20),
)  # fmt: skip
def test_a_constant_offset_is_its_length_and_its_radial_part(ox, oy, cx, cy):
    n = 8
    # A camera exactly on a true position has no direction towards it (the code counts 0).
    assume(all(math.dist((cx, cy), _walker(k, p)) > 1e-6 for k in range(n) for p in range(2)))
    tracks = [_track(p, range(n), (ox, oy)) for p in range(2)]
    f = foot_point_errors(_truth(n, 2), tracks, n, FPS, (cx, cy))
    assert f.missed == 0 and len(f.error_m) == 2 * n
    np.testing.assert_allclose(f.error_m, math.hypot(ox, oy), atol=1e-9)
    want = []
    for k in range(n):
        for p in range(2):
            x, y = _walker(k, p)
            r = np.array([cx - x, cy - y])
            want.append(float(np.array([ox, oy]) @ r / np.linalg.norm(r)))
    np.testing.assert_allclose(np.sort(f.towards_camera_m), np.sort(want), atol=1e-9)
