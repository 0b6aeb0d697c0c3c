"""`vantage serve` in a real browser: rendering, controls, walks, files, and shared sessions."""

from __future__ import annotations

import json
import re
import threading
import time
from dataclasses import replace

import numpy as np
import pytest

from e2e.helpers import (
    camera_labels,
    click_button,
    click_canvas,
    control_input,
    set_control,
    summary,
    wait_for,
)
from vantage.app.files import download_name
from vantage.core.io import scene_to_dict, validate_against_schema

pytestmark = pytest.mark.browser


def test_focal_length_changes_observability_and_frustum(open_page, design):
    page, _ = open_page()
    before = summary(page)
    frustum = design.server.scene.get_handle_by_name("/cameras/cam1/frustum")
    fov_before = frustum.fov
    set_control(page, "Focal length (mm)", 8)
    wait_for(lambda: design.state.scene.sensor.focal_length_mm == 8.0)
    wait_for(lambda: summary(page) != before)
    assert design.state.wait_idle(120)
    wait_for(lambda: summary(page) == _expected_summary(design))
    frustum = design.server.scene.get_handle_by_name("/cameras/cam1/frustum")
    assert frustum.fov == pytest.approx(design.state.scene.sensor.vfov_rad)
    assert frustum.fov < fov_before  # a longer lens, a narrower view


def _expected_summary(design) -> str:
    return f"Normalized observability: {design.state.shown().placements.normalized:.3f}"


def test_cameras_one_to_three_shows_three_frustums(open_page, design):
    page, _ = open_page()
    set_control(page, "Cameras", 1)
    wait_for(lambda: design.state.scene.cameras.count == 1)
    assert design.state.wait_idle(120)
    wait_for(lambda: len(camera_labels(page)) == 1)
    set_control(page, "Cameras", 3)
    wait_for(lambda: design.state.scene.cameras.count == 3)
    assert design.state.wait_idle(120)
    wait_for(lambda: len(camera_labels(page)) == 3)
    ids = [c.pose.id for c in design.state.shown().placements.cameras]
    assert len(ids) == 3
    for cid in ids:
        assert design.server.scene.get_handle_by_name(f"/cameras/{cid}/frustum") is not None


def test_add_walk_with_two_floor_clicks(open_page, design):
    page, client = open_page()
    # A known, almost top-down view, so canvas pixels left of the panel land on the floor.
    # Wait until the browser reports both the position and the look-at point: clicking while
    # only one of them has arrived casts the ray from a half-updated camera (a flaky miss).
    applied = threading.Event()
    target_pos = np.array([18.0, 4.0, 40.0])
    target_look = np.array([18.0, 11.0, 0.0])

    def _check(cam) -> None:
        if np.allclose(cam.position, target_pos, atol=0.01) and np.allclose(
            cam.look_at, target_look, atol=0.01
        ):
            applied.set()

    client.camera.on_update(_check)
    # Position first: a look-at sent before it was seen to be undone by the position update.
    client.camera.position = tuple(target_pos)
    client.camera.look_at = tuple(target_look)
    assert applied.wait(30), "the browser did not report the new camera"
    before = {w.id for w in design.state.scene.walks}
    click_button(page, "Add walk")
    page.get_by_text("Click the walk's start").first.wait_for(timeout=30_000)
    click_canvas(page, 60, 140)  # the 3D canvas fills the page; the panel is on the right
    page.get_by_text("now click its end").first.wait_for(timeout=30_000)
    click_canvas(page, 200, 240)
    added = wait_for(lambda: {w.id for w in design.state.scene.walks} - before)
    walk = next(w for w in design.state.scene.walks if w.id in added)
    assert walk.length > 1.0
    # The first click was further up the screen, i.e. further along +y on the floor.
    assert walk.start[1] > walk.end[1] and walk.start[0] < walk.end[0], (
        walk,
        client.camera.position,
    )
    assert design.state.selected_walk == walk.id
    wait_for(lambda: page.locator(f"xpath=//td[normalize-space()='{walk.id}']").count() > 0)


def test_download_placements_validates(open_page, design, tmp_path):
    page, _ = open_page()
    with page.expect_download(timeout=30_000) as info:
        click_button(page, "Download placements")
    target = tmp_path / "placements.json"
    info.value.save_as(target)
    assert info.value.suggested_filename == download_name(
        design.state.scene.name, "placements", "json"
    )
    data = json.loads(target.read_text())
    validate_against_schema(data, "vantage-placements")
    assert len(data["cameras"]) == len(design.state.placements.cameras)


def test_bad_upload_shows_error_and_keeps_design(open_page, design):
    page, _ = open_page()
    scene_before = design.state.scene
    bad = {"format": "vantage-scene", "version": 1, "sensor": {"focal_length_mm": -4}, "paths": []}
    page.locator("input[type=file]").first.set_input_files(
        files=[
            {
                "name": "broken.json",
                "mimeType": "application/json",
                "buffer": json.dumps(bad).encode(),
            }
        ]
    )
    page.get_by_text("Scene not opened").first.wait_for(timeout=20_000)
    assert page.get_by_text(re.compile(r"broken\.json: sensor")).count() >= 1
    assert design.state.scene == scene_before
    page.locator("input[type=file]").first.set_input_files(
        files=[{"name": "junk.json", "mimeType": "application/json", "buffer": b"{not json"}]
    )
    page.get_by_text(re.compile(r"junk\.json: line 1")).first.wait_for(timeout=20_000)
    assert design.state.scene == scene_before


