"""The Floor plan panel: open a DXF, image or mesh plan; give an image its scale; download the
layout as DXF or as a printable PDF.

The work is `vantage.app.floor_plan_session.FloorPlanSession` (no viser); this module gives the
controls their behaviour and keeps the image plans in the scene (`vantage.app.underlay_view`)
in step with the session and the design.

**Image scale, two clicks.** "Pick on image" arms the next two scene clicks of *that* browser
(as "Add walk" does): each lands on the image waiting for its scale (drawn left of the floor
plan) or, once imported, on the scene's underlay, and fills "Point 1 (px)" then "Point 2 (px)".
The fields can be typed too. With "Distance (m)" between the points, "Apply scale" imports the
image. Clicks while not armed are the Walks panel's (they select walks).

Uploads are refused over the exchange module's size cap as they start
(`viser_workarounds.refuse_oversize_uploads`), and their bytes dropped from the button once
read.
"""

from __future__ import annotations

import logging
import math
import textwrap
import threading

import viser

from vantage.app.files import download_name
from vantage.app.floor_plan_session import (
    DRAWING_UNITS,
    FloorPlanSession,
    ImportOutcome,
    PendingImage,
)
from vantage.app.panels.context import AppContext, notify, user_event
from vantage.app.state import Snapshot
from vantage.app.underlay_view import UnderlayView
from vantage.app.viser_workarounds import refuse_oversize_uploads, release_upload, set_value
from vantage.core.io import VantageInputError
from vantage.core.model import floor_point
from vantage.core.model.scene import Scene

log = logging.getLogger(__name__)

FROM_FILE = "from the file"
PLAN_SUFFIXES = ".dxf,.png,.jpg,.jpeg,.obj,.glb,.gltf,.stl,.ply"
NOTIFICATION_SECONDS = 6.0


def floor_plan_panel(ctx: AppContext) -> None:
    """Open a floor plan (DXF, image, mesh); download the layout as DXF or PDF."""
    panel = FloorPlanPanel(ctx, FloorPlanSession(ctx.state))
    ctx.handles.update({"floor plan": panel.session, **panel.handles()})


