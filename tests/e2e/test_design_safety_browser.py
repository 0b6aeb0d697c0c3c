"""Issue 14, data safety, in a real browser: a value the file reader refuses is refused beside
its control and never saved; one set of ranges; Clear walks asks and Ctrl+Z undoes; an upload
shows only its outcome."""

from __future__ import annotations

import json
import re

import pytest

from e2e.helpers import click_button, control_input, set_control, summary, wait_for
from vantage.core.io import load_scene
from vantage.core.model import limits

pytestmark = pytest.mark.browser


def _note(page, text: str):
    return page.locator("[role=alert]").filter(has_text=text)


def _slider_max(page, label: str) -> float:
    thumb = page.locator(
        f"xpath=//label[normalize-space()='{label}']"
        "/ancestor::div[contains(@class,'mantine-Flex-root')][1]//*[@role='slider']"
    ).first
    return float(thumb.get_attribute("aria-valuemax"))


def test_focal_length_zero_is_refused_beside_the_box_and_never_saved(open_page, design):
    page, _ = open_page()
    set_control(page, "Focal length (mm)", 5)  # an edit, so that there is a save file
    wait_for(lambda: design.state.scene.sensor.focal_length_mm == 5.0)
    before = 5.0
    set_control(page, "Focal length (mm)", 0)
    wait_for(lambda: _note(page, "from 1 to 50 mm, got 0").count() > 0)
    # The box shows the design's value again, the design and the save file keep it.
    wait_for(lambda: float(control_input(page, "Focal length (mm)").input_value()) == before)
    assert design.state.scene.sensor.focal_length_mm == before
    assert load_scene(design.state._save_path).sensor.focal_length_mm == before
    assert design.state.wait_idle(120)
    assert design.state.shown().error is None  # the optimizer never saw it
    assert "Could not optimise" not in page.content()
    # A good value afterwards clears the note.
    set_control(page, "Focal length (mm)", 6)
    wait_for(lambda: design.state.scene.sensor.focal_length_mm == 6.0)
    wait_for(lambda: _note(page, "from 1 to 50 mm").count() == 0)


def test_a_refused_sensor_diagonal_does_not_stay_in_the_box(open_page, design):
    page, _ = open_page()
    before = design.state.scene.sensor.sensor_diagonal_mm
    set_control(page, "Sensor diagonal (mm)", 0.5)
    wait_for(lambda: _note(page, "got 0.5").count() > 0)
    wait_for(lambda: float(control_input(page, "Sensor diagonal (mm)").input_value()) == before)
    assert design.state.scene.sensor.sensor_diagonal_mm == before
    # The result of the design as it was does not clear it (the refusal is still news) ...
    assert design.state.wait_idle(120)
    assert _note(page, "got 0.5").count() > 0
    # ... the next edit the design takes, from any control, does.
    focal = design.state.scene.sensor.focal_length_mm
    set_control(page, "Focal length (mm)", focal + 1)
    wait_for(lambda: design.state.scene.sensor.focal_length_mm == focal + 1)
    wait_for(lambda: _note(page, "got 0.5").count() == 0)


def test_the_controls_take_the_file_readers_ranges(open_page, design):
    page, _ = open_page()
    assert _slider_max(page, "Cameras") == limits.CAMERA_COUNT.high
    assert _slider_max(page, "Mount height (m)") == limits.MOUNT_HEIGHT_M.high
    assert _slider_max(page, "Focal length (mm)") == limits.FOCAL_LENGTH_MM.high
    # 15 m is a mount height a file may hold: the app takes it too (it used to stop at 10).
    set_control(page, "Mount height (m)", 15)
    wait_for(lambda: design.state.scene.cameras.mount_height_m == 15.0)
    # Past the range, refused beside the slider; the design keeps 15.
    set_control(page, "Mount height (m)", 25)
    wait_for(lambda: _note(page, "from 0.1 to 20 m, got 25").count() > 0)
    assert design.state.scene.cameras.mount_height_m == 15.0
    # 12 cameras is a design (the CLI and files allow up to 16): it stays 12, result and all.
    set_control(page, "Cameras", 12)
    wait_for(lambda: design.state.scene.cameras.count == 12)
    assert design.state.wait_idle(300)
    wait_for(lambda: "12 cameras" in summary(page) + page.inner_text("body"), timeout=60)
    assert len(design.state.shown().placements.cameras) == 12
    assert control_input(page, "Cameras").input_value() == "12"


def test_clear_walks_asks_first_and_undo_brings_them_back(open_page, design):
    page, _ = open_page()
    walks = design.state.scene.walks
    assert walks
    click_button(page, "Clear walks")
    page.get_by_text("Clear all walks?").first.wait_for(timeout=20_000)
    page.get_by_role("button", name="Keep the walks").click()
    wait_for(lambda: page.get_by_text("Clear all walks?").count() == 0)
    assert design.state.scene.walks == walks
    click_button(page, "Clear walks")
    page.get_by_role("button", name="Remove all walks").click()
    wait_for(lambda: design.state.scene.walks == ())
    # Keys go to the page, not to a text box (a box keeps Ctrl+Z for its own text).
    page.evaluate("() => document.activeElement && document.activeElement.blur()")
    # The shortcut presses the Undo button, which is enabled once the edit has reached the page.
    wait_for(lambda: page.get_by_role("button", name="Undo").first.is_enabled())
    page.keyboard.press("Control+z")
    wait_for(lambda: design.state.scene.walks == walks)
    # The shortcut presses the Redo button, which is enabled once the undo has reached the page.
    wait_for(lambda: page.get_by_role("button", name="Redo").first.is_enabled())
    page.keyboard.press("Control+Shift+z")
    wait_for(lambda: design.state.scene.walks == ())
    click_button(page, "Undo")
    wait_for(lambda: design.state.scene.walks == walks)
    assert design.state.wait_idle(120)


def test_a_refused_upload_shows_only_its_outcome(open_page, design):
    page, _ = open_page()
    bad = {"format": "vantage-scene", "version": 1, "sensor": {"focal_length_mm": 0}, "paths": []}
    page.locator("input[type=file]").first.set_input_files(
        files=[
            {
                "name": "zero.json",
                "mimeType": "application/json",
                "buffer": json.dumps(bad).encode(),
            }
        ]
    )
    page.get_by_text("Scene not opened").first.wait_for(timeout=30_000)
    assert page.get_by_text(re.compile(r"zero\.json: sensor\.focal_length_mm")).count() >= 1
    # The page's own green "File uploaded successfully" does not stand beside the red outcome.
    wait_for(lambda: page.get_by_text("File uploaded successfully").count() == 0, timeout=20)
