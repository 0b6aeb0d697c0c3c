"""The Floor plan panel in a real browser: a DXF written here with ezdxf opened into the design
(with its report), a bad file refused with the design kept, an image scaled by two clicks and a
distance, and the DXF and PDF downloads read back."""

from __future__ import annotations

import io
import math
import re
import threading
from dataclasses import replace

import cv2
import ezdxf
import numpy as np
import pytest

from e2e.helpers import (
    ARTIFACTS,
    click_button,
    close_notifications,
    open_folder,
    set_control,
    settled_screenshot,
    wait_for,
)
from vantage.app.viser_workarounds import upload_button_id
from vantage.core.io.demo import demo_scene
from vantage.core.model.scene import Scene

pytestmark = pytest.mark.browser


def SCENE() -> Scene:  # noqa: N802 - the e2e fixtures' per-module scene hook
    """The demo hall with four walks and one camera: re-optimising after an import stays short."""
    scene = demo_scene()
    return replace(scene, walks=scene.walks[:4], cameras=replace(scene.cameras, count=1))


def hall_dxf() -> bytes:
    """A 40 x 25 m hall around the demo's walks, drawn in millimetres as CAD programs do: outer
    walls as one closed polyline, an interior wall as two parallel lines 200 mm apart, and a
    column block inserted twice."""
    doc = ezdxf.new("R2010")
    doc.header["$INSUNITS"] = 4
    msp = doc.modelspace()
    for layer in ("A-WALL", "S-COLS"):
        doc.layers.add(layer)
    msp.add_lwpolyline(
        [(-2000, -2000), (38000, -2000), (38000, 23000), (-2000, 23000)],
        close=True,
        dxfattribs={"layer": "A-WALL"},
    )
    msp.add_line((30000, -2000), (30000, 6000), dxfattribs={"layer": "A-WALL"})
    msp.add_line((30200, -2000), (30200, 6000), dxfattribs={"layer": "A-WALL"})
    column = doc.blocks.new("COLUMN")
    column.add_lwpolyline(
        [(-200, -200), (200, -200), (200, 200), (-200, 200)],
        close=True,
        dxfattribs={"layer": "S-COLS"},
    )
    msp.add_blockref("COLUMN", (10000, 20000))
    msp.add_blockref("COLUMN", (20000, 20000))
    buffer = io.StringIO()
    doc.write(buffer)
    return buffer.getvalue().encode()


def plan_png() -> bytes:
    """A 600 x 400 px scan: a thick outline and an interior wall on white."""
    img = np.full((400, 600, 3), 255, np.uint8)
    cv2.rectangle(img, (30, 30), (570, 370), (0, 0, 0), 6)
    cv2.line(img, (300, 30), (300, 250), (0, 0, 0), 4)
    ok, encoded = cv2.imencode(".png", img)
    assert ok
    return encoded.tobytes()


def _file_input(page, design, label: str):
    """The hidden file input behind an upload button (viser names it after the button's id)."""
    uuid = upload_button_id(design.ctx.handles[label])
    return page.locator(f"input[id='file_upload_{uuid}']")


def _open_floor_plan_panel(page) -> None:
    open_folder(page, "Floor plan", page.get_by_role("button", name="Open floor plan").first)


def test_open_dxf_shows_the_report_and_puts_the_floor_in_the_design(open_page, design):
    page, _ = open_page()
    _open_floor_plan_panel(page)
    walks_before = design.state.scene.walks
    _file_input(page, design, "Open floor plan").set_input_files(
        files=[{"name": "hall.dxf", "mimeType": "application/dxf", "buffer": hall_dxf()}]
    )
    page.get_by_text("Floor plan opened").first.wait_for(timeout=30_000)
    # The report, in the panel: units, the layers and what they became.
    page.get_by_text(
        re.compile(r"hall\.dxf: \d+ wall segment\(s\), 2 obstacle\(s\)")
    ).first.wait_for(timeout=20_000)
    assert page.get_by_text(re.compile(r"units mm")).count() >= 1
    assert page.get_by_text(re.compile(r"layer 'S-COLS'")).count() >= 1
    # The design has the drawing's floor (in metres) and kept its walks.
    scene = design.state.scene
    xs = [p[0] for p in scene.outline()]
    ys = [p[1] for p in scene.outline()]
    assert (min(xs), max(xs), min(ys), max(ys)) == pytest.approx((-2.0, 38.0, -2.0, 23.0))
    assert len(scene.floor.obstacles) == 2
    assert any(
        abs(w.a[0] - 30.1) < 0.05 and abs(w.b[0] - 30.1) < 0.05 for w in scene.floor.walls
    )  # the double line
    assert scene.walks == walks_before
    # The 3D view follows: the new floor's walls are drawn, and a result comes for it.
    assert design.state.wait_idle(180)
    assert design.state.shown().scene.floor == scene.floor
    wait_for(lambda: design.server.scene.get_handle_by_name("/floor/obstacles/0") is not None)


def test_bad_floor_plan_is_reported_and_the_design_kept(open_page, design):
    page, _ = open_page()
    _open_floor_plan_panel(page)
    before = design.state.scene
    _file_input(page, design, "Open floor plan").set_input_files(
        files=[{"name": "plan.dxf", "mimeType": "application/dxf", "buffer": plan_png()}]
    )
    page.get_by_text("Floor plan not opened").first.wait_for(timeout=20_000)
    assert page.get_by_text(re.compile(r"plan\.dxf: \(file\): is a PNG image, not a DXF")).count()
    assert page.get_by_text("(the design is unchanged)", exact=False).count() >= 1
    assert design.state.scene is before
    # Truncated DXF: still one line, still nothing changed.
    _file_input(page, design, "Open floor plan").set_input_files(
        files=[{"name": "cut.dxf", "mimeType": "application/dxf", "buffer": hall_dxf()[:300]}]
    )
    wait_for(lambda: page.get_by_text(re.compile(r"cut\.dxf: ")).count() > 0, timeout=20)
    assert design.state.scene is before


