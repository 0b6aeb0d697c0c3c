"""Image floor plans in the 3D scene: the scene's underlay as a textured floor, an image waiting
for its scale beside the floor plan, and the two scale points picked on either.

viser's `add_image` lays the image's row 0 along the node's -y edge; a plan's top row belongs
at the far edge (image down is floor -y, `vantage.core.exchange.image_import`), so rows are
flipped before sending, and the node is turned by the underlay's rotation. Images go to the
browser at most `DISPLAY_PX` on their long side (a texture, not the scan). Each image is sent
only when it changed (the scene's floor compares without its `extra`, so the underlay's own
content is the key).
"""

from __future__ import annotations

import base64
import logging
import threading
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import viser

from vantage.app.floor_plan_session import ImagePlane
from vantage.core.model import rotation_to_wxyz, yaw_rotation

log = logging.getLogger(__name__)

UNDERLAY_NODE = "/floor_plan/underlay"
PENDING_NODE = "/floor_plan/pending"
PENDING_LABEL_NODE = "/floor_plan/pending_label"
POINTS_NODE = "/floor_plan/scale_points"
DISPLAY_PX = 2048
UNDERLAY_Z = 0.001  # above the grid (-2 mm), below the outline (5 mm) and the heatmap (1 cm)
POINT_COLOR = (255, 40, 160)


def decode_image(content: bytes) -> np.ndarray | None:
    """RGB pixels of PNG/JPG bytes, at most `DISPLAY_PX` on the long side (None: unreadable)."""
    import cv2

    image = cv2.imdecode(np.frombuffer(content, dtype=np.uint8), cv2.IMREAD_COLOR)
    if image is None:
        return None
    h, w = image.shape[:2]
    scale = DISPLAY_PX / max(h, w)
    if scale < 1.0:
        size = (max(1, round(w * scale)), max(1, round(h * scale)))
        image = cv2.resize(image, size, interpolation=cv2.INTER_AREA)
    return np.ascontiguousarray(image[..., ::-1])


def underlay_bytes(underlay: Mapping[str, Any]) -> bytes | None:
    """The underlay's image: embedded (`data`) or linked (`image`, an absolute path or one the
    server can open as it is); None when it cannot be had."""
    data = underlay.get("data")
    if isinstance(data, str):
        try:
            return base64.b64decode(data)
        except ValueError:
            return None
    path = underlay.get("image")
    if isinstance(path, str):
        try:
            return Path(path).read_bytes()
        except OSError:
            log.info("underlay image %s not found from the server's folder", path)
    return None


class UnderlayView:
    """Draws image plans (thread-safe)."""

    def __init__(self, server: viser.ViserServer) -> None:
        self._server = server
        self._scene = server.scene
        self._lock = threading.Lock()
        self._keys: dict[str, object] = {}

    def show_underlay(self, underlay: object) -> None:
        """The scene's `floor.underlay` (or None: nothing) as a textured floor."""
        key: object = None
        if isinstance(underlay, dict):
            key = (underlay.get("data"), underlay.get("image"), repr(_placement(underlay)))
        with self._lock:
            if self._keys.get(UNDERLAY_NODE) == key:
                return
            self._keys[UNDERLAY_NODE] = key
            if not isinstance(underlay, dict):
                self._scene.remove_by_name(UNDERLAY_NODE)
                return
            content = underlay_bytes(underlay)
            try:
                plane = ImagePlane.of_underlay(underlay)
            except (KeyError, TypeError, ValueError):
                plane = None
            if content is None or plane is None:
                self._scene.remove_by_name(UNDERLAY_NODE)
                return
            self._draw(UNDERLAY_NODE, content, plane)

    def show_pending(
        self, name: str | None, content: bytes | None, plane: ImagePlane | None
    ) -> None:
        """An image waiting for its scale (None: none), drawn where `plane` says."""
        # bytes cache their hash: a 50 MB image is hashed once, not on every refresh
        key = None if content is None or plane is None else (name, hash(content), plane)
        with self._lock:
            if self._keys.get(PENDING_NODE) == key:
                return
            self._keys[PENDING_NODE] = key
            if content is None or plane is None:
                self._scene.remove_by_name(PENDING_NODE)
                self._scene.remove_by_name(PENDING_LABEL_NODE)
                return
            self._draw(PENDING_NODE, content, plane)
            x, y = plane.point(plane.size_px[0] / 2.0, 0.0)
            self._scene.add_label(
                PENDING_LABEL_NODE,
                f"{name}: no scale yet",
                position=(x, y, 0.3),
                anchor="bottom-center",
            )

    def show_points(self, plane: ImagePlane | None, pixels: Sequence[tuple[float, float]]) -> None:
        """Mark the scale points (pixels of `plane`'s image) with their numbers."""
        key = None if plane is None or not pixels else (plane, tuple(pixels))
        with self._lock:
            if self._keys.get(POINTS_NODE) == key:
                return
            self._keys[POINTS_NODE] = key
            self._scene.remove_by_name(POINTS_NODE)
            if plane is None or not pixels:
                return
            size = max(8.0 * plane.m_per_px, 0.15)
            xyz = np.array([(*plane.point(u, v), 0.02) for u, v in pixels], dtype=np.float64)
            self._scene.add_point_cloud(
                f"{POINTS_NODE}/points",
                xyz,
                POINT_COLOR,
                point_size=size,
                point_shape="circle",
                precision="float32",
            )
            for i, (x, y, _) in enumerate(xyz):
                self._scene.add_label(
                    f"{POINTS_NODE}/label{i + 1}",
                    str(i + 1),
                    position=(float(x), float(y), 0.1),
                    anchor="bottom-center",
                )

    def _draw(self, node: str, content: bytes, plane: ImagePlane) -> None:
        image = decode_image(content)
        if image is None:
            self._scene.remove_by_name(node)
            return
        w_m, h_m = plane.size_m
        cx, cy = plane.centre
        self._scene.add_image(
            node,
            np.ascontiguousarray(image[::-1]),  # see the module docstring
            render_width=w_m,
            render_height=h_m,
            format="jpeg",
            jpeg_quality=85,
            position=(cx, cy, UNDERLAY_Z),
            wxyz=tuple(rotation_to_wxyz(yaw_rotation(plane.rotation_deg))),
            cast_shadow=False,
            receive_shadow=False,
        )


def _placement(underlay: Mapping[str, Any]) -> tuple[object, ...]:
    return (
        underlay.get("size_px"),
        underlay.get("origin"),
        underlay.get("m_per_px"),
        underlay.get("rotation_deg"),
    )


__all__ = ["UnderlayView", "decode_image", "underlay_bytes"]
