"""Issue 14, cameras that behave, in a real browser: Move by a floor click, handles only on the
picked camera (a drag of its arrows slides it and never tilts it), a pan or orbit that never
edits, locks shown in the view and written to the placements, the gestures said on the page,
and a walk table whose columns have headers and do not run together."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from e2e.helpers import (
    choose,
    click_button,
    click_canvas,
    floor_at,
    open_folder,
    pixel_of,
    set_view,
    wait_for,
)
from vantage.app.panels.cameras import GESTURES, MOVE, NO_CAMERA
from vantage.app.viser_workarounds import set_value
from vantage.core.io import validate_against_schema

pytestmark = pytest.mark.browser

VIEWPORT = {"width": 1000, "height": 700}  # room for the canvas left of the panel
# Nearly top-down over the hall's left half: the floor fills the canvas left of the panel.
VIEW = ((14.0, 0.0, 40.0), (14.0, 11.0, 0.0))


def _pose(design, camera_id: str):
    return next(p for p in design.state.poses if p.id == camera_id)


def _open(open_page, design):
    # No camera picked, as a page opens on a fresh server (the module's server is shared).
    set_value(design.ctx.handles["Camera"], NO_CAMERA)
    design.view.pick(None)
    page, client = open_page(VIEWPORT)
    set_view(client, *VIEW)
    open_folder(page, "Cameras", page.get_by_role("button", name=MOVE).first)
    return page, client


def _far_floor_pixel(client, design, camera_id: str) -> tuple[float, float]:
    """A canvas pixel on the floor, left of the panel, well away from the camera's handles."""
    here = np.array(pixel_of(client, VIEWPORT, _pose(design, camera_id).position))
    outline = np.asarray(design.state.scene.outline())
    lo, hi = outline.min(axis=0) + 1.0, outline.max(axis=0) - 1.0
    for px in range(80, 560, 20):
        for py in range(120, 640, 20):
            x, y = floor_at(client, VIEWPORT, px, py)
            inside = lo[0] < x < hi[0] and lo[1] < y < hi[1]
            if inside and np.hypot(*(here - (px, py))) > 260:
                return float(px), float(py)
    raise AssertionError("no floor pixel away from the camera")


def test_move_puts_the_picked_camera_where_the_floor_is_clicked_and_locks_it(
    open_page, design, tmp_path
):
    page, client = _open(open_page, design)
    before = _pose(design, "cam1")
    choose(page, "Camera", "cam1")
    wait_for(lambda: design.view.picked == "cam1")
    # Only the picked camera has handles.
    wait_for(lambda: design.server.scene.get_handle_by_name("/handles/move") is not None)
    px, py = _far_floor_pixel(client, design, "cam1")
    expected = floor_at(client, VIEWPORT, px, py)
    click_button(page, MOVE)
    page.get_by_text("Click cam1's new spot on the floor.").first.wait_for(timeout=20_000)
    click_canvas(page, px, py)
    wait_for(lambda: "cam1" in {p.id for p in design.state.scene.cameras.fixed})
    placed = next(p for p in design.state.scene.cameras.fixed if p.id == "cam1")
    assert placed.position[:2] == pytest.approx(expected, abs=0.4)
    # Height and angles are the camera's own: a Move only moves.
    assert placed.position[2] == pytest.approx(before.position[2])
    assert placed.yaw_deg == pytest.approx(before.yaw_deg)
    assert placed.pitch_deg == pytest.approx(before.pitch_deg)
    page.get_by_text("cam1 placed at").first.wait_for(timeout=20_000)
    assert design.state.wait_idle(120)
    # Locked, and seen to be: a pin on the camera, "(locked)" in the table, the Lock box.
    wait_for(lambda: design.server.scene.get_handle_by_name("/cameras/cam1/lock") is not None)
    wait_for(lambda: page.get_by_text("cam1 (locked)").count() > 0)
    assert design.server.scene.get_handle_by_name("/cameras/cam2/lock") is None
    # ... and in the downloaded placements.
    with page.expect_download(timeout=30_000) as info:
        click_button(page, "Download placements")
    target = tmp_path / "placements.json"
    info.value.save_as(target)
    data = json.loads(target.read_text())
    validate_against_schema(data, "vantage-placements")
    flags = {c["id"]: c.get("locked", False) for c in data["cameras"]}
    assert flags["cam1"] is True and flags["cam2"] is False


