"""What the app needs from viser 1.1 about uploads that its public API does not offer.

This is the one module that reaches into viser's internals (`_impl`, `_messages`, the GUI's
upload states and message handlers); everything else uses the public API. Five gaps, and
one typing fix:

- **No upload limit.** viser buffers every part of an upload in memory until the file is
  complete, and `on_upload` runs only then: a 4 GB video would be held whole before the panel
  could refuse it. `refuse_oversize_uploads` checks the size the browser announces first.
- **An upload button keeps the last file as its value**, and the public `value` setter cannot
  replace it (it rebuilds the value as `type(old)(new)`, which an `UploadedFile` refuses), so a
  video's bytes would stay in memory until the next upload. `release_upload` drops them.
- **No public id of a button.** The page names an upload button's hidden file input after it
  and upload messages carry it (`upload_button_id`; browser tests find the input by it).
- **An upload's own toast.** The page shows "File uploaded successfully" for every upload,
  beside the app's own outcome ("Scene not opened" in red next to a green success).
  `UploadToasts` learns each upload's id as it starts and `hide` removes that toast once the
  app reports the outcome, so only the outcome shows.
- **No keyboard events.** `run_page_script` runs a script in every page (viser sends its
  plotly set-up the same way); the History panel's Ctrl+Z is one.

- **`.value` looks read-only to mypy.** viser 1.1 defines the setter of `_GuiInputHandle.value`
  apart from its getter (a method sits between them), so mypy takes the property as read-only
  and rejects every `handle.value = ...`. `set_value` is that assignment, type-checked against
  the handle's value type, with the one `type: ignore` it needs.

If these internals change in another viser, the functions log and do nothing: the size check
after arrival (`VideoSession.load_video`) stays as the guard, and the bytes stay until the next
upload.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from typing import TYPE_CHECKING, TypeVar

import viser

if TYPE_CHECKING:
    from viser._gui_handles import _GuiInputHandle

log = logging.getLogger(__name__)

T = TypeVar("T")


def set_value(handle: _GuiInputHandle[T], value: T) -> None:
    """`handle.value = value` (synced to every page), as mypy cannot see viser's setter."""
    handle.value = value  # type: ignore[misc]  # the setter exists: see the module docstring


RefuseUpload = Callable[[viser.ClientHandle | None, str, int], None]
"""Tells a browser its upload was refused: (that browser if still connected, file name, size)."""


def upload_button_id(button: viser.GuiUploadButtonHandle) -> str:
    """The button's uuid: the id of its file input in the page (`file_upload_<uuid>`)."""
    return button._impl.uuid


def release_upload(button: viser.GuiUploadButtonHandle) -> None:
    """Drop the upload's bytes from the button: viser keeps the last file as its value."""
    try:
        button._impl.value = viser.UploadedFile("", b"")
    except Exception:  # a viser without these internals: the bytes just stay until the next one
        log.debug("could not release an upload's bytes", exc_info=True)


def refuse_oversize_uploads(
    server: viser.ViserServer,
    button: viser.GuiUploadButtonHandle,
    limit: Callable[[], int],
    refuse: RefuseUpload,
) -> bool:
    """Refuse an upload over `limit()` bytes as it starts, not after it has all arrived.

    viser has no upload limit of its own and buffers every part in memory until the file is
    complete (a 4 GB file would be held whole before `on_upload` could refuse it). The browser
    announces the size first (`FileTransferStartUpload`); this handler runs right after viser's
    own, drops the transfer's buffer so that later parts are discarded on arrival, and acks the
    whole size so the button is usable again. The size check in `load_video` stays as the
    guard if these viser internals change (then this returns False and does nothing).

    Returns:
        Whether the check is in place.
    """
    try:
        from viser import _messages

        gui = server.gui
        transfers = gui._current_file_upload_states
        interface = gui._websock_interface
        uuid = button._impl.uuid
    except (ImportError, AttributeError):
        return False

    def on_upload_start(client_id: int, message: _messages.FileTransferStartUpload) -> None:
        try:
            if message.source_component_uuid != uuid or message.size_bytes <= limit():
                return
            transfers.pop(message.transfer_uuid, None)
            interface.queue_message(
                _messages.FileTransferPartAck(
                    source_component_uuid=uuid,
                    transfer_uuid=message.transfer_uuid,
                    transferred_bytes=message.size_bytes,
                    total_bytes=message.size_bytes,
                )
            )
            refuse(server.get_clients().get(client_id), message.filename, message.size_bytes)
        except Exception:
            log.exception("upload size check failed")

    interface.register_handler(_messages.FileTransferStartUpload, on_upload_start)
    return True


def run_page_script(server: viser.ViserServer, source: str) -> bool:
    """Run JavaScript in every page, late joiners included (viser's `RunJavascriptMessage`,
    which its plotly support sends the same way). Returns whether it was sent."""
    try:
        from viser import _messages

        server.gui._websock_interface.queue_message(_messages.RunJavascriptMessage(source=source))
    except (ImportError, AttributeError):
        log.warning("this viser cannot run page scripts; keyboard shortcuts are off")
        return False
    return True


class UploadToasts:
    """The page's own "Uploading ... / File uploaded successfully" toast of each upload, so it
    can be removed when the app shows the outcome (only the outcome should show).

    The page names that toast `upload-<transfer uuid>` and announces the transfer first
    (`FileTransferStartUpload`); this remembers the last transfer per (browser, button).
    """

    def __init__(self, server: viser.ViserServer) -> None:
        self._server = server
        self._last: dict[tuple[int, str], str] = {}
        try:
            from viser import _messages

            def on_start(client_id: int, message: _messages.FileTransferStartUpload) -> None:
                self._last[(client_id, message.source_component_uuid)] = message.transfer_uuid

            server.gui._websock_interface.register_handler(
                _messages.FileTransferStartUpload, on_start
            )
        except (ImportError, AttributeError):
            log.debug("upload toasts cannot be tracked in this viser", exc_info=True)

    def hide(self, client: viser.ClientHandle, button: viser.GuiUploadButtonHandle) -> None:
        """Remove the page's toast of `button`'s last upload from `client` (if still there)."""
        try:
            from viser import _messages

            transfer = self._last.pop((client.client_id, button._impl.uuid), None)
            if transfer is not None:
                client._websock_connection.queue_message(
                    _messages.RemoveNotificationMessage(f"upload-{transfer}")
                )
        except Exception:  # a viser without these internals: both toasts show, nothing breaks
            log.debug("could not remove an upload toast", exc_info=True)


__all__ = [
    "RefuseUpload",
    "UploadToasts",
    "refuse_oversize_uploads",
    "release_upload",
    "run_page_script",
    "set_value",
    "upload_button_id",
]
