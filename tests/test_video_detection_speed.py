"""The detector's fast helpers agree with the plain forms they replace (speed only, issue 18)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from vantage.core.video import Calibration
from vantage.core.video.detection import PersonDetector, _extent, _median_u8
from vantage.core.video.foot_model import run_bottom
from vantage.core.video.synthetic import SyntheticCamera

CAM = SyntheticCamera.looking_at(
    position=(-1.5, -3.0, 3.5), target=(3.5, 4.0, 0.0), image_size=(640, 480), hfov_deg=70.0
)
CAL = Calibration(homography=CAM.homography)


def _run_bottom_plain(rows_ok: np.ndarray, start: int, max_gap: int) -> int | None:
    """Row by row: the first True row >= start, then on while gaps are <= max_gap rows."""
    first = next((i for i in range(max(start, 0), len(rows_ok)) if rows_ok[i]), None)
    if first is None:
        return None
    last = first
    for i in range(first + 1, len(rows_ok)):
        if rows_ok[i]:
            if i - last - 1 > max_gap:
                break
            last = i
    return last


@settings(max_examples=200, deadline=None)
@given(
    rows=hnp.arrays(bool, st.integers(0, 60)),
    start=st.integers(-3, 70),
    max_gap=st.integers(0, 4),
)
def test_run_bottom_matches_the_row_by_row_rule(rows: np.ndarray, start: int, max_gap: int) -> None:
    assert run_bottom(rows, start, max_gap) == _run_bottom_plain(rows, start, max_gap)


@settings(max_examples=200, deadline=None)
@given(a=hnp.arrays(np.uint8, hnp.array_shapes(min_dims=1, max_dims=3, max_side=12)))
def test_histogram_median_is_numpy_median(a: np.ndarray) -> None:
    assert _median_u8(a) == float(np.median(a))


@settings(max_examples=200, deadline=None)
@given(m=hnp.arrays(bool, hnp.array_shapes(min_dims=2, max_dims=2, min_side=0, max_side=20)))
def test_extent_is_the_true_pixels_bounding_box(m: np.ndarray) -> None:
    rows, cols = np.flatnonzero(m.any(axis=1)), np.flatnonzero(m.any(axis=0))
    want = (
        (int(cols[0]), int(rows[0]), int(cols[-1] - cols[0] + 1), int(rows[-1] - rows[0] + 1))
        if len(rows)
        else (0, 0, 0, 0)
    )
    assert _extent(m) == want
    assert _extent(m[:, ::2]) == _extent(np.ascontiguousarray(m[:, ::2]))  # views too


@settings(max_examples=100, deadline=None)
@given(u=st.floats(0.0, 320.0), v=st.floats(0.0, 240.0))
def test_plain_float_lean_matches_the_numpy_projection(u: float, v: float) -> None:
    det = PersonDetector(CAL, CAM.image_size, working_width=320)
    fast = det._lean(u, v)
    det._lean_coeffs = None  # the numpy path: floor point, then two projected points
    plain = det._lean(u, v)
    assert abs(fast - plain) <= 1e-9 * max(1.0, abs(plain))


@settings(max_examples=30, deadline=None)
@given(st.integers(1, 30), st.integers(0, 2**31 - 1))
def test_pixel_median_is_numpys(count: int, seed: int) -> None:
    from vantage.core.video.pipeline import _pixel_median

    rng = np.random.default_rng(seed)
    frames = [rng.integers(0, 256, (6, 5, 3), dtype=np.uint8) for _ in range(count)]
    want = np.median(np.stack(frames), axis=0).astype(np.uint8)
    assert np.array_equal(_pixel_median(frames), want)


def test_median_background_reads_the_same_frames_through_or_by_seeking(tmp_path, monkeypatch):
    import cv2

    from vantage.core.video import pipeline

    path = str(tmp_path / "clip.avi")
    wr = cv2.VideoWriter(path, cv2.VideoWriter_fourcc(*"MJPG"), 10.0, (64, 48))
    rng = np.random.default_rng(3)
    for k in range(60):
        f = np.full((48, 64, 3), 100, np.uint8)
        f[:, k % 64] = rng.integers(0, 256, 3)  # a moving stripe over a still scene
        wr.write(f)
    wr.release()
    through = pipeline.median_background(path)
    monkeypatch.setattr(pipeline, "SEQUENTIAL_SAMPLE_FRAMES", 0)  # force the seeks
    seeking = pipeline.median_background(path)
    assert through is not None and seeking is not None
    assert np.array_equal(through, seeking)