def test_dragging_the_move_arrow_slides_the_camera_and_never_tilts_it(open_page, design):
    page, client = _open(open_page, design)
    choose(page, "Camera", "cam1")
    wait_for(lambda: design.server.scene.get_handle_by_name("/handles/move") is not None)
    before = _pose(design, "cam1")
    x, y, z = before.position

    def locked() -> bool:
        return "cam1" in {p.id for p in design.state.scene.cameras.fixed}

    # A grab can miss while the page is still drawing the handles it was just sent; the drag
    # then orbits the view instead. So each try starts from the same view, until one grabs.
    for _ in range(5):
        set_view(client, *VIEW)
        # The red arrow points along +x from the camera: grab it half-way along, drag further.
        start = pixel_of(client, VIEWPORT, (x, y, z))
        tip = pixel_of(client, VIEWPORT, (x + 1.0, y, z))
        direction = np.subtract(tip, start)
        direction /= np.linalg.norm(direction)
        grab = np.add(start, 60.0 * direction)
        page.mouse.move(*grab)
        page.mouse.down()
        for k in range(1, 11):
            page.mouse.move(*(grab + 8.0 * k * direction))
        page.mouse.up()
        try:
            wait_for(locked, timeout=10)
            break
        except AssertionError:
            assert design.state.scene.cameras.fixed == ()  # a missed grab edits nothing
    assert locked(), "no drag of the move arrow took"
    after = next(p for p in design.state.scene.cameras.fixed if p.id == "cam1")
    assert after.position[0] > x + 0.5  # slid along +x
    assert after.position[1] == pytest.approx(y, abs=0.3)
    assert after.position[2] == pytest.approx(z)  # no height change
    assert after.pitch_deg == pytest.approx(before.pitch_deg)  # and no tilt (issue 14)
    assert after.yaw_deg == pytest.approx(before.yaw_deg)


@pytest.mark.parametrize("button", ["right", "left"])
def test_a_pan_or_orbit_over_a_camera_never_edits(open_page, design, button):
    page, client = _open(open_page, design)
    scene, poses = design.state.scene, design.state.poses
    view_before = np.array(client.camera.position)
    # Start the drag right on a camera (with no camera picked there is nothing to grab).
    px, py = pixel_of(client, VIEWPORT, _pose(design, "cam1").position)
    page.mouse.move(px, py)
    page.mouse.down(button=button)
    for k in range(1, 11):
        page.mouse.move(px + 9 * k, py - 6 * k)
    page.mouse.up(button=button)
    wait_for(lambda: not np.allclose(client.camera.position, view_before, atol=1e-3))
    assert design.state.wait_idle(120)
    assert design.state.scene == scene  # nothing locked, nothing moved
    assert design.state.poses == poses


def test_the_page_says_what_each_gesture_does(open_page, design):
    page, _ = _open(open_page, design)
    text = page.get_by_text("left-drag orbits").first.inner_text()
    for words in ("right-drag pans", "the wheel zooms", "none of these edits", "press Move"):
        assert words in text, words
    assert "Move" in GESTURES


def test_the_walk_table_has_headers_and_columns_that_do_not_run_together(open_page, design):
    page, _ = open_page(VIEWPORT)
    headers = page.locator("xpath=//table[.//th[normalize-space()='Dist. m']]//th")
    open_folder(page, "Results", headers.first)
    names = [h.strip() for h in headers.all_inner_texts()]
    assert names == ["Walk", "Camera", "Obs.", "Seen", "Dist. m", "θ°", "φ°", "px/m", "EN 62676-4"]
    boxes = [headers.nth(k).bounding_box() for k in range(len(names))]
    for left, right in zip(boxes, boxes[1:], strict=False):
        assert left["x"] + left["width"] <= right["x"] + 0.5  # side by side, no overlap
    # Every walk's name is shown whole: its cell is not cut (it wraps instead).
    cells = page.locator("xpath=//table[.//th[normalize-space()='Dist. m']]//tbody/tr/td[1]")
    assert cells.count() == len(design.state.scene.walks)
    cut = cells.evaluate_all("cells => cells.filter(c => c.scrollWidth > c.clientWidth + 1).length")
    assert cut == 0
    assert set(cells.all_inner_texts()) == {w.id for w in design.state.scene.walks}
    assert math.isfinite(boxes[-1]["width"]) and boxes[-1]["width"] > 0
