"""DXF floor plans in (vantage.core.exchange.dxf_import): drawings written here with ezdxf the way
CAD programs write them, in other units, with blocks, double lines, nested inserts and damage."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from exchange_helpers import lines, new_drawing, room_drawing, room_segments
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st
from shapely.geometry import Polygon

from vantage.core.exchange.dxf_import import parse_layer_rules, read_dxf
from vantage.core.exchange.walls import merge_wall_lines
from vantage.core.io import VantageInputError, scene_from_dict

REPO = Path(__file__).resolve().parents[1]


def _walls(floor) -> list[tuple[tuple[float, float], tuple[float, float]]]:
    return [(w.a, w.b) for w in floor.walls]


def _has_wall(floor, p, q, tol=0.02) -> bool:
    for a, b in _walls(floor):
        for s, e in ((a, b), (b, a)):
            if math.dist(s, p) <= tol and math.dist(e, q) <= tol:
                return True
    return False


def _covered(floor, p, q, tol=0.02) -> bool:
    """Is the segment p-q covered by one wall (within tol)?"""
    for a, b in _walls(floor):
        a_, b_ = np.asarray(a), np.asarray(b)
        d = b_ - a_
        length = np.linalg.norm(d)
        u = d / length
        n = np.array([-u[1], u[0]])
        ok = True
        for pt in (p, q):
            rel = np.asarray(pt) - a_
            if abs(rel @ n) > tol or not -tol <= rel @ u <= length + tol:
                ok = False
        if ok:
            return True
    return False


# --- walls --------------------------------------------------------------------------------------


def test_double_line_room_becomes_centre_lines(tmp_path):
    floor, report = read_dxf(room_drawing(tmp_path / "room.dxf"))
    assert report.units == "mm" and report.units_source == "$INSUNITS 4"
    # Exterior walls: centre lines 0.15 m in, meeting at the corners.
    assert _covered(floor, (0.15, 0.15), (0.15, 5.85))
    assert _covered(floor, (0.15, 5.85), (9.85, 5.85))
    assert _covered(floor, (9.85, 0.15), (9.85, 5.85))
    assert _covered(floor, (5.0, 0.15), (9.85, 0.15))  # east of the door, across the T-junction
    # The door stays open: nothing covers its middle.
    assert not any(_covered(floor, (4.5, 0.15), (4.5, 0.15), tol=0.2) for _ in [0])
    # The interior wall (0.1 thick) is snapped to the outer walls' centre lines at both ends.
    assert _has_wall(floor, (6.0, 0.15), (6.0, 5.85))
    assert report.double_line_walls == len(floor.walls) == 6
    assert "2 cap(s)" in " ".join(report.notes)
    assert all(w.height_m is None and not w.transparent for w in floor.walls)


def test_single_line_walls_are_kept_as_drawn(tmp_path):
    doc = new_drawing(6)
    lines(doc.modelspace(), [((0, 0), (8, 0)), ((8, 0), (8, 5)), ((2, 0), (2, 3))], "WALLS")
    doc.saveas(tmp_path / "single.dxf")
    floor, report = read_dxf(tmp_path / "single.dxf", wall_height_m=2.5)
    assert report.double_line_walls == 0
    assert _covered(floor, (0, 0), (8, 0)) and _covered(floor, (8, 0), (8, 5))
    assert _covered(floor, (2, 0), (2, 3))
    assert {w.height_m for w in floor.walls} == {2.5}


@pytest.mark.parametrize(("code", "k"), [(4, 1000.0), (1, 1 / 0.0254), (6, 1.0), (5, 100.0)])
def test_units_from_insunits_scale_to_metres(tmp_path, code, k):
    floor, report = read_dxf(room_drawing(tmp_path / "r.dxf", units=code, k=k))
    assert report.metres_per_unit == pytest.approx(1.0 / k)
    assert _has_wall(floor, (6.0, 0.15), (6.0, 5.85), tol=1e-4)
    assert report.extent_m[0] == pytest.approx(9.7, abs=1e-3)
    assert not report.warnings


def test_units_option_overrides_insunits(tmp_path):
    path = room_drawing(tmp_path / "r.dxf", units=6, k=100.0)  # says metres, drawn in cm
    floor, report = read_dxf(path, units="cm")
    assert report.units_source == "--units"
    assert _has_wall(floor, (6.0, 0.15), (6.0, 5.85), tol=1e-4)


def test_unitless_implausible_extent_names_the_likely_unit(tmp_path):
    doc = new_drawing(None)
    msp = doc.modelspace()
    lines(msp, [((0, 0), (30000, 0)), ((30000, 0), (30000, 20000)),
                ((30000, 20000), (0, 20000)), ((0, 20000), (0, 0))], "A-WALL")  # fmt: skip
    doc.saveas(tmp_path / "big.dxf")
    _, report = read_dxf(tmp_path / "big.dxf")
    assert report.units == "m" and report.units_source.startswith("assumed")
    (warning,) = report.warnings
    assert "30000 x 20000 m" in warning and "--units mm" in warning


# --- layers -------------------------------------------------------------------------------------


def test_default_layer_filter_and_the_report(tmp_path):
    doc = new_drawing(6)
    msp = doc.modelspace()
    lines(msp, [((0, 0), (10, 0)), ((10, 0), (10, 8)), ((10, 8), (0, 8)), ((0, 8), (0, 0))],
          "MAUERWERK")  # fmt: skip
    lines(msp, [((3, 0), (5, 0))], "A-GLAZ")
    lines(msp, [((1, 1), (2, 2))], "A-DOOR")
    lines(msp, [((1, 2), (2, 3))], "A-FURN")
    lines(msp, [((1, 3), (2, 4))], "XREF-SITE")
    msp.add_circle((5, 4), 0.25, dxfattribs={"layer": "Stützen"})
    msp.add_text("Office", dxfattribs={"layer": "A-ANNO-TEXT"})
    msp.add_lwpolyline([(1, 6), (2, 6), (2, 7), (1, 7)], close=True, dxfattribs={"layer": "WÄNDE"})
    doc.saveas(tmp_path / "layers.dxf")
    floor, report = read_dxf(tmp_path / "layers.dxf")
    roles = {e.name: e.role for e in report.layers}
    assert roles == {
        "MAUERWERK": "walls",
        "A-GLAZ": "glazing",
        "A-DOOR": "ignored",
        "A-FURN": "ignored",
        "XREF-SITE": "unknown",
        "Stützen": "columns",
        "A-ANNO-TEXT": "ignored",
        "WÄNDE": "walls",
    }
    assert [w for w in floor.walls if w.transparent]  # the glazing
    assert len(floor.obstacles) == 1
    assert report.layer("Stützen").obstacles == 1
    text = "\n".join(report.lines())
    assert "'XREF-SITE': unknown" in text and "skipped 1: LINE" in text
    assert "'A-DOOR': ignored (doors are openings)" in text
    assert json.loads(json.dumps(report.to_dict()))["layers"][0]["name"] == "MAUERWERK"


def test_layers_option_reads_only_the_named_layers(tmp_path):
    doc = new_drawing(6)
    msp = doc.modelspace()
    lines(msp, [((0, 0), (10, 0))], "S-STRUCT")
    lines(msp, [((0, 5), (10, 5))], "A-WALL")
    msp.add_circle((5, 2), 0.3, dxfattribs={"layer": "PFOSTEN"})
    doc.saveas(tmp_path / "custom.dxf")
    floor, report = read_dxf(tmp_path / "custom.dxf", layers=["walls=s-str*", "columns=PFOSTEN"])
    assert _covered(floor, (0, 0), (10, 0)) and not _covered(floor, (0, 5), (10, 5))
    assert len(floor.obstacles) == 1
    assert report.layer("A-WALL").role == "unknown"
    with pytest.raises(ValueError, match="unknown role 'doors'"):
        parse_layer_rules(["doors=A-DOOR"])


def test_no_wall_layer_lists_the_layers(tmp_path):
    doc = new_drawing(6)
    lines(doc.modelspace(), [((0, 0), (1, 1))], "PLAN")
    lines(doc.modelspace(), [((0, 0), (1, 2))], "SITE")
    doc.saveas(tmp_path / "nowall.dxf")
    with pytest.raises(VantageInputError) as err:
        read_dxf(tmp_path / "nowall.dxf")
    message = str(err.value)
    assert "no wall layer found (layers in the file: PLAN, SITE)" in message
    assert "--layers walls=" in message and "\n" not in message


# --- blocks -------------------------------------------------------------------------------------


def test_blocks_nested_on_layer_zero_take_the_insert_layer(tmp_path):
    doc = new_drawing(4)
    col = doc.blocks.new("COL")
    col.add_lwpolyline([(-200, -200), (200, -200), (200, 200), (-200, 200)], close=True)
    pair = doc.blocks.new("PAIR")
    pair.add_blockref("COL", (0, 0))
    pair.add_blockref("COL", (0, 4000))
    msp = doc.modelspace()
    lines(msp, [((0, 0), (10, 0)), ((10, 0), (10, 8)), ((10, 8), (0, 8)), ((0, 8), (0, 0))],
          "A-WALL", 1000)  # fmt: skip
    msp.add_blockref("PAIR", (3000, 2000), dxfattribs={"layer": "A-COLS"})
    msp.add_blockref("PAIR", (7000, 2000), dxfattribs={"layer": "A-COLS", "rotation": 90})
    msp.add_blockref("PAIR", (5000, 5000), dxfattribs={"layer": "A-FURN"})  # ignored
    doc.saveas(tmp_path / "blocks.dxf")
    floor, report = read_dxf(tmp_path / "blocks.dxf")
    centres = sorted(
        (round(float(np.mean([p[0] for p in o.polygon])), 3),
         round(float(np.mean([p[1] for p in o.polygon])), 3))
        for o in floor.obstacles
    )  # fmt: skip
    # The turned pair's second column, (0, 4000) turned 90 degrees, lands on (3, 2): one obstacle.
    assert centres == [(3.0, 2.0), (3.0, 6.0), (7.0, 2.0)]
    assert report.layer("A-COLS").entities == {"INSERT": 6, "LWPOLYLINE": 4}
    assert report.layer("A-FURN").skipped


def test_rotated_nested_insert_lands_where_the_composed_transform_says(tmp_path):
    doc = new_drawing(4)
    col = doc.blocks.new("COL")
    col.add_lwpolyline([(-200, -200), (200, -200), (200, 200), (-200, 200)], close=True)
    pair = doc.blocks.new("PAIR")
    pair.add_blockref("COL", (0, 0))
    pair.add_blockref("COL", (0, 4000))
    msp = doc.modelspace()
    lines(msp, [((0, 0), (10, 0))], "A-WALL", 1000)
    msp.add_blockref("PAIR", (7000, 2000), dxfattribs={"layer": "A-COLS", "rotation": 90})
    doc.saveas(tmp_path / "rot.dxf")
    floor, _ = read_dxf(tmp_path / "rot.dxf")
    centres = sorted(tuple(np.round(np.mean(o.polygon, axis=0), 6)) for o in floor.obstacles)
    assert centres == [(3.0, 2.0), (7.0, 2.0)]  # (0, 4000) turned 90 degrees is (-4000, 0)


def test_mirrored_and_scaled_inserts_and_minsert(tmp_path):
    doc = new_drawing(6)
    blk = doc.blocks.new("SQ", base_point=(1, 1))
    blk.add_lwpolyline([(0, 0), (2, 0), (2, 2), (0, 2)], close=True)
    msp = doc.modelspace()
    lines(msp, [((-20, -20), (20, -20))], "A-WALL")
    msp.add_blockref("SQ", (10, 0), dxfattribs={"layer": "A-COLS", "xscale": -1.0})
    msp.add_blockref("SQ", (0, 10), dxfattribs={"layer": "A-COLS", "xscale": 0.5, "yscale": 2})
    grid = msp.add_blockref("SQ", (-10, 0), dxfattribs={"layer": "A-COLS"})
    grid.grid(size=(2, 3), spacing=(5, 4))  # MINSERT: 2 rows, 3 columns
    doc.saveas(tmp_path / "m.dxf")
    floor, _ = read_dxf(tmp_path / "m.dxf")
    boxes = sorted(tuple(np.round(np.r_[np.min(o.polygon, 0), np.max(o.polygon, 0)], 6))
                   for o in floor.obstacles)  # fmt: skip
    assert (9.0, -1.0, 11.0, 1.0) in boxes  # mirrored about its base point
    assert (-0.5, 8.0, 0.5, 12.0) in boxes  # scaled about its base point
    assert len(boxes) == 2 + 6


@settings(max_examples=25, deadline=None)
@given(
    st.floats(-50, 50), st.floats(-50, 50), st.floats(-180, 180), st.floats(0.3, 3.0),
    st.floats(-20, 20), st.floats(-20, 20), st.floats(-180, 180), st.floats(0.3, 3.0),
)  # fmt: skip
@example(0.0, 0.0, 0.0, 1.0, 1.171875, 0.0, 6.103515625e-05, 1.0)  # found by hypothesis in CI
def test_nested_insert_equals_the_composed_transforms(tmp_path_factory, x1, y1, r1, s1,
                                                      x2, y2, r2, s2):  # fmt: skip
    """A square in block INNER, inserted in OUTER, inserted in model space: its corners land at
    p M_inner M_outer with ezdxf's own insert matrices."""
    tmp = tmp_path_factory.mktemp("nest")
    doc = new_drawing(6)
    square = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]
    inner = doc.blocks.new("INNER")
    inner.add_lwpolyline(square, close=True)
    outer = doc.blocks.new("OUTER")
    ref_inner = outer.add_blockref(
        "INNER", (x2, y2), dxfattribs={"rotation": r2, "xscale": s2, "yscale": s2}
    )
    msp = doc.modelspace()
    lines(msp, [((-500, -500), (500, -500))], "A-WALL")
    ref_outer = msp.add_blockref(
        "OUTER", (x1, y1), dxfattribs={"layer": "A-COLS", "rotation": r1, "xscale": s1,
                                       "yscale": s1}
    )  # fmt: skip
    m = ref_inner.matrix44() @ ref_outer.matrix44()
    expected = np.array([tuple(m.transform((x, y, 0)))[:2] for x, y in square])
    doc.saveas(tmp / "n.dxf")
    floor, _ = read_dxf(tmp / "n.dxf")
    (obstacle,) = floor.obstacles
    got = np.asarray(obstacle.polygon, dtype=float)
    # Each corner matched to its nearest expected corner, one to one. (Sorting rounded tuples
    # was order-fragile: a rotation of 6e-5 deg put 2.17187 and 2.17188 in different orders.)
    assert got.shape == expected.shape
    gap = np.linalg.norm(got[:, None, :] - expected[None, :, :], axis=2)
    nearest = gap.argmin(axis=1)
    assert sorted(nearest) == [0, 1, 2, 3]
    np.testing.assert_allclose(gap.min(axis=1), 0.0, atol=1e-4)


