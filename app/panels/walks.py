"""The Walks panel: draw walks on the floor, select them by clicking, weigh and delete them.

"Add walk" is per browser: the next two floor clicks of that browser are the walk's start and
end (`AppContext.walk_drafts`). Any other click on the floor selects the nearest walk within
`WALK_PICK_RADIUS_M` (unless the Cameras panel is waiting for a camera's new spot).

"Clear walks" asks first (a dialog in that browser only): it removes every walk at once. It and
every other edit can be undone (the History buttons, Ctrl+Z).
"""

from __future__ import annotations

import logging
import math

import numpy as np
import viser

from vantage.app.panels.context import (
    AppContext,
    ProblemNote,
    clamp,
    guarded_edit,
    notify,
    user_event,
)
from vantage.app.state import DesignState, Snapshot
from vantage.app.viser_workarounds import set_value
from vantage.core.model import distances_to_segments, floor_point, limits

log = logging.getLogger(__name__)

WALK_PICK_RADIUS_M = 1.0
WEIGHT_RANGE = limits.WALK_WEIGHT.bounds  # the file reader's range
NO_WALK = "(none)"


class WalksPanel:
    """The "Walks" folder and the floor clicks that draw and pick walks."""

    def __init__(self, ctx: AppContext) -> None:
        self._ctx, self._state = ctx, ctx.state
        gui = ctx.server.gui
        with gui.add_folder("Walks"):
            self.add = gui.add_button("Add walk", icon=viser.Icon.PLUS)
            self.selected = gui.add_dropdown("Walk", [NO_WALK], initial_value=NO_WALK)
            # A number box, not a slider: weights run from 0 to 1000 (a video walk's weight is
            # how many tracks it stands for), too wide a range to drag to 0.1.
            self.weight = gui.add_number(
                "Weight", 1.0, min=WEIGHT_RANGE[0], max=WEIGHT_RANGE[1], step=0.1, disabled=True
            )
            self.weight_note = ProblemNote(gui)
            self.delete = gui.add_button("Delete walk", disabled=True, icon=viser.Icon.TRASH)
            self.clear = gui.add_button("Clear walks", color="red")
        self.add.on_click(user_event(self.on_add_walk_click))
        ctx.server.scene.on_click()(self.on_floor_click)
        self.selected.on_update(user_event(self.on_walk_choice))
        self.weight.on_update(user_event(self.on_weight_change))
        self.delete.on_click(user_event(self.on_delete_click))
        self.clear.on_click(user_event(self.on_clear_click))
        self._shown_walk: object = object()  # (walk id, loaded revision) the weight slider shows
        ctx.on_snapshot(self.follow)

    def on_add_walk_click(self, client: viser.ClientHandle) -> None:
        with self._ctx.drafts_lock:
            self._ctx.camera_moves.pop(client.client_id, None)  # one floor-click action at a time
            self._ctx.walk_drafts[client.client_id] = None
        notify(client, "Add walk", "Click the walk's start on the floor, then its end.")

    def on_floor_click(self, event: viser.SceneClickEvent) -> None:
        try:
            point = floor_point(event.ray_origin, event.ray_direction)
            if point is None:
                return
            if event.client is not None and any(
                action(event.client, point) for action in list(self._ctx.floor_actions)
            ):
                return  # used by another panel (a camera's Move)
            if not self._draft_walk(event.client, point):
                select_walk_near(self._state, point)
        except Exception:
            log.exception("floor click failed")

    def _draft_walk(self, client: viser.ClientHandle, point: tuple[float, float]) -> bool:
        """A click while drawing a walk: its start, or its end (then the walk is added).

        Returns:
            False if this browser is not drawing a walk (the click picks a walk instead).
        """
        ctx = self._ctx
        with ctx.drafts_lock:
            drafting = client.client_id in ctx.walk_drafts
            start = ctx.walk_drafts.get(client.client_id)
            if drafting and start is None:
                ctx.walk_drafts[client.client_id] = point
            elif drafting:
                del ctx.walk_drafts[client.client_id]
        if not drafting:
            return False
        if start is None:
            notify(
                client, "Add walk", f"Start at ({point[0]:.1f}, {point[1]:.1f}); now click its end."
            )
        elif math.dist(start, point) < 0.1:
            notify(client, "Add walk", "Start and end are the same point; walk not added.")
        else:
            self._state.add_walk(start, point)
        return True

    def on_walk_choice(self, client: viser.ClientHandle) -> None:
        value = self.selected.value
        self._state.select_walk(None if value == NO_WALK else value)

    def on_weight_change(self, client: viser.ClientHandle) -> None:
        state = self._state
        walk_id = state.selected_walk
        if walk_id is None:
            return
        weight = float(self.weight.value)

        def weight_now() -> float:
            return next((w.weight for w in state.scene.walks if w.id == walk_id), 1.0)

        def revert() -> None:
            set_value(self.weight, weight_now())

        guarded_edit(
            self.weight_note,
            lambda: state.set_walk_weight(walk_id, weight),
            revert,
            lambda: f"weight {weight_now():g}",
        )

    def on_delete_click(self, client: viser.ClientHandle) -> None:
        walk_id = self._state.selected_walk
        if walk_id is not None:
            self._state.delete_walk(walk_id)

    def on_clear_click(self, client: viser.ClientHandle) -> None:
        """Ask first, in this browser only: clearing removes every walk at once."""
        count = len(self._state.scene.walks)
        if count == 0:
            return
        with client.gui.add_modal("Clear all walks?") as modal:
            client.gui.add_markdown(
                f"This removes all **{count}** walks of the design. Undo (Ctrl+Z) brings them back."
            )
            confirm = client.gui.add_button("Remove all walks", color="red")
            cancel = client.gui.add_button("Keep the walks")

        @confirm.on_click
        def _(_event: object) -> None:
            modal.close()
            self._state.clear_walks()

        @cancel.on_click
        def _(_event: object) -> None:
            modal.close()

    def follow(self, snap: Snapshot) -> None:
        state = self._state
        walks = state.scene.walks
        ids = [w.id for w in walks]
        options = (NO_WALK, *ids)
        if tuple(self.selected.options) != options:
            self.selected.options = options
        current = state.selected_walk
        set_value(self.selected, current if current in ids else NO_WALK)
        walk = next((w for w in walks if w.id == current), None)
        self.weight.disabled = walk is None
        self.delete.disabled = walk is None
        # The weight slider follows a newly selected walk only, not its own drags (the reason is
        # in DesignPanel.follow).
        if walk is not None and self._shown_walk != (current, state.loaded_revision):
            set_value(self.weight, clamp(round(walk.weight, 1), *WEIGHT_RANGE))
        self._shown_walk = (current, state.loaded_revision)

    def handles(self) -> dict[str, object]:
        return {
            "Add walk": self.add,
            "Walk": self.selected,
            "Weight": self.weight,
            "Delete walk": self.delete,
            "Clear walks": self.clear,
        }


def select_walk_near(state: DesignState, point: tuple[float, float]) -> None:
    """Select the walk nearest to a floor point if it is within the pick radius, else none."""
    walks = state.scene.walks
    if not walks:
        return
    starts = np.array([w.start for w in walks], dtype=np.float64)
    ends = np.array([w.end for w in walks], dtype=np.float64)
    d = distances_to_segments(point, starts, ends)
    i = int(d.argmin())
    state.select_walk(walks[i].id if d[i] <= WALK_PICK_RADIUS_M else None)


def walks_panel(ctx: AppContext) -> None:
    """Draw walks on the floor, select them by clicking, weigh and delete them."""
    ctx.handles.update(WalksPanel(ctx).handles())


__all__ = ["WALK_PICK_RADIUS_M", "WalksPanel", "walks_panel"]
