"""Drawings out: the DXF export read back with ezdxf, the printable plan, footprints clipped to
the outline."""

from __future__ import annotations

import io
import math
import re
from dataclasses import replace
from pathlib import Path

import ezdxf
import numpy as np
import pytest
import scenes
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import Point, Polygon

from vantage.core.exchange import clip_to_outline, seen_floor_parts
from vantage.core.exchange.dxf_export import CAMERA_ATTRIBUTES, CAMERA_BLOCK, placements_dxf
from vantage.core.exchange.dxf_import import read_dxf
from vantage.core.exchange.footprints import MIN_PART_M2
from vantage.core.exchange.plan_drawing import plan_drawing
from vantage.core.floorplan.visible_region import visible_floor_region
from vantage.core.io import load_scene
from vantage.core.model import camera_footprint
from vantage.core.model.scene import CameraPose, Floor, Obstacle, Scene, Sensor, Walk, Wall
from vantage.core.objective import evaluate

REPO = Path(__file__).resolve().parents[1]
POSES = (
    CameraPose("cam1", (5.0, 12.0, 2.8), yaw_deg=0.0, pitch_deg=-12.0),
    CameraPose("cam2", (21.0, 9.0, 2.8), yaw_deg=-90.0, pitch_deg=-25.0),
    CameraPose("cam3", (26.0, 22.5, 2.8), yaw_deg=-120.0, pitch_deg=-20.0,
               sensor=Sensor(2.8, 6.0, 16 / 9, (2560, 1440))),
)  # fmt: skip


@pytest.fixture(scope="module")
def office():
    scene = load_scene(REPO / "assets" / "office_scene.json")
    return scene, evaluate(scene, POSES)


def _read(data: bytes):
    return ezdxf.read(io.StringIO(data.decode("utf-8")))


def test_dxf_export_reads_back_with_layers_blocks_attributes_and_units(office):
    scene, placements = office
    doc = _read(placements_dxf(scene, placements))
    assert doc.header["$INSUNITS"] == 4  # the office was drawn in millimetres
    msp = doc.modelspace()
    layers = {layer.dxf.name for layer in doc.layers}
    assert layers >= {
        "VANTAGE-OUTLINE", "VANTAGE-WALL", "VANTAGE-GLAZING", "VANTAGE-OBSTACLE",
        "VANTAGE-CAMERA", "VANTAGE-FOOTPRINT", "VANTAGE-WALK", "VANTAGE-WALK-LABEL",
    }  # fmt: skip
    inserts = msp.query(f'INSERT[name=="{CAMERA_BLOCK}"]')
    assert len(inserts) == 3
    by_id = {ref.get_attrib_text("ID"): ref for ref in inserts}
    cam3 = by_id["cam3"]
    assert {a.dxf.tag for a in cam3.attribs} == set(CAMERA_ATTRIBUTES)
    assert cam3.get_attrib_text("HEIGHT") == "2.80 m"
    assert cam3.get_attrib_text("YAW") == "-120.0 deg"
    assert cam3.get_attrib_text("PITCH") == "-20.0 deg"
    assert cam3.get_attrib_text("LENS") == "2.8 mm"
    assert cam3.get_attrib_text("RESOLUTION") == "2560x1440"
    assert float(cam3.get_attrib_text("OBSERVABILITY")) == pytest.approx(
        placements.cameras[2].observability, abs=5e-4
    )
    assert tuple(cam3.dxf.insert)[:2] == pytest.approx((26000.0, 22500.0))
    assert cam3.dxf.rotation == pytest.approx(-120.0)
    walls = msp.query('LINE[layer=="VANTAGE-WALL"]')
    glass = msp.query('LINE[layer=="VANTAGE-GLAZING"]')
    assert len(walls) + len(glass) == len(scene.floor.walls)
    assert len(msp.query('LINE[layer=="VANTAGE-WALK"]')) == len(scene.walks)
    labels = [t.dxf.text for t in msp.query('TEXT[layer=="VANTAGE-WALK-LABEL"]')]
    report = {w.walk_id: w for w in placements.walks}
    first = scene.walks[0].id
    assert f"{first} {report[first].observability:.2f} {report[first].dori}" in labels
    # Footprints lie inside the outline (scaled back to metres).
    outline = Polygon(scene.outline()).buffer(1e-3)
    footprints = msp.query('LWPOLYLINE[layer=="VANTAGE-FOOTPRINT"]')
    assert footprints
    for poly in footprints:
        pts = np.array([p[:2] for p in poly.get_points()]) / 1000.0
        assert outline.contains(Polygon(pts))


