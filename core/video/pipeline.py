"""Video (or frames) + calibration -> tracks -> walks: the one call the CLI and the UI make.

UI-friendly by design: `progress(frames_done, frames_total)` is called as frames are processed
(frames_total may be 0 when unknown), `should_cancel()` is polled every frame and raises
`AnalysisCancelled`, and the result is a plain dataclass.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from vantage.core.model.scene import Walk

from .appearance import AppearanceExtractor
from .calibration import Calibration
from .detection import DEFAULT_WORKING_WIDTH, Detection, PersonDetector
from .errors import (
    MAX_VIDEO_BYTES,
    AnalysisCancelled,
    CalibrationError,
    VideoError,
    VideoTooLargeError,
    unreadable,
)
from .tracking import FloorTracker, TrackerSettings
from .tracks import Track
from .walks import (
    DEFAULT_MIN_LENGTH_M,
    DEFAULT_TOLERANCE_M,
    Piece,
    merge_groups,
    merge_pieces,
    pieces_from_tracks,
)

__all__ = [
    "MAX_VIDEO_BYTES",
    "VideoAnalysis",
    "analyze_frames",
    "analyze_video",
    "check_video_size",
    "median_background",
    "probe_video",
]


Progress = Callable[[int, int], None]
CancelCheck = Callable[[], bool]


@dataclass
class VideoAnalysis:
    """What a video (or trajectory file) yields.

    Attributes:
        walks: merged, weighted straight walks (source "video").
        tracks: the confirmed, smoothed floor tracks they come from.
        pieces: the straight pieces before merging (for display / diagnostics).
        frames: frames processed.
        fps: frame rate used for time stamps and the tracker.
        image_size: (width, height) of the video.
        seconds: wall-clock time of the analysis.
        detections: foot points found over all frames.
        walk_pieces: for each walk, the indices into `pieces` of the pieces it merges.
    """

    walks: list[Walk]
    tracks: list[Track]
    pieces: list[Piece]
    frames: int
    fps: float
    image_size: tuple[int, int]
    seconds: float
    detections: int
    extra: dict[str, Any] = field(default_factory=dict)
    walk_pieces: list[list[int]] = field(default_factory=list)

    @property
    def frames_per_second(self) -> float:
        return self.frames / self.seconds if self.seconds > 0 else math.inf


def check_video_size(
    source: str | os.PathLike[str] | bytes | int, *, limit: int = MAX_VIDEO_BYTES, name: str = ""
) -> int:
    """Raise `VideoTooLargeError` if a video (path, bytes or a byte count) is over `limit`.

    Returns the size in bytes.
    """
    if isinstance(source, int):
        size = source
    elif isinstance(source, bytes | bytearray | memoryview):
        size = len(source)
    else:
        name = name or os.fspath(source)
        try:
            size = Path(source).stat().st_size
        except OSError as e:
            raise VideoError(unreadable(e), file=name, field="(file)") from None
    if size > limit:
        raise VideoTooLargeError(
            f"{size / 1e6:.0f} MB is over the {limit / 1e6:.0f} MB limit",
            file=name or None,
            field="(file)",
        )
    return size


# A still image's first bytes: OpenCV opens one as a video of one frame (its image-sequence
# reader), and `paths` then reported "0 frames, 0 walks" and wrote an empty file.
STILL_IMAGE_MAGIC = (
    (b"\x89PNG\r\n\x1a\n", "a PNG image"),
    (b"\xff\xd8\xff", "a JPEG image"),
    (b"GIF87a", "a GIF image"),
    (b"GIF89a", "a GIF image"),
    (b"BM", "a BMP image"),
    (b"II*\x00", "a TIFF image"),
    (b"MM\x00*", "a TIFF image"),
)


def _still_image_kind(name: str) -> str | None:
    with open(name, "rb") as f:
        head = f.read(16)
    if head[:4] == b"RIFF" and head[8:12] == b"WEBP":
        return "a WebP image"
    return next((kind for magic, kind in STILL_IMAGE_MAGIC if head.startswith(magic)), None)


TEXT_SNIFF_BYTES = 4096


def _text_file_problem(name: str) -> str | None:
    """Why a text file is not a video, or None for a binary file. OpenCV's FFmpeg decodes a text
    file as a "video" of rendered characters (ETH's obsmat.txt: 640x400, 4826 frames): it ran for
    12 minutes and made 3948 walks out of it (a review, 2026-12-25)."""
    from vantage.core.video.tracks import TRACK_LAYOUTS, guess_track_format

    with open(name, "rb") as f:
        head = f.read(TEXT_SNIFF_BYTES)
    if not head or b"\x00" in head:
        return None
    try:
        text = head.decode("utf-8")
    except UnicodeDecodeError as e:
        if e.start < len(head) - 4:  # not only a character cut at the end of the sample
            return None
        text = head[: e.start].decode("utf-8")
    printable = sum(ch.isprintable() or ch in "\t\r\n" for ch in text)
    if printable < 0.98 * len(text):
        return None
    if len(head) == TEXT_SNIFF_BYTES:
        text = text[: text.rfind("\n") + 1]  # the sample's last row may be cut short
    guess = guess_track_format(text)
    if guess is not None:
        return (
            f"is a text file, not a video: it looks like {TRACK_LAYOUTS[guess]}; read it "
            f"with --format {guess}"
        )
    return (
        "is a text file, not a video: give a video file (mp4, avi, mov, ...), or a trajectory "
        "file with --format eth|ucy|mot"
    )


def probe_video(path: str | os.PathLike[str]) -> tuple[int, int, float, int]:
    """(width, height, fps, frame count) of a video, or `VideoError` if OpenCV cannot decode it."""
    name = os.fspath(path)
    if not Path(name).is_file():
        raise VideoError("file not found", file=name, field="(file)")
    still = _still_image_kind(name)
    if still is not None:
        raise VideoError(
            f"is {still}, not a video: give a video file (mp4, avi, mov, ...)",
            file=name,
            field="(file)",
        )
    text = _text_file_problem(name)
    if text is not None:
        raise VideoError(text, file=name, field="(file)")
    cap = cv2.VideoCapture(name)
    try:
        if not cap.isOpened():
            raise VideoError("cannot be opened as a video", file=name, field="(file)")
        ok, frame = cap.read()
        if not ok or frame is None:
            raise VideoError("has no decodable frames", file=name, field="(file)")
        fps = float(cap.get(cv2.CAP_PROP_FPS) or 0.0)
        n = int(cap.get(cv2.CAP_PROP_FRAME_COUNT) or 0)
        return frame.shape[1], frame.shape[0], fps, max(n, 0)
    finally:
        cap.release()


SEQUENTIAL_SAMPLE_FRAMES = 50  # up to this many frames per sample, read through instead of seeking


def median_background(path: str | os.PathLike[str], *, samples: int = 25) -> np.ndarray | None:
    """Median of frames spread over the video: the empty scene, if people keep moving.

    Short videos are read through (`grab`, decoding only the sampled frames' pixels): on PETS
    (795 frames) that takes 0.3 s where 25 seeks took 1.3 s, and it gives the exact frames
    where a seek lands on the nearest key frame in some codecs. Long videos seek.
    """
    cap = cv2.VideoCapture(os.fspath(path))
    try:
        n = int(cap.get(cv2.CAP_PROP_FRAME_COUNT) or 0)
        if n < 2 * samples:
            return None
        wanted = np.linspace(0, n - 1, samples).astype(int)
        frames = []
        if n <= SEQUENTIAL_SAMPLE_FRAMES * samples:
            todo = set(int(k) for k in wanted)
            for k in range(int(wanted[-1]) + 1):
                if not cap.grab():
                    break
                if k in todo:
                    ok, f = cap.retrieve()
                    if ok:
                        frames.append(f)
        else:
            for k in wanted:
                cap.set(cv2.CAP_PROP_POS_FRAMES, int(k))
                ok, f = cap.read()
                if ok:
                    frames.append(f)
        if len(frames) < samples // 2:
            return None
        return _pixel_median(frames)
    finally:
        cap.release()


def _pixel_median(frames: list[np.ndarray]) -> np.ndarray:
    """Per-pixel median as uint8, equal to np.median's (np.partition is ~1.5x faster)."""
    stack = np.stack(frames)
    m = len(frames)
    if m % 2 == 0:  # np.median averages the two middle values
        return np.median(stack, axis=0).astype(np.uint8)
    flat = stack.reshape(m, -1).T.copy()
    mid = np.partition(flat, m // 2, axis=1)[:, m // 2]
    return mid.reshape(stack.shape[1:]).astype(np.uint8)


def _video_frames(cap: cv2.VideoCapture) -> Iterator[np.ndarray]:
    while True:
        ok, frame = cap.read()
        if not ok:
            return
        yield frame


def _measurement_cov(
    cal: Calibration, dets: list[Detection], settings: TrackerSettings
) -> tuple[np.ndarray, np.ndarray]:
    z = np.array([d.floor for d in dets], dtype=float).reshape(-1, 2)
    if not dets:
        return z, np.zeros((0, 2, 2))
    J = cal.jacobian(np.array([d.foot_px for d in dets]))
    R = settings.meas_sigma_px**2 * J @ J.transpose(0, 2, 1)
    R += settings.meas_sigma_m**2 * np.eye(2)[None]
    return z, R


def analyze_frames(
    frames: Iterable[np.ndarray],
    calibration: Calibration,
    *,
    fps: float,
    total_frames: int = 0,
    background: np.ndarray | None = None,
    min_length_m: float = DEFAULT_MIN_LENGTH_M,
    tolerance_m: float = DEFAULT_TOLERANCE_M,
    working_width: int = DEFAULT_WORKING_WIDTH,
    tracker: TrackerSettings | None = None,
    detector_options: Mapping[str, Any] | None = None,
    progress: Progress | None = None,
    should_cancel: CancelCheck | None = None,
    progress_every: int = 10,
) -> VideoAnalysis:
    """Detect, track and fit walks over BGR (or grey) frames.

    Args:
        frames: the frames in order.
        calibration: image pixels -> floor metres.
        fps: frame rate (time stamps, tracker dynamics).
        total_frames: for progress reports (0 = unknown).
        background: an empty-scene frame to start the background model from (optional).
        min_length_m: shortest straight piece kept.
        tolerance_m: how far a track may stray from a straight piece before it is split.
        working_width: detection runs at this width (pixels) for speed.
        detector_options: extra `PersonDetector` keywords (e.g. `foot_column`, `bottom_frac`,
            `foot_offset_m`).
        progress: called with (frames_done, frames_total) every `progress_every` frames and at
            the end.
        should_cancel: polled every frame; True raises `AnalysisCancelled`.
    """
    t0 = time.perf_counter()
    settings = tracker or TrackerSettings()
    it = iter(frames)
    detector: PersonDetector | None = None
    trk = FloorTracker(fps, settings)
    # Colour histograms of the boxes (who is who where people cross); skipped when weighed 0.
    looks = AppearanceExtractor() if settings.appearance_weight > 0 else None
    n = 0
    ndet = 0
    size = (0, 0)
    for frame in it:
        if should_cancel is not None and should_cancel():
            raise AnalysisCancelled(f"cancelled after {n} frames")
        if detector is None:
            size = (int(frame.shape[1]), int(frame.shape[0]))
            # Now the image size is known, the homography can be checked where it is used.
            try:
                calibration.check(size)
            except CalibrationError as e:
                raise e.located(calibration.extra.get("file")) from None
            detector = PersonDetector(
                calibration,
                size,
                working_width=working_width,
                background=background,
                **dict(detector_options or {}),
            )
        dets = detector.detect(frame)
        ndet += len(dets)
        z, R = _measurement_cov(calibration, dets, settings)
        app = looks(frame, np.array([d.bbox for d in dets])) if looks is not None else None
        trk.step(n, z, R, app)
        n += 1
        if progress is not None and n % progress_every == 0:
            progress(n, total_frames)
    tracks = trk.finish()
    pieces = pieces_from_tracks(tracks, min_length_m=min_length_m, tolerance_m=tolerance_m)
    groups = merge_groups(pieces)
    walks = merge_pieces(pieces, groups=groups)
    if progress is not None:
        progress(n, total_frames or n)
    return VideoAnalysis(
        walks=walks,
        tracks=tracks,
        pieces=pieces,
        frames=n,
        fps=float(fps),
        image_size=size,
        seconds=time.perf_counter() - t0,
        detections=ndet,
        walk_pieces=groups,
    )


def analyze_video(
    path: str | os.PathLike[str],
    calibration: Calibration,
    *,
    fps: float | None = None,
    max_bytes: int = MAX_VIDEO_BYTES,
    init_background: bool = True,
    min_length_m: float = DEFAULT_MIN_LENGTH_M,
    tolerance_m: float = DEFAULT_TOLERANCE_M,
    working_width: int = DEFAULT_WORKING_WIDTH,
    tracker: TrackerSettings | None = None,
    detector_options: Mapping[str, Any] | None = None,
    progress: Progress | None = None,
    should_cancel: CancelCheck | None = None,
) -> VideoAnalysis:
    """A video file -> walks on the floor (see `analyze_frames`).

    Args:
        fps: override the container's frame rate (some files carry a wrong one).
        max_bytes: refuse larger files (`VideoTooLargeError`).
        init_background: start the background model from the median of ~25 sampled frames
            (costs one seek per sample; avoids ghosts of people standing in the first frame).

    Raises:
        VideoError: unreadable or undecodable video; VideoTooLargeError: over `max_bytes`.
        CalibrationError: the homography is implausible for this video's image.
        AnalysisCancelled: `should_cancel()` returned True.
    """
    t0 = time.perf_counter()
    name = os.fspath(path)
    check_video_size(name, limit=max_bytes)
    w, h, file_fps, n = probe_video(name)
    rate = float(fps) if fps else (file_fps if file_fps > 0 else 25.0)
    bg = median_background(name) if init_background else None
    cap = cv2.VideoCapture(name)
    try:
        res = analyze_frames(
            _video_frames(cap),
            calibration,
            fps=rate,
            total_frames=n,
            background=bg,
            min_length_m=min_length_m,
            tolerance_m=tolerance_m,
            working_width=working_width,
            tracker=tracker,
            detector_options=detector_options,
            progress=progress,
            should_cancel=should_cancel,
        )
    except cv2.error as e:
        raise VideoError(
            f"decoding failed ({str(e).splitlines()[-1][:80]})", file=name, field="(file)"
        ) from None
    finally:
        cap.release()
    if res.frames == 0:
        raise VideoError("has no decodable frames", file=name, field="(file)")
    res.seconds = time.perf_counter() - t0
    res.extra["video"] = name
    return res
