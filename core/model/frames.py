"""Camera frames: the rotation of a camera from its yaw and pitch, and quaternions for the viewer.

Frames follow DESIGN.md section 2 (world right-handed, z up, yaw counter-clockwise from +x, pitch
the optical axis' elevation, no roll). The renderer needs a camera's orientation as an OpenCV frame
(+x image right, +y image down, +z forward), which is what `camera_rotation` returns.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from vantage.core.model.observability import camera_axes


def camera_rotation(yaw_deg: float, pitch_deg: float) -> np.ndarray:
    """World-from-camera rotation of the OpenCV camera frame: columns are right, down, forward.

    Note that `camera_rotation(yaw, pitch) == yaw_rotation(yaw) @ camera_rotation(0, pitch)`.
    """
    axis, right, up = camera_axes(
        np.array([math.radians(yaw_deg)]), np.array([math.radians(pitch_deg)])
    )
    return np.stack([right[0], -up[0], axis[0]], axis=1)


def yaw_rotation(yaw_deg: float) -> np.ndarray:
    """Rotation about +z by `yaw_deg` (the frame a camera's drag handle turns in)."""
    c, s = math.cos(math.radians(yaw_deg)), math.sin(math.radians(yaw_deg))
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def yaw_pitch_from_rotation(rotation: np.ndarray) -> tuple[float, float]:
    """(yaw_deg, pitch_deg) of an OpenCV camera rotation; roll is dropped (cameras have none)."""
    forward = np.asarray(rotation, dtype=np.float64)[:, 2]
    forward = forward / max(float(np.linalg.norm(forward)), 1e-300)
    pitch = math.degrees(math.asin(max(-1.0, min(1.0, float(forward[2])))))
    # Straight up or down the yaw is undefined by the axis; the image-right vector still fixes it.
    if math.hypot(forward[0], forward[1]) < 1e-9:
        right = np.asarray(rotation, dtype=np.float64)[:, 0]
        return math.degrees(math.atan2(right[0], -right[1])), pitch
    return math.degrees(math.atan2(forward[1], forward[0])), pitch


def rotation_to_wxyz(rotation: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a rotation matrix (Shepperd's method, stable everywhere)."""
    m = np.asarray(rotation, dtype=np.float64)
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    if trace > 0:
        s = 2.0 * math.sqrt(trace + 1.0)
        q = [0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s]
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = [(m[2, 1] - m[1, 2]) / s, 0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s]
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = [(m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s]
    else:
        s = 2.0 * math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = [(m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s]
    quat = np.array(q)
    quat /= np.linalg.norm(quat)
    return quat if quat[0] >= 0 else -quat


def wxyz_to_rotation(wxyz: Sequence[float] | np.ndarray) -> np.ndarray:
    """Rotation matrix of a (w, x, y, z) quaternion (normalised first)."""
    w, x, y, z = np.asarray(wxyz, dtype=np.float64) / max(float(np.linalg.norm(wxyz)), 1e-300)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )
