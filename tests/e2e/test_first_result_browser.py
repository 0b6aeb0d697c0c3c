"""A fresh server in a real browser: the design is on screen before its first result.

With no camera on screen the first result is a global search: seconds on a warm server, minutes
while the kernels compile. Until it came, the page showed an empty 3D view.
"""

from __future__ import annotations

import threading

import cv2
import numpy as np
import pytest
from test_app_cold_start import _blocking_engine

from e2e.conftest import VIEWPORT, small_scene
from e2e.helpers import SUMMARY, wait_for
from vantage.app.server import VantageApp

pytestmark = pytest.mark.browser


def _drawn_share(png: bytes) -> float:
    """Share of the canvas's pixels that differ from its most common colour (the background)."""
    img = cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_COLOR).reshape(-1, 3)
    colours, counts = np.unique(img // 8, axis=0, return_counts=True)
    background = colours[np.argmax(counts)].astype(int)
    return float(np.mean(np.abs(img // 8 - background).max(axis=1) > 1))


def test_floor_and_walks_show_while_the_first_result_is_pending(browser):
    release = threading.Event()
    app = VantageApp(small_scene(), port=0, env_map=False,
                     engine=_blocking_engine(release), cold_start=True)  # fmt: skip
    page = browser.new_page(viewport=VIEWPORT)
    try:
        page.goto(app.url)
        canvas = page.locator("canvas").first
        canvas.wait_for(timeout=60_000)
        waiting = page.get_by_text("optimising: the first result is on its way")
        waiting.first.wait_for(timeout=60_000)
        # The floor plan, its walls and walks in the small framed view: measured 0.018 of the
        # canvas; without drawing the design first the canvas stays one colour (measured 0.0).
        # Only the 3D view's own pixels: the panel and the toasts float over the canvas.
        page.add_style_tag(
            content="* { visibility: hidden !important } canvas { visibility: visible !important }"
        )
        shares: list[float] = []
        wait_for(lambda: shares.append(_drawn_share(canvas.screenshot())) or shares[-1] > 0.005)
        print(f"drawn share of the canvas before the first result: {shares[-1]:.3f}")
        assert app.state.busy  # still no result: what is drawn is the design itself
        release.set()
        wait_for(lambda: page.get_by_text(SUMMARY).count() > 0 and waiting.count() == 0)
    finally:
        release.set()
        page.close()
        app.stop()
