"""Placements file: the writer matches DESIGN.md section 4; evaluate's pose reader validates."""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import pytest

from vantage.core.io import (
    VantageInputError,
    camera_poses_from_dict,
    load_camera_poses,
    placements_to_dict,
    save_placements,
    validate_against_schema,
)
from vantage.core.model.placements import CameraReport, Placements, WalkReport
from vantage.core.model.scene import CameraPose, Sensor

LENS = Sensor(4.0, 6.0, 1.7778, (1920, 1080))

DESIGN_EXAMPLE = {
    "format": "vantage-placements",
    "version": 1,
    "scene": "Lobby",
    "objective": {"kind": "best", "value": 1.62, "normalized": 0.81},
    "cameras": [
        {
            "id": "cam1",
            "position": [5.5, 8.1, 2.7],
            "yaw_deg": -90.0,
            "pitch_deg": -14.0,
            "focal_length_mm": 4.0,
            "sensor_diagonal_mm": 6.0,
            "aspect_ratio": 1.7778,
            "resolution_px": [1920, 1080],
            "hfov_deg": 82.4,
            "vfov_deg": 52.2,
            "observability": 0.81,
            "paths": ["p1"],
        }
    ],
    "paths": [
        {
            "id": "p1",
            "camera": "cam1",
            "observability": 0.81,
            "distance_m": 5.4,
            "theta_deg": 11.2,
            "phi_deg": 3.0,
            "in_view": True,
            "pixels_per_m": 320.0,
            "dori": "identify",
            # Issue 16 adds it to DESIGN.md's example: the share of the walk seen past walls.
            "visible_share": 1.0,
        }
    ],
}


def design_placements() -> Placements:
    pose = CameraPose("cam1", (5.5, 8.1, 2.7), -90.0, -14.0)
    camera = CameraReport(pose, LENS, 82.4, 52.2, 0.81, ("p1",))
    walk = WalkReport("p1", "cam1", 0.81, 5.4, 11.2, 3.0, True, 320.0, "identify")
    return Placements("Lobby", "best", 1.62, 0.81, (camera,), (walk,))


def error_of(data: Any, **kwargs: Any) -> VantageInputError:
    with pytest.raises(VantageInputError) as info:
        camera_poses_from_dict(data, file="placements.json", **kwargs)
    assert "\n" not in str(info.value)
    assert str(info.value).startswith(f"placements.json: {info.value.field}: ")
    return info.value


# --- writing ------------------------------------------------------------------------------------


def test_writer_matches_design_example_exactly() -> None:
    written = placements_to_dict(design_placements())
    assert json.dumps(written) == json.dumps(DESIGN_EXAMPLE)  # same keys, same order, same values
    validate_against_schema(written, "vantage-placements")


def test_design_example_validates_against_schema() -> None:
    validate_against_schema(DESIGN_EXAMPLE, "vantage-placements")


def test_unseen_walk_writes_null_figures_and_validates(tmp_path: Path) -> None:
    base = design_placements()
    unseen = WalkReport(
        "p2", None, 0.0, float("inf"), float("nan"), float("nan"), False, 0.0, "none"
    )
    placements = Placements("Lobby", "sum", 0.5, 0.25, base.cameras, (*base.walks, unseen))
    written = placements_to_dict(placements)
    assert written["paths"][1] == {
        "id": "p2",
        "camera": None,
        "observability": 0.0,
        "distance_m": None,
        "theta_deg": None,
        "phi_deg": None,
        "in_view": False,
        "pixels_per_m": 0.0,
        "dori": "none",
        "visible_share": 1.0,
    }
    validate_against_schema(written, "vantage-placements")
    target = tmp_path / "out.json"
    save_placements(placements, target)
    assert json.loads(target.read_text()) == written


def test_non_finite_objective_is_a_bug_not_a_file() -> None:
    base = design_placements()
    broken = Placements("Lobby", "best", float("nan"), 0.0, base.cameras, base.walks)
    with pytest.raises(ValueError, match="non-finite"):
        placements_to_dict(broken)


def test_pose_extras_and_placements_extras_are_written() -> None:
    base = design_placements()
    pose = CameraPose("cam1", (1.0, 2.0, 3.0), 0.0, extra={"robot": "r1", "id": "ignored"})
    camera = CameraReport(pose, LENS, 1.0, 1.0, 0.5, ())
    written = placements_to_dict(
        Placements("S", "best", 0.0, 0.0, (camera,), base.walks, extra={"run": {"seed": 3}})
    )
    assert written["cameras"][0]["robot"] == "r1" and written["cameras"][0]["id"] == "cam1"
    assert written["run"] == {"seed": 3}


def test_written_file_reads_back_as_poses(tmp_path: Path) -> None:
    target = tmp_path / "p.json"
    save_placements(design_placements(), target)
    (pose,) = load_camera_poses(target)
    assert pose == CameraPose("cam1", (5.5, 8.1, 2.7), -90.0, -14.0, LENS)
    assert pose.extra == {}  # derived figures are not kept as extras
    assert [p.name for p in tmp_path.iterdir()] == ["p.json"]


