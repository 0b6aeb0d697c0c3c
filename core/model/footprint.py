"""Where a camera's view meets the floor: the view footprint (the paper's Fig. 13/14).

The footprint is the view frustum cut by the floor plane z = 0: the floor points inside all four
side planes of the view pyramid. A camera whose image holds the horizon would see an unbounded
region, so the footprint stops at `max_range_m` from the camera, measured horizontally.
"""

from __future__ import annotations

import math

import numpy as np

from vantage.core.model.floor_geometry import drop_repeats, signed_area
from vantage.core.model.frames import camera_rotation
from vantage.core.model.scene import CameraPose, Sensor

DEFAULT_MAX_RANGE_M = 60.0


def camera_footprint(
    pose: CameraPose,
    sensor: Sensor,
    *,
    max_range_m: float = DEFAULT_MAX_RANGE_M,
    circle_segments: int = 96,
    bounds: tuple[float, float, float, float] | None = None,
) -> np.ndarray:
    """The camera's view on the floor z = 0 as an (M, 2) convex polygon, counter-clockwise.

    The floor points a camera images are those inside all four side planes of its view pyramid:
    four half-planes on the floor. Intersected with the disc of `max_range_m` around the camera
    (an inscribed polygon) the region is bounded even when the image holds the horizon.

    Args:
        pose: the camera; `pose.sensor` overrides `sensor` when set.
        sensor: the lens giving the horizontal and vertical field of view.
        max_range_m: how far, horizontally, the footprint reaches at most.
        circle_segments: sides of the polygon standing in for the range circle.
        bounds: optional (x0, y0, x1, y1) box to clip to, e.g. the floor plan's extent.

    Returns:
        The polygon's vertices; empty (0, 2) when the camera is at or below the floor or sees
        no floor within range.
    """
    lens = pose.sensor or sensor
    centre = np.asarray(pose.position, dtype=np.float64).reshape(3)
    if centre[2] <= 0.0:
        return np.zeros((0, 2))
    rot = camera_rotation(pose.yaw_deg, pose.pitch_deg)
    tx, ty = math.tan(lens.hfov_rad / 2.0), math.tan(lens.vfov_rad / 2.0)
    # Inward normals of the pyramid's sides in the camera frame (x right, y down, z forward).
    inward = np.array([[-1.0, 0.0, tx], [1.0, 0.0, tx], [0.0, -1.0, ty], [0.0, 1.0, ty]]) @ rot.T
    angles = np.linspace(0.0, 2.0 * math.pi, max(8, int(circle_segments)), endpoint=False)
    polygon = centre[:2] + max_range_m * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    # Floor point p is inside when normal . ((p, 0) - C) >= 0, a half-plane in p.
    planes = [(normal[:2], float(normal @ centre)) for normal in inward]
    if bounds is not None:
        x0, y0, x1, y1 = (float(v) for v in bounds)
        planes += [
            (np.array([1.0, 0.0]), x0),
            (np.array([-1.0, 0.0]), -x1),
            (np.array([0.0, 1.0]), y0),
            (np.array([0.0, -1.0]), -y1),
        ]
    for normal, offset in planes:
        polygon = _clip_half_plane(polygon, normal, offset)
        if len(polygon) == 0:
            return np.zeros((0, 2))
    return drop_repeats(polygon)


def _clip_half_plane(polygon: np.ndarray, normal: np.ndarray, offset: float) -> np.ndarray:
    """Sutherland-Hodgman: the part of a convex polygon where normal . p >= offset."""
    side = polygon @ normal - offset
    out = []
    n = len(polygon)
    for i in range(n):
        j = (i + 1) % n
        if side[i] >= 0:
            out.append(polygon[i])
        if (side[i] >= 0) != (side[j] >= 0):
            t = side[i] / (side[i] - side[j])
            out.append(polygon[i] + t * (polygon[j] - polygon[i]))
    return np.array(out).reshape(-1, 2)


def footprint_area(polygon: np.ndarray) -> float:
    """Area of a footprint polygon, m^2."""
    return abs(signed_area(np.asarray(polygon, dtype=np.float64).reshape(-1, 2)))
