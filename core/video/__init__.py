"""Video and trajectories -> walks: calibration, detection, tracking, straight-walk fitting.

The public face; modules behind it are one concept each (`calibration`, `detection`, `tracking`,
`tracks`, `walks`, `pipeline`, `synthetic`, `evaluation`). Typical use:

    cal = load_calibration("cal.json")  # or calibrate_from_chessboard(frame, ...)
    res = analyze_video("clip.avi", cal, progress=cb, should_cancel=stop)
    res.walks  # list[Walk], source "video", weight = how many straight pieces each stands for

    walks = walks_from_tracks(load_tracks("obsmat.txt", "eth"))
"""

from __future__ import annotations

# Names resolve on first use (PEP 562): `vantage --help` and `vantage optimize` must not pay
# for OpenCV and filterpy, which the video modules import.
_EXPORTS = {
    "AnalysisCancelled": "errors",
    "Calibration": "calibration",
    "CalibrationError": "errors",
    "Detection": "detection",
    "FloorTracker": "tracking",
    "MAX_VIDEO_BYTES": "errors",
    "PersonDetector": "detection",
    "Piece": "walks",
    "PinholeCamera": "calibration",
    "TRACK_FORMATS": "tracks",
    "Track": "tracks",
    "TrackFileError": "errors",
    "TrackerSettings": "tracking",
    "VideoAnalysis": "pipeline",
    "VideoError": "errors",
    "VideoTooLargeError": "errors",
    "analyze_frames": "pipeline",
    "analyze_video": "pipeline",
    "calibrate_from_aruco": "calibration",
    "calibrate_from_chessboard": "calibration",
    "calibration_from_bytes": "calibration",
    "calibration_from_dict": "calibration",
    "camera_from_homography": "calibration",
    "check_homography": "calibration",
    "check_video_size": "pipeline",
    "homography_from_correspondences": "calibration",
    "load_calibration": "calibration",
    "load_tracks": "tracks",
    "merge_pieces": "walks",
    "pieces_from_tracks": "walks",
    "probe_video": "pipeline",
    "save_calibration": "calibration",
    "segment_track": "walks",
    "split_points": "walks",
    "tracks_to_dicts": "tracks",
    "walks_from_tracks": "walks",
}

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
    "calibration_from_bytes",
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


def __getattr__(name: str):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(f"{__name__}.{module}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)
