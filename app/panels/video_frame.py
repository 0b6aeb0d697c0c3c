"""The uploaded video's first frame in the 3D scene, and the calibration points marked on it.

The frame lies flat on the floor beside the floor plan (`FramePlane`): a click on it is a pick
ray that meets the image's plane at a known place, so it gives the pixel without any
browser-side code. Each part is drawn again only when what it shows has changed.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import viser

from vantage.app.video_session import Correspondence, FramePlane, VideoInfo
from vantage.core.model import floor_point
from vantage.core.model.scene import Scene

FRAME_DISPLAY_WIDTH = 1280  # the first frame is sent to browsers at most this wide
FRAME_POINT_COLOR = (255, 40, 160)
PENDING_POINT_COLOR = (255, 220, 0)

FRAME_NODE = "/video/frame"
POINTS_NODE = "/video/frame_points"
LABELS_NODE = "/video/frame_labels"
PENDING_NODE = "/video/pending"

PointsKey = tuple[tuple[Correspondence, ...], tuple[float, float] | None, FramePlane | None, bool]


class FrameView:
    """What the scene shows of the video: its first frame, the points, the pixel last clicked.

    Not thread-safe by itself: the panel draws under its own lock.
    """

    def __init__(self, scene_api: viser.SceneApi) -> None:
        self._scene = scene_api
        self.video: VideoInfo | None = None  # whose first frame is drawn
        self.plane: FramePlane | None = None  # where it lies (None: no frame)
        self.pending: tuple[float, float] | None = None  # clicked pixel, not a point yet
        self._points_key: PointsKey | None = None

    def show_video(self, info: VideoInfo | None, scene: Scene, *, visible: bool) -> None:
        """Draw `info`'s first frame beside `scene`'s floor plan, unless it is drawn already."""
        if info is self.video:
            return
        self.video = info
        self.pending = None
        self._scene.remove_by_name(FRAME_NODE)
        if info is None:
            self.plane = None
            return
        self.plane = FramePlane.beside(scene, (info.width, info.height))
        self._draw_frame(info, self.plane, visible=visible)

    def show_points(self, points: tuple[Correspondence, ...], *, visible: bool) -> None:
        """Mark the calibration points and the pending pixel, unless they are marked already."""
        key: PointsKey = (points, self.pending, self.plane, visible)
        if key == self._points_key:
            return
        self._points_key = key
        self._draw_points(points, visible=visible)

    def set_visible(self, visible: bool) -> None:
        """Show or hide the frame (its points follow at the next `show_points`)."""
        handle = self._scene.get_handle_by_name(FRAME_NODE)
        if handle is not None:
            handle.visible = visible
        self._points_key = None  # redrawn with the new visibility

    def pixel_at(
        self, ray_origin: Sequence[float], ray_direction: Sequence[float]
    ) -> tuple[float, float] | None:
        """The pixel of the frame a pick ray meets, or None (no frame, or off the image)."""
        if self.plane is None:
            return None
        hit = floor_point(ray_origin, ray_direction)
        return self.plane.pixel(*hit) if hit is not None else None

    def _draw_frame(self, info: VideoInfo, plane: FramePlane, *, visible: bool) -> None:
        rgb = info.first_frame[..., ::-1]
        step = max(1, math.ceil(info.width / FRAME_DISPLAY_WIDTH))
        # Rows flipped: viser lays image row 0 along the node's -y edge; the photo's top row
        # belongs at +y to read upright from the default view (see FramePlane).
        image = np.ascontiguousarray(rgb[::-step, ::step])
        w_m, h_m = plane.size_m
        self._scene.add_image(
            FRAME_NODE,
            image,
            render_width=w_m,
            render_height=h_m,
            format="jpeg",
            jpeg_quality=85,
            position=plane.centre,
            visible=visible,
            cast_shadow=False,
            receive_shadow=False,
        )

    def _draw_points(self, points: Sequence[Correspondence], *, visible: bool) -> None:
        scene, plane = self._scene, self.plane
        scene.remove_by_name(LABELS_NODE)
        scene.remove_by_name(POINTS_NODE)
        scene.remove_by_name(PENDING_NODE)
        if plane is None:
            return
        size = max(6.0 * plane.metres_per_px, 0.08)
        if points:
            xyz = np.array([plane.point(*p.image, lift=0.01) for p in points], dtype=np.float64)
            scene.add_point_cloud(
                POINTS_NODE,
                xyz,
                FRAME_POINT_COLOR,
                point_size=size,
                point_shape="circle",
                precision="float32",
                visible=visible,
            )
            for i, p in enumerate(points):
                scene.add_label(
                    f"{LABELS_NODE}/{i + 1}",
                    f"{i + 1}: ({p.floor[0]:g}, {p.floor[1]:g})",
                    position=plane.point(*p.image, lift=0.05),
                    anchor="bottom-center",
                    visible=visible,
                )
        if self.pending is not None:
            scene.add_point_cloud(
                PENDING_NODE,
                np.array([plane.point(*self.pending, lift=0.012)], dtype=np.float64),
                PENDING_POINT_COLOR,
                point_size=size,
                point_shape="diamond",
                precision="float32",
                visible=visible,
            )


__all__ = ["FrameView"]
