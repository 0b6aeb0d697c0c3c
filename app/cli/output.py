"""Where a command's results go: JSON to stdout or to `-o` (atomically), logs to stderr."""

from __future__ import annotations

import contextlib
import errno
import json
import os
import sys
import tempfile
from collections.abc import Iterator


def log(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


@contextlib.contextmanager
def unknown_fields_warned() -> Iterator[None]:
    """Warn on stderr about each field the files read inside are given and do not use.

    Kept on a round trip by the file contract, so not an error; but `focal_lenght_mm` left the
    default lens in the design without a word. Nothing is said when reading fails (its error
    is the message)."""
    from vantage.core.io import unknown_field_notes

    with unknown_field_notes() as notes:
        yield
    for note in notes:
        log(f"warning: {note}")


def emit(document: dict, out: str | None) -> None:
    """Write a JSON document to `out` atomically, or to stdout."""
    if out:
        from vantage.core.io import write_json_atomic

        write_json_atomic(document, out)
        log(f"wrote {out}")
    else:
        sys.stdout.write(json.dumps(document, indent=1) + "\n")


def check_output(out: str | None) -> None:
    """Fail before minutes of work when `-o` cannot be written (a review waited out an
    optimisation to learn that /sys was read-only): its folder must exist and take a file.

    Raises:
        OSError: naming `out`, with what is wrong as the message (a path through a file, a
            missing folder, a folder given as the file, a folder that takes no new file).
    """
    if not out:
        return
    path = os.path.abspath(out)
    folder = os.path.dirname(path)
    if not os.path.isdir(folder):
        ancestor = folder
        while not os.path.exists(ancestor) and os.path.dirname(ancestor) != ancestor:
            ancestor = os.path.dirname(ancestor)
        if os.path.exists(ancestor) and not os.path.isdir(ancestor):
            raise OSError(errno.ENOTDIR, f"{ancestor} is a file, not a folder", out)
        raise OSError(errno.ENOENT, f"no such folder: {folder} (create it first)", out)
    if os.path.isdir(path):
        raise OSError(errno.EISDIR, "is a folder, not a file", out)
    try:  # the writer's own way: a temporary file beside the output, then a rename
        with tempfile.NamedTemporaryFile(dir=folder, prefix=f".{os.path.basename(path)}."):
            pass
    except OSError as exc:
        raise OSError(exc.errno, f"cannot write in {folder} ({exc.strerror})", out) from None


def failed_path(exc: OSError, out: str | None) -> str:
    """The path to blame for an OSError: `-o`'s, when the error is about writing it (its
    temporary file, or no file named at all, as for a full disk)."""
    name = exc.filename
    if out and (
        name is None or os.path.basename(str(name)).startswith(f".{os.path.basename(out)}.")
    ):
        return out
    return str(name) if name is not None else "output"
