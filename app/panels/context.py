"""What every panel is given (`AppContext`), and what its callbacks share.

`user_event` wraps a callback for browser edits, `notify` tells one browser what happened, and
`clamp` puts a design value (a file may hold any) on a slider's range.

Callbacks ignore events without a client: those are the panels' own programmatic updates when
the state changes elsewhere (another browser, an uploaded file), not user edits.
"""

from __future__ import annotations

import html
import logging
import threading
import weakref
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Literal, Protocol, overload

import viser

from vantage.app.render import SceneView
from vantage.app.state import DesignState, Snapshot
from vantage.app.viser_workarounds import UploadToasts
from vantage.core.io import VantageInputError
from vantage.core.model.scene import Scene

log = logging.getLogger(__name__)

NOTIFICATION_SECONDS = 5.0  # an error stays until closed


FloorAction = Callable[[viser.ClientHandle, tuple[float, float]], bool]


@dataclass
class AppContext:
    """What a panel needs: the server, the state, the 3D view and a place to follow snapshots."""

    server: viser.ViserServer
    state: DesignState
    view: SceneView
    snapshot_hooks: list[Callable[[Snapshot], None]] = field(default_factory=list)
    busy_hooks: list[Callable[[bool], None]] = field(default_factory=list)
    close_hooks: list[Callable[[], None]] = field(default_factory=list)  # run on server stop
    # By label, for tests and other panels: GUI handles, and the video panel's session.
    handles: dict[str, object] = field(default_factory=dict)
    walk_drafts: dict[int, tuple[float, float] | None] = field(default_factory=dict)
    camera_moves: dict[int, str] = field(default_factory=dict)  # browser -> camera to place
    drafts_lock: threading.Lock = field(default_factory=threading.Lock)
    # What a floor click does, asked in order before it draws a walk or picks one:
    # `action(client, (x, y))` returns True when it used the click (a camera's Move).
    floor_actions: list[FloorAction] = field(default_factory=list)
    cold_start: bool = False  # the kernels are not compiled yet: the first result takes minutes
    # The real engine's note for a design whose kernels compile first ("" when cached;
    # `design.kernels_note`); None with a test's fake engine.
    compile_note: Callable[[Scene], str] | None = None
    upload_toasts: UploadToasts | None = None  # the page's own upload toasts, to remove

    def on_snapshot(self, hook: Callable[[Snapshot], None]) -> None:
        self.snapshot_hooks.append(hook)

    def upload_outcome(
        self,
        client: viser.ClientHandle | None,
        button: viser.GuiUploadButtonHandle,
        title: str,
        body: str,
        *,
        error: bool = False,
        warning: bool = False,
    ) -> None:
        """Tell the uploading browser what became of its file, in place of the page's own
        "File uploaded successfully" (which would stand green beside a red refusal)."""
        if client is None:
            return
        if self.upload_toasts is not None:
            self.upload_toasts.hide(client, button)
        try:
            notify(client, title, body, error=error, warning=warning)
        except Exception:  # the browser may have gone away meanwhile
            log.debug("notification to a closed client dropped", exc_info=True)

    def on_busy(self, hook: Callable[[bool], None]) -> None:
        self.busy_hooks.append(hook)


class ClientEvent(Protocol):
    """What viser passes to a GUI callback (a `viser.GuiEvent`); only the browser matters here."""

    @property
    def client(self) -> viser.ClientHandle | None: ...


def user_event(func: Callable[[viser.ClientHandle], None]) -> Callable[[ClientEvent], None]:
    """Run a callback only for edits a browser made, and keep bad input from escaping it.

    Args:
        func: called with the browser that made the edit; an exception it raises is logged and
            shown to that browser as a red notification.

    Returns:
        The callback to register with viser (`on_update`, `on_click`, `on_upload`).
    """

    def wrapper(event: ClientEvent) -> None:
        client = event.client
        if client is None:
            return
        try:
            func(client)
        except Exception as exc:
            log.exception("control callback failed")
            notify(client, "Could not apply that change", str(exc), error=True)

    wrapper.__name__ = getattr(func, "__name__", "callback")
    return wrapper


