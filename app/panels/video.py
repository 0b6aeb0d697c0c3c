"""The Video panel: a video of people walking (or a trajectory file) -> walks in the design.

The work and its state are the GUI-free `VideoSession` (`vantage.app.video_session`); this
module gives the controls (`video_controls`) their behaviour and keeps them, and the first frame
in the scene (`video_frame`), in step with the session. The session reports changes from any
thread (the analysis runs on its own); `VideoPanel.refresh` redraws under one lock, in one
viser batch.

Uploads go through `vantage.app.viser_workarounds`: a video over the limit is refused as its
upload starts, and the bytes of every upload are dropped from its button once read.
"""

from __future__ import annotations

import functools
import logging
import threading
from collections.abc import Callable, Sequence

import viser

from vantage.app.panels.context import AppContext, notify, user_event
from vantage.app.panels.video_controls import NO_POINT, VideoControls
from vantage.app.panels.video_frame import FrameView
from vantage.app.render import draw_tracks
from vantage.app.video_session import (
    Correspondence,
    Outcome,
    VideoSession,
    max_video_bytes_from_env,
)
from vantage.app.viser_workarounds import refuse_oversize_uploads, release_upload, set_value
from vantage.core.video import Calibration, VideoError

log = logging.getLogger(__name__)

NOTIFICATION_SECONDS = 6.0
TRACKS_NODE = "/video/tracks"
OUTCOME_TITLES = {"done": "Video analysed", "cancelled": "Analysis cancelled"}


def video_panel(ctx: AppContext) -> None:
    """Video (or trajectory file) -> walks: upload, calibrate, analyse."""
    session = build_video_panel(ctx)
    ctx.close_hooks.append(session.close)  # removes the uploaded video's temporary folder


def build_video_panel(ctx: AppContext, *, max_bytes: int | None = None) -> VideoSession:
    """Add the "Video" folder and the first-frame image; returns the panel's `VideoSession`.

    Args:
        ctx: the app's `AppContext`.
        max_bytes: the upload limit (default: `VANTAGE_MAX_VIDEO_MB` or 500 MB); the session's
            `max_bytes` may be changed later (tests do).
    """
    limit = max_video_bytes_from_env() if max_bytes is None else max_bytes
    session = VideoSession(ctx.state, max_bytes=limit)
    panel = VideoPanel(ctx, session)
    ctx.handles.update({"video": session, **panel.controls.handles()})
    return session


def tell(
    client: viser.ClientHandle | None,
    title: str,
    body: str,
    *,
    error: bool = False,
    warning: bool = False,
) -> None:
    """`notify`, except that a browser gone meanwhile (a long analysis) is no error."""
    try:
        notify(client, title, body, error=error, warning=warning, seconds=NOTIFICATION_SECONDS)
    except Exception:  # the browser may have gone away meanwhile
        log.debug("notification to a closed client dropped", exc_info=True)


