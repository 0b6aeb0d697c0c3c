"""Paths file: walks from video/trajectories with their source and optional display tracks."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from vantage.core.io import (
    VantageInputError,
    load_paths,
    paths_from_dict,
    paths_to_dict,
    save_paths,
    validate_against_schema,
)
from vantage.core.model.scene import Walk

WALKS = (
    Walk("v1", (0.1, 0.2), (3.3, 4.4), 2.0, "video", extra={"frames": [10, 52]}),
    Walk("v2", (-1.0, 1 / 3), (2.0, 1 / 7), 0.5, "video"),
)
SOURCE = {"kind": "video", "file": "vtest.avi", "calibration": "calib.json"}
TRACKS = [{"id": "t1", "points": [[0.0, 0.1, 0.2], [0.4, 1.0, 1.5]], "colour": "red"}]


def error_of(data: Any) -> VantageInputError:
    with pytest.raises(VantageInputError) as info:
        paths_from_dict(data, file="paths.json")
    assert "\n" not in str(info.value)
    assert str(info.value).startswith(f"paths.json: {info.value.field}: ")
    return info.value


def test_round_trip_with_tracks(tmp_path: Path) -> None:
    target = tmp_path / "paths.json"
    save_paths(WALKS, target, source=SOURCE, tracks=TRACKS)
    walks, source, document = load_paths(target)
    assert walks == WALKS and walks[0].extra == {"frames": [10, 52]}
    assert source == SOURCE
    assert document["tracks"] == TRACKS
    assert walks[1].start[1] == 1 / 3  # full precision
    validate_against_schema(document, "vantage-paths")
    assert [p.name for p in tmp_path.iterdir()] == ["paths.json"]


def test_writer_output_validates_and_omits_absent_tracks() -> None:
    document = paths_to_dict(WALKS, source=SOURCE)
    assert "tracks" not in document
    assert list(document)[:2] == ["format", "version"]
    validate_against_schema(document, "vantage-paths")


def test_writer_is_deterministic(tmp_path: Path) -> None:
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    save_paths(WALKS, a, source=SOURCE, tracks=TRACKS)
    save_paths(load_paths(a)[0], b, source=SOURCE, tracks=TRACKS)
    assert a.read_bytes() == b.read_bytes()


def test_source_is_optional_and_walk_source_defaults_to_user() -> None:
    data = {
        "format": "vantage-paths",
        "version": 1,
        "paths": [{"id": "a", "start": [0, 0], "end": [1, 0]}],
    }
    walks, source, _ = paths_from_dict(data)
    assert source == {} and walks[0].source == "user"


GOOD = json.loads(json.dumps(paths_to_dict(WALKS, source=SOURCE, tracks=TRACKS)))


def _with(**changes: Any) -> dict[str, Any]:
    data = json.loads(json.dumps(GOOD))
    data.update(changes)
    return data


@pytest.mark.parametrize(
    ("data", "field", "words"),
    [
        (_with(format="vantage-scene"), "format", "vantage-scene file"),
        (_with(version=3), "version", "newer Vantage"),
        ({"format": "vantage-paths", "version": 1}, "paths", "missing"),
        (_with(source=[1]), "source", "expected an object"),
        (_with(paths=[{"id": "a", "start": [0, 0], "end": [0, 0]}]), "paths[0].end", "zero length"),
        (_with(paths=[{"id": "a", "start": [0, 0], "end": [1, 0], "weight": -2}]),
         "paths[0].weight", "from 0 to 1000"),
        (_with(paths=[{"id": "a", "start": [0, 0], "end": [1, 0], "weight": 1001}]),
         "paths[0].weight", "from 0 to 1000"),
        (_with(paths=[{"id": "a", "start": [0, 0], "end": [1, 0], "source": "lidar"}]),
         "paths[0].source", "unknown value"),
        (_with(paths=[GOOD["paths"][0], GOOD["paths"][0]]), "paths[1].id", "duplicate path id"),
        (_with(tracks={}), "tracks", "expected a list"),
        (_with(tracks=[{"points": []}]), "tracks[0].id", "missing"),
        (_with(tracks=[{"id": "t", "points": [[0, 1]]}]), "tracks[0].points[0]", "[t, x, y]"),
        (_with(tracks=[{"id": "t", "points": [[0, 1, float("nan")]]}]),
         "tracks[0].points[0][2]", "finite"),
    ],
)  # fmt: skip
def test_bad_paths_document(data: Any, field: str, words: str) -> None:
    e = error_of(data)
    assert e.field == field and words in e.problem
