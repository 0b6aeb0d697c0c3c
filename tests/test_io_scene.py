"""Scene file: defaults, round trips (exact floats, extras kept), and every bad input's message."""

from __future__ import annotations

import copy
import json
import os
import pickle
import re
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vantage.core.io import (
    VantageInputError,
    _jsonfile,
    load_scene,
    load_schema,
    save_scene,
    scene_from_dict,
    scene_to_dict,
    unknown_field_notes,
    validate_against_schema,
)
from vantage.core.model import limits
from vantage.core.model.scene import CameraRules, Floor, Scene, Sensor, Subject

EXAMPLE: dict[str, Any] = {
    "format": "vantage-scene",
    "version": 1,
    "name": "Lobby",
    "floor": {
        "outline": [[0, 0], [20, 0], [20, 12], [0, 12]],
        "walls": [{"a": [8, 0], "b": [8, 5], "height_m": 3.0}],
        "obstacles": [{"polygon": [[12, 6], [14, 6], [14, 8], [12, 8]], "height_m": 1.2}],
    },
    "sensor": {
        "focal_length_mm": 4.0,
        "sensor_diagonal_mm": 6.0,
        "aspect_ratio": 1.7778,
        "resolution_px": [1920, 1080],
    },
    "cameras": {"count": 2, "mount_height_m": 2.7, "mount": "anywhere", "zones": [], "fixed": []},
    "subject": {"height_m": 1.8, "aim_height_m": 1.0},
    "view_check": "body",
    "objective": "best",
    "paths": [{"id": "p1", "start": [2, 3], "end": [9, 3], "weight": 1.0}],
}

MINIMAL: dict[str, Any] = {
    "format": "vantage-scene",
    "version": 1,
    "sensor": {},
    "paths": [{"id": "p1", "start": [0, 0], "end": [4, 0]}],
}


def exact(value: Any) -> str:
    """JSON text with sorted keys: compares floats bit for bit (-0.0 differs from 0.0)."""
    return json.dumps(value, sort_keys=True, allow_nan=False)


def error_of(data: Any, file: str | None = "scene.json") -> VantageInputError:
    with pytest.raises(VantageInputError) as info:
        scene_from_dict(data, file=file)
    return info.value


# --- the error type -----------------------------------------------------------------------------


def test_error_message_is_one_line_with_file_field_problem_hint() -> None:
    e = VantageInputError("a.json", "paths[3].start[1]", "expected a number", "use metres")
    assert str(e) == "a.json: paths[3].start[1]: expected a number (use metres)"
    assert isinstance(e, ValueError)
    assert str(VantageInputError(None, "x", "bad")) == "x: bad"
    assert "\n" not in str(VantageInputError("f", "x", "two\nlines", "and\nmore"))


def test_error_survives_pickling() -> None:
    e = pickle.loads(pickle.dumps(VantageInputError("a.json", "f", "p", "h")))
    assert (e.file, e.field, e.problem, e.hint) == ("a.json", "f", "p", "h")


# --- reading good files -------------------------------------------------------------------------


def test_minimal_scene_takes_documented_defaults() -> None:
    scene = scene_from_dict(MINIMAL)
    assert scene.sensor == Sensor()
    assert scene.name == "Untitled"
    assert scene.floor == Floor() and scene.floor.outline is None
    assert scene.cameras == CameraRules()
    assert scene.subject == Subject()
    assert (scene.view_check, scene.objective) == ("body", "best")
    walk = scene.walks[0]
    assert (walk.weight, walk.source, walk.start, walk.end) == (1.0, "user", (0.0, 0.0), (4.0, 0.0))


def test_design_example_reads_as_written() -> None:
    scene = scene_from_dict(EXAMPLE)
    assert scene.name == "Lobby"
    assert scene.floor.outline == ((0, 0), (20, 0), (20, 12), (0, 12))
    assert scene.floor.walls[0].b == (8.0, 5.0) and scene.floor.obstacles[0].height_m == 1.2
    assert scene.sensor.aspect_ratio == 1.7778 and scene.sensor.resolution_px == (1920, 1080)
    assert scene.cameras.count == 2
    validate_against_schema(EXAMPLE, "vantage-scene")


