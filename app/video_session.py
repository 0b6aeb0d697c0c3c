"""The Video panel's state and work, without viser: a video of people walking -> walks.

`VideoSession` holds the panel's state and does its work without viser, so tests drive it
directly: the uploaded video (kept in a temporary file for OpenCV) and its first frame, the floor
calibration (a file, points clicked on the frame, a chessboard or ArUco markers), and one analysis
at a time on its own thread (`vantage.core.video.analyze_video`, with progress and cancel). The
result's walks (source "video") go into the design through `DesignState.edit`, which re-runs the
optimizer when Live is on; its raw tracks are drawn on the floor. A trajectory file (ETH, UCY,
MOT) becomes walks the same way, without the analysis.

Why a thread of its own and not the design's latest-wins worker: an analysis takes seconds to
minutes and must not be cancelled by the next slider move, while the optimizer runs that follow
its result must stay cancellable by one.

`FramePlane` is where the first frame lies in the 3D scene, so that a floor click gives a pixel.
The controls that drive all this are `vantage.app.panels.video`.
"""

from __future__ import annotations

import json
import logging
import math
import os
import re
import shutil
import tempfile
import threading
import time
import weakref
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Concatenate, Literal, ParamSpec, Protocol, TypeVar, cast

import numpy as np

from vantage.app.state import DesignState
from vantage.core.model.scene import Scene, Walk
from vantage.core.model.walk_merge import off_floor_warning, walks_off_floor, with_video_walks
from vantage.core.video import (
    MAX_VIDEO_BYTES,
    TRACK_FORMATS,
    AnalysisCancelled,
    Calibration,
    CalibrationError,
    Track,
    TrackFileError,
    VideoAnalysis,
    VideoError,
    analyze_video,
    calibrate_from_aruco,
    calibrate_from_chessboard,
    calibration_from_bytes,
    check_video_size,
    homography_from_correspondences,
    load_tracks,
    probe_video,
    walks_from_tracks,
)
from vantage.core.video.tracks import TrackFormat

log = logging.getLogger(__name__)

MAX_VIDEO_MB_ENV = "VANTAGE_MAX_VIDEO_MB"  # overrides the upload limit of `vantage serve` (MiB)
MAX_TRACK_FILE_BYTES = 50 * 1024 * 1024
PROGRESS_INTERVAL_S = 0.25  # GUI updates while analysing (the browser shows ~4 a second)


P = ParamSpec("P")
R = TypeVar("R")


class VideoPanelError(ValueError):
    """Something the user asked for cannot be done yet (no video, no calibration, busy)."""


class Analysis(Protocol):
    """How a video is analysed: `vantage.core.video.analyze_video`, or a test's stand-in."""

    def __call__(
        self,
        path: Path,
        calibration: Calibration,
        *,
        fps: float | None,
        max_bytes: int,
        progress: Callable[[int, int], None],
        should_cancel: Callable[[], bool],
    ) -> VideoAnalysis: ...


@dataclass(frozen=True)
class VideoInfo:
    """The uploaded video: its name, size and first frame (BGR)."""

    name: str
    path: Path
    width: int
    height: int
    fps: float
    frame_count: int
    first_frame: np.ndarray

    def describe(self) -> str:
        frames = f"{self.frame_count} frames" if self.frame_count else "frame count unknown"
        rate = f" at {self.fps:g} fps" if self.fps > 0 else ""
        return f"{self.name}: {self.width}×{self.height}, {frames}{rate}"


@dataclass(frozen=True)
class Correspondence:
    """A point clicked on the first frame and where it lies on the floor."""

    image: tuple[float, float]  # pixels, u right, v down
    floor: tuple[float, float]  # metres, design frame


@dataclass(frozen=True)
class Outcome:
    """How an analysis (or an import) ended, as shown to the user."""

    kind: Literal["done", "cancelled", "failed"]
    message: str
    walks: int = 0
    warning: bool = False  # done, but something to check (walks off the floor): kept on screen


