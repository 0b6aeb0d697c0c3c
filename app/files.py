"""Bytes in and out of the browser: placements and scene downloads, scene uploads.

Uploads arrive whole in memory with no size limit of their own (viser), so the limit and every
check happen here, before anything touches the design; a bad file becomes a `VantageInputError`
whose one-line text the page shows.
"""

from __future__ import annotations

import json
import re
import unicodedata

from vantage.core.io import (
    MAX_FILE_BYTES,
    VantageInputError,
    placements_to_dict,
    scene_from_dict,
    scene_to_dict,
)
from vantage.core.model.placements import Placements
from vantage.core.model.scene import Scene

UPLOAD_LIMIT_BYTES = min(MAX_FILE_BYTES, 10 * 1024 * 1024)  # a scene is kilobytes


def download_name(scene_name: str, kind: str, suffix: str) -> str:
    """`<scene>-<kind>.<suffix>` as a safe file name (letters, digits, '-', '_', '.'), so that
    the downloads of two designs do not all land as `placements.json` (a review, 2026-12-25)."""
    ascii_name = unicodedata.normalize("NFKD", scene_name).encode("ascii", "ignore").decode()
    stem = re.sub(r"[^A-Za-z0-9._-]+", "-", ascii_name).strip("-._").lower()[:48].rstrip("-._")
    return f"{stem or 'vantage'}-{kind}.{suffix}"


def placements_bytes(placements: Placements) -> bytes:
    return (json.dumps(placements_to_dict(placements), indent=1) + "\n").encode("utf-8")


def scene_bytes(scene: Scene) -> bytes:
    return (json.dumps(scene_to_dict(scene), indent=1) + "\n").encode("utf-8")


def scene_from_upload(name: str, content: bytes, *, limit: int = UPLOAD_LIMIT_BYTES) -> Scene:
    """Parse an uploaded scene file, or raise `VantageInputError` saying what is wrong."""
    name = name or "upload"
    if len(content) > limit:
        raise VantageInputError(
            name,
            "(file)",
            f"{len(content)} bytes is larger than the {limit}-byte limit",
            "open a vantage-scene JSON file",
        )
    try:
        text = content.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise VantageInputError(
            name, "(file)", "not UTF-8 text", "open a vantage-scene JSON file"
        ) from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as e:
        raise VantageInputError(
            name, f"line {e.lineno}, column {e.colno}", f"invalid JSON: {e.msg}"
        ) from None
    except RecursionError:
        raise VantageInputError(name, "(file)", "JSON is nested too deeply") from None
    return scene_from_dict(data, file=name)
