"""What the app needs from viser 1.1 about uploads that its public API does not offer.

This is the one module that reaches into viser's internals (`_impl`, `_messages`, the GUI's
upload states and message handlers); everything else uses the public API. Three gaps:

- **No upload limit.** viser buffers every part of an upload in memory until the file is
  complete, and `on_upload` runs only then: a 4 GB video would be held whole before the panel
  could refuse it. `refuse_oversize_uploads` checks the size the browser announces first.
- **An upload button keeps the last file as its value**, and the public `value` setter cannot
  replace it (it rebuilds the value as `type(old)(new)`, which an `UploadedFile` refuses), so a
  video's bytes would stay in memory until the next upload. `release_upload` drops them.
- **No public id of a button.** The page names an upload button's hidden file input after it
  and upload messages carry it (`upload_button_id`; browser tests find the input by it).

If these internals change in another viser, the functions log and do nothing: the size check
after arrival (`VideoSession.load_video`) stays as the guard, and the bytes stay until the next
upload.
"""

from __future__ import annotations

import logging
from collections.abc import Callable

import viser

log = logging.getLogger(__name__)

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


__all__ = ["RefuseUpload", "refuse_oversize_uploads", "release_upload", "upload_button_id"]
