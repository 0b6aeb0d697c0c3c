"""The Vantage app: one viser server, one shared design, panels and a 3D view wired to it.

All browsers connected to a server share the same GUI controls and 3D scene (viser's server-level
API broadcasts both and replays them to late joiners), and every edit goes through the one
`DesignState`, so two architects on one server always look at the same design.
"""

from __future__ import annotations

import logging
import threading
from pathlib import Path

import viser

from vantage.app.panels import PANELS, AppContext
from vantage.app.render import SceneView
from vantage.app.state import DesignState, Engine, Snapshot
from vantage.core import jit_cache
from vantage.core.model import camera_rotation, wxyz_to_rotation, yaw_pitch_from_rotation
from vantage.core.model.scene import Scene

log = logging.getLogger(__name__)


class PortInUseError(RuntimeError):
    """The requested port is taken (viser would silently have moved to another one)."""


class VantageApp:
    """A running design session.

    Args:
        scene: the design to open.
        host, port: where to listen; the port must be free.
        save_path: the autosave file (None: no autosave).
        env_map: light the scene with viser's environment map; headless browsers (tests) render
            far faster without it.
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
        env_map: bool = True,
        live: bool = True,
        engine: Engine | None = None,
        verbose: bool = False,
        cold_start: bool | None = None,
    ):
        self.server = viser.ViserServer(host=host, port=port, verbose=verbose)
        if self.server.get_port() != port:
            taken = self.server.get_port()
            self.server.stop()
            raise PortInUseError(
                f"port {port} on {host} is already in use (try --port {taken} or stop the other "
                "server)"
            )
        self.host, self.port = host, port
        self.state = DesignState(scene, save_path=save_path, live=live, engine=engine)
        self._drag_lock = threading.Lock()
        self._drag_pitch: dict[str, float] = {}

        scene_api = self.server.scene
        scene_api.set_up_direction("+z")
        if not env_map:
            scene_api.configure_environment_map(None)
        self.server.gui.configure_theme(control_width="large")
        self.view = SceneView(self.server, on_camera_drag=self._on_camera_drag)
        if cold_start is None:  # the real engine on an empty numba cache compiles first
            cold_start = engine is None and not jit_cache.is_warm()
        self.ctx = AppContext(
            server=self.server, state=self.state, view=self.view, cold_start=cold_start
        )
        for build in PANELS:
            build(self.ctx)
        self.state.add_listener(self._on_snapshot)
        self.state.add_busy_listener(self._on_busy)
        self._frame_initial_camera(scene)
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
        self.view.draw(snap)
        for hook in self.ctx.snapshot_hooks:
            try:
                hook(snap)
            except Exception:
                log.exception("panel update failed")

    def _on_busy(self, busy: bool) -> None:
        for hook in self.ctx.busy_hooks:
            hook(busy)

    async def _on_camera_drag(self, camera_id: str, event: viser.TransformControlsEvent) -> None:
        # An async callback: viser runs these on its event loop in order, so "end" is never
        # overtaken by a late "update" (thread-pool callbacks may run out of order). The work
        # is an exact re-score, a millisecond or two.
        try:
            with self._drag_lock:
                if event.phase == "start" or camera_id not in self._drag_pitch:
                    self.view.set_dragging(camera_id, True)
                    self._drag_pitch[camera_id] = self.view.camera_pitch(camera_id)
                rotation = wxyz_to_rotation(event.target.wxyz) @ camera_rotation(
                    0.0, self._drag_pitch[camera_id]
                )
                yaw, pitch = yaw_pitch_from_rotation(rotation)
                x, y, z = (float(v) for v in event.target.position)
                self.state.drag_camera(camera_id, (x, y, max(0.05, z)), yaw, pitch)
                if event.phase == "end":
                    del self._drag_pitch[camera_id]
                    self.view.set_dragging(camera_id, False)
                    self.state.end_drag(camera_id)
        except Exception:
            log.exception("camera drag failed")

    def _frame_initial_camera(self, scene: Scene) -> None:
        """Browsers open looking at the floor plan from above one long side."""
        outline = scene.outline()
        xs = [p[0] for p in outline]
        ys = [p[1] for p in outline]
        cx, cy = (min(xs) + max(xs)) / 2.0, (min(ys) + max(ys)) / 2.0
        span = max(max(xs) - min(xs), max(ys) - min(ys), 5.0)
        cam = self.server.initial_camera
        # Aimed a little right of centre: the control panel covers the right of the page.
        cam.look_at = (cx + 0.12 * span, cy, 0.0)
        cam.position = (cx + 0.12 * span, cy - 0.6 * span, 0.55 * span)
        cam.up = (0.0, 0.0, 1.0)
