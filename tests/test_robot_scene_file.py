"""The scene's optional `robot` object (DESIGN.md section 4): read, validated, kept as written."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import pytest

from vantage.core.io import (
    RobotSettings,
    VantageInputError,
    load_scene,
    robot_settings,
    save_scene,
    scene_from_dict,
    scene_to_dict,
    validate_against_schema,
)

SCENE = {
    "format": "vantage-scene",
    "version": 1,
    "sensor": {"focal_length_mm": 4.0},
    "paths": [{"id": "p1", "start": [0, 0], "end": [4, 0]}],
    "robot": {
        "map_from_scene": [12.5, -3.0, 90.0],
        "camera_offset": [0.2, 0.0, 0.0],
        "allowed_hosts": ["192.168.1.20", "Robot.local", "[fe80::1]"],
        "dock": "north",  # a foreign key: kept
    },
}


def test_robot_object_is_read_and_normalised() -> None:
    settings = robot_settings(scene_from_dict(SCENE))
    assert settings == RobotSettings(
        map_from_scene=(12.5, -3.0, 90.0),
        camera_offset=(0.2, 0.0, 0.0),
        allowed_hosts=("192.168.1.20", "robot.local", "fe80::1"),
    )


def test_the_robot_radius_is_read_and_defaults_to_a_small_base() -> None:
    assert RobotSettings().radius_m == 0.2
    doc = {**SCENE, "robot": {**SCENE["robot"], "radius_m": 0.35}}
    assert robot_settings(scene_from_dict(doc)).radius_m == 0.35
    validate_against_schema(doc, "vantage-scene")


def test_no_robot_object_means_identity_and_loopback_only() -> None:
    doc = {k: v for k, v in SCENE.items() if k != "robot"}
    assert robot_settings(scene_from_dict(doc)) == RobotSettings()
    assert "robot" not in scene_to_dict(scene_from_dict(doc))


def test_robot_object_round_trips_exactly(tmp_path: Path) -> None:
    path = tmp_path / "scene.json"
    save_scene(scene_from_dict(SCENE), path)
    again = json.loads(path.read_text(encoding="utf-8"))
    assert again["robot"] == SCENE["robot"]
    assert robot_settings(load_scene(path)).map_from_scene == (12.5, -3.0, 90.0)


def test_schema_accepts_the_robot_object_and_rejects_a_short_transform() -> None:
    validate_against_schema(SCENE, "vantage-scene")
    bad = copy.deepcopy(SCENE)
    bad["robot"]["map_from_scene"] = [1, 2]
    with pytest.raises(VantageInputError, match="robot.map_from_scene"):
        validate_against_schema(bad, "vantage-scene")


@pytest.mark.parametrize(
    ("robot", "field", "problem"),
    [
        ("north", "robot", "expected an object"),
        ({"map_from_scene": [1, 2]}, "robot.map_from_scene", "[x, y, yaw_deg] (3 numbers)"),
        ({"map_from_scene": [1, "2", 0]}, "robot.map_from_scene[1]", "expected a number"),
        ({"map_from_scene": [0, 0, 400]}, "robot.map_from_scene[2]", "outside [-360, 360]"),
        ({"camera_offset": [0, 0]}, "robot.camera_offset", "[forward, left, yaw_deg]"),
        ({"camera_offset": [12, 0, 0]}, "robot.camera_offset[0]", "farther than 10 m"),
        ({"allowed_hosts": "robot.local"}, "robot.allowed_hosts", "expected a list"),
        ({"allowed_hosts": ["ws://robot.local"]}, "robot.allowed_hosts[0]", "not a host name"),
        ({"allowed_hosts": ["a b"]}, "robot.allowed_hosts[0]", "not a host name"),
        ({"allowed_hosts": [""]}, "robot.allowed_hosts[0]", "must not be empty"),
        ({"radius_m": -0.1}, "robot.radius_m", "footprint radius"),
        ({"radius_m": 6}, "robot.radius_m", "larger than 5 m"),
        ({"radius_m": "0.3"}, "robot.radius_m", "expected a number"),
    ],
)
def test_bad_robot_objects_name_file_and_field(tmp_path: Path, robot, field, problem) -> None:
    doc = {**SCENE, "robot": robot}
    path = tmp_path / "scene.json"
    path.write_text(json.dumps(doc), encoding="utf-8")
    with pytest.raises(VantageInputError) as err:
        load_scene(path)
    message = str(err.value)
    assert message.startswith(f"{path}: {field}: "), message
    assert problem in message
    assert "\n" not in message


def test_nan_in_the_robot_object_is_refused() -> None:
    doc = {**SCENE, "robot": {"map_from_scene": [0, float("nan"), 0]}}
    with pytest.raises(VantageInputError, match=r"robot\.map_from_scene\[1\]"):
        scene_from_dict(doc)