def test_video_source_and_partial_sensor() -> None:
    data = copy.deepcopy(MINIMAL)
    data["paths"][0]["source"] = "video"
    data["sensor"] = {"focal_length_mm": 8.0}
    scene = scene_from_dict(data)
    assert scene.walks[0].source == "video"
    assert scene.sensor == Sensor(focal_length_mm=8.0)


def test_fixed_camera_lens_defaults_to_scene_sensor() -> None:
    data = copy.deepcopy(EXAMPLE)
    data["cameras"]["fixed"] = [
        {"id": "c1", "position": [1, 2, 2.7], "yaw_deg": 90},
        {"id": "c2", "position": [1, 2, 2.7], "yaw_deg": 0, "pitch_deg": -10, "focal_length_mm": 6},
    ]
    c1, c2 = scene_from_dict(data).cameras.fixed
    assert c1.sensor is None and c1.pitch_deg == 0.0
    assert c2.sensor == Sensor(6.0, 6.0, 1.7778, (1920, 1080))


def test_empty_path_list_is_a_valid_scene() -> None:
    assert scene_from_dict({**MINIMAL, "paths": []}).walks == ()


# --- round trips --------------------------------------------------------------------------------


def test_round_trip_through_a_file(tmp_path: Path) -> None:
    scene = scene_from_dict(EXAMPLE)
    target = tmp_path / "lobby.json"
    save_scene(scene, target)
    again = load_scene(target)
    assert again == scene
    assert exact(scene_to_dict(again)) == exact(scene_to_dict(scene))
    assert [p.name for p in tmp_path.iterdir()] == ["lobby.json"]  # no temp file left behind


def test_writer_is_deterministic_and_ordered(tmp_path: Path) -> None:
    scene = scene_from_dict(EXAMPLE)
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    save_scene(scene, a)
    save_scene(scene_from_dict(json.loads(a.read_text())), b)
    assert a.read_bytes() == b.read_bytes()
    keys = list(scene_to_dict(scene))
    assert keys[:3] == ["format", "version", "name"] and keys[-1] == "paths"
    validate_against_schema(json.loads(a.read_text()), "vantage-scene")


def test_far_from_origin_polygon_keeps_its_area() -> None:
    x, y = 1757380.0, 640669216.0
    zone = [[x, y], [x + 1, y], [x + 1, y + 0.125], [x, y + 0.125]]
    data = _with("cameras.zones", [zone])
    assert scene_from_dict(data).cameras.zones[0][2] == (x + 1, y + 0.125)


def test_blockers_without_height_are_full_height_and_glazing_round_trips() -> None:
    doc = {
        "format": "vantage-scene", "version": 1,
        "sensor": {"focal_length_mm": 4.0, "sensor_diagonal_mm": 6.0},
        "floor": {"walls": [{"a": [0, 0], "b": [4, 0]},
                            {"a": [0, 2], "b": [4, 2], "height_m": 1.1, "transparent": True}],
                  "obstacles": [{"polygon": [[1, 1], [2, 1], [2, 2]]}]},
        "paths": [],
    }  # fmt: skip
    scene = scene_from_dict(doc)
    full, glazed = scene.floor.walls
    assert full.height_m is None and not full.transparent
    assert glazed.height_m == 1.1 and glazed.transparent
    assert scene.floor.obstacles[0].height_m is None
    out = scene_to_dict(scene)
    # Written as read: no height invented for a full-height blocker, the flag only when set.
    assert out["floor"]["walls"] == doc["floor"]["walls"]
    assert out["floor"]["obstacles"] == [{"polygon": [[1, 1], [2, 1], [2, 2]]}]
    validate_against_schema(out, "vantage-scene")


def test_missing_outline_is_not_written() -> None:
    assert "outline" not in scene_to_dict(scene_from_dict(MINIMAL))["floor"]