@dataclass(frozen=True)
class Progress:
    """An analysis under way: frames done of total (0 = unknown) after `elapsed_s` seconds."""

    frames_done: int
    frames_total: int
    elapsed_s: float

    @property
    def fraction(self) -> float:
        if self.frames_total <= 0:
            return 0.0
        return min(1.0, self.frames_done / self.frames_total)

    @property
    def seconds_left(self) -> float | None:
        if self.frames_done <= 0 or self.frames_total <= 0:
            return None
        rate = self.frames_done / max(self.elapsed_s, 1e-6)
        return max(0.0, (self.frames_total - self.frames_done) / rate)

    def describe(self) -> str:
        if self.frames_done == 0:
            return "Preparing (reading the background)…"
        total = f" / {self.frames_total}" if self.frames_total else ""
        left = self.seconds_left
        eta = f" · {_duration(left)} left" if left is not None else ""
        return f"{self.frames_done}{total} frames{eta}"


@dataclass(frozen=True)
class FramePlane:
    """Where the first frame lies in the 3D scene: flat on the floor, pixel u along +x.

    The image is drawn with its top row at +y so it reads upright from the default view; pixel
    (u, v) (centre of the top-left pixel at 0, 0) lies at centre + ((u + 0.5 - W/2) s,
    (H/2 - v - 0.5) s) with s metres per pixel.
    """

    centre: tuple[float, float, float]
    metres_per_px: float
    image_size: tuple[int, int]

    @classmethod
    def beside(cls, scene: Scene, image_size: tuple[int, int]) -> FramePlane:
        """In front of the floor plan (its -y side, nearest the default view), centred on it,
        2 m off: as wide as the plan at most and as tall as the plan (at least 6 m).

        Not to the plan's right (+x): the control panel floats over the right of the page, and
        there the frame was drawn under it (issue 14)."""
        outline = np.asarray(scene.outline(), dtype=np.float64)
        x0, y0 = outline.min(axis=0)
        x1, y1 = outline.max(axis=0)
        w, h = image_size
        s = min(max(float(y1 - y0), 6.0) / h, max(float(x1 - x0), 6.0) / w)
        return cls(
            centre=(float(x0 + x1) / 2.0, float(y0) - 2.0 - s * h / 2.0, 0.003),
            metres_per_px=s,
            image_size=(int(w), int(h)),
        )

    @property
    def corners(self) -> np.ndarray:
        """The frame's four corners on the floor, (4, 3) metres."""
        w_m, h_m = self.size_m
        cx, cy, cz = self.centre
        return np.array(
            [[cx + sx * w_m / 2.0, cy + sy * h_m / 2.0, cz] for sx in (-1, 1) for sy in (-1, 1)]
        )

    def camera_view(
        self, fov_rad: float, aspect: float, *, left: float = 0.03, right: float = 0.45
    ) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """(position, look_at) of a view from above in which the frame fills the page's left.

        The frame spans the fractions `left`..`right` of the canvas width (the control panel
        covers the right of the page) and fits its height.

        Args:
            fov_rad: the browser camera's vertical field of view; aspect: its width / height.
        """
        w_m, h_m = self.size_m
        tan_v = math.tan(max(fov_rad, 0.1) / 2.0)
        tan_h = tan_v * max(aspect, 0.2)
        height = max(w_m / ((right - left) * 2.0 * tan_h), h_m / (1.8 * tan_v))
        cx, cy, _ = self.centre
        # Screen fraction f lies at x = aim + (2 f - 1) * height * tan_h on the floor.
        aim = cx + w_m / 2.0 - (2.0 * right - 1.0) * height * tan_h
        return (aim, cy - 0.05 * height, height), (aim, cy, 0.0)

    @property
    def size_m(self) -> tuple[float, float]:
        return self.image_size[0] * self.metres_per_px, self.image_size[1] * self.metres_per_px

    def pixel(self, x: float, y: float) -> tuple[float, float] | None:
        """The pixel under floor point (x, y), or None if the point is off the image."""
        w, h = self.image_size
        s = self.metres_per_px
        u = (x - self.centre[0]) / s + w / 2.0 - 0.5
        v = h / 2.0 - (y - self.centre[1]) / s - 0.5
        if not (-0.5 <= u <= w - 0.5 and -0.5 <= v <= h - 0.5):
            return None
        return float(u), float(v)

    def point(self, u: float, v: float, *, lift: float = 0.0) -> tuple[float, float, float]:
        """The scene point over pixel (u, v)."""
        w, h = self.image_size
        s = self.metres_per_px
        return (
            self.centre[0] + (u + 0.5 - w / 2.0) * s,
            self.centre[1] + (h / 2.0 - v - 0.5) * s,
            self.centre[2] + lift,
        )


