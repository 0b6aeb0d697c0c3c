"""`vantage import` and `vantage export` (README's command-line section): outputs, --into,
exit codes and one-line messages."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest
from exchange_helpers import room_drawing

from vantage.app.cli import main
from vantage.core.io import load_scene

REPO = Path(__file__).resolve().parents[1]
OFFICE_DXF = REPO / "assets" / "office.dxf"
OFFICE_SCENE = REPO / "assets" / "office_scene.json"
PLACEMENTS = {
    "format": "vantage-placements",
    "version": 1,
    "cameras": [
        {"id": "cam1", "position": [5.0, 12.0, 2.8], "yaw_deg": 0.0, "pitch_deg": -12.0},
        {"id": "cam2", "position": [21.0, 9.0, 2.8], "yaw_deg": -90.0, "pitch_deg": -25.0},
    ],
}


def _err_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


def test_import_writes_the_scene_and_prints_the_report(tmp_path, capsys):
    out = tmp_path / "office.json"
    assert main(["import", str(OFFICE_DXF), "-o", str(out)]) == 0
    err = capsys.readouterr().err
    assert "units mm ($INSUNITS 4" in err
    assert "layer 'A-DOOR': ignored (doors are openings)" in err
    assert "outline: largest closed polyline on outline layer 'A-AREA-BNDY'" in err
    assert "layer 'A-AREA-BNDY': outline (outline); 1 LWPOLYLINE -> the outline" in err
    scene = load_scene(out)
    assert scene.floor == load_scene(OFFICE_SCENE).floor
    assert scene.walks == () and scene.name == "office"
    assert scene.floor.extra["source"] == {"file": "office.dxf", "format": "dxf", "units": "mm"}


def test_import_to_stdout(capsys):
    assert main(["import", str(OFFICE_DXF)]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["format"] == "vantage-scene" and len(doc["floor"]["walls"]) == 111


def test_import_into_keeps_walks_and_names_those_outside(tmp_path, capsys):
    room = room_drawing(tmp_path / "room.dxf")
    out = tmp_path / "new.json"
    assert main(["import", str(room), "--into", str(OFFICE_SCENE), "--wall-height-m", "2.6",
                 "-o", str(out)]) == 0  # fmt: skip
    err = capsys.readouterr().err
    before, after = load_scene(OFFICE_SCENE), load_scene(out)
    assert after.walks == before.walks and after.sensor == before.sensor
    assert after.cameras == before.cameras and after.name == before.name
    assert {w.height_m for w in after.floor.walls} == {2.6}
    assert "walk(s) of 60 now fall outside the floor: corridor-east-1" in err


def test_import_an_image_with_scale_points(tmp_path, capsys):
    image = np.full((300, 500, 3), 255, np.uint8)
    cv2.rectangle(image, (20, 20), (480, 280), (0, 0, 0), 10)
    cv2.imwrite(str(tmp_path / "scan.png"), image)
    out = tmp_path / "scenes" / "scan.json"
    out.parent.mkdir()
    args = ["import", str(tmp_path / "scan.png"), "--scale-points", "20", "280", "480", "280",
            "--distance-m", "23", "--extract-walls", "-o", str(out)]  # fmt: skip
    assert main(args) == 0
    floor = load_scene(out).floor
    assert floor.extra["underlay"]["image"] == "../scan.png"
    assert len(floor.walls) >= 4
    capsys.readouterr()
    assert main(["import", str(tmp_path / "scan.png"), "-o", str(out)]) == 2
    line = _err_line(capsys)
    assert "--scale-points: an image needs a scale" in line


def test_import_a_mesh(tmp_path):
    import trimesh

    parts = []
    for x0, y0, x1, y1 in ((0, 0, 8, 0.2), (0, 5.8, 8, 6), (0, 0, 0.2, 6), (7.8, 0, 8, 6)):
        box = trimesh.creation.box(extents=(x1 - x0, y1 - y0, 3.0))
        box.apply_translation(((x0 + x1) / 2, (y0 + y1) / 2, 1.5))
        parts.append(box)
    trimesh.util.concatenate(parts).export(tmp_path / "shell.stl")
    out = tmp_path / "shell.json"
    assert main(["import", str(tmp_path / "shell.stl"), "-o", str(out)]) == 0
    assert len(load_scene(out).floor.walls) == 4


@pytest.mark.parametrize(
    ("content", "name", "expected"),
    [
        (b"\x89PNG\r\n\x1a\n" + b"\0" * 64, "plan.dxf", "is a PNG image, not a DXF file"),
        (b"", "empty.dxf", "is empty, not a DXF file"),
        (b"  0\nSECTION\n  2\nENTITIES\n  0\nENDSEC\n  0\nEOF\n", "none.dxf", "drawing is empty"),
        (b"hello", "what.txt", "cannot tell what kind of floor plan"),
    ],
)
def test_bad_files_exit_2_with_one_line(tmp_path, capsys, content, name, expected):
    path = tmp_path / name
    path.write_bytes(content)
    fmt = ["--format", "dxf"] if name.endswith(".dxf") else []
    assert main(["import", str(path), *fmt, "-o", str(tmp_path / "o.json")]) == 2
    line = _err_line(capsys)
    assert line.startswith(f"error: {path}") and expected in line
    assert not (tmp_path / "o.json").exists()


def test_a_png_named_dxf_is_refused_by_name_with_the_way_on(tmp_path, capsys):
    """Without --format the name is what the user claims: content of another kind is refused
    (not read as an image that then asks for a scale), naming the suffix and the option."""
    path = tmp_path / "plan.dxf"
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + b"\0" * 64)
    assert main(["import", str(path), "-o", str(tmp_path / "o.json")]) == 2
    line = _err_line(capsys)
    assert "is a PNG image, not a DXF drawing" in line and "--format image" in line
    assert not (tmp_path / "o.json").exists()


def test_no_wall_layer_lists_the_layers_exit_2(tmp_path, capsys):
    import ezdxf

    doc = ezdxf.new()
    doc.modelspace().add_line((0, 0), (5, 5), dxfattribs={"layer": "SITE"})
    doc.saveas(tmp_path / "site.dxf")
    assert main(["import", str(tmp_path / "site.dxf"), "-o", str(tmp_path / "o.json")]) == 2
    assert "no wall layer found (layers in the file: SITE)" in _err_line(capsys)
    bad = main(["import", str(tmp_path / "site.dxf"), "--layers", "doors=SITE"])
    assert bad == 2 and "unknown role 'doors'" in _err_line(capsys)


@pytest.mark.parametrize("fmt", ["dxf", "pdf", "png", "svg"])
def test_export_formats(tmp_path, capsys, fmt):
    placements = tmp_path / "p.json"
    placements.write_text(json.dumps(PLACEMENTS))
    out = tmp_path / f"plan.{fmt}"
    args = ["export", str(placements), "--scene", str(OFFICE_SCENE), "-o", str(out)]
    assert main([*args, "--no-heatmap"] if fmt != "dxf" else args) == 0
    magic = {"dxf": b"  0\nSECTION", "pdf": b"%PDF", "png": b"\x89PNG", "svg": b"<?xml"}[fmt]
    assert out.read_bytes().startswith(magic)
    err = capsys.readouterr().err
    assert f"wrote {out} ({fmt}, 2 camera(s), 60 walk(s)" in err
    assert "warning" not in err  # placements of this scene, on its floor


def test_export_warns_about_placements_of_another_scene(tmp_path, capsys):
    placements = tmp_path / "p.json"
    placements.write_text(json.dumps({**PLACEMENTS, "scene": "Lobby"}))
    out = tmp_path / "plan.dxf"
    assert main(["export", str(placements), "--scene", str(OFFICE_SCENE), "-o", str(out)]) == 0
    err = capsys.readouterr().err
    assert "scene: these placements were made for 'Lobby', the scene given is" in err
    assert out.exists()  # said, not refused: a what-if drawing is legitimate


def test_export_refuses_an_unknown_suffix_and_a_bad_scene(tmp_path, capsys):
    placements = tmp_path / "p.json"
    placements.write_text(json.dumps(PLACEMENTS))
    args = ["export", str(placements), "--scene", str(OFFICE_SCENE)]
    assert main([*args, "-o", str(tmp_path / "plan.doc")]) == 2
    assert "cannot tell the format" in _err_line(capsys)
    assert main(["export", str(placements), "--scene", str(placements), "-o", "x.pdf"]) == 2
    assert "vantage-placements file, not a vantage-scene file" in _err_line(capsys)


def test_readme_import_and_export_commands_run(tmp_path):
    """The README's import/export lines, as written, from a fresh folder with the assets."""
    readme = (REPO / "README.md").read_text()
    block = readme.split("### Floor plans and drawings", 1)[1].split("```bash", 1)[1]
    commands = [c.strip() for c in block.split("```", 1)[0].splitlines() if c.strip()]
    commands = [c.split("  #", 1)[0].strip() for c in commands if c.startswith("vantage ")]
    assert len(commands) >= 4
    shutil.copytree(REPO / "assets", tmp_path / "assets")
    (tmp_path / "placements.json").write_text(json.dumps(PLACEMENTS))
    for command in commands:
        if " optimize " in f" {command} ":
            continue  # optimize has its own tests; the placements above stand in for its output
        argv = command.split()[1:]
        done = subprocess.run(
            [sys.executable, "-m", "vantage.app.cli", *argv],
            cwd=tmp_path, capture_output=True, text=True, timeout=300,
        )  # fmt: skip
        assert done.returncode == 0, (command, done.stderr)