class VideoPanel:
    """The Video panel's behaviour: callbacks into the session, and following it."""

    def __init__(self, ctx: AppContext, session: VideoSession) -> None:
        self._ctx = ctx
        self._server, self._state, self.session = ctx.server, ctx.state, session
        self.controls = VideoControls(ctx.server.gui)
        self.frame = FrameView(ctx.server.scene)
        self._draw_lock = threading.RLock()
        self._tracks_key: tuple[int, ...] | None = None  # the tracks drawn (by identity)
        self._connect_uploads()
        self._connect_calibration()
        self._connect_analysis()
        session.on_change(self.safe_refresh)
        self.safe_refresh()

    # --- uploads ---------------------------------------------------------------------------------

    def _connect_uploads(self) -> None:
        c = self.controls
        refuse_oversize_uploads(
            self._server, c.upload, lambda: self.session.max_bytes, self._refuse_video
        )
        c.upload.on_upload(user_event(self.on_video_upload))
        c.calibration.upload.on_upload(user_event(self.on_calibration_upload))
        c.trajectory.upload.on_upload(user_event(self.on_tracks_upload))

    def _refuse_video(self, client: viser.ClientHandle | None, name: str, size: int) -> None:
        try:
            self.session.check_size(name, size)
        except VideoError as e:
            self._ctx.upload_outcome(
                client,
                self.controls.upload,
                "Video not loaded",
                f"{e} (nothing was kept)",
                error=True,
            )

    def on_video_upload(self, client: viser.ClientHandle) -> None:
        uploaded = self.controls.upload.value
        release_upload(self.controls.upload)
        try:
            info = self.session.load_video(uploaded.name, uploaded.content)
        except ValueError as e:
            self._ctx.upload_outcome(
                client, self.controls.upload, "Video not loaded", str(e), error=True
            )
            return
        self._ctx.upload_outcome(
            client,
            self.controls.upload,
            "Video loaded",
            f"{info.describe()}. Calibrate it, then press Analyze video.",
        )

    def on_calibration_upload(self, client: viser.ClientHandle) -> None:
        button = self.controls.calibration.upload
        uploaded = button.value
        release_upload(button)
        try:
            self.session.load_calibration(uploaded.name, uploaded.content)
        except ValueError as e:
            self._ctx.upload_outcome(client, button, "Calibration not loaded", str(e), error=True)
            return
        self._ctx.upload_outcome(
            client, button, "Calibration loaded", self.session.calibration_text()
        )

    def on_tracks_upload(self, client: viser.ClientHandle) -> None:
        trajectory = self.controls.trajectory
        uploaded = trajectory.upload.value
        release_upload(trajectory.upload)
        rate = float(trajectory.rate.value) or None
        self.session.replace_video_walks = bool(self.controls.analysis.replace_walks.value)
        try:
            outcome = self.session.import_tracks(
                uploaded.name, uploaded.content, str(trajectory.format.value), fps=rate
            )
        except ValueError as e:
            self._ctx.upload_outcome(
                client, trajectory.upload, "Tracks not imported", str(e), error=True
            )
            return
        # Walks off the floor (tracks in another frame than the plan's) stay on screen until
        # closed: a 6 s toast went by unread while the optimizer moved every camera outside.
        title = "Tracks imported: check the walks" if outcome.warning else "Tracks imported"
        self._ctx.upload_outcome(
            client, trajectory.upload, title, outcome.message, warning=outcome.warning
        )

    # --- calibration -----------------------------------------------------------------------------

    def _connect_calibration(self) -> None:
        cal = self.controls.calibration
        cal.points.view_frame.on_click(user_event(self.on_view_frame_click))
        self._server.scene.on_click()(self.on_frame_click)
        cal.points.add.on_click(user_event(self.on_add_point_click))
        cal.points.remove.on_click(user_event(self.on_remove_point_click))
        cal.points.clear.on_click(user_event(self.on_clear_points_click))
        cal.chessboard.find.on_click(user_event(self.on_find_chessboard_click))
        cal.markers.find.on_click(user_event(self.on_find_markers_click))
        cal.download.on_click(user_event(self.on_download_calibration_click))

    def on_view_frame_click(self, client: viser.ClientHandle) -> None:
        plane = self.frame.plane
        if plane is None:
            tell(client, "No frame", "Upload a video first.", error=True)
            return
        set_value(self.controls.analysis.show_frame, True)
        self._set_frame_visible(True)
        camera = client.camera
        position, look_at = plane.camera_view(float(camera.fov), float(camera.aspect))
        # Position first: viser moves look_at along with it (keeping the view direction).
        camera.position = position
        camera.look_at = look_at

    def on_frame_click(self, event: viser.SceneClickEvent) -> None:
        """A click on the first frame fills "Image point (px)" (other clicks are no concern)."""
        try:
            if not self.controls.analysis.show_frame.value:
                return
            pixel = self.frame.pixel_at(event.ray_origin, event.ray_direction)
            if pixel is None:
                return
            u, v = round(pixel[0], 1), round(pixel[1], 1)
            set_value(self.controls.calibration.points.image_point, (u, v))
            self.frame.pending = (u, v)
            self.safe_refresh()
            tell(
                event.client,
                "Point on the frame",
                f"Pixel ({u:.0f}, {v:.0f}): enter where it lies on the floor, then Add point.",
            )
        except Exception:
            log.exception("frame click failed")

    def on_add_point_click(self, client: viser.ClientHandle) -> None:
        points = self.controls.calibration.points
        try:
            n = self.session.add_point(points.image_point.value, points.floor_point.value)
        except ValueError as e:
            tell(client, "Point not added", str(e), error=True)
            return
        self.frame.pending = None
        left = max(0, 4 - n)
        more = f" {left} more needed." if left else ""
        tell(client, f"Point {n} added", self.session.calibration_text() + "." + more)

    def on_remove_point_click(self, client: viser.ClientHandle) -> None:
        chosen = self.controls.calibration.points.chosen.value
        if chosen != NO_POINT:
            self.session.remove_point(int(chosen) - 1)

    def on_clear_points_click(self, client: viser.ClientHandle) -> None:
        self.session.clear_points()

    def on_find_chessboard_click(self, client: viser.ClientHandle) -> None:
        self._calibrate(client, self._find_chessboard)

    def on_find_markers_click(self, client: viser.ClientHandle) -> None:
        self._calibrate(client, self._find_markers)

    def _find_chessboard(self) -> Calibration:
        board = self.controls.calibration.chessboard
        return self.session.calibrate_chessboard(
            (int(board.columns.value), int(board.rows.value)),
            float(board.square.value),
            origin_m=board.origin.value,
            yaw_deg=float(board.yaw.value),
        )

    def _find_markers(self) -> Calibration:
        markers = self.controls.calibration.markers
        return self.session.calibrate_aruco(str(markers.places.value), float(markers.size.value))

    def _calibrate(self, client: viser.ClientHandle, action: Callable[[], Calibration]) -> None:
        try:
            action()
        except ValueError as e:
            tell(client, "Not calibrated", str(e), error=True)
            return
        tell(client, "Calibrated", self.session.calibration_text())

    def on_download_calibration_click(self, client: viser.ClientHandle) -> None:
        try:
            data = self.session.calibration_bytes()
        except ValueError as e:
            tell(client, "No calibration", str(e), error=True)
            return
        client.send_file_download("calibration.json", data, save_immediately=True)

    # --- analysis and what the scene shows -------------------------------------------------------

    def _connect_analysis(self) -> None:
        analysis = self.controls.analysis
        analysis.analyze.on_click(user_event(self.on_analyze_click))
        analysis.cancel.on_click(user_event(self.on_cancel_click))
        analysis.show_tracks.on_update(self.on_show_tracks_change)
        analysis.show_frame.on_update(self.on_show_frame_change)

    def on_analyze_click(self, client: viser.ClientHandle) -> None:
        self.session.fps = float(self.controls.fps.value) or None
        self.session.replace_video_walks = bool(self.controls.analysis.replace_walks.value)
        try:
            self.session.start_analysis(on_finished=functools.partial(report_outcome, client))
        except ValueError as e:
            tell(client, "Cannot analyse yet", str(e), error=True)

    def on_cancel_click(self, client: viser.ClientHandle) -> None:
        self.session.cancel()

    def on_show_tracks_change(self, _event: object) -> None:
        handle = self._server.scene.get_handle_by_name(TRACKS_NODE)
        if handle is not None:
            handle.visible = bool(self.controls.analysis.show_tracks.value)

    def on_show_frame_change(self, _event: object) -> None:
        self._set_frame_visible(bool(self.controls.analysis.show_frame.value))

    def _set_frame_visible(self, visible: bool) -> None:
        self.frame.set_visible(visible)
        self.safe_refresh()

    # --- following the session -------------------------------------------------------------------

    def safe_refresh(self) -> None:
        try:
            self.refresh()
        except Exception:
            log.exception("video panel refresh failed")

    def refresh(self) -> None:
        """Show the session as it is now (called on any thread)."""
        with self._draw_lock, self._server.atomic():
            self._show_video()
            self._show_calibration()
            self._show_analysis()
            self._show_tracks()

    def _show_video(self) -> None:
        info = self.session.video
        limit = f"≤ {self.session.max_bytes / 2**20:.0f} MB"
        self.controls.status.content = (
            f"**{_markdown_text(info.describe())}**" if info else f"No video yet ({limit})."
        )
        visible = bool(self.controls.analysis.show_frame.value)
        self.frame.show_video(info, self._state.scene, visible=visible)

    def _show_calibration(self) -> None:
        cal = self.controls.calibration
        cal.status.content = _markdown_text(self.session.calibration_text())
        points = self.session.points
        cal.points.table.content = points_markdown(points)
        options = (NO_POINT, *(str(i + 1) for i in range(len(points))))
        if tuple(cal.points.chosen.options) != options:
            cal.points.chosen.options = options
            set_value(cal.points.chosen, options[-1])
        cal.points.remove.disabled = not points
        cal.points.clear.disabled = not points
        self.frame.show_points(points, visible=bool(self.controls.analysis.show_frame.value))

    def _show_analysis(self) -> None:
        analysis = self.controls.analysis
        running = self.session.running
        analysis.analyze.disabled = running
        self.controls.upload.disabled = running
        analysis.cancel.visible = running
        progress = self.session.progress
        analysis.progress_bar.visible = running
        if progress is not None:
            set_value(analysis.progress_bar, 100.0 * progress.fraction)
            analysis.progress_text.content = progress.describe()
        else:
            last = self.session.last_outcome
            analysis.progress_text.content = f"*{_markdown_text(last.message)}*" if last else ""

    def _show_tracks(self) -> None:
        tracks = self.session.tracks
        key = tuple(id(t) for t in tracks)
        if key != self._tracks_key:
            self._tracks_key = key
            visible = bool(self.controls.analysis.show_tracks.value)
            draw_tracks(self._server, [t.xy for t in tracks], visible=visible, name=TRACKS_NODE)


def report_outcome(client: viser.ClientHandle, outcome: Outcome) -> None:
    """Tell the browser that started an analysis how it ended (on the analysis thread)."""
    title = OUTCOME_TITLES.get(outcome.kind, "Video analysis failed")
    if outcome.warning:
        title += ": check the walks"
    tell(client, title, outcome.message, error=outcome.kind == "failed", warning=outcome.warning)


def points_markdown(points: Sequence[Correspondence]) -> str:
    """The calibration points as a table: image pixel and floor point of each."""
    if not points:
        return "*No points yet.*"
    rows = ["| # | Image u, v (px) | Floor x, y (m) |", "|---|---|---|"]
    for i, p in enumerate(points, start=1):
        rows.append(
            f"| {i} | {p.image[0]:.1f}, {p.image[1]:.1f} | {p.floor[0]:.2f}, {p.floor[1]:.2f} |"
        )
    return "\n".join(rows)


def _markdown_text(text: str) -> str:
    """Text (a file name, a message) shown literally in Markdown."""
    return text.replace("|", "\\|").replace("*", "\\*").replace("_", "\\_")


__all__ = ["VideoPanel", "build_video_panel", "points_markdown", "video_panel"]
