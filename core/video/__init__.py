"""Video and trajectories -> walks: calibration, detection, tracking, straight-walk fitting.

The public face; modules behind it are one concept each (`calibration`, `detection`, `tracking`,
`tracks`, `walks`, `pipeline`, `synthetic`, `evaluation`). Typical use:

    cal = load_calibration("cal.json")  # or calibrate_from_chessboard(frame, ...)
    res = analyze_video("clip.avi", cal, progress=cb, should_cancel=stop)
    res.walks  # list[Walk], source "video", weight = how many straight pieces each stands for

    walks = walks_from_tracks(load_tracks("obsmat.txt", "eth"))
"""

from __future__ import annotations

from .calibration import (
    Calibration,
    PinholeCamera,
    calibrate_from_aruco,
    calibrate_from_chessboard,
    calibration_from_dict,
    camera_from_homography,
    check_homography,
    homography_from_correspondences,
    load_calibration,
    save_calibration,
)
from .detection import Detection, PersonDetector
from .errors import (
    AnalysisCancelled,
    CalibrationError,
    TrackFileError,
    VideoError,
    VideoTooLargeError,
)
from .pipeline import (
    MAX_VIDEO_BYTES,
    VideoAnalysis,
    analyze_frames,
    analyze_video,
    check_video_size,
    probe_video,
)
from .tracking import FloorTracker, TrackerSettings
from .tracks import TRACK_FORMATS, Track, load_tracks, tracks_to_dicts
from .walks import (
    Piece,
    merge_pieces,
    pieces_from_tracks,
    segment_track,
    split_points,
    walks_from_tracks,
)

__all__ = [
    "MAX_VIDEO_BYTES",
    "TRACK_FORMATS",
    "AnalysisCancelled",
    "Calibration",
    "CalibrationError",
    "Detection",
    "FloorTracker",
    "PersonDetector",
    "PinholeCamera",
    "Piece",
    "Track",
    "TrackFileError",
    "TrackerSettings",
    "VideoAnalysis",
    "VideoError",
    "VideoTooLargeError",
    "analyze_frames",
    "analyze_video",
    "calibrate_from_aruco",
    "calibrate_from_chessboard",
    "calibration_from_dict",
    "camera_from_homography",
    "check_homography",
    "check_video_size",
    "homography_from_correspondences",
    "load_calibration",
    "load_tracks",
    "merge_pieces",
    "pieces_from_tracks",
    "probe_video",
    "save_calibration",
    "segment_track",
    "split_points",
    "tracks_to_dicts",
    "walks_from_tracks",
]