def test_bulges_and_arcs_become_chords_on_the_arc(tmp_path):
    doc = new_drawing(6)
    msp = doc.modelspace()
    # A semicircular bulge from (0, 0) to (4, 0): centre (2, 0), radius 2, below the chord.
    msp.add_lwpolyline([(0, 0, 0, 0, 1.0), (4, 0)], format="xyseb", dxfattribs={"layer": "WALL"})
    msp.add_arc((10, 0), 3, 0, 90, dxfattribs={"layer": "WALL"})
    doc.saveas(tmp_path / "arcs.dxf")
    floor, _ = read_dxf(tmp_path / "arcs.dxf", layers=["walls=WALL"])
    pts = np.array([p for w in floor.walls for p in (w.a, w.b)])
    semi = pts[pts[:, 0] < 5]
    np.testing.assert_allclose(np.hypot(semi[:, 0] - 2, semi[:, 1]), 2.0, atol=1e-6)
    assert semi[:, 1].min() == pytest.approx(-2.0, abs=0.01)  # positive bulge: clockwise side
    quarter = pts[pts[:, 0] >= 5]
    np.testing.assert_allclose(np.hypot(quarter[:, 0] - 10, quarter[:, 1]), 3.0, atol=1e-6)


# --- outline ------------------------------------------------------------------------------------