def test_opened_scene_with_a_misspelt_field_says_which_and_what_it_resembles(open_page, design):
    page, _ = open_page()
    scene_before = design.state.scene
    doc = scene_to_dict(scene_before)
    doc["sensor"]["focal_lenght_mm"] = 8.0
    page.locator("input[type=file]").first.set_input_files(
        files=[{"name": "typo.json", "mimeType": "application/json",
                "buffer": json.dumps(doc).encode()}]
    )  # fmt: skip
    page.get_by_text("Scene opened, with fields not used").first.wait_for(timeout=20_000)
    said = page.get_by_text(re.compile(r"typo\.json: sensor\.focal_lenght_mm: .*did you mean"))
    assert said.count() >= 1
    # The design opened (the lens as the file's known fields say), the misspelt key kept.
    assert design.state.scene.sensor.focal_length_mm == scene_before.sensor.focal_length_mm
    assert design.state.scene.sensor.extra == {"focal_lenght_mm": 8.0}
    design.state.replace_scene(scene_before)
    assert design.state.wait_idle(120)


def test_two_pages_see_each_others_edits(open_page, design):
    page_a, _ = open_page()
    page_b, _ = open_page()
    set_control(page_a, "Cameras", 2)
    wait_for(lambda: control_input(page_b, "Cameras").input_value() == "2")
    assert design.state.wait_idle(120)
    expected = _expected_summary(design)
    wait_for(lambda: summary(page_a) == expected and summary(page_b) == expected)
    wait_for(lambda: len(camera_labels(page_b)) == 2)
    set_control(page_b, "Mount height (m)", 4.5)
    wait_for(lambda: control_input(page_a, "Mount height (m)").input_value() == "4.5")
    assert design.state.wait_idle(120)
    wait_for(lambda: design.state.shown().placements.cameras[0].pose.position[2] == 4.5)


def test_dragging_focal_slider_for_five_seconds_ends_on_the_final_value(open_page, design):
    page, _ = open_page()
    thumb = page.locator(
        "xpath=//label[normalize-space()='Focal length (mm)']"
        "/ancestor::div[contains(@class,'mantine-Flex-root')][1]//*[@role='slider']"
    ).first
    track = page.locator(
        "xpath=//label[normalize-space()='Focal length (mm)']"
        "/ancestor::div[contains(@class,'mantine-Flex-root')][1]"
        "//div[contains(@class,'mantine-Slider-track')]"
    ).first
    tb, tr = thumb.bounding_box(), track.bounding_box()
    y = tb["y"] + tb["height"] / 2
    page.mouse.move(tb["x"] + tb["width"] / 2, y)
    page.mouse.down()
    start = time.monotonic()
    k = 0
    while time.monotonic() - start < 5.0:
        frac = 0.1 + 0.8 * abs(((k * 0.02) % 2.0) - 1.0)  # sweep back and forth
        page.mouse.move(tr["x"] + frac * tr["width"], y)
        k += 1
    page.mouse.up()
    final = float(control_input(page, "Focal length (mm)").input_value())
    wait_for(lambda: design.state.scene.sensor.focal_length_mm == pytest.approx(final))
    t0 = time.monotonic()
    assert design.state.wait_idle(120)
    drained = time.monotonic() - t0
    shown = design.state.shown()
    assert shown.stage == "global"
    assert shown.scene.sensor.focal_length_mm == pytest.approx(final)
    wait_for(lambda: summary(page) == _expected_summary(design))
    # No backlog: after release only the last value's quick+global run remains.
    assert drained < 30.0


def test_install_tolerance_sliders_report_simulated_installations(open_page, design):
    page, _ = open_page()
    set_control(page, "Install tolerance (°)", 2)
    wait_for(lambda: design.state.scene.cameras.tolerance.angle_deg == 2.0)
    # Each slider changes only its own field (a file's finer value survives the other).
    design.state.edit(
        lambda sc: replace(
            sc,
            cameras=replace(sc.cameras, tolerance=replace(sc.cameras.tolerance, position_m=0.125)),
        )  # fmt: skip
    )
    set_control(page, "Install tolerance (°)", 2.5)
    wait_for(lambda: design.state.scene.cameras.tolerance.angle_deg == 2.5)
    assert design.state.scene.cameras.tolerance.position_m == 0.125
    set_control(page, "Install tolerance (m)", 0.1)
    wait_for(lambda: design.state.scene.cameras.tolerance.position_m == 0.1)
    set_control(page, "Install tolerance (°)", 2)
    wait_for(lambda: design.state.scene.cameras.tolerance.angle_deg == 2.0)
    assert design.state.wait_idle(120)
    block = wait_for(lambda: design.state.shown().placements.extra.get("tolerance"))
    assert block["position_m"] == 0.1 and block["angle_deg"] == 2.0
    line = page.get_by_text("Installed within 0.1 m / 2°")
    wait_for(lambda: line.count() > 0)
    assert f"mean {block['installed']['mean_normalized']:.3f}" in line.first.inner_text()
    # A margin the lens cannot hold is refused with a message; the design keeps its tolerance.
    set_control(page, "Focal length (mm)", 12)
    wait_for(lambda: design.state.scene.sensor.focal_length_mm == 12.0)
    set_control(page, "Install tolerance (°)", 10)
    # Beside the slider, in the file reader's words (one validation path).
    note = page.locator("[role=alert]").filter(has_text="half field of view")
    wait_for(lambda: note.count() > 0)
    assert "Not applied" in note.first.inner_text()
    assert design.state.scene.cameras.tolerance.angle_deg == 2.0
    wait_for(lambda: float(control_input(page, "Install tolerance (°)").input_value()) == 2.0)