def test_scene_with_floor_names_what_falls_outside():
    from vantage.core.exchange import scene_with_floor
    from vantage.core.model.scene import CameraPose, CameraRules, Floor, Scene, Sensor, Walk

    scene = Scene(
        sensor=Sensor(),
        walks=(Walk("in", (1, 1), (3, 1)), Walk("out", (1, 1), (30, 1))),
        cameras=CameraRules(
            count=2,
            fixed=(CameraPose("far", (50.0, 50.0, 3.0), 0.0),),
            zones=(((1, 1), (2, 1), (2, 2)), ((40, 40), (41, 40), (41, 41))),
        ),
    )
    floor = Floor(outline=((0, 0), (10, 0), (10, 10), (0, 10)))
    new, warnings = scene_with_floor(floor, into=scene)
    assert new.floor == floor and new.walks == scene.walks and new.cameras == scene.cameras
    assert warnings == [
        "1 walk(s) of 2 now fall outside the floor: out",
        "fixed camera(s) outside the floor: far",
        "camera zone(s) outside the floor: cameras.zones[1]",
    ]
    fresh, none = scene_with_floor(floor, name="Plan")
    assert fresh.name == "Plan" and fresh.walks == () and none == []


def _partly_off_floor_scene():
    from vantage.core.model.scene import (
        CameraPose,
        CameraRules,
        Floor,
        Scene,
        Sensor,
        Walk,
        Wall,
    )  # fmt: skip

    return Scene(
        sensor=Sensor(),
        floor=Floor(
            outline=((0, 0), (10, 0), (10, 10), (0, 10)),
            walls=(
                Wall((2.0, 2.0), (2.0, 6.0)),  # inside
                Wall((-5.0, 5.0), (15.0, 5.0)),  # ends outside, crosses the floor: fine
                Wall((40.0, 40.0), (45.0, 40.0)),  # wholly outside
            ),
        ),
        walks=(Walk("in", (1, 1), (3, 1)), Walk("far", (100, 100), (120, 110))),
        cameras=CameraRules(count=2, fixed=(CameraPose("far", (100.0, 100.0, 3.0), 0.0),)),
    )


