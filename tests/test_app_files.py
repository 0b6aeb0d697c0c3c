"""Uploads and downloads: size limit, bad files give the one-line message, round trips."""

from __future__ import annotations

import json
import re

import pytest
from hypothesis import given
from hypothesis import strategies as st

from vantage.app.files import download_name, placements_bytes, scene_bytes, scene_from_upload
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


@pytest.mark.parametrize(
    ("scene_name", "expected"),
    [
        ("Station concourse (demo)", "station-concourse-demo-placements.json"),
        ("Büro 3. OG / Nord", "buro-3.-og-nord-placements.json"),
        ("../../etc/passwd", "etc-passwd-placements.json"),
        ("", "vantage-placements.json"),
        ("***", "vantage-placements.json"),
    ],
)
def test_downloads_are_named_after_the_design(scene_name, expected):
    assert download_name(scene_name, "placements", "json") == expected


@given(st.text(max_size=200))
def test_a_download_name_is_always_a_plain_file_name(scene_name):
    name = download_name(scene_name, "plan", "pdf")
    assert re.fullmatch(r"[a-z0-9][a-z0-9._-]{0,47}-plan\.pdf|vantage-plan\.pdf", name), name
    assert "/" not in name and "\\" not in name and not name.startswith(".")