def test_save_replaces_existing_file_and_keeps_its_mode(tmp_path: Path) -> None:
    target = tmp_path / "s.json"
    target.write_text("old")
    os.chmod(target, 0o640)
    save_scene(scene_from_dict(MINIMAL), target)
    assert load_scene(target).walks[0].id == "p1"
    assert target.stat().st_mode & 0o777 == 0o640


def test_failed_save_leaves_old_file_intact(tmp_path: Path) -> None:
    target = tmp_path / "s.json"
    save_scene(scene_from_dict(MINIMAL), target)
    before = target.read_bytes()
    broken = scene_from_dict(MINIMAL).with_changes(extra={"bad": object()})
    with pytest.raises(TypeError):
        save_scene(broken, target)
    assert target.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["s.json"]


def test_extra_keys_survive_at_every_level() -> None:
    data = copy.deepcopy(EXAMPLE)
    data["x_top"] = {"nested": [1, 2.5, None, True, "s"]}
    data["floor"]["x_floor"] = 1
    data["floor"]["walls"][0]["x_wall"] = "w"
    data["floor"]["obstacles"][0]["x_obstacle"] = [1]
    data["sensor"]["x_sensor"] = {"model": "IMX327"}
    data["cameras"]["x_cameras"] = False
    data["cameras"]["fixed"] = [{"id": "c", "position": [0, 0, 2], "yaw_deg": 0, "x_pose": 3}]
    data["subject"]["x_subject"] = 0.5
    data["paths"][0]["x_path"] = {"frames": [1, 2]}
    out = scene_to_dict(scene_from_dict(data))
    assert out["x_top"] == data["x_top"]
    assert out["floor"]["x_floor"] == 1
    assert out["floor"]["walls"][0]["x_wall"] == "w"
    assert out["floor"]["obstacles"][0]["x_obstacle"] == [1]
    assert out["sensor"]["x_sensor"] == {"model": "IMX327"}
    assert out["cameras"]["x_cameras"] is False
    assert out["cameras"]["fixed"][0]["x_pose"] == 3
    assert out["subject"]["x_subject"] == 0.5
    assert out["paths"][0]["x_path"] == {"frames": [1, 2]}


def test_extras_are_copies_not_aliases() -> None:
    data = copy.deepcopy(MINIMAL)
    data["x"] = {"list": [1]}
    scene = scene_from_dict(data)
    data["x"]["list"].append(2)
    scene_to_dict(scene)["x"]["list"].append(3)
    assert scene.extra == {"x": {"list": [1]}}


def test_numpy_numbers_are_written_as_plain_json() -> None:
    np = pytest.importorskip("numpy")
    scene = scene_from_dict(MINIMAL)
    walk = scene.walks[0]
    odd = walk.__class__(walk.id, (np.float64(0.1), np.float32(2)), walk.end, np.float64(2.0))
    sensor = Sensor(resolution_px=(np.int64(640), np.int64(480)))
    text = _jsonfile.dumps_document(scene_to_dict(scene.with_changes(walks=(odd,), sensor=sensor)))
    assert scene_from_dict(json.loads(text)).walks[0].start == (0.1, 2.0)


# --- property: exact values and extras survive --------------------------------------------------

coordinate = st.floats(min_value=-1e8, max_value=1e8, allow_nan=False)  # readers take |x| <= 1e9
size = st.floats(min_value=1e-3, max_value=1e3)
positive = st.floats(min_value=0.0, max_value=1e6, exclude_min=True)
non_negative = st.floats(min_value=0.0, max_value=1e6)


def within(allowed: limits.Range) -> st.SearchStrategy[float]:
    """Any value the reader takes for a field bounded by `vantage.core.model.limits`."""
    if allowed.whole:
        return st.integers(int(allowed.low), int(allowed.high))
    return st.floats(min_value=allowed.low, max_value=allowed.high)