def _box_walls(msp, layer="A-WALL"):
    lines(msp, [((0, 0), (10, 0)), ((10, 0), (10, 8)), ((10, 8), (0, 8)), ((0, 8), (0, 0)),
                ((4, 0), (4, 8))], layer)  # fmt: skip


def test_outline_from_an_outline_layer(tmp_path):
    doc = new_drawing(6)
    msp = doc.modelspace()
    _box_walls(msp)
    msp.add_lwpolyline([(-1, -1), (11, -1), (11, 9), (-1, 9)], close=True,
                       dxfattribs={"layer": "A-AREA-BNDY"})  # fmt: skip
    doc.saveas(tmp_path / "o.dxf")
    floor, report = read_dxf(tmp_path / "o.dxf")
    assert report.outline == "largest closed polyline on outline layer 'A-AREA-BNDY'"
    assert sorted(floor.outline) == sorted([(-1, -1), (11, -1), (11, 9), (-1, 9)])


def test_outline_from_a_closed_wall_polyline_that_encloses_the_walls(tmp_path):
    doc = new_drawing(6)
    msp = doc.modelspace()
    msp.add_lwpolyline([(0, 0), (10, 0), (10, 8), (0, 8)], close=True, dxfattribs={"layer": "WALL"})
    msp.add_lwpolyline([(2, 2), (3, 2), (3, 3), (2, 3)], close=True, dxfattribs={"layer": "WALL"})
    doc.saveas(tmp_path / "o.dxf")
    floor, report = read_dxf(tmp_path / "o.dxf")
    assert report.outline == "largest closed polyline on wall layer 'WALL'"
    assert sorted(floor.outline) == [(0, 0), (0, 8), (10, 0), (10, 8)]


def test_outline_fallbacks_polygonize_closing_and_bounding_box(tmp_path):
    doc = new_drawing(6)
    _box_walls(doc.modelspace())
    doc.saveas(tmp_path / "closed.dxf")
    _, report = read_dxf(tmp_path / "closed.dxf")
    assert report.outline == "outer boundary of the walls (polygonize)"
    doc = new_drawing(6)
    lines(doc.modelspace(), [((0, 0), (4, 0)), ((5.5, 0), (10, 0)), ((10, 0), (10, 8)),
                             ((10, 8), (0, 8)), ((0, 8), (0, 0))], "A-WALL")  # fmt: skip
    doc.saveas(tmp_path / "open.dxf")
    floor, report = read_dxf(tmp_path / "open.dxf")
    assert report.outline == "outer boundary of the walls (gaps up to 2 m closed)"
    assert sorted(floor.outline) == [(0, 0), (0, 8), (10, 0), (10, 8)]
    doc = new_drawing(6)
    lines(doc.modelspace(), [((0, 0), (10, 0)), ((0, 8), (10, 8))], "A-WALL")
    doc.saveas(tmp_path / "two.dxf")
    floor, report = read_dxf(tmp_path / "two.dxf")
    assert report.outline.startswith("bounding box")
    assert sorted(floor.outline) == [(0, 0), (0, 8), (10, 0), (10, 8)]


