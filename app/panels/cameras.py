"""The Cameras panel: pick a camera, move it by a click on the floor, turn it, lock it.

Placing a camera by hand must be easy and safe (issue 14: 15-pixel handles, two drags meant to
move a camera tilted it, a right-button pan turned and locked it). So:

- **Move**: pick a camera, press "Move", click its new spot on the floor. The camera keeps its
  height and angles; it is locked there and the others re-optimise around it.
- **Turn**: the picked camera alone has handles in the view: arrows and a square to slide it,
  and a larger ring apart from them that turns it about the vertical (no handle tilts it).
  "Yaw (°)", "Pitch (°)" and "Height (m)" set the angles and height exactly.
- **Looking around never edits**: with no camera picked (the default) there are no handles at
  all, so any drag orbits (left), pans (right) or zooms (wheel) the view.

The page says this in the panel (`GESTURES`). A locked camera becomes a `cameras.fixed` pose
of the design: the optimizer keeps it while it moves the others; "Lock camera" releases it.
"""

from __future__ import annotations

import viser

from vantage.app.panels.context import (
    AppContext,
    ProblemNote,
    guarded_edit,
    notify,
    user_event,
)
from vantage.app.state import Snapshot
from vantage.app.viser_workarounds import set_value
from vantage.core.model import limits

NO_CAMERA = "(none)"
MOVE = "Move (click the floor)"
GESTURES = (
    "**In the view:** left-drag orbits, right-drag pans, the wheel zooms; none of these edits. "
    "**To place a camera:** pick it below, press *Move*, then click its new spot on the floor. "
    "The picked camera shows handles: drag the arrows or square to slide it, the large ring "
    "to turn it. A camera placed by hand is locked; untick *Lock camera* to let the optimizer "
    "move it again."
)