json_scalar = (
    st.none()
    | st.booleans()
    | st.integers()
    | st.floats(allow_nan=False, allow_infinity=False)
    | st.text(max_size=8)
)
json_value = st.recursive(
    json_scalar,
    lambda inner: (
        st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=5), inner, max_size=3)
    ),
    max_leaves=8,
)
extra_keys = st.dictionaries(st.text(max_size=6).map(lambda s: "x-" + s), json_value, max_size=3)


@st.composite
def rectangles(draw: st.DrawFn) -> list[list[float]]:
    x, y, w, h = draw(coordinate), draw(coordinate), draw(size), draw(size)
    return [[x, y], [x + w, y], [x + w, y + h], [x, y + h]]


@st.composite
def walks(draw: st.DrawFn, index: int) -> dict[str, Any]:
    start = [draw(coordinate), draw(coordinate)]
    end = [start[0] + draw(size), start[1] + draw(coordinate.filter(lambda v: abs(v) < 1e6))]
    walk = {"id": f"p{index}", "start": start, "end": end,
            "weight": draw(within(limits.WALK_WEIGHT))}  # fmt: skip
    walk["source"] = draw(st.sampled_from(["user", "video"]))
    return {**walk, **draw(extra_keys)}


@st.composite
def scene_documents(draw: st.DrawFn) -> dict[str, Any]:
    height = draw(st.floats(min_value=0.01, max_value=10.0))
    n_walks = draw(st.integers(min_value=0, max_value=3))
    floor: dict[str, Any] = {
        "walls": [
            {
                "a": [draw(coordinate), draw(coordinate)],
                "b": [draw(coordinate), draw(coordinate)],
                "height_m": draw(non_negative),
                **draw(extra_keys),
            }
        ],  # fmt: skip
        "obstacles": [{"polygon": draw(rectangles()), "height_m": draw(non_negative)}],
        **draw(extra_keys),
    }
    if draw(st.booleans()):
        floor["outline"] = draw(rectangles())
    lens = {
        "focal_length_mm": draw(within(limits.FOCAL_LENGTH_MM)),
        "sensor_diagonal_mm": draw(within(limits.SENSOR_DIAGONAL_MM)),
        "aspect_ratio": draw(within(limits.ASPECT_RATIO)),
        "resolution_px": [draw(within(limits.RESOLUTION_PX)), draw(within(limits.RESOLUTION_PX))],
    }
    fixed = {
        "id": "cam1",
        "position": [draw(coordinate), draw(coordinate), draw(non_negative)],
        "yaw_deg": draw(coordinate),
        "pitch_deg": draw(st.floats(min_value=-90, max_value=90)),
        **lens,
        **draw(extra_keys),
    }
    return {
        "format": "vantage-scene",
        "version": 1,
        "name": draw(st.text(max_size=10)),
        "floor": floor,
        "sensor": {**lens, **draw(extra_keys)},
        "cameras": {
            "count": draw(within(limits.CAMERA_COUNT)),
            "mount_height_m": draw(within(limits.MOUNT_HEIGHT_M)),
            "mount": draw(st.sampled_from(["anywhere", "walls"])),
            "zones": [draw(rectangles())],
            "fixed": [fixed],
            **draw(extra_keys),
        },
        "subject": {
            "height_m": height,
            "aim_height_m": height * draw(st.floats(0.0, 1.0)),
            **draw(extra_keys),
        },
        "view_check": draw(st.sampled_from(["body", "path"])),
        "objective": draw(st.sampled_from(["best", "sum"])),
        "paths": [draw(walks(i)) for i in range(n_walks)],
        **draw(extra_keys),
    }


@settings(max_examples=150, deadline=None)
@given(scene_documents())
def test_round_trip_preserves_every_value_exactly(document: dict[str, Any]) -> None:
    written = scene_to_dict(scene_from_dict(document))
    assert exact(written) == exact(document)
    text = _jsonfile.dumps_document(written)
    assert exact(scene_to_dict(scene_from_dict(json.loads(text)))) == exact(document)
    validate_against_schema(written, "vantage-scene")


# --- fields given and not read: kept, and said -------------------------------------------------