# --- bad files ----------------------------------------------------------------------------------


def _one_line_error(path, **kw) -> str:
    with pytest.raises(VantageInputError) as err:
        read_dxf(path, **kw)
    text = str(err.value)
    assert "\n" not in text and text.startswith(str(path))
    return text


def test_bad_files_are_one_line_errors(tmp_path):
    png = tmp_path / "plan.dxf"
    png.write_bytes(b"\x89PNG\r\n\x1a\n" + b"\0" * 100)
    assert "is a PNG image, not a DXF file (use --format image)" in _one_line_error(png)
    empty = tmp_path / "empty.dxf"
    empty.write_bytes(b"")
    assert "is empty, not a DXF file" in _one_line_error(empty)
    dwg = tmp_path / "plan2.dxf"
    dwg.write_bytes(b"AC1032" + b"\0" * 200)
    assert "DWG" in _one_line_error(dwg)
    doc = new_drawing(6)
    doc.saveas(tmp_path / "nothing.dxf")
    assert "the drawing is empty" in _one_line_error(tmp_path / "nothing.dxf")
    assert "file not found" in _one_line_error(tmp_path / "missing.dxf")


def test_size_cap(tmp_path, monkeypatch):
    import vantage.core.exchange.sources as sources

    path = room_drawing(tmp_path / "r.dxf")
    monkeypatch.setattr(sources, "MAX_PLAN_BYTES", 1000)
    assert "larger than the" in _one_line_error(path)


def test_binary_dxf_reads_like_ascii(tmp_path):
    doc = new_drawing(4)
    lines(doc.modelspace(), room_segments(), "A-WALL", 1000)
    doc.saveas(tmp_path / "bin.dxf", fmt="bin")
    assert (tmp_path / "bin.dxf").read_bytes().startswith(b"AutoCAD Binary DXF")
    floor, report = read_dxf(tmp_path / "bin.dxf")
    assert _has_wall(floor, (6.0, 0.15), (6.0, 5.85)) and not report.warnings


def test_damaged_dxf_is_recovered_or_refused_in_one_line(tmp_path):
    path = room_drawing(tmp_path / "room.dxf")
    data = path.read_bytes()
    # Truncated in the middle of the entities: recover reads what is there, and says so.
    cut = tmp_path / "cut.dxf"
    cut.write_bytes(data[: int(len(data) * 0.8)])
    floor, report = read_dxf(cut)
    assert floor.walls
    # Corrupt bytes: a group code that is not a number breaks the structure.
    text = data.decode()
    broken = tmp_path / "broken.dxf"
    broken.write_text(text.replace("ENTITIES", "ENTITIES\n  0\nLINE\nXX\nnot-a-code", 1))
    try:
        floor, report = read_dxf(broken)
    except VantageInputError as exc:
        assert "\n" not in str(exc) and "ezdxf.recover" in str(exc)
    else:
        assert any("ezdxf.recover" in w for w in report.warnings)
    # Cut inside the header (ezdxf's sniffing runs off the end): one line, never a crash.
    for size in (40, 300, 2000):
        short = tmp_path / f"short{size}.dxf"
        short.write_bytes(data[:size])
        with pytest.raises(VantageInputError) as info:
            read_dxf(short)
        assert "\n" not in str(info.value) and str(info.value).startswith(str(short))
    # Random bytes with a DXF header: nothing to recover.
    junk = tmp_path / "junk.dxf"
    junk.write_bytes(b"  0\nSECTION\n" + bytes(range(256)) * 40)
    try:
        floor, report = read_dxf(junk)
    except VantageInputError as exc:
        assert "\n" not in str(exc)
    else:
        pytest.fail("junk read as a floor plan")


def test_bytes_in_give_the_same_floor(tmp_path):
    path = room_drawing(tmp_path / "room.dxf")
    from_path, _ = read_dxf(path)
    from_bytes, report = read_dxf(path.read_bytes(), name="upload.dxf")
    assert from_bytes == from_path and report.source == "upload.dxf"


# --- the bundled office -------------------------------------------------------------------------


def test_the_bundled_office_imports_as_its_scene():
    floor, report = read_dxf(REPO / "assets" / "office.dxf", name="office.dxf")
    scene = scene_from_dict(json.loads((REPO / "assets" / "office_scene.json").read_text()))
    assert floor == scene.floor
    assert 100 <= len(floor.walls) <= 300 and 40 <= len(scene.walks) <= 80
    assert report.layer("A-DOOR").role == "ignored" and report.layer("A-FURN").skipped
    assert any(w.transparent for w in floor.walls)
    assert len(floor.obstacles) == 8


# --- properties of the geometry -----------------------------------------------------------------


