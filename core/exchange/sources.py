"""Bytes of a floor-plan file, from a path or an upload, and what they really are.

Every reader takes `bytes` or a path, so that the CLI passes a path and the app passes the
uploaded bytes. Files are capped in size before anything parses them, and sniffed: a PNG named
`.dxf` is reported as a PNG, with the `--format` that reads it.
"""

from __future__ import annotations

import os
from pathlib import Path

from vantage.core.io import MAX_FILE_BYTES, VantageInputError

__all__ = [
    "FILE_FIELD",
    "MAX_PLAN_BYTES",
    "PlanSource",
    "FORMAT_OF",
    "describe_content",
    "read_source",
    "sniff",
]

FILE_FIELD = "(file)"
MAX_PLAN_BYTES = MAX_FILE_BYTES  # 50 MB: a 20 000-entity DXF is 3 MB, a scanned plan 5-20 MB

Source = bytes | bytearray | memoryview | str | os.PathLike[str]


class PlanSource:
    """The bytes of a file and the name to report it by."""

    def __init__(self, data: bytes, name: str, path: Path | None):
        self.data = data
        self.name = name
        self.path = path  # None for uploads

    @property
    def suffix(self) -> str:
        return Path(self.name).suffix.lower().lstrip(".")


def read_source(
    source: Source, *, name: str | None = None, max_bytes: int | None = None
) -> PlanSource:
    """The file's bytes (at most `max_bytes`), or a `VantageInputError` saying why not.

    Args:
        source: A path, or the file's content as bytes (an upload).
        name: What to call it in messages (default: the path, or "upload").
        max_bytes: The size cap; None: `MAX_PLAN_BYTES` (looked up at call time).
    """
    if max_bytes is None:
        max_bytes = MAX_PLAN_BYTES
    if isinstance(source, bytes | bytearray | memoryview):
        data = bytes(source)
        label = name or "upload"
        if len(data) > max_bytes:
            raise _too_big(label, max_bytes)
        return PlanSource(data, label, None)
    path = Path(os.fspath(source))
    label = name or os.fspath(source)
    try:
        with open(path, "rb") as handle:
            data = handle.read(max_bytes + 1)  # one past the cap: pipes and /dev files lie
    except FileNotFoundError:
        raise VantageInputError(label, FILE_FIELD, "file not found") from None
    except IsADirectoryError:
        raise VantageInputError(label, FILE_FIELD, "is a directory, not a file") from None
    except PermissionError:
        raise VantageInputError(label, FILE_FIELD, "permission denied") from None
    except OSError as e:
        raise VantageInputError(label, FILE_FIELD, f"cannot read file: {e.strerror}") from None
    if len(data) > max_bytes:
        raise _too_big(label, max_bytes)
    return PlanSource(data, label, path)


def _too_big(label: str, max_bytes: int) -> VantageInputError:
    return VantageInputError(
        label,
        FILE_FIELD,
        f"file is larger than the {max_bytes / 1024 / 1024:g} MB limit",
        "export the plan without raster images, or split it",
    )


def sniff(data: bytes) -> str:
    """What the bytes are, from their first bytes: "png", "jpeg", "dxf", "dxf-binary", "dwg",
    "glb", "ply", "stl", "obj", "pdf", "zip", "json", "empty" or "unknown"."""
    head = data[:512]
    if not data.strip():
        return "empty"
    if head.startswith(b"\x89PNG\r\n\x1a\n"):
        return "png"
    if head.startswith(b"\xff\xd8\xff"):
        return "jpeg"
    if head.startswith(b"AutoCAD Binary DXF"):
        return "dxf-binary"
    if head[:4] in (b"AC10", b"AC15", b"AC18", b"AC10", b"AC21", b"AC24", b"AC27", b"AC32"):
        return "dwg"
    if head.startswith(b"glTF"):
        return "glb"
    if head.startswith(b"ply"):
        return "ply"
    if head.startswith(b"%PDF"):
        return "pdf"
    if head.startswith(b"PK\x03\x04"):
        return "zip"
    text = head.lstrip(b"\xef\xbb\xbf \t\r\n")
    if text.startswith((b"{", b"[")):
        return "json"
    if text.startswith(b"solid") or _binary_stl(data):
        return "stl"
    lines = [ln.strip() for ln in text.splitlines()[:4]]
    if len(lines) >= 2 and lines[0] == b"0" and lines[1] in (b"SECTION", b"EOF"):
        return "dxf"
    if len(lines) >= 2 and lines[0] == b"999":  # a DXF comment first
        return "dxf"
    if any(ln.startswith((b"v ", b"vn ", b"f ", b"o ", b"g ", b"mtllib", b"#")) for ln in lines):
        return "obj"
    return "unknown"


def _binary_stl(data: bytes) -> bool:
    """An 80-byte header, a triangle count and 50 bytes per triangle."""
    if len(data) < 84:
        return False
    count = int.from_bytes(data[80:84], "little")
    return count > 0 and len(data) == 84 + 50 * count


_NAMES = {
    "png": "a PNG image",
    "jpeg": "a JPEG image",
    "dxf": "a DXF drawing",
    "dxf-binary": "a binary DXF drawing",
    "dwg": "a DWG drawing (AutoCAD's native format)",
    "glb": "a GLB mesh",
    "ply": "a PLY mesh",
    "stl": "an STL mesh",
    "obj": "an OBJ mesh",
    "pdf": "a PDF document",
    "zip": "a ZIP archive",
    "json": "JSON text",
    "empty": "empty",
    "unknown": "of unknown content",
}

FORMAT_OF = {
    "png": "image",
    "jpeg": "image",
    "dxf": "dxf",
    "dxf-binary": "dxf",
    "glb": "mesh",
    "ply": "mesh",
    "stl": "mesh",
    "obj": "mesh",
}


def describe_content(kind: str) -> str:
    """The sniffed kind in words ("a PNG image")."""
    return _NAMES.get(kind, kind)