def notes_of(data: Any, file: str | None = "scene.json") -> list[str]:
    with unknown_field_notes() as notes:
        scene_from_dict(data, file=file)
    return notes


def test_a_misspelt_field_is_said_with_the_field_it_resembles() -> None:
    data = copy.deepcopy(EXAMPLE)
    data["sensor"]["focal_lenght_mm"] = 8.0
    data["cameras"]["countt"] = 3
    scene = scene_from_dict(data)
    assert scene.sensor.focal_length_mm == 4.0  # the key is not read ...
    assert scene.sensor.extra == {"focal_lenght_mm": 8.0}  # ... but kept
    notes = notes_of(data)
    assert len(notes) == 2
    assert notes[0].startswith("scene.json: sensor.focal_lenght_mm: not a field Vantage reads")
    assert "did you mean 'focal_length_mm'?" in notes[0]
    assert "cameras.countt" in notes[1] and "did you mean 'count'?" in notes[1]


def test_foreign_keys_are_said_once_per_place_however_many_walks_carry_them() -> None:
    data = copy.deepcopy(EXAMPLE)
    data["paths"] = [
        {"id": f"p{i}", "start": [0, i], "end": [4, i], "colour": "red"} for i in range(40)
    ]
    data["project"] = "B-12"
    notes = notes_of(data, file=None)
    assert notes == [
        "paths[0].colour (and 39 more like it): not a field Vantage reads: kept in the file, "
        "not used",
        "project: not a field Vantage reads: kept in the file, not used",
    ]


def test_what_vantage_itself_writes_is_not_unknown() -> None:
    data = copy.deepcopy(EXAMPLE)
    data["robot"] = {"allowed_hosts": ["10.0.0.5"]}  # read by robot_settings
    data["floor"]["source"] = {"file": "plan.dxf", "format": "dxf", "units": "mm"}
    data["floor"]["underlay"] = {"file": "plan.png"}
    data["paths"][0].update({"source": "video", "tracks": ["3", "7"], "spread_m": 0.12})
    assert notes_of(data) == []
    for bundled in ("demo_scene.json", "office_scene.json"):
        with unknown_field_notes() as notes:
            load_scene(Path(__file__).resolve().parents[1] / "assets" / bundled)
        assert notes == [], bundled
    assert scene_from_dict(data).floor.extra["underlay"] == {"file": "plan.png"}


def test_notes_are_collected_only_inside_the_block() -> None:
    data = copy.deepcopy(EXAMPLE)
    data["sensor"]["focal_lenght_mm"] = 8.0
    scene_from_dict(data)  # outside: silent, as library code expects
    with unknown_field_notes() as notes:
        assert notes == []  # filled when the block closes
        scene_from_dict(data)
    assert len(notes) == 1


def _foreign_fields(node: dict[str, Any], prefix: str = "") -> list[str]:
    """Where the generated documents' own extras are: keys "x-..." (not inside their values)."""
    out = []
    for key, value in node.items():
        field = prefix + key
        if key.startswith("x-"):
            out.append(field)
        elif isinstance(value, dict):
            out += _foreign_fields(value, field + ".")
        elif isinstance(value, list):
            for i, item in enumerate(value):
                if isinstance(item, dict):
                    out += _foreign_fields(item, f"{field}[{i}].")
    return out


@settings(max_examples=60, deadline=None)
@given(scene_documents())
def test_every_foreign_key_and_only_those_are_said(document: dict[str, Any]) -> None:
    # One note per place a foreign key sits (walks alike counted once), naming its first field.
    first: dict[str, str] = {}
    for field in _foreign_fields(document):
        first.setdefault(re.sub(r"\[\d+\]", "[*]", field), field)
    notes = notes_of(document, file=None)
    assert len(notes) == len(first)
    for field in first.values():
        assert any(
            note.startswith(field + ":") or note.startswith(field + " (and") for note in notes
        )


# --- bad input ----------------------------------------------------------------------------------


def _with(path: str, value: Any) -> dict[str, Any]:
    """EXAMPLE with the value at a dotted/indexed path replaced (`...` deletes the key)."""
    data = copy.deepcopy(EXAMPLE)
    parts = path.replace("[", ".").replace("]", "").split(".")
    target: Any = data
    for part in parts[:-1]:
        target = target[int(part)] if part.isdigit() else target[part]
    last: Any = int(parts[-1]) if parts[-1].isdigit() else parts[-1]
    if value is ...:
        del target[last]
    else:
        target[last] = value
    return data


BAD_CASES = [
    # (path to change, new value, expected field, words in the problem)
    ("format", ..., "format", "missing required field"),
    ("format", "vantage-movie", "format", "unknown format"),
    ("format", "vantage-placements", "format", "vantage-placements file"),
    ("format", 3, "format", "expected a string"),
    ("version", ..., "version", "missing"),
    ("version", 2, "version", "newer Vantage"),
    ("version", 0, "version", "at least 1"),
    ("version", 1.0, "version", "whole number"),
    ("version", True, "version", "whole number"),
    ("sensor", ..., "sensor", "missing"),
    ("paths", ..., "paths", "missing"),
    ("paths", {}, "paths", "expected a list"),
    ("paths[0]", [1, 2], "paths[0]", "expected an object"),
    ("paths[0].id", ..., "paths[0].id", "missing"),
    ("paths[0].id", "", "paths[0].id", "empty"),
    ("paths[0].start", [1], "paths[0].start", "2 numbers"),
    ("paths[0].start[1]", "3", "paths[0].start[1]", "expected a number"),
    ("paths[0].start[1]", True, "paths[0].start[1]", "boolean"),
    ("paths[0].start[1]", None, "paths[0].start[1]", "expected a number"),
    ("paths[0].end", [2, 3], "paths[0].end", "zero length"),
    ("paths[0].weight", -1.0, "paths[0].weight", "from 0 to 1000"),
    ("paths[0].weight", False, "paths[0].weight", "boolean"),
    ("paths[0].source", "drone", "paths[0].source", "unknown value"),
    ("paths[0].start[0]", 10**400, "paths[0].start[0]", "too large"),
    ("sensor", [], "sensor", "expected an object"),
    ("sensor.focal_length_mm", 0, "sensor.focal_length_mm", "from 1 to 50 mm, got 0"),
    ("sensor.focal_length_mm", -4.0, "sensor.focal_length_mm", "from 1 to 50 mm"),
    ("sensor.sensor_diagonal_mm", 0.0, "sensor.sensor_diagonal_mm", "from 1 to 50 mm"),
    ("sensor.aspect_ratio", -1, "sensor.aspect_ratio", "from 0.25 to 4"),
    ("sensor.resolution_px", [1920], "sensor.resolution_px", "2 whole numbers"),
    ("sensor.resolution_px", [1920, 0], "sensor.resolution_px[1]", "from 1 to 100000 px"),
    ("sensor.resolution_px", [1920.0, 1080], "sensor.resolution_px[0]", "whole number"),
    ("sensor.resolution_px", [True, 1080], "sensor.resolution_px[0]", "whole number"),
    ("sensor.resolution_px", "1920x1080", "sensor.resolution_px", "expected a list"),
    ("floor", 1, "floor", "expected an object"),
    ("floor.outline", [[0, 0], [1, 0]], "floor.outline", "at least 3 points"),
    ("floor.outline", [[0, 0], [1, 1], [2, 2]], "floor.outline", "zero area"),
    ("floor.outline[2]", [1, 2, 3], "floor.outline[2]", "2 numbers"),
    ("floor.walls[0].height_m", -3.0, "floor.walls[0].height_m", "at least 0"),
    ("floor.walls[0].a", ..., "floor.walls[0].a", "missing"),
    ("floor.walls[0].transparent", "yes", "floor.walls[0].transparent", "true or false"),
    ("floor.obstacles[0].transparent", 1, "floor.obstacles[0].transparent", "true or false"),
    ("floor.obstacles[0].height_m", -0.1, "floor.obstacles[0].height_m", "at least 0"),
    ("floor.obstacles[0].polygon", [[0, 0]], "floor.obstacles[0].polygon", "at least 3"),
    ("cameras.count", 0, "cameras.count", "whole number from 1 to 16"),
    ("cameras.count", 17, "cameras.count", "from 1 to 16, got 17"),
    ("cameras.count", 2.0, "cameras.count", "whole number"),
    ("cameras.mount_height_m", -2.7, "cameras.mount_height_m", "from 0.1 to 20 m"),
    ("cameras.mount_height_m", 15.5e3, "cameras.mount_height_m", "from 0.1 to 20 m"),
    ("sensor.focal_length_mm", 51, "sensor.focal_length_mm", "from 1 to 50 mm"),
    ("paths[0].weight", 1001, "paths[0].weight", "from 0 to 1000"),
    ("cameras.mount", "ceiling", "cameras.mount", "unknown value"),
    ("cameras.zones", [[[0, 0], [1, 0], [2, 0]]], "cameras.zones[0]", "zero area"),
    ("cameras.fixed", [{"id": "c", "position": [1, 2], "yaw_deg": 0}], "cameras.fixed[0].position",
     "3 numbers"),
    ("cameras.fixed", [{"id": "c", "position": [1, 2, 3]}], "cameras.fixed[0].yaw_deg", "missing"),
    ("subject.height_m", 0, "subject.height_m", "greater than 0"),
    ("subject.height_m", -1.8, "subject.height_m", "greater than 0"),
    ("subject.aim_height_m", 2.0, "subject.aim_height_m", "outside the subject's body [0, 1.8]"),
    ("subject.aim_height_m", -0.5, "subject.aim_height_m", "outside"),
    ("subject", {"height_m": 0.9}, "subject.aim_height_m", "[0, 0.9]"),
    ("view_check", "corners", "view_check", "unknown value"),
    ("objective", "max", "objective", "unknown value"),
    ("name", 5, "name", "expected a string"),
    ("paths[0].weight", float("nan"), "paths[0].weight", "finite"),
    ("x_extra", [1, float("inf")], "x_extra[1]", "finite"),
]  # fmt: skip


@pytest.mark.parametrize(("path", "value", "field", "words"), BAD_CASES)
def test_bad_input_names_file_and_field(path: str, value: Any, field: str, words: str) -> None:
    e = error_of(_with(path, value))
    assert e.field == field
    assert e.file == "scene.json"
    assert words in e.problem
    message = str(e)
    assert "\n" not in message
    assert message.startswith(f"scene.json: {field}: ")


def test_newer_version_says_upgrade() -> None:
    e = error_of(_with("version", 7))
    assert "upgrade" in str(e).lower() and "newer Vantage" in str(e)


def test_duplicate_path_ids() -> None:
    data = copy.deepcopy(EXAMPLE)
    data["paths"].append({"id": "p1", "start": [0, 0], "end": [1, 1]})
    e = error_of(data)
    assert e.field == "paths[1].id" and "duplicate" in e.problem and "paths[0].id" in str(e.hint)


def test_duplicate_fixed_camera_ids() -> None:
    pose = {"id": "c", "position": [1, 2, 3], "yaw_deg": 0}
    e = error_of(_with("cameras.fixed", [pose, dict(pose)]))
    assert e.field == "cameras.fixed[1].id" and "duplicate camera id" in e.problem


def test_not_an_object_at_top_level() -> None:
    e = error_of([1, 2])
    assert e.field == "(top level)" and "expected an object" in e.problem


def test_in_memory_error_has_no_file() -> None:
    e = error_of(_with("version", 2), file=None)
    assert e.file is None and str(e).startswith("version: ")


# --- bad files ----------------------------------------------------------------------------------


def load_error(path: Path) -> VantageInputError:
    with pytest.raises(VantageInputError) as info:
        load_scene(path)
    assert "\n" not in str(info.value)
    assert str(info.value).startswith(str(path) + ": ")
    return info.value