@settings(max_examples=60, deadline=None)
@given(
    st.floats(-1e4, 1e4), st.floats(-1e4, 1e4), st.floats(0, 2 * math.pi), st.floats(0.5, 30),
    st.floats(0.02, 0.6), st.floats(0, 0.3), st.floats(0, 0.3),
)  # fmt: skip
def test_double_lines_merge_to_their_centre_line(x, y, angle, length, thickness, shift0, shift1):
    """Two parallel faces `thickness` apart (their ends shifted, as at corners) become one wall
    on the centre line, over the faces' overlap, within a micrometre (faces overlapping by
    less than their spacing are no wall: a door's two jambs)."""
    assume(length - max(shift0, shift1) >= thickness + 1e-3)
    u = np.array([math.cos(angle), math.sin(angle)])
    n = np.array([-u[1], u[0]])
    p = np.array([x, y])
    a = np.array([p + shift0 * u - n * thickness / 2, p + length * u + n * thickness / 2])
    b = np.array([p + length * u - n * thickness / 2, p + shift1 * u + n * thickness / 2])
    merged = merge_wall_lines(a, b, max_thickness_m=0.6, snap_m=0.0)
    assert merged.count == 1 and merged.pairs == 1
    ends = np.array([merged.a[0], merged.b[0]])
    off = (ends - p) @ n
    np.testing.assert_allclose(off, 0.0, atol=1e-6)
    along = np.sort((ends - p) @ u)
    # The overlap, carried on along the longer face half way to its end (a corner's centre).
    np.testing.assert_allclose(along, [(shift0 + shift1) / 2, length], atol=1e-6)
    assert merged.thickness[0] == pytest.approx(thickness, abs=1e-6)


@settings(max_examples=20, deadline=None)
@given(
    st.sampled_from([("mm", 4, 1000.0), ("cm", 5, 100.0), ("in", 1, 1 / 0.0254),
                     ("ft", 2, 1 / 0.3048)]),
    st.floats(-100, 100), st.floats(-100, 100), st.floats(0, 360), st.floats(0.05, 0.5),
)  # fmt: skip
def test_unit_scaling_commutes_with_the_import(tmp_path_factory, unit, x, y, turn, t):
    """The room drawn in any unit (moved, turned, any wall thickness) imports as the same room
    drawn in metres: every tolerance is applied in metres, after scaling."""
    name, code, k = unit
    tmp = tmp_path_factory.mktemp("units")
    c, s_ = math.cos(math.radians(turn)), math.sin(math.radians(turn))

    def place(p):
        return (x + c * p[0] - s_ * p[1], y + s_ * p[0] + c * p[1])

    segments = [(place(p), place(q)) for p, q in room_segments(t=t)]
    floors = []
    for code_, k_ in ((6, 1.0), (code, k)):
        doc = new_drawing(code_)
        lines(doc.modelspace(), segments, "A-WALL", k_)
        doc.saveas(tmp / "u.dxf")
        floor, report = read_dxf(tmp / "u.dxf")
        floors.append(floor)
    assert report.units == name
    metres, scaled = floors
    assert len(metres.walls) == len(scaled.walls)
    for w0, w1 in zip(metres.walls, scaled.walls, strict=True):
        np.testing.assert_allclose([w0.a, w0.b], [w1.a, w1.b], atol=1e-5)
    if "polygonize" in report.outline:
        assert len(metres.outline) == len(scaled.outline)
        np.testing.assert_allclose(metres.outline, scaled.outline, atol=1e-5)
    else:
        # The door leaves the outer wall open, so the outline is the morphological closing of
        # `outline_from_walls` (1 m): its corners come from polygonised arcs (8 segments a
        # quarter: up to 4.8 mm off the true corner) whose vertices move with the last bits of
        # the scaled input, and the ring is then simplified within 5 mm (`polygon_points`).
        # Each outline is within 9.8 mm of the room, so two are within 19.6 mm of each other
        # (hypothesis found 4.3 mm in inches and 6.0 mm in millimetres). A tolerance applied in
        # drawing units would be off by whole walls, not millimetres.
        hausdorff = Polygon(metres.outline).hausdorff_distance(Polygon(scaled.outline))
        assert hausdorff <= 0.0196