class CamerasPanel:
    """The "Cameras" folder: the camera dropdown, Move, its angles and height, and its lock."""

    def __init__(self, ctx: AppContext) -> None:
        self._ctx = ctx
        self._state = ctx.state
        gui = ctx.server.gui
        with gui.add_folder("Cameras"):
            gui.add_markdown(GESTURES)
            self.chosen = gui.add_dropdown("Camera", [NO_CAMERA], initial_value=NO_CAMERA)
            self.move = gui.add_button(MOVE, icon=viser.Icon.ARROWS_MOVE, disabled=True)
            self.yaw = gui.add_number(
                "Yaw (°)", 0.0, min=-180.0, max=180.0, step=1.0, disabled=True
            )
            self.pitch = gui.add_number(
                "Pitch (°)",
                0.0,
                min=limits.PITCH_DEG.low,
                max=limits.PITCH_DEG.high,
                step=1.0,
                disabled=True,
            )
            self.height = gui.add_number(
                "Height (m)",
                0.0,
                min=0.0,
                max=limits.MOUNT_HEIGHT_M.high,
                step=0.1,
                disabled=True,
            )
            self.pose_note = ProblemNote(gui)
            self.lock = gui.add_checkbox("Lock camera", False, disabled=True)
        self.chosen.on_update(user_event(self.on_camera_choice))
        self.move.on_click(user_event(self.on_move_click))
        self.yaw.on_update(user_event(self.on_angle_change))
        self.pitch.on_update(user_event(self.on_angle_change))
        self.height.on_update(user_event(self.on_angle_change))
        self.lock.on_update(user_event(self.on_lock_change))
        ctx.floor_actions.append(self.on_floor_point)
        ctx.on_snapshot(self.follow)

    # --- callbacks ------------------------------------------------------------------------------

    def on_camera_choice(self, client: viser.ClientHandle) -> None:
        value = self.chosen.value
        self._ctx.view.pick(None if value == NO_CAMERA else value)
        self.follow(None)

    def on_move_click(self, client: viser.ClientHandle) -> None:
        camera_id = self.chosen.value
        if camera_id == NO_CAMERA:
            return
        with self._ctx.drafts_lock:
            self._ctx.walk_drafts.pop(client.client_id, None)  # one floor-click action at a time
            self._ctx.camera_moves[client.client_id] = camera_id
        notify(client, "Move", f"Click {camera_id}'s new spot on the floor.")

    def on_floor_point(self, client: viser.ClientHandle, point: tuple[float, float]) -> bool:
        """A floor click: this browser's pending Move, if any (then the click is used up)."""
        with self._ctx.drafts_lock:
            camera_id = self._ctx.camera_moves.pop(client.client_id, None)
        if camera_id is None:
            return False
        try:
            if self._state.place_camera(camera_id, position=point):
                notify(
                    client,
                    "Move",
                    f"{camera_id} placed at ({point[0]:.1f}, {point[1]:.1f}) and locked.",
                )
        except ValueError as exc:  # the design refused the pose (VantageInputError)
            notify(client, "Camera not moved", str(exc), error=True)
        return True

    def on_angle_change(self, client: viser.ClientHandle) -> None:
        camera_id = self.chosen.value
        pose = next((p for p in self._state.poses if p.id == camera_id), None)
        if pose is None:
            return
        x, y, _ = pose.position
        yaw, pitch, height = (
            float(self.yaw.value),
            float(self.pitch.value),
            float(self.height.value),
        )
        if (yaw, pitch, height) == (
            round((pose.yaw_deg + 180.0) % 360.0 - 180.0, 1),
            round(pose.pitch_deg, 1),
            round(pose.position[2], 2),
        ):
            return  # the boxes following a new result, not a user's change
        guarded_edit(
            self.pose_note,
            lambda: self._state.place_camera(
                camera_id, position=(x, y, height), yaw_deg=yaw, pitch_deg=pitch
            ),
            lambda: self.follow(None),
            lambda: (
                f"yaw {pose.yaw_deg:.0f}°, pitch {pose.pitch_deg:.0f}°, "
                f"height {pose.position[2]:g} m"
            ),
        )

    def on_lock_change(self, client: viser.ClientHandle) -> None:
        if self.chosen.value != NO_CAMERA:
            self._state.set_camera_locked(self.chosen.value, bool(self.lock.value))

    # --- following the state --------------------------------------------------------------------

    def follow(self, snap: Snapshot | None) -> None:
        state = self._state
        poses = state.poses
        ids = tuple(p.id for p in poses)
        options = (NO_CAMERA, *ids)
        if tuple(self.chosen.options) != options:
            value = self.chosen.value
            self.chosen.options = options
            # A camera that is gone is unpicked (and loses its handles); none is picked for
            # the user: with no camera picked there are no handles to grab by accident.
            set_value(self.chosen, value if value in ids else NO_CAMERA)
            if self.chosen.value == NO_CAMERA:
                self._ctx.view.pick(None)
        pose = next((p for p in poses if p.id == self.chosen.value), None)
        has = pose is not None
        # Set only what changed: each assignment is a message to every page.
        for control in (self.move, self.yaw, self.pitch, self.height, self.lock):
            _set(control, "disabled", not has)
        _set(self.lock, "value", has and state.is_locked(self.chosen.value))
        if pose is not None:
            _set(self.yaw, "value", round((pose.yaw_deg + 180.0) % 360.0 - 180.0, 1))
            _set(self.pitch, "value", round(pose.pitch_deg, 1))
            _set(self.height, "value", round(pose.position[2], 2))


def _set(control: object, name: str, value: object) -> None:
    if getattr(control, name) != value:
        setattr(control, name, value)


def cameras_panel(ctx: AppContext) -> None:
    """Pick a camera, move it by a click on the floor, turn it, lock it."""
    panel = CamerasPanel(ctx)
    ctx.handles.update(
        {
            "Camera": panel.chosen,
            "Move": panel.move,
            "Yaw (°)": panel.yaw,
            "Pitch (°)": panel.pitch,
            "Height (m)": panel.height,
            "Lock camera": panel.lock,
            "cameras panel": panel,
        }
    )


__all__ = ["GESTURES", "MOVE", "CamerasPanel", "cameras_panel"]
