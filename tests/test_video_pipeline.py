"""End to end on synthetic video with known walks; tracker, progress, cancel and size limit."""

from __future__ import annotations

import json
import os
from pathlib import Path

import cv2
import numpy as np
import pytest

from vantage.core.video import (
    AnalysisCancelled,
    Calibration,
    CalibrationError,
    FloorTracker,
    TrackerSettings,
    VideoError,
    VideoTooLargeError,
    analyze_frames,
    analyze_video,
    calibrate_from_chessboard,
    check_video_size,
)
from vantage.core.video.evaluation import match_segments
from vantage.core.video.synthetic import BOX_FOOT_RADIUS_M, Walker, make_synthetic_video

# The first generator's bodies stand on a 5 cm post, not two shoes (synthetic.BOX_FOOT_RADIUS_M).
BOX = {"foot_offset_m": BOX_FOOT_RADIUS_M}


@pytest.fixture(scope="module")
def clip():
    v = make_synthetic_video(seed=3)
    return v, list(v.frames())


def _score(v, res):
    m = match_segments([(w.start, w.end) for w in v.walks], [(w.start, w.end) for w in res.walks])
    return m


def test_true_homography_walks_within_5cm_and_half_degree(clip) -> None:
    v, frames = clip
    res = analyze_frames(
        frames, Calibration(homography=v.camera.homography), fps=v.fps, detector_options=BOX
    )
    m = _score(v, res)
    assert m.matched_share == 1.0
    assert len(res.walks) == len(v.walks)  # no duplicate or broken walks
    assert float(np.median(m.endpoint_err_m)) <= 0.05, m.endpoint_err_m
    assert float(np.median(m.angle_err_deg)) <= 0.5, m.angle_err_deg
    assert all(w.source == "video" for w in res.walks)


def test_chessboard_calibration_walks_within_12cm(clip) -> None:
    v, frames = clip
    b = v.extra["chessboard"]
    cal = calibrate_from_chessboard(
        frames[0], inner_corners=b["inner_corners"], square_m=b["square_m"], origin_m=b["origin_m"]
    )
    res = analyze_frames(frames, cal, fps=v.fps, detector_options=BOX)
    m = _score(v, res)
    assert m.matched_share == 1.0
    assert float(np.median(m.endpoint_err_m)) <= 0.12, m.endpoint_err_m


def test_progress_and_cancel(clip) -> None:
    v, frames = clip
    cal = Calibration(homography=v.camera.homography)
    seen: list[tuple[int, int]] = []
    analyze_frames(
        frames[:40], cal, fps=v.fps, total_frames=40, progress=lambda d, t: seen.append((d, t))
    )
    assert seen[-1] == (40, 40)
    assert [d for d, _ in seen] == sorted(d for d, _ in seen)
    calls = {"n": 0}

    def stop() -> bool:
        calls["n"] += 1
        return calls["n"] > 5

    with pytest.raises(AnalysisCancelled):
        analyze_frames(frames, cal, fps=v.fps, should_cancel=stop)
    assert calls["n"] == 6


def test_mirrored_calibration_rejected_at_video_size(clip) -> None:
    v, frames = clip
    swap = np.array([[0, 1, 0], [1, 0, 0], [0, 0, 1.0]])
    with pytest.raises(CalibrationError, match="mirrored"):
        analyze_frames(frames[:3], Calibration(homography=swap @ v.camera.homography), fps=v.fps)


def test_tracker_keeps_identities_through_a_crossing() -> None:
    rng = np.random.default_rng(0)
    tr = FloorTracker(10.0)
    R = np.tile(np.eye(2) * 0.05**2, (2, 1, 1))
    for k in range(60):
        t = k / 10
        a = np.array([t * 1.2, 0.0])
        b = np.array([t * 1.2, 3.0 - t * 0.9])  # crosses a's line at an angle
        z = np.vstack([a, b]) + rng.normal(0, 0.05, (2, 2))
        if k == 30:
            z = z[:1]  # one missed detection
        if k % 7 == 0:
            z = np.vstack([z, rng.uniform(-5, 10, (1, 2))])  # clutter: never confirmed
        tr.step(k, z, np.tile(np.eye(2) * 0.05**2, (len(z), 1, 1)) if len(z) != 2 else R)
    tracks = tr.finish()
    assert len(tracks) == 2
    a, b = sorted(tracks, key=lambda t: t.points[0, 2])
    assert abs(a.points[0, 2]) < 0.15 and abs(b.points[0, 2] - 3.0) < 0.15
    # No identity swap at the crossing: a still ends on y = 0, b on its own line.
    assert abs(a.points[-1, 2]) < 0.15
    assert abs(b.points[-1, 2] - (3.0 - 5.9 * 0.9)) < 0.15
    assert len(a.points) == 60


