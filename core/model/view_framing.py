"""Where a viewer's camera must stand so that given points fill a given part of its image.

Why: the app's control panel floats over the right of the page, so a view aimed at the floor's
centre hides the floor's right side behind it (issue 14). The app asks for a view in which the
floor plan fills the free part of the canvas instead: `frame_points` takes the points to show,
the viewing direction and the image rectangle they must fit in, and returns the camera position
and look-at point.

A pinhole camera (vertical field of view `fov_rad`, image `aspect` = width / height, up = +z)
looking along `direction` from C projects a point P to normalised image coordinates
x = (P - C) . r / ((P - C) . d) / tan_h, y likewise with the up vector; x = -1 is the image's left
edge, +1 its right. For a fixed direction, moving the camera along r or u shifts every point's
image sideways and moving it along d scales the image about its centre, so a few rounds of
"shift the points' bounding box onto the target box, then scale it to fit" settle the view.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

__all__ = ["frame_points", "project_points"]


def _axes(direction: Sequence[float]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    d = np.asarray(direction, dtype=float)
    d = d / np.linalg.norm(d)
    right = np.cross(d, [0.0, 0.0, 1.0])
    right = right / np.linalg.norm(right)
    up = np.cross(right, d)
    return d, right, up


def project_points(
    points: np.ndarray,
    position: Sequence[float],
    look_at: Sequence[float],
    fov_rad: float,
    aspect: float,
) -> np.ndarray:
    """Points (N, 3) -> normalised image coordinates (N, 2): x right, y up, both -1..1 on the
    image's edges. Points behind the camera come out as NaN."""
    c = np.asarray(position, dtype=float)
    d, right, up = _axes(np.asarray(look_at, dtype=float) - c)
    rel = np.atleast_2d(np.asarray(points, dtype=float)) - c
    depth = rel @ d
    tan_v = math.tan(fov_rad / 2.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        x = (rel @ right) / depth / (tan_v * aspect)
        y = (rel @ up) / depth / tan_v
    out = np.column_stack([x, y])
    out[depth <= 1e-9] = np.nan
    return out


def frame_points(
    points: np.ndarray,
    direction: Sequence[float],
    fov_rad: float,
    aspect: float,
    box: tuple[float, float, float, float],
    *,
    rounds: int = 12,
) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """(position, look_at) of a camera looking along `direction` that shows `points` inside
    `box` of its image.

    Args:
        points: (N, 3) world points to show (e.g. the floor plan's corners and wall tops).
        direction: the viewing direction (it need not be unit length; it must not be vertical).
        fov_rad: the vertical field of view; aspect: image width / height.
        box: (left, right, bottom, top) in normalised image coordinates (-1..1), e.g. the free
            part of the canvas left of a panel.

    Returns:
        The camera position and the point it looks at (on the line of sight through the image
        centre, at the points' mean depth).
    """
    pts = np.atleast_2d(np.asarray(points, dtype=float))
    d, right, up = _axes(direction)
    centre = pts.mean(axis=0)
    spread = float(np.linalg.norm(pts - centre, axis=1).max()) or 1.0
    tan_v = math.tan(fov_rad / 2.0)
    tan_h = tan_v * aspect
    left, rightmost, bottom, top = box
    box_w, box_h = rightmost - left, top - bottom
    box_cx, box_cy = (left + rightmost) / 2.0, (bottom + top) / 2.0
    distance = 2.0 * spread / min(tan_v, tan_h)
    camera = centre - distance * d
    for _ in range(rounds):
        rel = pts - camera
        depth = np.maximum(rel @ d, 1e-6)
        x = (rel @ right) / depth / tan_h
        y = (rel @ up) / depth / tan_v
        # Shift: move the camera sideways so the box centre of the points lands on the target
        # (at the mean depth the image shifts by offset / (depth * tan)).
        mean_depth = float(depth.mean())
        dx = ((x.min() + x.max()) / 2.0 - box_cx) * mean_depth * tan_h
        dy = ((y.min() + y.max()) / 2.0 - box_cy) * mean_depth * tan_v
        camera = camera + dx * right + dy * up
        # Scale: move along the view direction so the points' extent fits the box.
        fit = max((x.max() - x.min()) / box_w, (y.max() - y.min()) / box_h)
        camera = camera - (fit - 1.0) * mean_depth * d
    rel = pts - camera
    look_at = camera + float((rel @ d).mean()) * d
    return (
        (float(camera[0]), float(camera[1]), float(camera[2])),
        (float(look_at[0]), float(look_at[1]), float(look_at[2])),
    )