def test_a_scene_partly_off_its_floor_is_said_to_be():
    """A review's walk 150 m off the demo's floor was credited 0.01 and lowered the score, and a
    fixed camera there used up one of the cameras, without a word."""
    from vantage.core.exchange import off_floor_warnings
    from vantage.core.io.demo import demo_scene

    # Walks that enter by a door start a step outside (the demo's, 6-9 cm): not warned.
    assert off_floor_warnings(demo_scene()) == []

    assert off_floor_warnings(_partly_off_floor_scene()) == [
        "1 walk(s) of 2 fall outside the floor: far",
        "fixed camera(s) outside the floor: far",
        "wall(s) wholly outside the floor: floor.walls[2]",
    ]


def test_optimize_and_the_app_say_what_is_off_the_floor(tmp_path, capsys):
    from dataclasses import replace

    from vantage.app.cli import main
    from vantage.app.panels.files import opened_message
    from vantage.core.io import save_scene

    scene = _partly_off_floor_scene()
    path = tmp_path / "scene.json"
    save_scene(scene, path)
    assert main(["optimize", str(path), "-o", str(tmp_path / "pl.json")]) == 0
    err = capsys.readouterr().err
    assert f"warning: {path}: 1 walk(s) of 2 fall outside the floor: far" in err
    assert f"warning: {path}: fixed camera(s) outside the floor: far" in err
    title, body, warning = opened_message(scene, [])
    assert warning and title == "Scene opened, partly off its floor"
    assert "fall outside the floor: far." in body and "floor.walls[2]" in body
    title, _, warning = opened_message(scene, ["scene.json: sensr: not a field"])
    assert warning and title == "Scene opened: check these"
    inside = replace(scene, walks=scene.walks[:1], floor=replace(scene.floor, walls=()),
                     cameras=replace(scene.cameras, fixed=()))  # fmt: skip
    assert opened_message(inside, [])[::2] == ("Scene opened", False)
