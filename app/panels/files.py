"""The File panel: download the placements and the scene; open a scene file.

The bytes are made by `vantage.app.files` (the same writers as the CLI); a file that does not
read as a scene is reported to the browser that sent it and leaves the design as it was. Only
the outcome shows: the page's own "File uploaded successfully" toast is removed first.

One button per file kind, added in the folder's order (`_downloads`, `_uploads`): an importer of
another kind (a floor plan, a DXF export) is one more button and handler beside these.
"""

from __future__ import annotations

import viser

from vantage.app.files import download_name, placements_bytes, scene_bytes, scene_from_upload
from vantage.app.panels.context import AppContext, notify, user_event
from vantage.app.panels.floor_plan import frame_floor
from vantage.core.exchange.floor_swap import off_floor_warnings
from vantage.core.io import VantageInputError, unknown_field_notes
from vantage.core.model.scene import Scene

MAX_NOTES_SHOWN = 5  # of the unknown-field notes, in the notification
KEEP_IT = (
    "Edits are kept in this server only until it stops: use Download scene to keep the design "
    "(and free the disk or fix the folder; the next edit saves again)"
)


class FilePanel:
    """The "File" folder: two downloads and the scene upload."""

    def __init__(self, ctx: AppContext) -> None:
        self._ctx = ctx
        self._state = ctx.state
        gui = ctx.server.gui
        with gui.add_folder("File"):
            self.placements = gui.add_button("Download placements", icon=viser.Icon.DOWNLOAD)
            self.scene = gui.add_button("Download scene", icon=viser.Icon.DOWNLOAD)
            self.upload = gui.add_upload_button(
                "Open scene", icon=viser.Icon.UPLOAD, mime_type="application/json"
            )
            self.autosave = gui.add_markdown("", visible=False)
        self.placements.on_click(user_event(self.on_download_placements))
        self.scene.on_click(user_event(self.on_download_scene))
        self.upload.on_upload(user_event(self.on_scene_upload))
        ctx.state.add_save_listener(self.on_save_problem)
        ctx.server.on_client_connect(self._tell_new_page)

    def on_save_problem(self, problem: str | None) -> None:
        """Autosaving failed (or works again): every page is told, and the File folder says it
        until it works again; a page opened meanwhile is told too (`_tell_new_page`)."""
        self.autosave.content = f"**Not saved:** {_escaped(problem)}. {KEEP_IT}" if problem else ""
        self.autosave.visible = problem is not None
        for client in self._ctx.server.get_clients().values():
            if problem is None:
                notify(client, "Autosave works again", "The design is saved again.")
            else:
                notify(client, "Autosave failed", f"{problem}. {KEEP_IT}", error=True)

    def _tell_new_page(self, client: viser.ClientHandle) -> None:
        problem = self._state.save_problem
        if problem is not None:
            notify(client, "Autosave failed", f"{problem}. {KEEP_IT}", error=True)

    def on_download_placements(self, client: viser.ClientHandle) -> None:
        data = placements_bytes(self._state.placements)
        name = download_name(self._state.scene.name, "placements", "json")
        client.send_file_download(name, data, save_immediately=True)

    def on_download_scene(self, client: viser.ClientHandle) -> None:
        data = scene_bytes(self._state.scene)
        name = download_name(self._state.scene.name, "scene", "json")
        client.send_file_download(name, data, save_immediately=True)

    def on_scene_upload(self, client: viser.ClientHandle) -> None:
        uploaded = self.upload.value
        try:
            with unknown_field_notes() as notes:
                scene = scene_from_upload(uploaded.name, uploaded.content)
        except VantageInputError as exc:
            self._ctx.upload_outcome(client, self.upload, "Scene not opened", str(exc), error=True)
            return
        self._state.replace_scene(scene)
        frame_floor(client, scene)  # another design may stand elsewhere, or be larger
        title, body, warning = opened_message(scene, notes)
        self._ctx.upload_outcome(client, self.upload, title, body, warning=warning)


def opened_message(scene: Scene, notes: list[str]) -> tuple[str, str, bool]:
    """(title, body, whether a warning) for a scene just opened with `notes` on its fields.

    Said until closed, not refused: a misspelt field leaves a default in the design, and a
    walk or camera off the floor counts in the score (a what-if may mean either; a review's
    walk 150 m off the demo's floor lowered the score without a word)."""
    opened = (
        f"{scene.name}: {len(scene.walks)} walks. Undo (Ctrl+Z) goes back to the design it "
        "replaced."
    )
    off_floor = [f"{text}." for text in off_floor_warnings(scene)]
    said = [*off_floor, *notes]
    if not said:
        return "Scene opened", opened, False
    shown = said[:MAX_NOTES_SHOWN]
    more = len(said) - len(shown)
    body = " ".join([opened, *shown]) + (f" (and {more} more)" if more else "")
    if off_floor and notes:
        return "Scene opened: check these", body, True
    if off_floor:
        return "Scene opened, partly off its floor", body, True
    return "Scene opened, with fields not used", body, True


def _escaped(text: str) -> str:
    return text.replace("*", "\\*").replace("_", "\\_")


def file_panel(ctx: AppContext) -> None:
    """Download the placements and the scene; open a scene file."""
    panel = FilePanel(ctx)
    ctx.handles.update(
        {
            "Download placements": panel.placements,
            "Download scene": panel.scene,
            "Open scene": panel.upload,
            "Autosave problem": panel.autosave,
        }
    )


__all__ = ["FilePanel", "file_panel", "opened_message"]
