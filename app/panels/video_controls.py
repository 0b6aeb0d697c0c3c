"""The Video panel's controls, added in the page's order (one shared set for every browser).

Layout only: `vantage.app.panels.video` gives them their behaviour. Each group is a small class
whose attributes are viser's handles, so a callback names what it reads (`points.image_point`).
"""

from __future__ import annotations

import viser

from vantage.core.video import TRACK_FORMATS

NO_POINT = "(none)"


# What the file picker offers: vantage-calibration JSON, Tsai XML/text, OpenCV YAML/XML.
CALIBRATION_FILE_TYPES = ".json,.xml,.yaml,.yml,.txt,application/json,text/xml,text/plain"


class CalibrationPointControls:
    """The "Points on the frame" folder: a clicked pixel, where it lies on the floor, the points."""

    def __init__(self, gui: viser.GuiApi) -> None:
        with gui.add_folder("Points on the frame", expand_by_default=False):
            gui.add_markdown(
                "Click a point on the first frame (beside the floor plan), enter where it "
                "lies on the floor, then *Add point*. Four or more spread-out points."
            )
            self.view_frame = gui.add_button("View frame", icon=viser.Icon.PHOTO)
            self.image_point = gui.add_vector2("Image point (px)", (0.0, 0.0), step=0.1)
            self.floor_point = gui.add_vector2("Floor point (m)", (0.0, 0.0), step=0.01)
            self.add = gui.add_button("Add point", icon=viser.Icon.PLUS)
            self.table = gui.add_markdown("")
            self.chosen = gui.add_dropdown("Point", [NO_POINT], initial_value=NO_POINT)
            self.remove = gui.add_button("Remove point", icon=viser.Icon.TRASH)
            self.clear = gui.add_button("Clear points")


class ChessboardControls:
    """A chessboard lying on the floor: its inner corners, square size, origin and yaw."""

    def __init__(self, gui: viser.GuiApi) -> None:
        with gui.add_folder("Chessboard", expand_by_default=False):
            self.columns = gui.add_number("Inner corners across", 9, min=3, max=40, step=1)
            self.rows = gui.add_number("Inner corners down", 6, min=3, max=40, step=1)
            self.square = gui.add_number("Square (m)", 0.3, min=0.005, max=5.0, step=0.005)
            self.origin = gui.add_vector2("Board origin (m)", (0.0, 0.0), step=0.01)
            self.yaw = gui.add_number("Board yaw (°)", 0.0, min=-360.0, max=360.0, step=1.0)
            self.find = gui.add_button("Find chessboard", icon=viser.Icon.SEARCH)


class MarkerControls:
    """ArUco markers at known places on the floor, and their size."""

    def __init__(self, gui: viser.GuiApi) -> None:
        with gui.add_folder("ArUco markers", expand_by_default=False):
            self.places = gui.add_text("Markers (id: x, y[, yaw]; …)", "")
            self.size = gui.add_number("Marker size (m)", 0.5, min=0.01, max=5.0, step=0.01)
            self.find = gui.add_button("Find markers", icon=viser.Icon.SEARCH)


class CalibrationControls:
    """The "Calibration" folder: its status, a file, points, a chessboard, markers, download."""

    def __init__(self, gui: viser.GuiApi) -> None:
        with gui.add_folder("Calibration"):
            self.status = gui.add_markdown("Not calibrated")
            self.upload = gui.add_upload_button(
                "Open calibration", icon=viser.Icon.UPLOAD, mime_type=CALIBRATION_FILE_TYPES
            )
            self.points = CalibrationPointControls(gui)
            self.chessboard = ChessboardControls(gui)
            self.markers = MarkerControls(gui)
            self.download = gui.add_button("Download calibration", icon=viser.Icon.DOWNLOAD)


class AnalysisControls:
    """Running the analysis (progress, cancel) and what the scene shows of the video."""

    def __init__(self, gui: viser.GuiApi) -> None:
        self.replace_walks = gui.add_checkbox("Replace earlier video walks", True)
        self.analyze = gui.add_button("Analyze video", icon=viser.Icon.PLAYER_PLAY)
        self.progress_bar = gui.add_progress_bar(0.0, visible=False)
        self.progress_text = gui.add_markdown("")
        self.cancel = gui.add_button("Cancel", color="red", icon=viser.Icon.X, visible=False)
        self.show_tracks = gui.add_checkbox("Show tracks", True)
        self.show_frame = gui.add_checkbox("Show frame", True)


class TrajectoryFileControls:
    """A research trajectory file (ETH, UCY, MOT) imported as walks, no video needed."""

    def __init__(self, gui: viser.GuiApi) -> None:
        with gui.add_folder("Trajectory file", expand_by_default=False):
            self.format = gui.add_dropdown("Track format", list(TRACK_FORMATS), initial_value="eth")
            self.rate = gui.add_number("Track rate (Hz, 0 = format's)", 0.0, min=0.0, max=240.0)
            self.upload = gui.add_upload_button("Import tracks", icon=viser.Icon.UPLOAD)


class VideoControls:
    """The "Video" folder (collapsed at first), all its controls in the page's order."""

    def __init__(self, gui: viser.GuiApi) -> None:
        with gui.add_folder("Video", expand_by_default=False):
            self.status = gui.add_markdown("")
            self.upload = gui.add_upload_button(
                "Upload video", icon=viser.Icon.UPLOAD, mime_type="video/*"
            )
            self.fps = gui.add_number(
                "Frame rate (fps, 0 = file's)", 0.0, min=0.0, max=240.0, step=0.1
            )
            self.calibration = CalibrationControls(gui)
            self.analysis = AnalysisControls(gui)
            self.trajectory = TrajectoryFileControls(gui)

    def handles(self) -> dict[str, object]:
        """The controls tests drive, by label."""
        return {
            "Upload video": self.upload,
            "Open calibration": self.calibration.upload,
            "Image point (px)": self.calibration.points.image_point,
            "Floor point (m)": self.calibration.points.floor_point,
            "Add point": self.calibration.points.add,
            "Analyze video": self.analysis.analyze,
            "Cancel": self.analysis.cancel,
            "video progress": self.analysis.progress_bar,
            "Import tracks": self.trajectory.upload,
            "Track format": self.trajectory.format,
        }


__all__ = [
    "NO_POINT",
    "AnalysisControls",
    "CalibrationControls",
    "CalibrationPointControls",
    "ChessboardControls",
    "MarkerControls",
    "TrajectoryFileControls",
    "VideoControls",
]
