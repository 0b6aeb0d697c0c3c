"""An upright person seen through the floor calibration: where the feet are, how far a head row
bounds them, and which image rows of a blob belong to the body.

Why (issue 18): a blob's lowest pixel is a poor foot point. Grey or beige trousers are labelled
"shadow" by the background model, a cast shadow on the floor makes the blob reach beyond the feet,
and a lifted foot makes the lowest row jump. The body is upright, so the calibration says where it
can be: its image is a column band around the image of a vertical line, its height at a foot point
is known, and its feet are the bottom of a narrow upright cylinder. The functions here are small
geometric pieces used by `detection.PersonDetector`.
"""

from __future__ import annotations

import numpy as np

from .calibration import Calibration, PinholeCamera

__all__ = ["foot_under_body", "foot_row_below_head", "run_bottom"]


def foot_under_body(
    calibration: Calibration,
    lowest_px: np.ndarray,
    radius_m: float,
    nadir: np.ndarray | None = None,
) -> np.ndarray:
    """Floor points under the body axis of upright cylinders whose image bottoms are `lowest_px`.

    The lowest image point of a floor circle of radius r touches the floor line of its image row
    (rows are level sets of v), so the centre F is r from that line, on the camera's far side. The
    pixel is in the body axis's column, and the image of a vertical line through F is, on the
    floor, the line from the camera's nadir through F: so F lies on that radial line, r / cos(a)
    beyond the pixel's floor point, a = the angle between the radial line and the row line's
    normal (0 on the principal axis, up to about half the field of view at the image's sides).
    Without a nadir (camera unknown): r along the normal.

    Args:
        lowest_px: (N, 2) full-resolution pixels on the lowest row, in the body axis's column.
        radius_m: the feet's radius (0: the lowest point itself, a box's bottom-centre).
        nadir: the camera's floor point (x, y), or None.
    """
    uv = np.atleast_2d(np.asarray(lowest_px, dtype=float))
    if radius_m == 0.0:
        return calibration.image_to_floor(uv)
    # The pixels and their right and lower neighbours in one call (row by row, as three calls).
    n_pts = len(uv)
    three = calibration.image_to_floor(np.concatenate([uv, uv + [1.0, 0.0], uv + [0.0, 1.0]]))
    p = three[:n_pts]
    along = three[n_pts : 2 * n_pts] - p  # the image row on the floor
    down = three[2 * n_pts :] - p  # towards the camera
    n = np.column_stack([along[:, 1], -along[:, 0]])
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)
    n *= -np.sign(np.sum(n * down, axis=1, keepdims=True))  # away from the camera
    if nadir is None:
        return p + radius_m * n
    radial = p - np.asarray(nadir, dtype=float)[None, :2]
    radial /= np.maximum(np.linalg.norm(radial, axis=1, keepdims=True), 1e-12)
    cos_a = np.clip(np.sum(radial * n, axis=1, keepdims=True), 0.5, 1.0)  # |a| <= 60 deg
    return p + radius_m / cos_a * radial


def foot_row_below_head(camera: PinholeCamera, head_px: np.ndarray, height_m: float) -> np.ndarray:
    """Image row (full-res) of the feet of a `height_m` person whose head top is at `head_px`.

    Why: a blob's top is the head (a cast shadow lies on the floor, below the head in the image),
    so the tallest plausible person bounds how far below it the feet can be; a shadow cast towards
    the camera adds floor beyond that bound. +inf where no such person exists (camera below the
    head height, or the pixel's ray does not descend).
    """
    uv = np.atleast_2d(np.asarray(head_px, dtype=float))
    rays = np.column_stack([uv, np.ones(len(uv))]) @ np.linalg.inv(camera.K).T @ camera.R
    c = camera.centre
    out = np.full(len(uv), np.inf)
    ok = (rays[:, 2] < -1e-9) & (c[2] > height_m)
    if not ok.any():
        return out
    s = (height_m - c[2]) / rays[ok, 2]
    xy = c[:2] + s[:, None] * rays[ok, :2]
    out[ok] = camera.project(np.column_stack([xy, np.zeros(len(xy))]))[:, 1]
    return out


def run_bottom(rows_ok: np.ndarray, start: int, max_gap: int = 2) -> int | None:
    """Last row of the run of `rows_ok` that begins at the first True row >= `start`.

    Gaps of up to `max_gap` rows are bridged (a closing that missed a row, the knee of a grey
    leg); a longer gap ends the body (what lies below is floor: a shadow or another blob).
    """
    ok = np.asarray(rows_ok)
    s = max(int(start), 0)
    idx = ok[s:].nonzero()[0]  # (methods, not np.flatnonzero / np.diff: called per person)
    if idx.size == 0:
        return None
    breaks = (idx[1:] - idx[:-1] > max_gap + 1).nonzero()[0]
    return int(idx[breaks[0]] if breaks.size else idx[-1]) + s
