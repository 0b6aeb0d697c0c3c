"""Uploads and downloads: size limit, bad files give the one-line message, round trips."""

from __future__ import annotations

import json

import pytest

from vantage.app.files import placements_bytes, scene_bytes, scene_from_upload
from vantage.core.io import VantageInputError, validate_against_schema
from vantage.core.io.demo import demo_scene
from vantage.core.model.scene import CameraPose
from vantage.core.objective.evaluate import evaluate


def test_scene_round_trips_through_download_and_upload():
    scene = demo_scene()
    assert scene_from_upload("s.json", scene_bytes(scene)) == scene


def test_placements_download_validates():
    scene = demo_scene()
    p = evaluate(scene, [CameraPose("cam1", (5.0, 5.0, 3.0), 30.0, -20.0)])
    validate_against_schema(json.loads(placements_bytes(p)), "vantage-placements")


@pytest.mark.parametrize(
    ("content", "expected"),
    [
        (b"{nope", "up.json: line 1, column 2: invalid JSON"),
        (b"\xff\xfe\x00", "up.json: (file): not UTF-8"),
        (b'{"format": "vantage-scene", "version": 1}', "up.json:"),
        (b"x" * 2000, "up.json: (file): 2000 bytes is larger than the 1000-byte limit"),
    ],
)
def test_bad_uploads_raise_the_users_message(content, expected):
    with pytest.raises(VantageInputError) as info:
        scene_from_upload("up.json", content, limit=1000)
    assert str(info.value).startswith(expected)
    assert "\n" not in str(info.value)