def test_dxf_export_in_metres_and_back_in_as_the_same_floor(office, tmp_path):
    scene, placements = office
    data = placements_dxf(scene, placements, units="m")
    assert _read(data).header["$INSUNITS"] == 6
    (tmp_path / "out.dxf").write_bytes(data)
    floor, report = read_dxf(tmp_path / "out.dxf")
    assert report.outline == "largest closed polyline on outline layer 'VANTAGE-OUTLINE'"
    np.testing.assert_allclose(floor.outline, scene.floor.outline, atol=1e-6)
    assert len(floor.obstacles) == len(scene.floor.obstacles)
    mine = shapely.unary_union([shapely.LineString([w.a, w.b]) for w in scene.floor.walls])
    back = shapely.unary_union([shapely.LineString([w.a, w.b]) for w in floor.walls])
    assert mine.symmetric_difference(back).length < 1e-3
    assert sum(w.transparent for w in floor.walls) > 0
    assert report.layer("VANTAGE-CAMERA").role == "unknown"  # cameras are not floor


def _pages(pdf: bytes) -> int:
    return len(re.findall(rb"/Type\s*/Page[^s]", pdf))


def test_plan_drawings_png_svg_pdf(office):
    scene, placements = office
    png = plan_drawing(scene, placements, "png", heatmap=False, dpi=60)
    assert png.startswith(b"\x89PNG")
    svg = plan_drawing(scene, placements, "svg", heatmap=False)
    assert b"<svg" in svg[:500]
    pdf = plan_drawing(scene, placements, "pdf", heatmap=False)
    assert pdf.startswith(b"%PDF")
    # The plan, then the camera schedule and the 60 walks at 38 a page.
    assert _pages(pdf) == 1 + math.ceil(len(scene.walks) / 38)
    with pytest.raises(ValueError, match="unknown drawing format"):
        plan_drawing(scene, placements, "tiff")


def test_plan_drawing_with_the_heatmap_of_one_more_camera(monkeypatch):
    """The heatmap is the surface of one more camera, the placed ones fixed."""
    import vantage.core.objective as objective

    scene = Scene(
        sensor=Sensor(),
        walks=(Walk("a", (2.0, 3.0), (6.0, 3.0)), Walk("b", (8.0, 2.0), (8.0, 7.0))),
        floor=Floor(outline=((0, 0), (10, 0), (10, 8), (0, 8))),
    )
    poses = (CameraPose("c1", (4.0, 7.0, 2.7), -90.0, -20.0),)
    seen = {}
    original = objective.objective_surface

    def spy(scene_, **kw):
        seen.update(kw)
        return original(scene_, **kw)

    monkeypatch.setattr(objective, "objective_surface", spy)
    with_map = plan_drawing(scene, evaluate(scene, poses), "png", dpi=40)
    assert tuple(seen["fixed"]) == poses
    without = plan_drawing(scene, evaluate(scene, poses), "png", dpi=40, heatmap=False)
    assert with_map != without