def _fragments(tr: FloorTracker, parts, fps: float = 10.0) -> list:
    """Feed walkers given as (first frame, last frame, start xy, velocity); return the tracks."""
    rng = np.random.default_rng(1)
    last = max(b for _, b, _, _ in parts)
    for k in range(last + 1):
        z = [
            np.asarray(p0) + np.asarray(v) * (k / fps) + rng.normal(0, 0.03, 2)
            for a, b, p0, v in parts
            if a <= k <= b
        ]
        z = np.array(z).reshape(-1, 2)
        tr.step(k, z, np.tile(np.eye(2) * 0.05**2, (len(z), 1, 1)))
    return tr.finish()


def test_tracker_joins_fragments_across_a_short_gap() -> None:
    # One walker along y = 0 at 1.2 m/s, not detected for 1.5 s (frames 30-44).
    walk = [(0, 29, (0, 0), (1.2, 0)), (45, 80, (0, 0), (1.2, 0))]
    joined = _fragments(FloorTracker(10.0), walk)
    assert len(joined) == 1
    t = joined[0]
    assert len(t.points) == 81  # the gap is filled by the smoother
    assert np.abs(t.points[:, 2]).max() < 0.15
    assert np.allclose(t.points[:, 1], 1.2 * t.points[:, 0], atol=0.2)
    # Switched off, the same detections give two tracks.
    assert len(_fragments(FloorTracker(10.0, TrackerSettings(merge_gap_s=0)), walk)) == 2
    # A second start 3 m off the first one's prediction is another person.
    far = [(0, 29, (0, 0), (1.2, 0)), (45, 80, (0, 3), (1.2, 0))]
    assert len(_fragments(FloorTracker(10.0), far)) == 2
    # A gap longer than merge_gap_s (2 s) is not bridged.
    late = [(0, 29, (0, 0), (1.2, 0)), (55, 80, (0, 0), (1.2, 0))]
    assert len(_fragments(FloorTracker(10.0), late)) == 2


def test_tracker_never_joins_tracks_that_overlap_in_time() -> None:
    # Two people one behind the other on the same line: the second appears (frame 25) where the
    # first will be (0.6 m ahead, inside the join gate), while the first is still tracked.
    parts = [(0, 30, (0, 0), (1.2, 0)), (25, 60, (0.6, 0), (1.2, 0))]
    tracks = _fragments(FloorTracker(10.0), parts)
    assert len(tracks) == 2
    spans = sorted((t.frames[0], t.frames[-1]) for t in tracks)
    assert spans[0] == (0, 30) and spans[1][0] == 25


def test_size_limit() -> None:
    assert check_video_size(b"x" * 10, limit=10) == 10
    with pytest.raises(VideoTooLargeError, match="limit"):
        check_video_size(11, limit=10, name="up.mp4")
    assert issubclass(VideoTooLargeError, ValueError)


def _write_video(path: Path, frames, fps: float) -> None:
    h, w = frames[0].shape[:2]
    wr = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), fps, (w, h))
    for f in frames:
        wr.write(f)
    wr.release()


def test_video_file_end_to_end_and_errors(tmp_path) -> None:
    v = make_synthetic_video(
        seed=5, walkers=[Walker((1.0, 2.0), (5.0, 5.0), 1.4, 0.3)], n_frames=45
    )
    p = tmp_path / "clip.avi"
    _write_video(p, list(v.frames()), v.fps)
    res = analyze_video(p, Calibration(homography=v.camera.homography))
    assert res.frames == 45 and res.image_size == (640, 480)
    assert len(res.walks) == 1
    m = match_segments([((1.0, 2.0), (5.0, 5.0))], [(w.start, w.end) for w in res.walks])
    assert m.matched_share == 1.0 and m.endpoint_err_m[0] < 0.25  # MJPG + a 4 s clip
    with pytest.raises(VideoTooLargeError):
        analyze_video(p, Calibration(homography=v.camera.homography), max_bytes=100)
    bad = tmp_path / "bad.avi"
    bad.write_bytes(b"not a video at all" * 10)
    with pytest.raises(VideoError) as ei:
        analyze_video(bad, Calibration(homography=v.camera.homography))
    assert str(bad) in str(ei.value)
    (tmp_path / "cal.json").write_text(json.dumps(
        {"format": "vantage-calibration", "version": 1,
         "homography": v.camera.homography.tolist()}))  # fmt: skip
    assert os.path.getsize(tmp_path / "cal.json") > 0
