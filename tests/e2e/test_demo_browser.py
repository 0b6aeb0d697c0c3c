"""The bundled demo in a real browser: it renders, every control is there, screenshots."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

from e2e.helpers import ARTIFACTS, SUMMARY, camera_labels, settled_screenshot, summary, wait_for
from vantage.core.io.demo import demo_scene

pytestmark = pytest.mark.browser

SCENE = demo_scene
DOCS_SCREENSHOT = Path(__file__).resolve().parents[2] / "docs" / "screenshot.png"


def test_page_renders_the_demo(open_page, design):
    page, _ = open_page()
    box = page.locator("canvas").first.bounding_box()
    assert box["width"] > 300 and box["height"] > 200
    assert SUMMARY.search(summary(page))
    n = len(design.state.shown().placements.cameras)
    wait_for(lambda: len(camera_labels(page)) == n)
    # Every documented control is on the page under its exact label.
    for label in (
        "Focal length (mm)",
        "Sensor",
        "Sensor diagonal (mm)",
        "Aspect ratio",
        "Resolution",
        "Cameras",
        "Mount height (m)",
        "Objective",
        "Live",
    ):
        assert page.locator(f"xpath=//label[normalize-space()='{label}']").count() == 1, label
    for button in (
        "Optimize",
        "Add walk",
        "Delete walk",
        "Clear walks",
        "Download placements",
        "Download scene",
        "Open scene",
    ):
        assert page.get_by_role("button", name=button).count() == 1, button
    settled_screenshot(page, ARTIFACTS / "demo.png")


def test_docs_screenshot(open_page, design):
    page, _ = open_page({"width": 1280, "height": 720})
    n = len(design.state.shown().placements.cameras)
    wait_for(lambda: len(camera_labels(page)) == n)
    close = page.locator(
        "button.mantine-Notification-closeButton, .mantine-Notification-root button"
    )
    for i in range(close.count()):
        close.nth(i).click()
    out = ARTIFACTS / "demo-1280.png"
    settled_screenshot(page, out, timeout=60.0)
    assert out.stat().st_size > 10_000  # a rendered page, not an empty canvas
    # The README's picture is refreshed on request only: a test run leaves the tree clean.
    if os.environ.get("VANTAGE_UPDATE_SCREENSHOT") == "1":
        DOCS_SCREENSHOT.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(out, DOCS_SCREENSHOT)
