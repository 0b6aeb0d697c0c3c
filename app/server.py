"""The Vantage app: one viser server, one shared design, panels and a 3D view wired to it.

All browsers connected to a server share the same GUI controls and 3D scene (viser's server-level
API broadcasts both and replays them to late joiners), and every edit goes through the one
`DesignState`, so two architects on one server always look at the same design.
"""

from __future__ import annotations

import logging
import math
import threading
from pathlib import Path

import numpy as np
import viser

from vantage.app.panels import PANELS, AppContext
from vantage.app.panels.context import clear_problem_notes, track_problem_notes
from vantage.app.panels.design import kernels_note
from vantage.app.ports import port_is_free
from vantage.app.render import SceneView
from vantage.app.state import DesignState, Engine, Snapshot
from vantage.app.viser_workarounds import UploadToasts
from vantage.core.io import VantageInputError
from vantage.core.model import camera_rotation, wxyz_to_rotation, yaw_pitch_from_rotation
from vantage.core.model.scene import Scene, drawn_height
from vantage.core.model.view_framing import frame_points

# The control panel floats over the right of the page: viser's "large" width is 24 em of 16 px,
# plus its margins. The default view frames the floor plan in the canvas left of it.
PANEL_PX = 24 * 16 + 32
VIEW_ELEVATION_DEG = 42.0  # the default view looks down from above the floor's near long side
DEFAULT_VIEWPORT = (1400, 900)  # for the first paint, before a browser says its size

log = logging.getLogger(__name__)


class PortInUseError(RuntimeError):
    """The requested port is taken (viser would silently have moved to another one)."""


