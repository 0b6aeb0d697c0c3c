"""Reading and writing Vantage JSON documents: size limit, strict decoding, atomic replace.

Readers turn every way a file can be unreadable into a `VantageInputError`; writers emit stable,
diff-friendly text (known keys in contract order, short number lists on one line, floats at full
precision) and never leave a half-written file behind.
"""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from vantage.core.io.errors import VantageInputError

MAX_FILE_BYTES = 50 * 1024 * 1024  # Far above any real scene; stops a video passed by mistake.

FILE_FIELD = "(file)"


def _non_finite(token: str) -> float:
    # Python's json accepts NaN/Infinity; keep them as floats so the reader reports their field.
    return float(token)


class _DuplicateKey(Exception):
    def __init__(self, key: str):
        self.key = key


def _unique_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    # json keeps the last of repeated keys silently: a second "paths" would replace the walks.
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise _DuplicateKey(key)
        out[key] = value
    return out


def parse_json_text(text: str, *, file: str | None = None) -> Any:
    """Decode JSON text; syntax errors carry their line and column as the field. Repeated keys
    in an object and integers too long to convert are errors too."""
    try:
        return json.loads(text, parse_constant=_non_finite, object_pairs_hook=_unique_keys)
    except json.JSONDecodeError as e:
        raise VantageInputError(
            file, f"line {e.lineno}, column {e.colno}", f"invalid JSON: {e.msg}"
        ) from None
    except _DuplicateKey as e:
        raise VantageInputError(
            file, FILE_FIELD, f"key {e.key!r} appears twice in one object",
            "give each key once",
        ) from None  # fmt: skip
    except RecursionError:
        raise VantageInputError(file, FILE_FIELD, "JSON is nested too deeply") from None
    except ValueError as e:  # an integer of thousands of digits (Python's conversion limit)
        raise VantageInputError(file, FILE_FIELD, f"a number is too long: {e}") from None


def read_json_file(path: str | os.PathLike[str], *, max_bytes: int | None = None) -> Any:
    """The parsed document at `path`, or a `VantageInputError` saying why it cannot be read.

    Args:
        path: The file.
        max_bytes: Size limit; None means `MAX_FILE_BYTES` (looked up at call time).
    """
    file = os.fspath(path)
    max_bytes = MAX_FILE_BYTES if max_bytes is None else max_bytes
    try:
        with open(file, "rb") as handle:
            # Read one byte past the limit rather than trusting stat: pipes and /dev files lie.
            raw = handle.read(max_bytes + 1)
    except FileNotFoundError:
        raise VantageInputError(file, FILE_FIELD, "file not found") from None
    except IsADirectoryError:
        raise VantageInputError(file, FILE_FIELD, "is a directory, not a file") from None
    except PermissionError:
        raise VantageInputError(file, FILE_FIELD, "permission denied") from None
    except OSError as e:
        raise VantageInputError(file, FILE_FIELD, f"cannot read file: {e.strerror}") from None
    if len(raw) > max_bytes:
        raise VantageInputError(
            file,
            FILE_FIELD,
            f"file is larger than the {max_bytes / 1024 / 1024:g} MB limit",
            "is this really a Vantage JSON file?",
        )
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise VantageInputError(
            file,
            FILE_FIELD,
            f"not UTF-8 text (byte 0x{raw[e.start]:02x} at offset {e.start})",
            "Vantage files are UTF-8 JSON",
        ) from None
    return parse_json_text(text, file=file)


def _is_flat(value: list[Any] | tuple[Any, ...]) -> bool:
    return all(not isinstance(v, Mapping | list | tuple) for v in value)


def _dump(value: Any, indent: int) -> str:
    pad, inner = " " * indent, " " * (indent + 2)
    if isinstance(value, Mapping):
        if not value:
            return "{}"
        body = ",\n".join(
            f"{inner}{json.dumps(str(k), ensure_ascii=False)}: {_dump(v, indent + 2)}"
            for k, v in value.items()
        )
        return "{\n" + body + "\n" + pad + "}"
    if isinstance(value, list | tuple):
        if _is_flat(value):
            # Points, resolutions and track samples read best on one line.
            return "[" + ", ".join(_dump(v, indent) for v in value) + "]"
        body = ",\n".join(inner + _dump(v, indent + 2) for v in value)
        return "[\n" + body + "\n" + pad + "]"
    # allow_nan=False: a non-finite number here is a bug upstream, and NaN is not JSON.
    return json.dumps(value, ensure_ascii=False, allow_nan=False)


def dumps_document(document: Mapping[str, Any]) -> str:
    """Stable JSON text for a document, keys in the order the writer built them."""
    return _dump(document, 0) + "\n"


def write_json_atomic(document: Mapping[str, Any], path: str | os.PathLike[str]) -> None:
    """Write a temp file beside `path`, then rename over it: readers never see half a file
    (see `write_bytes_atomic`)."""
    text = dumps_document(document)  # Serialise first: a bug must not leave a stray temp file.
    write_bytes_atomic(text.encode("utf-8"), path)


def write_bytes_atomic(data: bytes, path: str | os.PathLike[str]) -> None:
    """Write a temp file beside `path`, then rename over it: readers never see half a file.

    A symlink is written through (its target replaced, the link kept). A target that is not a
    regular file (`/dev/null`, a pipe) is written to directly: renaming over it would replace
    the device or pipe with a file, which as root silently breaks `/dev/null` for everyone.
    """
    target = Path(path)
    # Through any symlinks to what `path` finally names: `/dev/stdout` leads to a pipe that
    # has no path of its own, so decide on the original path, which open() follows.
    if target.exists() and not target.is_file():
        with open(path, "wb") as handle:
            handle.write(data)
        return
    if target.is_symlink():
        target = target.resolve()
    directory = target.parent if str(target.parent) else Path(".")
    fd, tmp = tempfile.mkstemp(dir=directory, prefix=f".{target.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        # mkstemp makes the file 0600; keep an existing file's mode, else an ordinary 0644.
        try:
            mode = target.stat().st_mode & 0o777
        except FileNotFoundError:
            mode = 0o644
        os.chmod(tmp, mode)
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise
