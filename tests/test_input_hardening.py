"""Bad input found by an adversarial audit of the CLI: each exits 2 with one line, or is placed
legally, never a traceback or a silently wrong result."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import numpy as np
import pytest

from vantage.app.cli import main
from vantage.core.floorplan.mounting import allowed_positions
from vantage.core.io import load_scene

SCENE = {
    "format": "vantage-scene",
    "version": 1,
    "name": "Hall",
    "floor": {"outline": [[0, 0], [36, 0], [36, 22], [0, 22]]},
    "sensor": {"focal_length_mm": 4.0, "sensor_diagonal_mm": 6.0, "aspect_ratio": 1.7778},
    "cameras": {"count": 2, "mount_height_m": 3.0},
    "paths": [
        {"id": "a", "start": [4, 4], "end": [14, 6]},
        {"id": "b", "start": [20, 15], "end": [30, 12], "weight": 2.0},
    ],
}


def _write(path: Path, doc) -> str:
    path.write_text(doc if isinstance(doc, str) else json.dumps(doc), encoding="utf-8")
    return str(path)


def _one_line(capsys, *needles: str) -> str:
    captured = capsys.readouterr()
    assert "Traceback" not in captured.err
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, captured.err
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])
    return lines[0]


def _changed(fn) -> dict:
    doc = copy.deepcopy(SCENE)
    fn(doc)
    return doc


def _nested(depth: int):
    value: list = []
    for _ in range(depth):
        value = [value]
    return value


BAD_SCENES = [
    ("huge weight", _changed(lambda d: d["paths"][0].update(weight=1e308)), "paths[0].weight"),
    ("huge coordinate", _changed(lambda d: d["paths"][1].update(end=[1e300, 0])), "paths[1].end"),
    ("huge mount", _changed(lambda d: d["cameras"].update(mount_height_m=1e300)), "mount_height"),
    ("deep extras", _changed(lambda d: d.update(x=_nested(500))), "nested more than 64"),
    ("self-crossing outline",
     _changed(lambda d: d["floor"].update(outline=[[0, 0], [36, 0], [10, 22], [36, 22]])),
     "edges 1 and 3 cross"),
    ("obstacle covering the floor",
     _changed(lambda d: d["floor"].update(
         obstacles=[{"polygon": [[-1, -1], [40, -1], [40, 30], [-1, 30]]}])),
     "no legal camera position"),
    ("zone outside the outline",
     _changed(lambda d: d["cameras"].update(zones=[[[100, 100], [110, 100], [110, 110]]])),
     "no legal camera position"),
]  # fmt: skip


@pytest.mark.parametrize(("label", "doc", "says"), BAD_SCENES, ids=[b[0] for b in BAD_SCENES])
def test_bad_scenes_exit_2_with_one_line(tmp_path, capsys, label, doc, says):
    scene = _write(tmp_path / "scene.json", doc)
    assert main(["optimize", scene]) == 2
    _one_line(capsys, says)


def test_duplicate_keys_and_endless_integers_are_input_errors(tmp_path, capsys):
    text = json.dumps(SCENE)[:-1] + ', "paths": []}'  # a second "paths" would drop the walks
    assert main(["optimize", _write(tmp_path / "dup.json", text)]) == 2
    _one_line(capsys, "dup.json", "'paths' appears twice")
    text = json.dumps(SCENE).replace('"weight": 2.0', '"weight": 1' + "0" * 5000)
    assert main(["optimize", _write(tmp_path / "long.json", text)]) == 2
    _one_line(capsys, "long.json", "too long")


def test_an_unpaired_surrogate_is_refused_before_it_reaches_a_file(tmp_path, capsys):
    text = json.dumps(SCENE).replace('"Hall"', '"Ha\\ud800ll"')
    scene = _write(tmp_path / "scene.json", text)
    assert main(["optimize", scene, "-o", str(tmp_path / "out.json")]) == 2
    _one_line(capsys, "scene.json", "name", "surrogate")
    assert not (tmp_path / "out.json").exists()


def test_usage_errors_are_one_line(tmp_path, capsys):
    scene = _write(tmp_path / "scene.json", SCENE)
    for argv in (["optimize", scene, "--seed", "-1"], ["optimize", scene, "--cameras", "0"],
                 ["optimize", scene, "--objective", "max"]):  # fmt: skip
        with pytest.raises(SystemExit) as exc:
            main(argv)
        assert exc.value.code == 2
        _one_line(capsys, "vantage optimize: error:", "--help")


def test_output_into_a_missing_folder_names_that_path_before_any_work(tmp_path, capsys):
    scene = _write(tmp_path / "scene.json", SCENE)
    out = str(tmp_path / "nodir" / "x.json")
    assert main(["optimize", scene, "-o", out]) == 2
    line = _one_line(capsys, out)
    assert ".tmp" not in line


def test_evaluate_takes_the_objective_the_file_was_scored_with(tmp_path):
    scene = _write(tmp_path / "scene.json", SCENE)
    out = tmp_path / "sum.json"
    assert main(["optimize", scene, "--objective", "sum", "-o", str(out)]) == 0
    again = tmp_path / "again.json"
    assert main(["evaluate", scene, str(out), "-o", str(again)]) == 0
    a = json.loads(out.read_text(encoding="utf-8"))
    b = json.loads(again.read_text(encoding="utf-8"))
    assert b["objective"] == a["objective"] and b["objective"]["kind"] == "sum"
    assert b["cameras"] == a["cameras"] and b["paths"] == a["paths"]


@pytest.mark.parametrize(
    "zone",
    [
        [[5, 5], [5.01, 5], [5.01, 5.01]],  # far smaller than the search's grid cells
        [[0, 5], [36, 5], [36, 5.001]],  # a sliver across the hall
    ],
)
def test_cameras_stay_inside_zones_narrower_than_the_search_grid(tmp_path, zone):
    doc = _changed(lambda d: d["cameras"].update(zones=[zone]))
    scene = _write(tmp_path / "scene.json", doc)
    out = tmp_path / "out.json"
    assert main(["optimize", scene, "-o", str(out)]) == 0
    placed = json.loads(out.read_text(encoding="utf-8"))
    xy = np.array([c["position"][:2] for c in placed["cameras"]])
    assert allowed_positions(load_scene(scene), xy).all(), xy


def test_paths_options_and_track_values_out_of_range_exit_2(tmp_path, capsys):
    tracks = tmp_path / "t.txt"
    tracks.write_text("0 1 0 0\n1 1 1 0\n2 1 2 0\n3 1 3 0\n", encoding="utf-8")
    for argv in (["paths", str(tracks), "--format", "ucy", "--fps", "1e-300"],
                 ["paths", str(tracks), "--format", "ucy", "--tolerance-m", "nan"],
                 ["paths", str(tracks), "--format", "ucy", "--min-length-m", "-1"]):  # fmt: skip
        with pytest.raises(SystemExit) as exc:
            main(argv)
        assert exc.value.code == 2
        _one_line(capsys, "vantage paths: error:")
    huge = tmp_path / "huge.txt"
    huge.write_text("0 1 -1e300 0\n1 1 1e300 0\n2 1 1e300 1e300\n", encoding="utf-8")
    assert main(["paths", str(huge), "--format", "ucy"]) == 2
    _one_line(capsys, "huge.txt", "data row 1")


@pytest.mark.skipif(not Path("/dev/zero").exists(), reason="no /dev/zero here")
def test_a_track_file_without_end_is_cut_at_the_size_limit(capsys):
    assert main(["paths", "/dev/zero", "--format", "ucy"]) == 2
    _one_line(capsys, "/dev/zero", "larger than 50 MB")