class VantageApp:
    """A running design session.

    Args:
        scene: the design to open.
        host, port: where to listen; the port must be free (0: any free port, chosen by the
            system when viser binds, so two servers started at once never race for a number;
            `port` then says which).
        save_path: the autosave file (None: no autosave).
        env_map: light the scene with viser's environment map (off by default: software-
            rendered browsers, headless ones included, draw every frame several times slower
            with it; `vantage serve --env-map` turns it on).
        live: start with "Live" on.
        engine: core functions to use (tests substitute fakes).
        cold_start: say on the page that the first result waits for numba to compile the
            kernels (None: when the real engine finds the cache empty).
    """

    def __init__(
        self,
        scene: Scene,
        *,
        host: str = "127.0.0.1",
        port: int = 8080,
        save_path: Path | None = None,
        env_map: bool = False,
        live: bool = True,
        engine: Engine | None = None,
        verbose: bool = False,
        cold_start: bool | None = None,
    ):
        if port != 0 and not port_is_free(host, port):
            # Checked before viser starts: viser would take the next port and print its banner
            # for it before this message (issue 14).
            raise PortInUseError(
                f"port {port} on {host} is already in use (try another --port or stop the "
                "other server)"
            )
        self.server = viser.ViserServer(host=host, port=port, verbose=verbose)
        if port != 0 and self.server.get_port() != port:  # taken after the check
            taken = self.server.get_port()
            self.server.stop()
            raise PortInUseError(
                f"port {port} on {host} is already in use (try --port {taken} or stop the other "
                "server)"
            )
        self.host, self.port = host, self.server.get_port()
        self.state = DesignState(scene, save_path=save_path, live=live, engine=engine)
        self._drag_lock = threading.Lock()
        self._drag_active: set[str] = set()  # cameras whose handle is being dragged

        scene_api = self.server.scene
        scene_api.set_up_direction("+z")
        if not env_map:
            scene_api.configure_environment_map(None)
        self.server.gui.configure_theme(control_width="large")
        self.view = SceneView(self.server, on_camera_drag=self._on_camera_drag)
        compile_note = kernels_note if engine is None else None
        if cold_start is None:  # the real engine on an empty numba cache compiles first
            cold_start = compile_note is not None and bool(compile_note(scene))
        self.ctx = AppContext(
            server=self.server,
            state=self.state,
            view=self.view,
            cold_start=cold_start,
            compile_note=compile_note,
            upload_toasts=UploadToasts(self.server),
        )
        for build in PANELS:
            build(self.ctx)
        self._generation_seen = -1  # the newest design generation drawn (`_on_snapshot`)
        track_problem_notes(self.server.gui, lambda: self.state.generation)
        self.state.add_listener(self._on_snapshot)
        self.state.add_busy_listener(self._on_busy)
        self._framed: set[int] = set()  # clients whose view was framed to their page's size
        # ... and whose framing has been sent: a view set after this is not overridden by it.
        self.framed_clients: set[int] = set()
        self._frame_initial_camera(scene)
        self.server.on_client_connect(self._on_client_connect)
        self.state.show_design()  # the floor and walks at once; cameras follow with the result
        self.state.recompute()

    @property
    def url(self) -> str:
        return f"http://{self.host}:{self.port}"

    def stop(self) -> None:
        for hook in self.ctx.close_hooks:
            try:
                hook()
            except Exception:
                log.exception("panel close failed")
        self.state.close()
        self.server.stop()

    def _on_snapshot(self, snap: Snapshot) -> None:
        if snap.generation > self._generation_seen:  # a new edit taken: old refusals are stale
            self._generation_seen = snap.generation
            clear_problem_notes(self.server.gui, snap.generation)
        self.view.draw(snap)
        for hook in self.ctx.snapshot_hooks:
            try:
                hook(snap)
            except Exception:
                log.exception("panel update failed")

    def _on_busy(self, busy: bool) -> None:
        for hook in self.ctx.busy_hooks:
            hook(busy)

    async def _on_camera_drag(
        self, camera_id: str, kind: str, event: viser.TransformControlsEvent
    ) -> None:
        """The picked camera's handles: "move" slides it on the floor plane (keeping its
        height and angles), "turn" turns it about the vertical (keeping its place and pitch).

        An async callback: viser runs these on its event loop in order, so "end" is never
        overtaken by a late "update" (thread-pool callbacks may run out of order). The work is
        an exact re-score, a millisecond or two; on release the camera is locked there."""
        try:
            with self._drag_lock:
                if event.phase == "start" or camera_id not in self._drag_active:
                    self.view.set_dragging(camera_id, True)
                    self._drag_active.add(camera_id)
                pose = self.view.camera_pose(camera_id)
                if pose is None:
                    return
                x, y, z = pose.position
                yaw, pitch = pose.yaw_deg, pose.pitch_deg
                if kind == "move":
                    x, y = (float(v) for v in event.target.position[:2])
                else:
                    rotation = wxyz_to_rotation(event.target.wxyz) @ camera_rotation(0.0, 0.0)
                    yaw, _ = yaw_pitch_from_rotation(rotation)
                self.state.drag_camera(camera_id, (x, y, z), yaw, pitch)
                if event.phase == "end":
                    self._drag_active.discard(camera_id)
                    self.view.set_dragging(camera_id, False)
                    self.state.end_drag(camera_id)
        except VantageInputError as exc:
            log.info("camera drag refused: %s", exc)
        except Exception:
            log.exception("camera drag failed")

    def _frame_initial_camera(self, scene: Scene) -> None:
        """Browsers open looking at the floor plan from above one long side, the plan inside
        the canvas left of the control panel (for the usual page size until a browser says
        its own; `_on_client_connect` then frames it for that page)."""
        position, look_at = self.framed_view(scene, math.radians(75.0), *DEFAULT_VIEWPORT)
        cam = self.server.initial_camera
        cam.look_at = look_at
        cam.position = position
        cam.up = (0.0, 0.0, 1.0)

    @staticmethod
    def framed_view(
        scene: Scene, fov_rad: float, width_px: int, height_px: int
    ) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """(position, look_at) showing the floor plan and what stands on it in the part of a
        `width_px` x `height_px` canvas that the control panel leaves free."""
        outline = np.asarray(scene.outline(), dtype=np.float64)
        x0, y0 = outline.min(axis=0)
        x1, y1 = outline.max(axis=0)
        top = drawn_height(None, scene)
        corners = [(x, y) for x in (x0, x1) for y in (y0, y1)]
        points = np.array([(x, y, z) for x, y in corners for z in (0.0, top)])
        free = max(0.35, (width_px - PANEL_PX) / max(width_px, 1))
        margin = 24.0 / max(width_px, 1)  # 12 px each side, in the -1..1 units
        box = (-1.0 + margin, -1.0 + 2.0 * free - margin, -0.92, 0.86)
        el = math.radians(VIEW_ELEVATION_DEG)
        direction = (0.0, math.cos(el), -math.sin(el))
        return frame_points(points, direction, fov_rad, width_px / max(height_px, 1), box)

    def _on_client_connect(self, client: viser.ClientHandle) -> None:
        """Frame the floor for this page's own size once it reports its camera."""

        def on_camera(camera: viser.CameraHandle) -> None:
            if client.client_id in self._framed:
                return
            width, height = int(camera.image_width), int(camera.image_height)
            if width <= 0 or height <= 0:
                return
            self._framed.add(client.client_id)
            try:
                position, look_at = self.framed_view(
                    self.state.scene, float(camera.fov), width, height
                )
                # Position first: viser moves look_at along with it (keeping the direction).
                camera.position = position
                camera.look_at = look_at
            except Exception:
                log.exception("framing the view failed")
            finally:
                self.framed_clients.add(client.client_id)

        client.camera.on_update(on_camera)
