"""The History row: undo and redo of design edits (buttons, and Ctrl+Z / Ctrl+Shift+Z / Ctrl+Y).

The history itself is the state's (`DesignState.undo`, `redo`: a bounded list of designs, a
slider drag one step); this panel only offers it. viser has no keyboard events, so the
shortcuts are a small script in the page (`viser_workarounds.run_page_script`) that clicks the
buttons; a shortcut typed into a text box is left to the box (its own text undo).
"""

from __future__ import annotations

import viser

from vantage.app.panels.context import AppContext, user_event
from vantage.app.viser_workarounds import run_page_script

UNDO, REDO = "Undo", "Redo"

# Runs once per page (late joiners get it too). It finds the buttons by their text, so it needs
# nothing from viser but the rendered page.
SHORTCUTS_JS = """
if (!window.__vantageShortcuts) {
  window.__vantageShortcuts = true;
  document.addEventListener("keydown", (e) => {
    if (!(e.ctrlKey || e.metaKey) || e.altKey) return;
    const key = (e.key || "").toLowerCase();
    let name = null;
    if (key === "z" && !e.shiftKey) name = "UNDO_LABEL";
    else if ((key === "z" && e.shiftKey) || key === "y") name = "REDO_LABEL";
    if (name === null) return;
    const t = e.target;
    const typing = t && (t.isContentEditable || t.tagName === "TEXTAREA" ||
      (t.tagName === "INPUT" && !["checkbox", "radio", "range", "button"].includes(t.type)));
    if (typing) return;
    const button = Array.from(document.querySelectorAll("button")).find(
      (b) => (b.textContent || "").trim() === name);
    if (!button || button.disabled) return;
    e.preventDefault();
    button.click();
  }, true);
}
""".replace("UNDO_LABEL", UNDO).replace("REDO_LABEL", REDO)


class HistoryPanel:
    """Two buttons at the top of the panel, enabled while there is something to undo/redo."""

    def __init__(self, ctx: AppContext) -> None:
        self._state = ctx.state
        gui = ctx.server.gui
        self.undo = gui.add_button(
            UNDO, icon=viser.Icon.ARROW_BACK_UP, disabled=not ctx.state.can_undo, hint="Ctrl+Z"
        )
        self.redo = gui.add_button(
            REDO,
            icon=viser.Icon.ARROW_FORWARD_UP,
            disabled=not ctx.state.can_redo,
            hint="Ctrl+Shift+Z or Ctrl+Y",
        )
        self.undo.on_click(user_event(self.on_undo_click))
        self.redo.on_click(user_event(self.on_redo_click))
        ctx.state.add_history_listener(self.follow)
        run_page_script(ctx.server, SHORTCUTS_JS)

    def on_undo_click(self, client: viser.ClientHandle) -> None:
        self._state.undo()

    def on_redo_click(self, client: viser.ClientHandle) -> None:
        self._state.redo()

    def follow(self, can_undo: bool, can_redo: bool) -> None:
        self.undo.disabled = not can_undo
        self.redo.disabled = not can_redo


def history_panel(ctx: AppContext) -> None:
    """Undo and redo of design edits."""
    panel = HistoryPanel(ctx)
    ctx.handles.update({UNDO: panel.undo, REDO: panel.redo})


__all__ = ["HistoryPanel", "history_panel"]
