"""The Floor plan panel's session without a browser: DXF, image and mesh uploads into the design
(with the report), bad files refused with the design kept, an image scaled by two points, and
the drawings out (DXF read back with ezdxf, PDF)."""

from __future__ import annotations

import base64
import io
import math
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path

import cv2
import ezdxf
import numpy as np
import pytest
import trimesh
from exchange_helpers import lines, new_drawing, room_segments
from hypothesis import given, settings
from hypothesis import strategies as st

from vantage.app.floor_plan_session import (
    FloorPlanSession,
    ImagePlane,
    ImportOutcome,
    PendingImage,
    byte_size,
    plan_format,
)
from vantage.app.panels.floor_plan import report_markdown
from vantage.app.state import DesignState, Engine
from vantage.core.io import VantageInputError, load_scene
from vantage.core.model.placements import Placements
from vantage.core.model.scene import CameraPose, CameraRules, Scene, Sensor, Walk
from vantage.core.objective import evaluate

PLANNED = CameraPose("cam1", (2.0, 3.0, 2.7), 0.0, -15.0)


def _scene() -> Scene:
    return Scene(
        sensor=Sensor(focal_length_mm=4.0),
        walks=(Walk("w1", (6.5, 2.0), (9.0, 2.0)), Walk("w2", (6.5, 4.0), (9.0, 4.5))),
        cameras=CameraRules(count=1),
        name="room",
    )


def _engine() -> Engine:
    def optimize(scene: Scene, **_: object) -> Placements:
        return evaluate(scene, [PLANNED])

    return Engine(optimize=optimize, evaluate=evaluate, surface=None)


@pytest.fixture
def state() -> Iterator[DesignState]:
    s = DesignState(_scene(), engine=_engine())
    s.recompute()
    assert s.wait_idle(60)
    yield s
    s.close()


@pytest.fixture
def session(state) -> FloorPlanSession:
    return FloorPlanSession(state)


def room_dxf(*, units: int = 4, k: float = 1000.0) -> bytes:
    """The 10 x 6 m room of the import tests (double-line walls, a door, an interior wall) in
    millimetres, plus a column block inserted twice (once inside another block), as text."""
    doc = new_drawing(units)
    msp = doc.modelspace()
    lines(msp, room_segments(), "A-WALL", k)
    column = doc.blocks.new("COL")
    column.add_lwpolyline(
        [(-150, -150), (150, -150), (150, 150), (-150, 150)],
        close=True,
        dxfattribs={"layer": "S-COLS"},
    )
    pair = doc.blocks.new("PAIR")
    pair.add_blockref("COL", (0, 0))
    msp.add_blockref("COL", (3000, 3000))
    msp.add_blockref("PAIR", (8000, 3000))
    buffer = io.StringIO()
    doc.write(buffer)
    return buffer.getvalue().encode()


def plan_png(width: int = 400, height: int = 250) -> bytes:
    img = np.full((height, width, 3), 255, np.uint8)
    cv2.rectangle(img, (20, 20), (width - 20, height - 20), (0, 0, 0), 4)
    ok, encoded = cv2.imencode(".png", img)
    assert ok
    return encoded.tobytes()


def test_a_dxf_replaces_the_floor_and_keeps_the_design(session, state) -> None:
    before = state.scene
    seen: list[None] = []
    session.on_change(lambda: seen.append(None))
    outcome = session.open("office/room.dxf", room_dxf())
    assert isinstance(outcome, ImportOutcome)
    assert outcome.name == "room.dxf" and outcome.format == "dxf"
    scene = state.scene
    # The floor is the drawing's, in metres; walks, lens and camera rules are the design's.
    xs = [p[0] for p in scene.outline()]
    ys = [p[1] for p in scene.outline()]
    assert (min(xs), max(xs), min(ys), max(ys)) == pytest.approx((0.0, 10.0, 0.0, 6.0), abs=0.2)
    assert len(scene.floor.walls) == outcome.walls > 4
    assert len(scene.floor.obstacles) == outcome.obstacles == 2
    assert scene.walks == before.walks and scene.sensor == before.sensor
    assert scene.cameras == before.cameras
    # The report says what was read, per layer, and the units.
    text = "\n".join(outcome.lines())
    assert "units mm" in text and "layer 'A-WALL'" in text and "layer 'S-COLS'" in text
    assert outcome.summary().startswith(f"room.dxf: {outcome.walls} wall segment(s), 2 obstacle")
    assert session.last_import == outcome and seen
    assert session.current_import() == outcome
    markdown = report_markdown(outcome)
    assert markdown.startswith("**room.dxf: ") and "```" in markdown
    assert state.wait_idle(60)
    assert state.placements.cameras[0].pose == PLANNED


def test_the_report_goes_once_another_floor_replaces_the_import(session, state) -> None:
    outcome = session.open("room.dxf", room_dxf())
    assert session.current_import() == outcome
    state.replace_scene(_scene())  # e.g. "Open scene"
    assert session.current_import() is None
    assert session.last_import == outcome


