"""The `vantage-paths` file: walks derived from video or trajectories, with where they came from.

`paths` are shaped as in a scene; `source` says what produced them (free-form object, e.g. the
video file and calibration); optional `tracks` keep the raw tracked points for display only.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from vantage.core.io._checks import (
    Node,
    as_list,
    as_object,
    as_point,
    as_string,
    check_header,
    optional,
    reject_non_finite,
    required,
    root,
)
from vantage.core.io._jsonfile import read_json_file, write_json_atomic
from vantage.core.io._shapes import number, walk_to_dict, walks_from_node
from vantage.core.model.scene import Walk

__all__ = [
    "PATHS_FORMAT",
    "PATHS_VERSION",
    "load_paths",
    "paths_from_dict",
    "paths_to_dict",
    "save_paths",
]

PATHS_FORMAT = "vantage-paths"
PATHS_VERSION = 1

Track = Mapping[str, Any]  # {"id": str, "points": [[t, x, y], ...]}


def paths_to_dict(
    walks: Iterable[Walk], *, source: Mapping[str, Any], tracks: Sequence[Track] | None = None
) -> dict[str, Any]:
    """A JSON-ready paths document; `tracks` is written only when given."""
    document: dict[str, Any] = {
        "format": PATHS_FORMAT,
        "version": PATHS_VERSION,
        "source": dict(source),
        "paths": [walk_to_dict(w) for w in walks],
    }
    if tracks is not None:
        document["tracks"] = [_track_to_dict(t) for t in tracks]
    return document


def save_paths(
    walks: Iterable[Walk],
    path: str | os.PathLike[str],
    *,
    source: Mapping[str, Any],
    tracks: Sequence[Track] | None = None,
) -> None:
    """Write a paths file atomically (temp file beside `path`, then rename)."""
    write_json_atomic(paths_to_dict(walks, source=source, tracks=tracks), path)


def load_paths(
    path: str | os.PathLike[str],
) -> tuple[tuple[Walk, ...], dict[str, Any], dict[str, Any]]:
    """Read a paths file: (walks, source, the whole validated document incl. tracks/extras)."""
    file = os.fspath(path)
    return paths_from_dict(read_json_file(file), file=file)


def paths_from_dict(
    data: Any, *, file: str | None = None
) -> tuple[tuple[Walk, ...], dict[str, Any], dict[str, Any]]:
    """Validate a paths document; returns (walks, source, document) like `load_paths`."""
    doc = root(data, file)
    check_header(doc, PATHS_FORMAT, PATHS_VERSION)
    reject_non_finite(doc)
    walks = walks_from_node(required(doc, "paths", 'list the walks as [{"id", "start", "end"}]'))
    source_node = optional(doc, "source")
    source = {} if source_node is None else dict(as_object(source_node))
    tracks_node = optional(doc, "tracks")
    if tracks_node is not None:
        for track in tracks_node.items():
            _check_track(track)
    return walks, source, dict(data)


def _check_track(node: Node) -> None:
    as_object(node)
    as_string(required(node, "id"))
    points = required(node, "points")
    as_list(points)
    for sample in points.items():
        as_point(sample, 3, "time in seconds, floor position in metres", names="[t, x, y]")


def _track_to_dict(track: Track) -> dict[str, Any]:
    out = {k: v for k, v in track.items() if k not in ("id", "points")}
    return {
        "id": str(track["id"]),
        "points": [[number(t), number(x), number(y)] for t, x, y in track["points"]],
        **out,
    }
