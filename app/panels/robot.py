"""The Robot panel: send a planned camera to a robot that carries it, follow it, cancel it.

The work is `vantage.app.robot_session.RobotSession` (no viser), one per server: every browser
sees the same goal, status line and robot (drawn by `vantage.app.robot_view`). "Send to robot"
returns at once — the robot client connects and drives on its own thread — and the status line
follows from the session's thread ("cam2: active, 3.4 m to go" … "cam2: succeeded, 0.12 m from
plan"). "Cancel" asks the robot to stop; on server shutdown the session cancels what still runs
(`AppContext.close_hooks`).

Which hosts: loopback always; others only when the scene's `robot.allowed_hosts` lists them or
the "Allowed hosts" field does. The field is this server session's and is not saved: a host a
project should keep driving belongs in its scene, where it is reviewed with the rest.
"""

from __future__ import annotations

import logging
import threading

import viser

from vantage.app.panels.context import AppContext, notify, user_event
from vantage.app.robot_session import (
    DEFAULT_ENDPOINT,
    RobotRequestError,
    RobotSession,
    RobotView,
)
from vantage.app.robot_view import RobotSceneView
from vantage.app.state import Snapshot
from vantage.app.viser_workarounds import set_value
from vantage.core.model.scene import Scene

log = logging.getLogger(__name__)

NO_CAMERA = "(none)"


def robot_panel(ctx: AppContext) -> None:
    """Send a planned camera to a robot; its status and pose, live."""
    session = RobotSession(ctx.state)
    panel = RobotPanel(ctx, session)
    ctx.close_hooks.append(session.close)  # cancel the goal before the server goes
    ctx.handles.update({"robot": session, **panel.handles()})


class RobotPanel:
    """The "Robot" folder's behaviour, and the robot in the scene."""

    def __init__(self, ctx: AppContext, session: RobotSession) -> None:
        self._server, self._state, self.session = ctx.server, ctx.state, session
        self.view = RobotSceneView(ctx.server)
        self._lock = threading.Lock()
        gui = ctx.server.gui
        with gui.add_folder("Robot", expand_by_default=False):
            gui.add_markdown(
                "Drive a robot so that the camera it carries ends at a planned camera's position "
                "and yaw (its height and pitch are the robot's own). `sim://` is a simulated "
                "robot in this server (`sim://?time_scale=20` runs it faster); `ws://host:9090` "
                "rosbridge (ROS 2, Nav2); `http://host:port` the JSON API."
            )
            self.endpoint = gui.add_text("Endpoint", DEFAULT_ENDPOINT)
            self.allowed = gui.add_text(
                "Allowed hosts",
                "",
                hint="hosts besides this machine, comma-separated (not saved; the scene's "
                "robot.allowed_hosts count too)",
            )
            self.camera = gui.add_dropdown("Robot camera", [NO_CAMERA], initial_value=NO_CAMERA)
            self.send = gui.add_button("Send to robot", icon=viser.Icon.SEND)
            self.cancel = gui.add_button("Cancel", color="red", icon=viser.Icon.X, disabled=True)
            self.status = gui.add_markdown(status_markdown(RobotView()))
        self.send.on_click(user_event(self.on_send_click))
        self.cancel.on_click(user_event(self.on_cancel_click))
        session.on_change(self.show)
        ctx.on_snapshot(self.follow)

    def on_send_click(self, client: viser.ClientHandle) -> None:
        camera = str(self.camera.value)
        if camera == NO_CAMERA:
            notify(client, "Not sent", "No camera to send yet.", error=True)
            return
        hosts = [h for h in str(self.allowed.value).replace(";", ",").split(",") if h.strip()]
        try:
            view = self.session.send(str(self.endpoint.value), camera, allowed_hosts=hosts)
        except RobotRequestError as exc:
            notify(client, "Not sent", str(exc), error=True)
            return
        self.show(view)

    def on_cancel_click(self, client: viser.ClientHandle) -> None:
        if not self.session.cancel():
            notify(client, "Nothing to cancel", "No goal is running.")

    def follow(self, snap: Snapshot) -> None:
        """The camera choices follow the design's cameras; a robot that has stopped is no
        longer drawn once another floor plan replaces the one it drove on."""
        ids = tuple(c.pose.id for c in snap.placements.cameras)
        options = (*ids,) if ids else (NO_CAMERA,)
        view = self.session.view()  # before our lock: the session calls `show` under its own
        with self._lock:
            if tuple(self.camera.options) != options:
                value = self.camera.value
                self.camera.options = options
                set_value(self.camera, value if value in ids else options[0])
            if not drawn_on(view, snap.scene):
                self.view.draw(RobotView(), snap.scene)  # removes it

    def show(self, view: RobotView) -> None:
        """Reflect the session's view (on the session's thread, or a callback's)."""
        try:
            with self._lock, self._server.atomic():
                self.status.content = status_markdown(view)
                self.cancel.disabled = not view.running
                self.send.disabled = view.running
                scene = self._state.scene
                self.view.draw(view if drawn_on(view, scene) else RobotView(), scene)
        except Exception:
            log.exception("robot panel update failed")

    def handles(self) -> dict[str, object]:
        return {
            "Endpoint": self.endpoint,
            "Allowed hosts": self.allowed,
            "Robot camera": self.camera,
            "Send to robot": self.send,
            "Robot cancel": self.cancel,
            "Robot status": self.status,
        }


def drawn_on(view: RobotView, scene: Scene) -> bool:
    """Whether the robot belongs in the 3D view of `scene`: a stopped robot's map coordinates
    belong to the floor plan its goal was planned on, not to another one opened since (a review
    found the demo's robot standing beside the office plan after "Open scene"). A running one
    stays drawn: it is still driving, and its status says where to."""
    return view.running or view.outline is None or view.outline == tuple(scene.outline())


def status_markdown(view: RobotView) -> str:
    """The status lines as the panel shows them (one per line, markdown-escaped)."""
    return "  \n".join(_markdown_text(line) for line in view.lines())


def _markdown_text(text: str) -> str:
    return text.replace("|", "\\|").replace("*", "\\*").replace("_", "\\_")


__all__ = ["RobotPanel", "drawn_on", "robot_panel", "status_markdown"]