class FloorPlanPanel:
    """The "Floor plan" folder and the scene clicks that pick scale points."""

    def __init__(self, ctx: AppContext, session: FloorPlanSession) -> None:
        self._server, self._state, self.session = ctx.server, ctx.state, session
        self.view = UnderlayView(ctx.server)
        self._lock = threading.RLock()
        self._picking: dict[int, int] = {}  # browser -> the point its next click sets (0, 1)
        gui = ctx.server.gui
        limit_mb = session.max_bytes / 2**20
        with gui.add_folder("Floor plan", expand_by_default=False):
            gui.add_markdown(
                f"A DXF drawing, an image (PNG, JPG) or a mesh (OBJ, GLB, STL, PLY), "
                f"≤ {limit_mb:g} MB. Its walls, obstacles and outline replace the design's "
                "floor; walks, lens and cameras stay."
            )
            self.upload = gui.add_upload_button(
                "Open floor plan", icon=viser.Icon.UPLOAD, mime_type=PLAN_SUFFIXES
            )
            self.units = gui.add_dropdown(
                "Drawing units", (FROM_FILE, *DRAWING_UNITS), initial_value=FROM_FILE
            )
            self.report = gui.add_markdown("")
            with gui.add_folder("Image scale", expand_by_default=False):
                self.image_status = gui.add_markdown("")
                self.view_image = gui.add_button("View image", icon=viser.Icon.EYE)
                self.pick = gui.add_button("Pick on image", icon=viser.Icon.POINTER)
                self.point1 = gui.add_vector2("Point 1 (px)", (0.0, 0.0), step=0.5)
                self.point2 = gui.add_vector2("Point 2 (px)", (0.0, 0.0), step=0.5)
                self.distance = gui.add_number("Distance (m)", 0.0, min=0.0, step=0.01)
                self.origin = gui.add_vector2("Point 1 lies at (m)", (0.0, 0.0), step=0.01)
                self.trace = gui.add_checkbox("Trace walls", False)
                self.apply = gui.add_button("Apply scale", icon=viser.Icon.CHECK)
            self.dxf = gui.add_button("Download DXF", icon=viser.Icon.DOWNLOAD)
            self.pdf = gui.add_button("Download plan (PDF)", icon=viser.Icon.DOWNLOAD)
        refuse_oversize_uploads(
            ctx.server, self.upload, lambda: self.session.max_bytes, self._refuse_upload
        )
        self.upload.on_upload(user_event(self.on_plan_upload))
        self.view_image.on_click(user_event(self.on_view_image_click))
        self.pick.on_click(user_event(self.on_pick_click))
        self.point1.on_update(lambda _event: self.safe_refresh())
        self.point2.on_update(lambda _event: self.safe_refresh())
        self.apply.on_click(user_event(self.on_apply_scale_click))
        self.dxf.on_click(user_event(self.on_download_dxf_click))
        self.pdf.on_click(user_event(self.on_download_pdf_click))
        ctx.server.scene.on_click()(self.on_scene_click)
        session.on_change(self.safe_refresh)
        ctx.on_snapshot(self.follow)
        self.safe_refresh()

    # --- opening a plan --------------------------------------------------------------------------

    def _refuse_upload(self, client: viser.ClientHandle | None, name: str, size: int) -> None:
        try:
            self.session.check_size(name, size)
        except VantageInputError as exc:
            tell(client, "Floor plan not opened", f"{exc} (the design is unchanged)", error=True)

    def on_plan_upload(self, client: viser.ClientHandle) -> None:
        uploaded = self.upload.value
        release_upload(self.upload)
        units = None if self.units.value == FROM_FILE else str(self.units.value)
        try:
            result = self.session.open(uploaded.name, uploaded.content, units=units)
        except VantageInputError as exc:
            tell(client, "Floor plan not opened", f"{exc} (the design is unchanged)", error=True)
            return
        if isinstance(result, PendingImage):
            w, h = result.size_px
            with self._lock:
                self._picking.pop(client.client_id, None)
            set_value(self.point1, (0.0, 0.0))
            set_value(self.point2, (0.0, 0.0))
            tell(
                client,
                "Image plan: give its scale",
                f'{result.name}: {w} × {h} px, drawn left of the floor plan. Under "Image '
                'scale": Pick on image, click two points a known distance apart, type the '
                "distance, then Apply scale.",
            )
            return
        self._opened(client, result)

    def _opened(self, client: viser.ClientHandle, outcome: ImportOutcome) -> None:
        tell(client, "Floor plan opened", outcome.summary(), error=False)
        frame_floor(client, self._state.scene)

    # --- image scale -----------------------------------------------------------------------------

    def on_view_image_click(self, client: viser.ClientHandle) -> None:
        plane = self.session.image_plane()
        if plane is None:
            tell(client, "No image", "Open a PNG or JPG floor plan first.", error=True)
            return
        camera = client.camera
        position, look_at = plane.camera_view(float(camera.fov), float(camera.aspect))
        # Position first: viser moves look_at along with it (keeping the view direction).
        camera.position = position
        camera.look_at = look_at

    def on_pick_click(self, client: viser.ClientHandle) -> None:
        if self.session.image_plane() is None:
            tell(client, "No image", "Open a PNG or JPG floor plan first.", error=True)
            return
        with self._lock:
            self._picking[client.client_id] = 0
        tell(client, "Pick on image", "Click the first point on the image, then the second.")

    def on_scene_click(self, event: viser.SceneClickEvent) -> None:
        """While this browser picks scale points, a click on the image sets the next one."""
        try:
            client = event.client
            with self._lock:
                which = self._picking.get(client.client_id)
            if which is None:
                return
            plane = self.session.image_plane()
            hit = floor_point(event.ray_origin, event.ray_direction)
            pixel = plane.pixel(*hit) if plane is not None and hit is not None else None
            if pixel is None:
                tell(client, "Pick on image", "That click missed the image; click on it.")
                return
            u, v = round(pixel[0], 1), round(pixel[1], 1)
            with self._lock:
                if which == 0:
                    self._picking[client.client_id] = 1
                else:
                    self._picking.pop(client.client_id, None)
            set_value(self.point1 if which == 0 else self.point2, (u, v))
            self.safe_refresh()
            more = "now click the second." if which == 0 else "type the distance, Apply scale."
            tell(client, f"Point {which + 1}", f"Pixel ({u:.1f}, {v:.1f}); {more}")
        except Exception:
            log.exception("scale point click failed")

    def on_apply_scale_click(self, client: viser.ClientHandle) -> None:
        (x1, y1), (x2, y2) = self.point1.value, self.point2.value
        try:
            outcome = self.session.apply_scale(
                (x1, y1, x2, y2),
                float(self.distance.value),
                origin_m=tuple(self.origin.value),
                extract_walls=bool(self.trace.value),
            )
        except VantageInputError as exc:
            tell(client, "Scale not applied", f"{exc} (the design is unchanged)", error=True)
            return
        self._opened(client, outcome)

    # --- drawings out ----------------------------------------------------------------------------

    def on_download_dxf_click(self, client: viser.ClientHandle) -> None:
        try:
            data = self.session.dxf_bytes()
        except VantageInputError as exc:
            tell(client, "No drawing", str(exc), error=True)
            return
        name = download_name(self._state.scene.name, "plan", "dxf")
        client.send_file_download(name, data, save_immediately=True)

    def on_download_pdf_click(self, client: viser.ClientHandle) -> None:
        tell(client, "Drawing the plan", "The PDF follows in a few seconds.")
        try:
            data = self.session.pdf_bytes()
        except VantageInputError as exc:
            tell(client, "No drawing", str(exc), error=True)
            return
        name = download_name(self._state.scene.name, "plan", "pdf")
        client.send_file_download(name, data, save_immediately=True)

    # --- following the session and the design ----------------------------------------------------

    def follow(self, snap: Snapshot) -> None:
        """The scene's underlay follows the design (another browser, an opened scene file)."""
        self.view.show_underlay(snap.scene.floor.extra.get("underlay"))
        self.safe_refresh()

    def safe_refresh(self) -> None:
        try:
            self.refresh()
        except Exception:
            log.exception("floor plan panel refresh failed")

    def refresh(self) -> None:
        with self._lock, self._server.atomic():
            pending = self.session.pending
            self.view.show_pending(
                pending.name if pending else None,
                pending.content if pending else None,
                pending.plane if pending else None,
            )
            plane = self.session.image_plane()
            points = [p for p in (self.point1.value, self.point2.value) if p != (0.0, 0.0)]
            self.view.show_points(plane, [(float(u), float(v)) for u, v in points])
            self.image_status.content = image_status(pending, plane is not None)
            self.apply.disabled = plane is None
            self.pick.disabled = plane is None
            self.view_image.disabled = plane is None
            last = self.session.current_import()
            self.report.content = report_markdown(last) if last else ""

    def handles(self) -> dict[str, object]:
        return {
            "Open floor plan": self.upload,
            "Drawing units": self.units,
            "Import report": self.report,
            "Image status": self.image_status,
            "View image": self.view_image,
            "Pick on image": self.pick,
            "Point 1 (px)": self.point1,
            "Point 2 (px)": self.point2,
            "Distance (m)": self.distance,
            "Point 1 lies at (m)": self.origin,
            "Trace walls": self.trace,
            "Apply scale": self.apply,
            "Download DXF": self.dxf,
            "Download plan (PDF)": self.pdf,
        }