def test_plan_drawing_shows_the_underlay(tmp_path, office):
    import cv2

    from vantage.core.exchange.image_import import read_image

    image = np.full((240, 420, 3), 255, np.uint8)
    cv2.rectangle(image, (20, 20), (400, 220), (0, 0, 0), 12)
    cv2.imwrite(str(tmp_path / "plan.png"), image)
    floor, _ = read_image(
        tmp_path / "plan.png", scale_points=(0, 240, 420, 240), distance_m=42.0, scene_dir=tmp_path
    )
    scene, placements = office
    plain = scene.with_changes(floor=replace(scene.floor, extra={}))
    under = scene.with_changes(floor=replace(scene.floor, extra=floor.extra))
    a = plan_drawing(plain, placements, "png", heatmap=False, dpi=40, scene_dir=tmp_path)
    b = plan_drawing(under, placements, "png", heatmap=False, dpi=40, scene_dir=tmp_path)
    assert a != b
    # A linked image that is not there is left out, not an error.
    c = plan_drawing(under, placements, "png", heatmap=False, dpi=40, scene_dir=tmp_path / "x")
    assert c == a


def test_footprint_clipped_to_an_l_shaped_outline():
    outline = [(0, 0), (10, 0), (10, 3), (3, 3), (3, 10), (0, 10)]
    pose = CameraPose("c", (1.5, 1.5, 3.0), yaw_deg=45.0, pitch_deg=-20.0)
    footprint = camera_footprint(pose, Sensor(2.8, 6.0, 16 / 9, (1920, 1080)))
    pieces = clip_to_outline(footprint, outline)
    expected = Polygon(footprint).intersection(Polygon(outline))
    assert sum(Polygon(p).area for p in pieces) == pytest.approx(expected.area)
    assert len(pieces) == len(shapely.get_parts(expected)) >= 1
    for piece in pieces:
        assert Polygon(piece).exterior.is_ccw
        assert not np.allclose(piece[0], piece[-1])
    # The notch cuts a view looking across it into two pieces.
    across = CameraPose("c", (8.0, 8.0, 3.0), yaw_deg=-135.0, pitch_deg=-8.0)
    view = camera_footprint(across, Sensor(2.8, 6.0, 16 / 9, (1920, 1080)), max_range_m=6.0)
    cut = clip_to_outline(view, outline)
    assert len(cut) == 2
    assert clip_to_outline(footprint, [(50, 50), (60, 50), (60, 60)]) == []
    assert clip_to_outline(np.zeros((0, 2)), outline) == []


def _walled_room():
    """A camera looking along +x at a wall 4.5 m away and a low column beside its view axis."""
    walk = Walk("w", (6.0, -1.0), (6.0, 1.0))
    room = scenes.mounted_scene([walk], outline=scenes.box(-2, -6, 12, 6))
    column = Obstacle(((6.0, 2.0), (6.4, 2.0), (6.4, 2.4), (6.0, 2.4)), height_m=1.2)
    floor = replace(room.floor, walls=(Wall((4.5, -0.5), (4.5, 0.5)),), obstacles=(column,))
    scene = replace(room, floor=floor)
    pose = CameraPose("c", (0.0, 0.0, 2.7), 0.0, -20.0)
    return scene, pose


BEHIND_WALL, IN_FRONT, BESIDE, BEHIND_COLUMN = (8.0, 0.0), (4.0, 0.0), (8.0, 3.0), (6.5, 2.45)


def test_seen_floor_leaves_out_what_walls_and_columns_hide():
    scene, pose = _walled_room()
    parts = seen_floor_parts(scene, pose)
    seen = shapely.union_all(parts)
    assert seen.equals_exact(visible_floor_region(scene, pose), 1e-9) or (
        seen.symmetric_difference(visible_floor_region(scene, pose)).area < MIN_PART_M2
    )
    assert not seen.contains(Point(BEHIND_WALL)) and not seen.contains(Point(BEHIND_COLUMN))
    assert seen.contains(Point(IN_FRONT)) and seen.contains(Point(BESIDE))
    assert sum(len(p.interiors) for p in parts) == 1  # the column and its short shadow
    for part in parts:
        assert part.exterior.is_ccw and not any(hole.is_ccw for hole in part.interiors)