class VideoSession:
    """The Video panel's state, shared by every browser on the server.

    Args:
        state: the design the resulting walks go into.
        max_bytes: larger videos are refused (viser holds an upload whole in memory).
        analyze: the analysis function (default `vantage.core.video.analyze_video`; tests may
            substitute a slower or failing one).
    """

    def __init__(
        self,
        state: DesignState,
        *,
        max_bytes: int = MAX_VIDEO_BYTES,
        analyze: Analysis | None = None,
    ) -> None:
        self.state = state
        self.max_bytes = int(max_bytes)
        self.replace_video_walks = True  # results replace earlier video walks (else add to them)
        self.fps: float | None = None  # override the file's frame rate
        self._analyze = analyze
        self._lock = threading.RLock()
        self._dir = Path(tempfile.mkdtemp(prefix="vantage-video-"))
        self._cleanup = weakref.finalize(self, shutil.rmtree, self._dir, ignore_errors=True)
        self._video: VideoInfo | None = None
        self._calibration: Calibration | None = None
        self._calibration_source = ""
        self._points: list[Correspondence] = []
        self._points_error: str | None = None
        self._tracks: list[Track] = []
        self._progress: Progress | None = None
        self._started = 0.0
        self._cancel = threading.Event()
        self._thread: threading.Thread | None = None
        self._last: Outcome | None = None
        self._listeners: list[Callable[[], None]] = []

    # --- reading -------------------------------------------------------------------------------

    @property
    def video(self) -> VideoInfo | None:
        with self._lock:
            return self._video

    @property
    def calibration(self) -> Calibration | None:
        with self._lock:
            return self._calibration

    @property
    def points(self) -> tuple[Correspondence, ...]:
        with self._lock:
            return tuple(self._points)

    @property
    def tracks(self) -> list[Track]:
        """The tracks of the last analysis or import (drawn on the floor)."""
        with self._lock:
            return list(self._tracks)

    @property
    def progress(self) -> Progress | None:
        """The analysis under way, or None."""
        with self._lock:
            return self._progress

    @property
    def running(self) -> bool:
        with self._lock:
            return self._thread is not None

    @property
    def last_outcome(self) -> Outcome | None:
        with self._lock:
            return self._last

    def calibration_text(self) -> str:
        with self._lock:
            cal = self._calibration
            if cal is None:
                if self._points_error and self._points:
                    return f"Not calibrated: {self._points_error}"
                return "Not calibrated"
            rms = (
                f", RMS {cal.reprojection_error_m * 100:.1f} cm"
                if cal.reprojection_error_m is not None
                else ""
            )
            points = f", {cal.points} points" if cal.points else ""
            return f"Calibrated from {self._calibration_source}{points}{rms}"

    def on_change(self, listener: Callable[[], None]) -> None:
        """Call `listener()` (on any thread) when anything the panel shows has changed."""
        self._listeners.append(listener)

    def wait(self, timeout: float | None = None) -> bool:
        """Block until no analysis is running; False on timeout."""
        with self._lock:
            thread = self._thread
        if thread is not None:
            thread.join(timeout)
            return not thread.is_alive()
        return True

    def close(self) -> None:
        self.cancel()
        self.wait(10.0)
        self._cleanup()

    # --- the video -----------------------------------------------------------------------------

    def check_size(self, name: str, size: int) -> None:
        """Raise `VideoTooLargeError` for an upload over the limit (before it is kept)."""
        check_video_size(int(size), limit=self.max_bytes, name=name)

    def load_video(self, name: str, content: bytes) -> VideoInfo:
        """Keep an uploaded video (in a temporary file) and read its first frame.

        Raises:
            VideoTooLargeError: over `max_bytes`; VideoError: OpenCV cannot decode it.
        """
        name = _display_name(name, "video")
        self.check_size(name, len(content))
        if self.running:
            raise VideoPanelError("an analysis is running: cancel it before loading a video")
        folder = Path(tempfile.mkdtemp(dir=self._dir))
        path = folder / _safe_filename(name, "video")
        try:
            path.write_bytes(content)
            width, height, fps, count = _located(probe_video, path, name)
            frame = _first_frame(path, name)
        except Exception:
            shutil.rmtree(folder, ignore_errors=True)
            raise
        info = VideoInfo(name, path, width, height, fps, count, frame)
        with self._lock:
            old = self._video
            self._video = info
        if old is not None:
            shutil.rmtree(old.path.parent, ignore_errors=True)
        self._changed()
        return info

    # --- calibration ---------------------------------------------------------------------------

    def load_calibration(self, name: str, content: bytes) -> Calibration:
        """A calibration file: `vantage-calibration` JSON (homography or correspondences), a
        Tsai camera (XML or text, as PETS ships it) or an OpenCV calibration (YAML or XML);
        core's `calibration_from_bytes` tells them apart by their content.

        Raises:
            CalibrationError: unreadable, malformed, implausible, or of another format (the
                message names the file and field, or lists the formats accepted).
        """
        name = _display_name(name, "calibration.json")
        video = self.video
        size = (video.width, video.height) if video else None
        cal = calibration_from_bytes(content, file=name, image_size=size)
        self._set_calibration(cal, f"file {name}")
        return cal

    def add_point(self, image: Sequence[float], floor: Sequence[float]) -> int:
        """Add a correspondence; returns how many there are. Four or more are fitted at once."""
        u, v, x, y = (float(image[0]), float(image[1]), float(floor[0]), float(floor[1]))
        if not all(math.isfinite(c) for c in (u, v, x, y)):
            raise VideoPanelError("image and floor coordinates must be finite numbers")
        video = self.video
        if video is not None and not (
            -0.5 <= u <= video.width - 0.5 and -0.5 <= v <= video.height - 0.5
        ):
            raise VideoPanelError(
                f"pixel ({u:.0f}, {v:.0f}) is outside the {video.width}×{video.height} frame"
            )
        with self._lock:
            self._points.append(Correspondence((u, v), (x, y)))
            n = len(self._points)
        self._fit_points()
        return n

    def remove_point(self, index: int) -> None:
        with self._lock:
            if not 0 <= index < len(self._points):
                raise VideoPanelError(f"there is no point {index + 1}")
            del self._points[index]
        self._fit_points()

    def clear_points(self) -> None:
        with self._lock:
            self._points.clear()
        self._fit_points()

    def calibrate_chessboard(
        self,
        inner_corners: tuple[int, int],
        square_m: float,
        *,
        origin_m: Sequence[float] = (0.0, 0.0),
        yaw_deg: float = 0.0,
    ) -> Calibration:
        """Find a chessboard lying on the floor in the first frame (`calibrate_from_chessboard`)."""
        frame = self._frame_for("a chessboard")
        cal = calibrate_from_chessboard(
            frame,
            inner_corners=(int(inner_corners[0]), int(inner_corners[1])),
            square_m=float(square_m),
            origin_m=(float(origin_m[0]), float(origin_m[1])),
            yaw_deg=float(yaw_deg),
        )
        self._set_calibration(cal, f"a {inner_corners[0]}×{inner_corners[1]} chessboard")
        return cal

    def calibrate_aruco(self, markers_text: str, marker_size_m: float) -> Calibration:
        """ArUco markers (4×4_50) at known places: `markers_text` is "id: x, y[, yaw]; ..."."""
        frame = self._frame_for("ArUco markers")
        markers = parse_markers(markers_text)
        cal = calibrate_from_aruco(frame, markers, marker_size_m=float(marker_size_m))
        self._set_calibration(cal, f"{len(markers)} ArUco markers")
        return cal

    def calibration_bytes(self) -> bytes:
        """The current calibration as a `vantage-calibration` file (for `vantage paths`)."""
        cal = self.calibration
        if cal is None:
            raise VideoPanelError("there is no calibration yet")
        return (json.dumps(cal.to_dict(), indent=2) + "\n").encode("utf-8")

    def _frame_for(self, what: str) -> np.ndarray:
        video = self.video
        if video is None:
            raise VideoPanelError(f"upload a video first: {what} is found in its first frame")
        return video.first_frame

    def _set_calibration(self, cal: Calibration, source: str) -> None:
        with self._lock:
            self._calibration = cal
            self._calibration_source = source
            self._points_error = None
        self._changed()

    def _fit_points(self) -> None:
        with self._lock:
            points = list(self._points)
            video = self._video
        cal, error = None, None
        if len(points) >= 4:
            try:
                cal = homography_from_correspondences(
                    np.array([p.image for p in points]),
                    np.array([p.floor for p in points]),
                    image_size=(video.width, video.height) if video else None,
                )
            except CalibrationError as e:
                error = e.reason
        elif points:
            error = f"{len(points)} of at least 4 points"
        with self._lock:
            if cal is not None:
                self._calibration = cal
                self._calibration_source = "points on the frame"
            elif self._calibration_source == "points on the frame":
                self._calibration = None  # the points no longer support it
            self._points_error = error
        self._changed()

    # --- analysis ------------------------------------------------------------------------------

    def start_analysis(self, *, on_finished: Callable[[Outcome], None] | None = None) -> None:
        """Analyse the video on a thread of its own; `on_finished(outcome)` is called there.

        Raises:
            VideoPanelError: no video, no calibration, or an analysis already running.
        """
        with self._lock:
            if self._thread is not None:
                raise VideoPanelError("an analysis is already running")
            video, cal = self._video, self._calibration
            if video is None:
                raise VideoPanelError("upload a video first")
            if cal is None:
                raise VideoPanelError(
                    "calibrate first: open a calibration file, click ≥ 4 points on the frame, "
                    "or find a chessboard"
                )
            self._cancel = threading.Event()
            self._started = time.perf_counter()
            self._progress = Progress(0, video.frame_count, 0.0)
            self._thread = threading.Thread(
                target=self._run,
                args=(video, cal, self._cancel, on_finished),
                name="vantage-video",
                daemon=True,
            )
            self._thread.start()
        self._changed()

    def cancel(self) -> bool:
        """Stop the running analysis (it ends within a frame); False if none was running."""
        with self._lock:
            if self._thread is None:
                return False
            self._cancel.set()
            return True

    def _run(
        self,
        video: VideoInfo,
        cal: Calibration,
        cancel: threading.Event,
        on_finished: Callable[[Outcome], None] | None,
    ) -> None:
        last_push = [0.0]

        def progress(done: int, total: int) -> None:
            now = time.perf_counter()
            with self._lock:
                self._progress = Progress(done, total, now - self._started)
            if now - last_push[0] >= PROGRESS_INTERVAL_S:
                last_push[0] = now
                self._changed()

        try:
            analyze = self._analyze or analyze_video
            result = analyze(
                video.path,
                cal,
                fps=self.fps,
                max_bytes=self.max_bytes,
                progress=progress,
                should_cancel=cancel.is_set,
            )
            outcome = self._accept(result.walks, result.tracks, f"{video.name}")
        except AnalysisCancelled:
            outcome = Outcome("cancelled", "Analysis cancelled; the design is unchanged.")
        except ValueError as e:  # VideoError, CalibrationError: the user's file, say what is wrong
            outcome = Outcome("failed", str(e).replace(str(video.path), video.name))
        except Exception as e:  # a bug must not take the server down; the design is untouched
            log.exception("video analysis failed")
            outcome = Outcome("failed", f"Video analysis failed: {e}")
        with self._lock:
            self._thread = None
            self._progress = None
            self._last = outcome
        self._changed()
        if on_finished is not None:
            try:
                on_finished(outcome)
            except Exception:
                log.exception("video outcome report failed")

    # --- trajectory files ----------------------------------------------------------------------

    def import_tracks(
        self, name: str, content: bytes, format: str, *, fps: float | None = None
    ) -> Outcome:
        """A trajectory file (ETH obsmat, UCY, MOT gt) -> walks in the design.

        Raises:
            TrackFileError: unreadable file or unknown format (message names file and field).
        """
        name = _display_name(name, "tracks.txt")
        if len(content) > MAX_TRACK_FILE_BYTES:
            raise TrackFileError(
                f"{len(content) / 1e6:.0f} MB is over the {MAX_TRACK_FILE_BYTES / 1e6:.0f} MB "
                "limit for trajectory files",
                file=name,
                field="(file)",
            )
        if format not in TRACK_FORMATS:
            raise TrackFileError(f"unknown format {format!r}", file=name, field="format")
        folder = Path(tempfile.mkdtemp(dir=self._dir))
        path = folder / _safe_filename(name, "tracks.txt")
        try:
            path.write_bytes(content)
            tracks = _located(load_tracks, path, name, cast(TrackFormat, format), fps=fps)
        finally:
            shutil.rmtree(folder, ignore_errors=True)
        return self._accept(walks_from_tracks(tracks), tracks, name)

    # --- into the design -----------------------------------------------------------------------

    def _accept(self, walks: Sequence[Walk], tracks: Sequence[Track], origin: str) -> Outcome:
        with self._lock:
            self._tracks = list(tracks)
        if not walks:
            self._changed()
            return Outcome(
                "done",
                f"{origin}: {len(tracks)} tracks but no straight walks of 2 m or more; "
                "the design is unchanged.",
            )
        replace_old = self.replace_video_walks
        self.state.edit(lambda scene: with_video_walks(scene, walks, replace_earlier=replace_old))
        self._changed()
        scene = self.state.scene
        outside = walks_off_floor(scene, scene.walks[len(scene.walks) - len(walks) :])
        note = (
            f" {off_floor_warning(outside, len(walks))}: is the calibration in the plan's "
            "floor frame?"
            if outside
            else ""
        )
        return Outcome(
            "done",
            f"{origin}: {len(walks)} walks from {len(tracks)} tracks added to the design.{note}",
            walks=len(walks),
            warning=bool(outside),
        )

    def _changed(self) -> None:
        for listener in list(self._listeners):
            try:
                listener()
            except Exception:
                log.exception("video panel update failed")


