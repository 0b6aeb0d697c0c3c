"""What every panel is given (`AppContext`), and what its callbacks share.

`user_event` wraps a callback for browser edits, `notify` tells one browser what happened, and
`clamp` puts a design value (a file may hold any) on a slider's range.

Callbacks ignore events without a client: those are the panels' own programmatic updates when
the state changes elsewhere (another browser, an uploaded file), not user edits.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol, overload

import viser

from vantage.app.render import SceneView
from vantage.app.state import DesignState, Snapshot

log = logging.getLogger(__name__)

NOTIFICATION_SECONDS = 5.0  # an error stays until closed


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
    drafts_lock: threading.Lock = field(default_factory=threading.Lock)
    cold_start: bool = False  # the kernels are not compiled yet: the first result takes minutes

    def on_snapshot(self, hook: Callable[[Snapshot], None]) -> None:
        self.snapshot_hooks.append(hook)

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
    seconds: float = NOTIFICATION_SECONDS,
) -> None:
    """A notification to one browser: red and kept until closed for an error, else `seconds`."""
    if client is None:
        return
    client.add_notification(
        title, body, auto_close_seconds=None if error else seconds, color="red" if error else None
    )


@overload
def clamp(value: float, lo: int, hi: int) -> int: ...
@overload
def clamp(value: float, lo: float, hi: float) -> float: ...
def clamp(value: float, lo: float, hi: float) -> float:
    """`value` within a slider's range (a design may hold any value); an int for an int range."""
    out = min(max(value, lo), hi)
    return type(lo)(out) if isinstance(lo, int) and not isinstance(lo, bool) else float(out)


__all__ = ["AppContext", "ClientEvent", "clamp", "notify", "user_event"]