def test_oversize_floor_plan_is_refused_as_it_starts(open_page, design):
    page, _ = open_page()
    _open_floor_plan_panel(page)
    session = design.ctx.handles["floor plan"]
    limit = session.max_bytes
    session.max_bytes = 1000
    before = design.state.scene
    try:
        _file_input(page, design, "Open floor plan").set_input_files(
            files=[{"name": "big.dxf", "mimeType": "application/dxf", "buffer": hall_dxf()}]
        )
        page.get_by_text(
            re.compile(r"big\.dxf: \(file\): .* is over the 1000 bytes limit")
        ).first.wait_for(timeout=20_000)
        assert design.state.scene is before
    finally:
        session.max_bytes = limit


def test_download_dxf_and_pdf(open_page, design, tmp_path):
    page, _ = open_page()
    _open_floor_plan_panel(page)
    cameras = [c.pose for c in design.state.shown().placements.cameras]
    with page.expect_download(timeout=60_000) as info:
        click_button(page, "Download DXF")
    target = tmp_path / "plan.dxf"
    info.value.save_as(target)
    assert info.value.suggested_filename == "station-concourse-demo-plan.dxf"  # the design's name
    doc = ezdxf.readfile(target)
    inserts = [e for e in doc.modelspace().query("INSERT") if e.has_attrib("ID")]
    assert sorted(e.get_attrib_text("ID") for e in inserts) == sorted(c.id for c in cameras)
    for insert in inserts:
        pose = next(c for c in cameras if c.id == insert.get_attrib_text("ID"))
        assert insert.dxf.insert.x == pytest.approx(pose.position[0], abs=1e-6)
        assert float(insert.get_attrib_text("HEIGHT").split()[0]) == pytest.approx(
            pose.position[2], abs=0.01
        )
    assert {"VANTAGE-CAMERA", "VANTAGE-WALK", "VANTAGE-OUTLINE"} <= {
        layer.dxf.name for layer in doc.layers
    }

    with page.expect_download(timeout=120_000) as info:
        click_button(page, "Download plan (PDF)")
    target = tmp_path / "plan.pdf"
    info.value.save_as(target)
    assert info.value.suggested_filename == "station-concourse-demo-plan.pdf"
    data = target.read_bytes()
    assert data.startswith(b"%PDF") and data.rstrip().endswith(b"%%EOF")
    assert len(data) > 10_000


def test_image_plan_scaled_by_two_clicks_and_a_distance(open_page, design):
    page, client = open_page()
    _open_floor_plan_panel(page)
    before = design.state.scene
    _file_input(page, design, "Open floor plan").set_input_files(
        files=[{"name": "scan.png", "mimeType": "image/png", "buffer": plan_png()}]
    )
    page.get_by_text("Image plan: give its scale").first.wait_for(timeout=20_000)
    assert design.state.scene is before  # nothing imported before the scale
    wait_for(lambda: design.server.scene.get_handle_by_name("/floor_plan/pending") is not None)
    open_folder(page, "Image scale", page.get_by_role("button", name="Pick on image").first)
    # Look at the image, then arm two clicks on it.
    plane = design.ctx.handles["floor plan"].image_plane()
    moved = threading.Event()
    client.camera.on_update(
        lambda cam: moved.set() if abs(cam.look_at[1] - plane.centre[1]) < 1.0 else None
    )
    click_button(page, "View image")
    assert moved.wait(30), "the browser did not take the view of the image"
    close_notifications(page)  # they stack over the left of the page
    settled_screenshot(page, ARTIFACTS / "floor_plan_image.png")
    click_button(page, "Pick on image")
    page.get_by_text("Click the first point on the image").first.wait_for(timeout=20_000)
    close_notifications(page)
    point1, point2 = design.ctx.handles["Point 1 (px)"], design.ctx.handles["Point 2 (px)"]
    page.mouse.click(160, 200)  # the image shows left of the panel (the artifact)
    wait_for(lambda: point1.value != (0.0, 0.0), timeout=20)
    page.get_by_text(re.compile(r"Pixel \(.*\); now click the second")).first.wait_for(
        timeout=20_000
    )
    close_notifications(page)
    page.mouse.click(230, 200)
    wait_for(lambda: point2.value != (0.0, 0.0), timeout=20)
    (u1, v1), (u2, v2) = point1.value, point2.value
    assert 0 <= u1 < u2 <= 600 and 0 <= v1 <= 400 and 0 <= v2 <= 400, (point1.value, point2.value)
    assert abs(v1 - v2) < 0.1 * abs(u2 - u1)  # the same screen row: about the same image row
    set_control(page, "Distance (m)", 12.5)
    wait_for(lambda: design.ctx.handles["Distance (m)"].value == 12.5, timeout=20)
    click_button(page, "Apply scale")
    page.get_by_text("Floor plan opened").first.wait_for(timeout=30_000)
    underlay = design.state.scene.floor.extra["underlay"]
    assert underlay["m_per_px"] == pytest.approx(12.5 / math.hypot(u2 - u1, v2 - v1), rel=1e-6)
    assert underlay["size_px"] == [600, 400]
    assert design.state.scene.walks == before.walks
    wait_for(lambda: design.server.scene.get_handle_by_name("/floor_plan/underlay") is not None)
    wait_for(lambda: design.server.scene.get_handle_by_name("/floor_plan/pending") is None)