def parse_markers(text: str) -> dict[int, tuple[float, ...]]:
    """ "0: 1, 2; 3: 4.5, 2, 90" -> {0: (1, 2), 3: (4.5, 2, 90)} (marker id -> x, y[, yaw])."""
    markers: dict[int, tuple[float, ...]] = {}
    for part in filter(None, (p.strip() for p in re.split(r"[;\n]", text))):
        ident, sep, rest = part.partition(":")
        try:
            values = tuple(float(v) for v in rest.split(","))
            key = int(ident)
        except ValueError:
            values, key = (), -1
        if not sep or key < 0 or len(values) not in (2, 3):
            raise CalibrationError(
                f"{part!r}: write each marker as 'id: x, y' or 'id: x, y, yaw'", field="aruco"
            )
        markers[key] = values
    if not markers:
        raise CalibrationError("list the markers as 'id: x, y; id: x, y; ...'", field="aruco")
    return markers


def _located(
    func: Callable[Concatenate[Path, P], R],
    path: Path,
    name: str,
    *args: P.args,
    **kwargs: P.kwargs,
) -> R:
    """Call a core reader on the temporary file; its errors name the upload, not the temp path."""
    try:
        return func(path, *args, **kwargs)
    except (VideoError, TrackFileError, CalibrationError) as e:
        field = e.field
        raise type(e)(e.reason.replace(str(path), name), file=name, field=field) from None