def test_the_dxf_footprints_are_the_floor_each_camera_sees():
    """Read back with ezdxf: behind a wall or a column is not drawn as covered."""
    scene, pose = _walled_room()
    doc = _read(placements_dxf(scene, evaluate(scene, [pose]), units="m"))
    rings = [
        Polygon([p[:2] for p in poly.get_points()])
        for poly in doc.modelspace().query('LWPOLYLINE[layer=="VANTAGE-FOOTPRINT"]')
    ]
    assert len(rings) == 2  # the seen floor's outline and the hole round the column

    def drawn_seen(point):  # inside an odd number of rings: the even-odd rule of a hatch
        return sum(ring.contains(Point(point)) for ring in rings) % 2 == 1

    assert drawn_seen(IN_FRONT) and drawn_seen(BESIDE)
    assert not drawn_seen(BEHIND_WALL) and not drawn_seen(BEHIND_COLUMN)


def test_the_printed_plan_shades_the_floor_each_camera_sees():
    from matplotlib.figure import Figure

    from vantage.core.exchange.plan_drawing import _draw_plan

    scene, pose = _walled_room()
    fig = Figure()
    _draw_plan(fig, scene, evaluate(scene, [pose]), None, None)
    shaded = [p for p in fig.axes[0].patches if (p.get_gid() or "").startswith("seen-floor-0")]
    assert shaded

    def drawn_seen(point):  # a hole is a ring of its own in the patch's path
        rings = [Polygon(ring) for patch in shaded for ring in patch.get_path().to_polygons()]
        return sum(ring.contains(Point(point)) for ring in rings) % 2 == 1

    assert drawn_seen(IN_FRONT) and drawn_seen(BESIDE)
    assert not drawn_seen(BEHIND_WALL) and not drawn_seen(BEHIND_COLUMN)
    labels = [t.get_text() for t in fig.axes[1].get_legend().get_texts()]
    assert any("mounting height" in text for text in labels)  # the camera labels are explained


@settings(deadline=None)  # pure Python, but a loaded CI machine stalls it
@given(
    st.floats(1.0, 3000.0),
    st.floats(1.0, 3000.0),
    st.floats(-1e4, 1e4),
    st.floats(-1e4, 1e4),
)
def test_the_plan_prints_at_the_largest_standard_scale_that_fits(width, height, x0, y0):
    from vantage.core.exchange.plan_drawing import (
        PLAN_BOX,
        SHEET_IN,
        STANDARD_SCALES,
        print_scale,
    )

    outline = np.array([[x0, y0], [x0 + width, y0], [x0 + width, y0 + height], [x0, y0 + height]])
    pad = 0.04 * max(width, height)
    n = print_scale(outline, pad)
    paper_m = np.array([PLAN_BOX[2] * SHEET_IN[0], PLAN_BOX[3] * SHEET_IN[1]]) * 0.0254
    needed = np.array([width, height]) + 2 * pad
    assert np.all(needed <= paper_m * n * (1 + 1e-9))  # it fits ...
    smaller = [s for s in STANDARD_SCALES if s < n]
    if n in STANDARD_SCALES and smaller:
        assert np.any(needed > paper_m * smaller[-1])  # ... and one scale larger would not


def test_the_sheet_is_drawn_at_its_stated_scale_with_a_title_block(office):
    from matplotlib.figure import Figure

    from vantage.core.exchange.plan_drawing import SHEET_IN, _draw_plan, print_scale

    scene, placements = office
    fig = Figure(figsize=SHEET_IN)
    _draw_plan(fig, scene, placements, None, None)
    ax = fig.axes[0]
    fig.canvas.draw()  # the equal aspect is applied at drawing
    width_in = ax.get_window_extent().width / fig.dpi
    metres = np.diff(ax.get_xlim())[0]
    outline = np.asarray(scene.outline())
    n = print_scale(outline, 0.04 * float(np.ptp(outline, axis=0).max()))
    assert metres / (width_in * 0.0254) == pytest.approx(n, rel=1e-3)
    text = "\n".join(t.get_text() for t in fig.texts)
    assert f"Scale 1:{n} at A3" in text and "Units: metres" in text