def test_walks_outside_the_new_floor_are_named(session, state) -> None:
    small = new_drawing(6)
    small.modelspace().add_lwpolyline(
        [(0, 0), (5, 0), (5, 5), (0, 5)], close=True, dxfattribs={"layer": "WALL"}
    )
    buffer = io.StringIO()
    small.write(buffer)
    outcome = session.open("small.dxf", buffer.getvalue().encode())
    assert isinstance(outcome, ImportOutcome)
    assert outcome.warnings == ("2 walk(s) of 2 now fall outside the floor: w1, w2",)
    assert "warning: 2 walk(s)" in outcome.lines()[-1]
    assert "1 warning(s)" in outcome.summary()


def test_units_override_the_file(session, state) -> None:
    # Drawn in centimetres but labelled millimetres: read as "cm", the room is 10 m again (the
    # outline runs along the walls' centre lines, 0.15 m inside the outer faces).
    session.open("room.dxf", room_dxf(units=4, k=100.0), units="cm")
    xs = [p[0] for p in state.scene.outline()]
    assert max(xs) - min(xs) == pytest.approx(9.7, abs=0.05)


@pytest.mark.parametrize(
    ("name", "content", "message"),
    [
        ("plan.dxf", plan_png(), "plan.dxf: (file): is a PNG image, not a DXF drawing"),
        ("plan.dxf", b"", "plan.dxf: (file): is empty"),
        ("plan.dxf", b"0\nSECTION\n2\nENTITIES\n0\nLINE\n8\n", "plan.dxf: "),
        ("notes.txt", b"hello, a floor plan this is not\n", "notes.txt: (file): is "),
        (
            "scan.png",
            b"\x89PNG\r\n\x1a\n" + b"\0" * 40,
            "scan.png: (file): is not a readable image",
        ),
        ("cloud.ply", b"ply\nformat ascii 1.0\nelement vertex 0\nend_header\n", "cloud.ply: "),
    ],
)
def test_bad_files_are_one_line_errors_and_change_nothing(
    session, state, name, content, message
) -> None:
    before = state.scene
    with pytest.raises(VantageInputError) as info:
        session.open(name, content)
    assert str(info.value).startswith(message)
    assert "\n" not in str(info.value)
    assert state.scene is before
    assert session.pending is None and session.last_import is None


def test_files_over_the_cap_are_refused_before_reading(state) -> None:
    session = FloorPlanSession(state, max_bytes=1000)
    too_big = r"big.dxf: \(file\): 4.9 kB is over the 1000 bytes limit"
    with pytest.raises(VantageInputError, match=too_big):
        session.check_size("big.dxf", 5000)
    with pytest.raises(VantageInputError, match="big.dxf: .* over the"):
        session.open("big.dxf", room_dxf())
    session.check_size("small.dxf", 999)
    assert FloorPlanSession(state).max_bytes == 50 * 2**20
    assert byte_size(812) == "812 bytes" and byte_size(55 * 2**20) == "55.0 MB"


def test_an_image_waits_for_its_scale_then_becomes_the_underlay(session, state) -> None:
    before = state.scene
    pending = session.open("scan.png", plan_png())
    assert isinstance(pending, PendingImage)
    assert pending.size_px == (400, 250)
    assert state.scene is before  # nothing imported without a scale
    # Its preview lies left of the floor plan; pixels and floor points map both ways.
    plane = session.image_plane()
    assert plane == pending.plane
    x0 = min(p[0] for p in before.outline())
    assert plane.point(400, 125)[0] < x0
    u, v = plane.pixel(*plane.point(37.5, 200.25))
    assert (u, v) == pytest.approx((37.5, 200.25))
    assert plane.pixel(x0 + 100.0, 0.0) is None
    # A scale that makes no sense is refused; the image stays pending.
    with pytest.raises(VantageInputError):
        session.apply_scale((20, 230, 20, 230), 5.0)
    with pytest.raises(VantageInputError):
        session.apply_scale((20, 230, 380, 230), 0.0)
    assert session.pending is not None and state.scene is before
    # Two points 360 px apart are 18 m apart: 5 cm a pixel; the first lands on the origin.
    outcome = session.apply_scale((20, 230, 380, 230), 18.0, origin_m=(1.0, 2.0))
    assert outcome.format == "image" and session.pending is None
    underlay = state.scene.floor.extra["underlay"]
    assert underlay["m_per_px"] == pytest.approx(0.05)
    assert base64.b64decode(underlay["data"]) == plan_png()  # embedded: an upload has no path
    scaled = ImagePlane.of_underlay(underlay)
    assert scaled.point(20, 230) == pytest.approx((1.0, 2.0))
    assert scaled.point(380, 230) == pytest.approx((19.0, 2.0))
    assert state.scene.walks == before.walks
    # Scaling again works on the scene's own underlay.
    assert session.image_plane() == scaled
    session.apply_scale((20, 230, 380, 230), 9.0)
    assert state.scene.floor.extra["underlay"]["m_per_px"] == pytest.approx(0.025)


def test_scaling_without_an_image_says_so(session, state) -> None:
    with pytest.raises(VantageInputError, match="there is no image to scale"):
        session.apply_scale((0, 0, 10, 0), 1.0)