def test_invalid_json_gives_line_and_column(tmp_path: Path) -> None:
    target = tmp_path / "broken.json"
    target.write_text('{"format": "vantage-scene",\n  "version": 1\n  "sensor": {}}')
    e = load_error(target)
    assert e.field == "line 3, column 3" and "invalid JSON" in e.problem


@pytest.mark.parametrize(("token", "field"), [("NaN", "sensor.focal_length_mm"),
                                              ("Infinity", "sensor.focal_length_mm"),
                                              ("-Infinity", "sensor.focal_length_mm"),
                                              ("1e999", "sensor.focal_length_mm")])  # fmt: skip
def test_non_finite_numbers_in_text_are_rejected(tmp_path: Path, token: str, field: str) -> None:
    target = tmp_path / "nan.json"
    target.write_text(
        '{"format": "vantage-scene", "version": 1, "sensor": {"focal_length_mm": TOKEN},'
        ' "paths": []}'.replace("TOKEN", token)
    )
    e = load_error(target)
    assert e.field == field and "finite" in e.problem


def test_missing_file(tmp_path: Path) -> None:
    e = load_error(tmp_path / "nope.json")
    assert e.field == "(file)" and "not found" in e.problem


def test_directory_is_not_a_file(tmp_path: Path) -> None:
    assert "directory" in load_error(tmp_path).problem


def test_file_size_limit(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    target = tmp_path / "big.json"
    target.write_text(json.dumps({**MINIMAL, "padding": "x" * 2000}))
    monkeypatch.setattr(_jsonfile, "MAX_FILE_BYTES", 1000)
    e = load_error(target)
    assert e.field == "(file)" and "limit" in e.problem


def test_default_size_limit_is_50_mb() -> None:
    from vantage.core.io import MAX_FILE_BYTES

    assert MAX_FILE_BYTES == 50 * 1024 * 1024


def test_not_utf8(tmp_path: Path) -> None:
    target = tmp_path / "latin1.json"
    target.write_bytes('{"name": "Caf\u00e9"}'.encode("latin-1"))
    e = load_error(target)
    assert e.field == "(file)" and "UTF-8" in e.problem


def test_utf8_bom_and_unicode_names(tmp_path: Path) -> None:
    target = tmp_path / "bom.json"
    target.write_bytes(b"\xef\xbb\xbf" + json.dumps({**MINIMAL, "name": "Caf\u00e9"}).encode())
    scene = load_scene(target)
    assert scene.name == "Caf\u00e9"
    save_scene(scene, target)
    assert "Caf\u00e9" in target.read_text(encoding="utf-8")


def test_scene_equality_ignores_extras_but_dicts_do_not() -> None:
    a = scene_from_dict(MINIMAL)
    b = scene_from_dict({**MINIMAL, "x": 1})
    assert a == b and scene_to_dict(a) != scene_to_dict(b)
    assert isinstance(a, Scene)


# --- schemas ------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["vantage-scene", "vantage-placements", "vantage-paths"])
def test_schemas_load_and_are_draft_2020_12(name: str) -> None:
    import jsonschema

    schema = load_schema(name)
    assert schema["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    assert schema["properties"]["format"] == {"const": name}
    jsonschema.Draft202012Validator.check_schema(schema)
    assert load_schema(f"{name}.schema.json") == schema


def test_unknown_schema_name() -> None:
    with pytest.raises(ValueError, match="no schema"):
        load_schema("vantage-movie")


def test_schema_violation_is_a_one_line_input_error() -> None:
    data = _with("paths[0].start[1]", "x")
    with pytest.raises(VantageInputError) as info:
        validate_against_schema(data, "vantage-scene", file="s.json")
    assert info.value.field == "paths[0].start[1]" and "\n" not in str(info.value)


def test_a_count_written_as_a_decimal_says_how_to_write_it() -> None:
    """Many JSON writers print 3 as 3.0 (a review); the contract keeps counts integers, and the
    message says what to write."""
    e = error_of(_with("cameras.count", 3.0))
    assert e.field == "cameras.count" and "got 3.0" in e.problem
    assert e.hint is not None and "write 3" in e.hint