def test_the_plan_and_the_dxf_use_the_apps_camera_colours():
    from matplotlib.colors import to_rgb
    from matplotlib.figure import Figure

    from vantage.core.exchange.palette import camera_color
    from vantage.core.exchange.plan_drawing import _draw_plan

    scene, pose = _walled_room()
    placements = evaluate(scene, [pose])
    fig = Figure()
    _draw_plan(fig, scene, placements, None, None)
    shaded = [p for p in fig.axes[0].patches if p.get_gid() == "seen-floor-0"]
    expected = tuple(c / 255 for c in camera_color(0))
    assert shaded and to_rgb(shaded[0].get_facecolor()) == pytest.approx(expected, abs=1e-3)
    doc = _read(placements_dxf(scene, placements, units="m"))
    rings = doc.modelspace().query('LWPOLYLINE[layer=="VANTAGE-FOOTPRINT"]')
    assert {tuple(r.rgb) for r in rings} == {camera_color(0)}


def test_the_schedule_explains_its_columns(office):
    from vantage.core.exchange.plan_drawing import _schedule_pages

    scene, placements = office
    first, *rest = _schedule_pages(scene, placements)
    notes = "\n".join(t.get_text() for t in first.texts)
    for term in ("Observability:", "Distance, angle:", "px/m:", "DORI class: EN 62676-4"):
        assert term in notes
    assert "identify ≥ 250" in notes
    assert all("Notes" not in t.get_text() for page in rest for t in page.texts)  # once


@pytest.mark.parametrize("units", ["m", "mm"])
def test_dxf_export_reads_back_with_the_walls_and_columns_heights(units, tmp_path):
    """A review found every wall and column full height after export and import (the export
    writes heights as DXF thickness; the import did not read it): the view they block, and so
    the score, changed (0.304 -> 0.257 on the demo with cameras 8 m up)."""
    outline = ((0.0, 0.0), (12.0, 0.0), (12.0, 8.0), (0.0, 8.0))
    walls = (
        Wall((4.0, 0.0), (4.0, 5.0), height_m=1.1),  # a low partition
        Wall((8.0, 3.0), (8.0, 8.0)),  # full height
        Wall((0.0, 4.0), (2.5, 4.0), height_m=2.4, transparent=True),
    )
    obstacles = (
        Obstacle(((6.0, 1.0), (6.5, 1.0), (6.5, 1.5), (6.0, 1.5)), height_m=0.9),
        Obstacle(((10.0, 6.0), (10.4, 6.0), (10.4, 6.4), (10.0, 6.4))),
    )
    scene = Scene(
        sensor=Sensor(),
        floor=Floor(outline=outline, walls=walls, obstacles=obstacles),
        walks=(Walk("w1", (1.0, 1.0), (3.0, 1.0)),),
    )
    placements = evaluate(scene, [CameraPose("cam1", (11.0, 1.0, 2.8), 150.0, -15.0)])
    (tmp_path / "out.dxf").write_bytes(placements_dxf(scene, placements, units=units))
    floor, report = read_dxf(tmp_path / "out.dxf")

    def key(wall: Wall) -> tuple:
        return tuple(sorted((tuple(np.round(wall.a, 3)), tuple(np.round(wall.b, 3)))))

    back = {key(w): w for w in floor.walls}
    assert set(back) == {key(w) for w in walls}
    for wall in walls:
        got = back[key(wall)]
        assert got.height_m == (None if wall.height_m is None else pytest.approx(wall.height_m))
        assert got.transparent == wall.transparent
    heights = sorted((Polygon(o.polygon).centroid.x, o.height_m) for o in floor.obstacles)
    assert [h for _, h in heights] == [pytest.approx(0.9), None]
    assert any("took their height from the drawing" in n for n in report.notes)