def _first_frame(path: Path, name: str) -> np.ndarray:
    import cv2

    cap = cv2.VideoCapture(os.fspath(path))
    try:
        ok, frame = cap.read()
    finally:
        cap.release()
    if not ok or frame is None:
        raise VideoError("has no decodable frames", file=name, field="(file)")
    if frame.ndim == 2:
        frame = cv2.cvtColor(frame, cv2.COLOR_GRAY2BGR)
    return frame


def _display_name(name: str, default: str) -> str:
    base = Path(str(name or "")).name.strip()
    return base or default


def _safe_filename(name: str, default: str) -> str:
    """A plain file name keeping the extension (some OpenCV back ends pick the demuxer by it)."""
    stem = re.sub(r"[^A-Za-z0-9_.-]+", "_", Path(name).stem)[:60] or Path(default).stem
    suffix = Path(name).suffix
    if not re.fullmatch(r"\.[A-Za-z0-9]{1,8}", suffix):
        suffix = Path(default).suffix
    return stem + suffix


def _duration(seconds: float) -> str:
    if seconds < 60:
        return f"{seconds:.0f} s"
    return f"{seconds // 60:.0f} min {seconds % 60:02.0f} s"


def max_video_bytes_from_env(default: int = MAX_VIDEO_BYTES) -> int:
    """The upload limit: `VANTAGE_MAX_VIDEO_MB` (MiB, like the 500 MB default) if set."""
    raw = os.environ.get(MAX_VIDEO_MB_ENV, "").strip()
    if not raw:
        return default
    try:
        mb = float(raw)
    except ValueError:
        log.warning("%s=%r is not a number; using the default", MAX_VIDEO_MB_ENV, raw)
        return default
    return max(1, int(mb * 1024 * 1024))


__all__ = [
    "Analysis",
    "Correspondence",
    "FramePlane",
    "Outcome",
    "Progress",
    "VideoInfo",
    "VideoPanelError",
    "VideoSession",
    "max_video_bytes_from_env",
    "parse_markers",
    "with_video_walks",
]