def image_status(pending: PendingImage | None, has_image: bool) -> str:
    """What the "Image scale" folder says about the image the points are picked on."""
    if pending is not None:
        w, h = pending.size_px
        return (
            f"**{_markdown_text(pending.name)}**: {w} × {h} px, no scale yet. Pick two points a "
            "known distance apart (or type their pixels, x right, y down), type the distance."
        )
    if has_image:
        return "The floor's underlay: pick two points and a distance to scale it again."
    return "*Open a PNG or JPG plan to scale it here.*"


REPORT_COLUMNS = 50  # what the large control panel shows of a code block's line, about


def report_markdown(outcome: ImportOutcome) -> str:
    """The import report as the panel shows it: a summary, then the importer's lines, wrapped
    (the panel's code box cut longer lines off; a continuation is indented under its line)."""
    lines = [wrap_report_line(line) for line in outcome.lines()]
    body = "\n".join(lines).replace("```", "'''")
    return f"**{_markdown_text(outcome.summary())}**\n\n```\n{body}\n```"


def wrap_report_line(line: str, width: int = REPORT_COLUMNS) -> str:
    """`line` in lines of at most `width` characters (or one word each), continuations
    indented 4 more."""
    if len(line) <= width:
        return line
    indent = line[: len(line) - len(line.lstrip(" "))]
    return "\n".join(
        textwrap.wrap(
            line.strip(),
            width,
            initial_indent=indent,
            subsequent_indent=indent + "    ",
            break_long_words=False,  # a file name stays whole, even if it runs over
            break_on_hyphens=False,
        )
    )


def frame_floor(client: viser.ClientHandle, scene: Scene) -> None:
    """Point one browser's view at a floor it has just opened (it may lie far from the last),
    framed as a page is on opening: the whole plan in the canvas left of the control panel, for
    this page's size. (A rougher framing left the right of the office plan under the panel.)"""
    # Imported here: the server module imports the panels.
    from vantage.app.server import DEFAULT_VIEWPORT, VantageApp

    try:
        camera = client.camera
        width, height = int(camera.image_width), int(camera.image_height)
        if width <= 0 or height <= 0:
            width, height = DEFAULT_VIEWPORT
        position, look_at = VantageApp.framed_view(scene, float(camera.fov), width, height)
        if not all(math.isfinite(v) for v in (*position, *look_at)):
            return
        # Position first: viser moves look_at along with it (keeping the direction).
        camera.position = position
        camera.look_at = look_at
    except Exception:  # the browser may have gone meanwhile
        log.debug("could not frame the new floor", exc_info=True)


def tell(client: viser.ClientHandle | None, title: str, body: str, *, error: bool = False) -> None:
    """`notify`, except that a browser gone meanwhile is no error."""
    try:
        notify(client, title, body, error=error, seconds=NOTIFICATION_SECONDS)
    except Exception:
        log.debug("notification to a closed client dropped", exc_info=True)


def _markdown_text(text: str) -> str:
    return text.replace("|", "\\|").replace("*", "\\*").replace("_", "\\_")


__all__ = ["FloorPlanPanel", "floor_plan_panel", "image_status", "report_markdown"]