def test_a_dxf_after_an_image_drops_the_pending_image(session, state) -> None:
    session.open("scan.png", plan_png())
    session.open("room.dxf", room_dxf())
    assert session.pending is None and session.image_plane() is None


def test_a_mesh_becomes_walls(session, state) -> None:
    parts = [
        trimesh.creation.box(extents=(10.0, 0.2, 3.0)).apply_translation((5.0, 0.0, 1.5)),
        trimesh.creation.box(extents=(10.0, 0.2, 3.0)).apply_translation((5.0, 6.0, 1.5)),
        trimesh.creation.box(extents=(0.2, 6.0, 3.0)).apply_translation((0.0, 3.0, 1.5)),
        trimesh.creation.box(extents=(0.2, 6.0, 3.0)).apply_translation((10.0, 3.0, 1.5)),
    ]
    content = trimesh.util.concatenate(parts).export(file_type="stl")
    outcome = session.open("building.stl", content)
    assert isinstance(outcome, ImportOutcome) and outcome.format == "mesh"
    assert outcome.walls >= 4 and len(state.scene.floor.walls) == outcome.walls


def test_plan_format_trusts_the_name_and_checks_the_content() -> None:
    assert plan_format("a.DXF", room_dxf()) == "dxf"
    assert plan_format("a.jpeg", plan_png()) == "image"  # a PNG named .jpeg is still an image
    assert plan_format("upload", plan_png()) == "image"  # no suffix: the content says
    with pytest.raises(VantageInputError, match="name it .png or .jpg"):
        plan_format("a.stl", plan_png())


def test_drawings_out_read_back(session, state) -> None:
    session.open("room.dxf", room_dxf())
    assert state.wait_idle(60)
    doc = ezdxf.read(io.StringIO(session.dxf_bytes().decode("utf-8")))
    assert doc.header["$INSUNITS"] == 4  # the drawing's own unit
    inserts = [e for e in doc.modelspace().query("INSERT") if e.has_attrib("ID")]
    assert [e.get_attrib_text("ID") for e in inserts] == ["cam1"]
    assert inserts[0].dxf.insert.x == pytest.approx(2000.0)
    pdf = session.pdf_bytes()
    assert pdf.startswith(b"%PDF") and len(pdf) > 10_000


def test_no_drawing_before_the_first_result() -> None:
    state = DesignState(_scene(), engine=_engine())
    try:
        with pytest.raises(VantageInputError, match="no result to draw yet"):
            FloorPlanSession(state).dxf_bytes()
    finally:
        state.close()


def test_image_plane_keeps_rotation() -> None:
    plane = ImagePlane((100, 50), (0.0, 0.0), 0.1, 90.0)
    # Image x runs along floor +y once turned by 90°.
    assert plane.point(10, 0) == pytest.approx((0.0, 1.0))
    back = ImagePlane.of_underlay(plane.as_underlay())
    assert back == plane
    assert replace(plane, rotation_deg=0.0).point(10, 0) == pytest.approx((1.0, 0.0))


def test_an_opened_floor_is_framed_as_a_page_is_on_opening() -> None:
    """The view after "Open floor plan" (and "Open scene") is the page's opening framing for
    the new floor: the whole plan left of the control panel, for that page's size."""
    from types import SimpleNamespace

    from vantage.app.panels.floor_plan import frame_floor
    from vantage.app.server import VantageApp

    office = load_scene(Path(__file__).resolve().parents[1] / "assets" / "office_scene.json")
    camera = SimpleNamespace(image_width=1400, image_height=900, fov=math.radians(75.0),
                             position=(0.0, 0.0, 1.0), look_at=(0.0, 0.0, 0.0))  # fmt: skip
    frame_floor(SimpleNamespace(camera=camera), office)
    position, look_at = VantageApp.framed_view(office, math.radians(75.0), 1400, 900)
    assert camera.position == position and camera.look_at == look_at
    # A page without a size yet is framed for the usual one, never left unframed.
    unsized = SimpleNamespace(image_width=0, image_height=0, fov=math.radians(75.0),
                              position=(0.0, 0.0, 1.0), look_at=(0.0, 0.0, 0.0))  # fmt: skip
    frame_floor(SimpleNamespace(camera=unsized), office)
    assert unsized.look_at == VantageApp.framed_view(office, math.radians(75.0), 1400, 900)[1]


@settings(deadline=None)  # pure Python, but a loaded CI machine stalls it
@given(st.lists(st.text(alphabet="ab '-:;()", min_size=0, max_size=140), max_size=6))
def test_the_report_lines_fit_the_panel_and_keep_every_word(lines) -> None:
    """The panel's code box cut off long lines (a review's finding): they are wrapped, with
    nothing lost or reordered."""
    from vantage.app.panels.floor_plan import REPORT_COLUMNS, wrap_report_line

    for line in lines:
        wrapped = wrap_report_line(line)
        if len(line) <= REPORT_COLUMNS:
            assert wrapped == line
        for part in wrapped.split("\n"):
            assert len(part) <= REPORT_COLUMNS or len(part.split()) == 1  # one long word
        assert wrapped.split() == line.split()
