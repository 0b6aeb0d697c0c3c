"""The default view frames the floor plan in the canvas left of the control panel (issue 14: it
hid the floor's right side behind the panel)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vantage.app.server import PANEL_PX, VantageApp
from vantage.core.io.demo import demo_scene
from vantage.core.model.scene import drawn_height
from vantage.core.model.view_framing import frame_points, project_points


@pytest.mark.parametrize("box", [(-1.0, 1.0, -1.0, 1.0), (-0.95, 0.2, -0.9, 0.85)])
@pytest.mark.parametrize("aspect", [16 / 9, 1.0, 0.6])
def test_the_points_fill_the_box(box, aspect):
    rng = np.random.default_rng(3)
    points = rng.uniform([0, 0, 0], [36, 22, 4], size=(40, 3))
    direction = (0.2, math.cos(0.7), -math.sin(0.7))
    position, look_at = frame_points(points, direction, math.radians(60), aspect, box)
    xy = project_points(points, position, look_at, math.radians(60), aspect)
    left, right, bottom, top = box
    assert np.all(np.isfinite(xy))
    assert xy[:, 0].min() >= left - 1e-3 and xy[:, 0].max() <= right + 1e-3
    assert xy[:, 1].min() >= bottom - 1e-3 and xy[:, 1].max() <= top + 1e-3
    # ... and fill it along one side (not a speck in the middle).
    fill = max((xy[:, 0].max() - xy[:, 0].min()) / (right - left),
               (xy[:, 1].max() - xy[:, 1].min()) / (top - bottom))  # fmt: skip
    assert fill == pytest.approx(1.0, abs=0.02)


@pytest.mark.parametrize("size", [(1400, 900), (1000, 700), (1920, 1080)])
def test_the_default_view_keeps_the_floor_left_of_the_panel(size):
    scene = demo_scene()
    width, height = size
    fov = math.radians(75.0)
    position, look_at = VantageApp.framed_view(scene, fov, width, height)
    outline = np.asarray(scene.outline())
    top = drawn_height(None, scene)
    corners = np.array([(x, y, z) for x, y in outline for z in (0.0, top)])
    xy = project_points(corners, position, look_at, fov, width / height)
    px = (xy[:, 0] + 1.0) / 2.0 * width
    py = (1.0 - xy[:, 1]) / 2.0 * height
    assert px.min() >= 0.0 and py.min() >= 0.0 and py.max() <= height
    assert px.max() <= width - PANEL_PX  # nothing under the control panel
