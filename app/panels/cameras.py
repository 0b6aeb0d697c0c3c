"""The Cameras panel: pick a camera and lock it where it is; dragging one in the view locks it too.

A locked camera becomes a `cameras.fixed` pose of the design: the optimizer keeps it while it
moves the others.
"""

from __future__ import annotations

import viser

from vantage.app.panels.context import AppContext, user_event
from vantage.app.state import Snapshot

NO_CAMERA = "(none)"


class CamerasPanel:
    """The "Cameras" folder: the camera dropdown and its lock."""

    def __init__(self, ctx: AppContext) -> None:
        self._state = ctx.state
        gui = ctx.server.gui
        with gui.add_folder("Cameras"):
            gui.add_markdown("Drag a camera's handles to move or turn it; it is then locked.")
            self.chosen = gui.add_dropdown("Camera", [NO_CAMERA], initial_value=NO_CAMERA)
            self.lock = gui.add_checkbox("Lock camera", False, disabled=True)
        self.chosen.on_update(user_event(self.on_camera_choice))
        self.lock.on_update(user_event(self.on_lock_change))
        ctx.on_snapshot(self.follow)

    def on_camera_choice(self, client: viser.ClientHandle) -> None:
        self.follow(None)

    def on_lock_change(self, client: viser.ClientHandle) -> None:
        if self.chosen.value != NO_CAMERA:
            self._state.set_camera_locked(self.chosen.value, bool(self.lock.value))

    def follow(self, snap: Snapshot | None) -> None:
        state = self._state
        ids = tuple(p.id for p in state.poses)
        options = (NO_CAMERA, *ids)
        if tuple(self.chosen.options) != options:
            value = self.chosen.value
            self.chosen.options = options
            self.chosen.value = value if value in ids else (ids[0] if ids else NO_CAMERA)
        has = self.chosen.value in ids
        self.lock.disabled = not has
        self.lock.value = has and state.is_locked(self.chosen.value)


def cameras_panel(ctx: AppContext) -> None:
    """Pick a camera and lock it where it is; dragging one in the view locks it too."""
    panel = CamerasPanel(ctx)
    ctx.handles.update({"Camera": panel.chosen, "Lock camera": panel.lock})


__all__ = ["CamerasPanel", "cameras_panel"]