# --- reading poses ------------------------------------------------------------------------------

MINIMAL = {
    "format": "vantage-placements",
    "version": 1,
    "cameras": [{"id": "a", "position": [1, 2, 2.5], "yaw_deg": 45}],
}


def test_minimal_pose_defaults() -> None:
    (pose,) = camera_poses_from_dict(MINIMAL)
    assert pose == CameraPose("a", (1.0, 2.0, 2.5), 45.0, 0.0, None)


def test_partial_lens_takes_the_rest_from_default_sensor() -> None:
    data = copy.deepcopy(MINIMAL)
    data["cameras"][0]["focal_length_mm"] = 8
    data["cameras"][0]["x_mount"] = "pole"
    default = Sensor(2.8, 4.5, 4 / 3, (1280, 960))
    (pose,) = camera_poses_from_dict(data, default_sensor=default)
    assert pose.sensor == Sensor(8.0, 4.5, 4 / 3, (1280, 960))
    assert pose.extra == {"x_mount": "pole"}
    (pose,) = camera_poses_from_dict(data)
    assert pose.sensor == Sensor(focal_length_mm=8.0)


def _camera_with(**changes: Any) -> dict[str, Any]:
    data = copy.deepcopy(MINIMAL)
    camera = data["cameras"][0]
    for key, value in changes.items():
        if value is ...:
            del camera[key]
        else:
            camera[key] = value
    return data


@pytest.mark.parametrize(
    ("changes", "field", "words"),
    [
        ({"id": ...}, "cameras[0].id", "missing"),
        ({"id": 7}, "cameras[0].id", "expected a string"),
        ({"position": ...}, "cameras[0].position", "missing"),
        ({"position": [1, 2]}, "cameras[0].position", "3 numbers"),
        ({"position": [1, 2, 3, 4]}, "cameras[0].position", "3 numbers"),
        ({"position": [1, True, 3]}, "cameras[0].position[1]", "boolean"),
        ({"position": [1, 2, -1]}, "cameras[0].position", "at least 0"),
        ({"yaw_deg": ...}, "cameras[0].yaw_deg", "missing"),
        ({"yaw_deg": "90"}, "cameras[0].yaw_deg", "expected a number"),
        ({"yaw_deg": float("nan")}, "cameras[0].yaw_deg", "finite"),
        ({"pitch_deg": -91}, "cameras[0].pitch_deg", "from -90 to 90°"),
        ({"pitch_deg": 95}, "cameras[0].pitch_deg", "from -90 to 90°, got 95"),
        ({"focal_length_mm": 0}, "cameras[0].focal_length_mm", "from 1 to 50 mm"),
        ({"sensor_diagonal_mm": -6}, "cameras[0].sensor_diagonal_mm", "from 1 to 50 mm"),
        ({"aspect_ratio": 0}, "cameras[0].aspect_ratio", "from 0.25 to 4"),
        ({"resolution_px": [640, -480]}, "cameras[0].resolution_px[1]", "from 1 to 100000 px"),
        ({"resolution_px": [640, 480, 3]}, "cameras[0].resolution_px", "2 whole numbers"),
    ],
)
def test_bad_camera_names_field(changes: dict[str, Any], field: str, words: str) -> None:
    e = error_of(_camera_with(**changes))
    assert e.field == field and words in e.problem


def test_two_number_position_hint_mentions_height() -> None:
    e = error_of(_camera_with(position=[1, 2]))
    assert "z" in str(e.hint)


def test_duplicate_camera_ids() -> None:
    data = copy.deepcopy(MINIMAL)
    data["cameras"].append(dict(data["cameras"][0]))
    e = error_of(data)
    assert e.field == "cameras[1].id" and "duplicate" in e.problem


@pytest.mark.parametrize(
    ("data", "field", "words"),
    [
        ({**MINIMAL, "format": "vantage-scene"}, "format", "vantage-scene file"),
        ({**MINIMAL, "format": "cams"}, "format", "unknown format"),
        ({**MINIMAL, "version": 2}, "version", "newer Vantage"),
        ({"format": "vantage-placements", "version": 1}, "cameras", "missing"),
        ({**MINIMAL, "cameras": []}, "cameras", "no cameras"),
        ({**MINIMAL, "cameras": {"a": 1}}, "cameras", "expected a list"),
        ("cameras", "(top level)", "expected an object"),
    ],
)
def test_bad_document(data: Any, field: str, words: str) -> None:
    e = error_of(data)
    assert e.field == field and words in e.problem


def test_bad_file(tmp_path: Path) -> None:
    target = tmp_path / "p.json"
    target.write_text("{]")
    with pytest.raises(VantageInputError) as info:
        load_camera_poses(target)
    assert info.value.file == str(target) and info.value.field == "line 1, column 2"