def notify(
    client: viser.ClientHandle | None,
    title: str,
    body: str,
    *,
    error: bool = False,
    warning: bool = False,
    seconds: float = NOTIFICATION_SECONDS,
) -> None:
    """A notification to one browser: red for an error, yellow for a warning, both kept until
    closed (something to read and act on); else gone after `seconds`."""
    if client is None:
        return
    color: Literal["red", "yellow"] | None = "red" if error else "yellow" if warning else None
    keep = error or warning
    client.add_notification(title, body, auto_close_seconds=None if keep else seconds, color=color)


class ProblemNote:
    """A red line right under a control: why the value last entered there was refused.

    Created right after its control, so that viser draws it beneath that control; hidden while
    there is nothing to say. The control itself shows the design's value again (the caller
    reverts it), so the page never displays a number the design does not hold. Every note of a
    page is cleared by the next edit the design takes, from any control (`clear_problem_notes`):
    a refusal stood under Mount height for minutes of other edits, also on pages opened later.
    """

    def __init__(self, gui: viser.GuiApi) -> None:
        self._html = gui.add_html("", visible=False)
        self.text = ""
        self._gui = gui
        self.shown_at = -1  # the design's generation when it was said
        _NOTES.setdefault(gui, []).append(self)

    def show(self, text: str) -> None:
        generation = _GENERATION.get(self._gui)
        self.shown_at = generation() if generation is not None else -1
        self.text = text
        self._html.content = (
            '<div role="alert" style="color:#c92a2a;font-size:0.8em;padding:0 0.75em 0.4em">'
            f"{html.escape(text)}</div>"
        )
        self._html.visible = True

    def clear(self) -> None:
        if self.text:
            self.text = ""
            self._html.visible = False


_NOTES: weakref.WeakKeyDictionary[viser.GuiApi, list[ProblemNote]] = weakref.WeakKeyDictionary()
_GENERATION: weakref.WeakKeyDictionary[viser.GuiApi, Callable[[], int]] = (
    weakref.WeakKeyDictionary()
)


def track_problem_notes(gui: viser.GuiApi, generation: Callable[[], int]) -> None:
    """Stamp `gui`'s notes with the design's generation when said (`DesignState.generation`)."""
    _GENERATION[gui] = generation


def clear_problem_notes(gui: viser.GuiApi, generation: int) -> None:
    """Hide the notes of `gui` said before the edit of `generation`: the design has taken an
    edit since. A note said after that edit stays (its snapshots may come seconds later: under
    load the refusal of 25 m was cleared by the result of the 15 m it followed)."""
    for note in _NOTES.get(gui, ()):
        if note.shown_at < generation:
            note.clear()


def refusal(exc: VantageInputError, kept: str) -> str:
    """A refused value's note: the file reader's problem (and hint), and what the design kept."""
    hint = f" ({exc.hint})" if exc.hint else ""
    return f"Not applied: {exc.problem}{hint}. Kept {kept}."


def guarded_edit(
    note: ProblemNote,
    edit: Callable[[], object],
    revert: Callable[[], None],
    kept: Callable[[], str],
) -> bool:
    """Run a design edit; if the design refuses it, put the control back and say why beside it.

    Args:
        note: the control's problem line.
        edit: the `DesignState` edit (raises `VantageInputError` when refused).
        revert: shows the design's value in the control again.
        kept: the value the design kept, as text for the note.

    Returns:
        Whether the edit was applied.
    """
    try:
        edit()
    except VantageInputError as exc:
        revert()
        note.show(refusal(exc, kept()))
        return False
    note.clear()
    return True


@overload
def clamp(value: float, lo: int, hi: int) -> int: ...
@overload
def clamp(value: float, lo: float, hi: float) -> float: ...
def clamp(value: float, lo: float, hi: float) -> float:
    """`value` within a slider's range (a design may hold any value); an int for an int range."""
    out = min(max(value, lo), hi)
    return type(lo)(out) if isinstance(lo, int) and not isinstance(lo, bool) else float(out)


__all__ = [
    "AppContext",
    "ClientEvent",
    "ProblemNote",
    "clamp",
    "guarded_edit",
    "notify",
    "refusal",
    "user_event",
]
