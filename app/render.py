"""Draws a `Snapshot` into viser's 3D scene: floor, walls, obstacles, walks, surface, cameras.

Drawing only: every number comes from core (footprints, camera frames, prisms, scores). Nodes are
kept by name and updated in place where viser allows, and a layer is redrawn only when what it
shows has changed, so a camera drag or a slider tick sends a few small messages, not the scene.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Awaitable, Callable

import numpy as np
import viser

from vantage.app.state import Snapshot
from vantage.core.floorplan.visible_region import region_mesh, visible_floor_region
from vantage.core.model import (
    camera_rotation,
    prism_mesh,
    rotation_to_wxyz,
    yaw_rotation,
)
from vantage.core.model.scene import Scene, drawn_height

# Distinct, colour-blind-friendly camera colours (Okabe-Ito), cycled past eight cameras.
CAMERA_COLORS: tuple[tuple[int, int, int], ...] = (
    (0, 114, 178),
    (213, 94, 0),
    (0, 158, 115),
    (204, 121, 167),
    (230, 159, 0),
    (86, 180, 233),
    (120, 94, 240),
    (90, 90, 90),
)
USER_WALK_LOW, USER_WALK_HIGH = np.array([253, 190, 60]), np.array([200, 20, 30])  # weight 0 -> max
VIDEO_WALK_LOW, VIDEO_WALK_HIGH = np.array([150, 210, 250]), np.array([20, 60, 170])
SELECTED_COLOR = (30, 200, 60)
TRACK_COLOR = (150, 60, 170)  # raw video tracks: thin purple lines, apart from both walk ramps
SURFACE_ALPHA = 150  # of 255: the floor plan stays readable under the heatmap

# A perceptually ordered map (viridis, 9 stops); enough for a legend-backed heatmap.
_VIRIDIS = np.array(
    [
        [68, 1, 84],
        [71, 44, 122],
        [59, 81, 139],
        [44, 113, 142],
        [33, 144, 141],
        [39, 173, 129],
        [92, 200, 99],
        [170, 220, 50],
        [253, 231, 37],
    ],
    dtype=np.float64,
)


def colormap(values: np.ndarray) -> np.ndarray:
    """RGB uint8 of values in 0..1 (viridis)."""
    v = np.clip(np.nan_to_num(np.asarray(values, dtype=np.float64)), 0.0, 1.0)
    pos = v * (len(_VIRIDIS) - 1)
    lo = np.floor(pos).astype(int)
    hi = np.minimum(lo + 1, len(_VIRIDIS) - 1)
    t = (pos - lo)[..., None]
    return (_VIRIDIS[lo] * (1 - t) + _VIRIDIS[hi] * t).astype(np.uint8)


def surface_peak(surface: object | None) -> float:
    """The colour scale's top: the surface's highest value (so a weak map is still readable)."""
    if surface is None:
        return 1.0
    value, mask = np.asarray(surface.normalized), np.asarray(surface.mask)  # type: ignore[attr-defined]
    peak = float(value[mask].max()) if mask.any() else 0.0
    return peak if peak > 1e-9 else 1.0


def legend_html(peak: float = 1.0) -> str:
    """The heatmap's colour bar, as a CSS gradient over the same stops, scaled 0..peak."""
    stops = ", ".join(f"rgb({r:.0f},{g:.0f},{b:.0f})" for r, g, b in _VIRIDIS)
    return (
        '<div style="font-size:0.8em;padding:0 0.5em">'
        "Objective surface: normalized observability one more camera there would add"
        f'<div style="height:10px;border-radius:3px;background:linear-gradient(to right, {stops})">'
        "</div>"
        '<div style="display:flex;justify-content:space-between"><span>0</span>'
        f"<span>{peak / 2:.2f}</span><span>{peak:.2f}</span></div></div>"
    )


def walk_color(weight: float, max_weight: float, source: str) -> tuple[int, int, int]:
    t = 1.0 if max_weight <= 0 else max(0.0, min(1.0, weight / max_weight))
    low, high = (
        (VIDEO_WALK_LOW, VIDEO_WALK_HIGH) if source == "video" else (USER_WALK_LOW, USER_WALK_HIGH)
    )
    c = low * (1 - t) + high * t
    return (int(c[0]), int(c[1]), int(c[2]))


def camera_color(index: int) -> tuple[int, int, int]:
    return CAMERA_COLORS[index % len(CAMERA_COLORS)]


def draw_tracks(
    server: viser.ViserServer,
    tracks_xy: list[np.ndarray],
    *,
    visible: bool = True,
    name: str = "/video/tracks",
) -> None:
    """Floor tracks (each (N, 2) metres) as thin polylines just above the floor."""
    segments = [np.stack([xy[:-1], xy[1:]], axis=1) for xy in tracks_xy if len(xy) >= 2]
    if not segments:
        server.scene.remove_by_name(name)
        return
    seg = np.concatenate(segments)
    seg = np.concatenate([seg, np.full((*seg.shape[:2], 1), 0.03)], axis=2)
    server.scene.add_line_segments(
        name,
        seg.astype(np.float64),
        colors=TRACK_COLOR,
        thickness=1.5,
        thickness_units="screen",
        visible=visible,
    )


CameraDragHandler = Callable[[str, viser.TransformControlsEvent], Awaitable[None]]


class SceneView:
    """Keeps viser's scene in step with the design state.

    Args:
        server: the viser server whose (shared) scene is drawn; every client sees it.
        on_camera_drag: awaited on viser's event loop for each transform-controls event of a
            camera, with the camera id (in order: start, updates, end).
    """

    def __init__(self, server: viser.ViserServer, *, on_camera_drag: CameraDragHandler):
        self._server = server
        self._scene = server.scene
        self._on_camera_drag = on_camera_drag
        self._lock = threading.Lock()
        self._floor_key: object = None
        self._walks_key: object = None
        self._surface_obj: object = None
        self._surface_visible = True
        self._show_all_labels = False
        self._cameras: dict[str, dict[str, object]] = {}
        self._dragging: set[str] = set()

    # --- toggles -------------------------------------------------------------------------------

    def set_surface_visible(self, visible: bool) -> None:
        with self._lock:
            self._surface_visible = visible
            handle = self._scene.get_handle_by_name("/surface")
            if handle is not None:
                handle.visible = visible

    def set_dragging(self, camera_id: str, dragging: bool) -> None:
        """While a camera is dragged its controls are left alone: re-posing them fights the user."""
        with self._lock:
            if dragging:
                self._dragging.add(camera_id)
            else:
                self._dragging.discard(camera_id)

    # --- drawing -------------------------------------------------------------------------------

    def draw(self, snap: Snapshot) -> None:
        with self._lock, self._server.atomic():
            scene = snap.scene
            floor_key = (scene.outline(), scene.floor)
            if floor_key != self._floor_key:
                self._draw_floor(scene)
                self._floor_key = floor_key
            walks_key = (scene.walks, snap.selected_walk)
            if walks_key != self._walks_key:
                self._draw_walks(scene, snap.selected_walk)
                self._walks_key = walks_key
            if snap.surface is not self._surface_obj:
                self._draw_surface(snap.surface)
                self._surface_obj = snap.surface
            self._draw_cameras(snap)

    def _draw_floor(self, scene: Scene) -> None:
        outline = np.asarray(scene.outline(), dtype=np.float64)
        x0, y0 = outline.min(axis=0)
        x1, y1 = outline.max(axis=0)
        width, height = float(x1 - x0), float(y1 - y0)
        self._scene.add_grid(
            "/floor/grid",
            width=math.ceil(width) + 2.0,
            height=math.ceil(height) + 2.0,
            plane="xy",
            cell_size=1.0,
            section_size=5.0,
            position=((x0 + x1) / 2.0, (y0 + y1) / 2.0, -0.002),
        )
        closed = np.concatenate([outline, outline[:1]])
        segments = np.stack([closed[:-1], closed[1:]], axis=1)
        segments = np.concatenate([segments, np.full((len(segments), 2, 1), 0.005)], axis=2)
        self._scene.add_line_segments(
            "/floor/outline",
            segments,
            colors=(40, 40, 40),
            thickness=3.0,
            thickness_units="screen",
        )
        self._scene.remove_by_name("/floor/walls")
        self._scene.remove_by_name("/floor/obstacles")
        for i, wall in enumerate(scene.floor.walls):
            a, b = np.asarray(wall.a, dtype=float), np.asarray(wall.b, dtype=float)
            length = float(np.linalg.norm(b - a))
            if length <= 0:
                continue
            yaw = math.degrees(math.atan2(b[1] - a[1], b[0] - a[0]))
            mid = (a + b) / 2.0
            self._scene.add_box(
                f"/floor/walls/{i}",
                color=(185, 180, 170),
                dimensions=(length, 0.12, drawn_height(wall.height_m, scene)),
                position=(float(mid[0]), float(mid[1]), drawn_height(wall.height_m, scene) / 2.0),
                wxyz=tuple(rotation_to_wxyz(yaw_rotation(yaw))),
                opacity=0.85,
            )
        for i, obstacle in enumerate(scene.floor.obstacles):
            vertices, faces = prism_mesh(obstacle.polygon, drawn_height(obstacle.height_m, scene))
            if len(faces):
                self._scene.add_mesh_simple(
                    f"/floor/obstacles/{i}",
                    vertices,
                    faces,
                    color=(150, 140, 130),
                    flat_shading=True,
                    opacity=0.9,
                )

    def _draw_walks(self, scene: Scene, selected: str | None) -> None:
        self._scene.remove_by_name("/walks")
        if not scene.walks:
            return
        z = 0.05
        points = np.array([[[*w.start, z], [*w.end, z]] for w in scene.walks], dtype=np.float64)
        max_weight = max(w.weight for w in scene.walks)
        colors = np.array(
            [
                SELECTED_COLOR if w.id == selected else walk_color(w.weight, max_weight, w.source)
                for w in scene.walks
            ],
            dtype=np.uint8,
        )
        self._scene.add_arrows(
            "/walks/arrows", points, colors, shaft_radius=0.09, head_radius=0.3, head_length=0.6
        )
        for w in scene.walks:
            cx, cy = w.centre
            visible = self._show_all_labels or w.id == selected
            self._scene.add_label(
                f"/walks/labels/{w.id}",
                f"{w.id} (weight {w.weight:g}{', video' if w.source == 'video' else ''})",
                position=(cx, cy, 0.3),
                visible=visible,
                anchor="bottom-center",
            )

    def _draw_surface(self, surface: object | None) -> None:
        if surface is None:
            self._scene.remove_by_name("/surface")
            return
        value = np.asarray(surface.normalized)  # type: ignore[attr-defined]
        mask = np.asarray(surface.mask)  # type: ignore[attr-defined]
        xs, ys = np.asarray(surface.xs), np.asarray(surface.ys)  # type: ignore[attr-defined]
        peak = surface_peak(surface)
        rgba = np.zeros((*value.shape, 4), dtype=np.uint8)
        rgba[..., :3] = colormap(value / peak)
        rgba[..., 3] = np.where(mask, SURFACE_ALPHA, 0)
        cell_x = float(xs[1] - xs[0]) if len(xs) > 1 else 1.0
        cell_y = float(ys[1] - ys[0]) if len(ys) > 1 else cell_x
        # viser lays image row 0 along the node's -y edge (OpenCV convention), which is where
        # the surface's first row (smallest y) belongs: no flip.
        self._scene.add_image(
            "/surface",
            rgba,
            render_width=cell_x * len(xs),
            render_height=cell_y * len(ys),
            format="png",
            position=(float(xs.mean()), float(ys.mean()), 0.01),
            visible=self._surface_visible,
            cast_shadow=False,
            receive_shadow=False,
        )

    def _draw_cameras(self, snap: Snapshot) -> None:
        scene = snap.scene
        reports = snap.placements.cameras
        locked = {p.id for p in scene.cameras.fixed}
        centres = {w.id: (*w.centre, scene.subject.aim_height_m) for w in scene.walks}
        seen_ids = set()
        for index, report in enumerate(reports):
            pose = report.pose
            cid = pose.id
            seen_ids.add(cid)
            color = camera_color(index)
            nodes = self._cameras.get(cid)
            if nodes is None:
                nodes = self._cameras[cid] = self._add_camera_nodes(cid)
            controls: viser.TransformControlsHandle = nodes["controls"]  # type: ignore[assignment]
            if cid not in self._dragging:
                controls.position = tuple(float(v) for v in pose.position)
                controls.wxyz = tuple(rotation_to_wxyz(yaw_rotation(pose.yaw_deg)))
            nodes["pitch"] = pose.pitch_deg
            self._scene.add_camera_frustum(
                f"/cameras/{cid}/frustum",
                fov=report.sensor.vfov_rad,
                aspect=report.sensor.aspect_ratio,
                scale=1.2,
                color=color,
                thickness=3.0,
                thickness_units="screen",
                wxyz=tuple(rotation_to_wxyz(camera_rotation(0.0, pose.pitch_deg))),
            )
            tag = " (locked)" if cid in locked else ""
            self._scene.add_label(
                f"/cameras/{cid}/label",
                f"{cid}{tag}: {report.observability:.3f}",
                position=(0.0, 0.0, 0.45),
                anchor="bottom-center",
            )
            # What the camera sees of the floor: its footprint inside the outline, minus the
            # shadows of walls and obstacles (core.floorplan.visible_region).
            region = visible_floor_region(scene, pose, report.sensor)
            pts, faces = region_mesh(region, z=0.02)
            if len(faces):
                self._scene.add_mesh_simple(
                    f"/footprints/{cid}",
                    pts,
                    faces,
                    color=color,
                    opacity=0.18,
                    side="double",
                    cast_shadow=False,
                    receive_shadow=False,
                )
            else:
                self._scene.remove_by_name(f"/footprints/{cid}")
            lines = [[pose.position, centres[w]] for w in report.walk_ids if w in centres]
            if lines:
                self._scene.add_line_segments(
                    f"/credits/{cid}",
                    np.array(lines, dtype=np.float64),
                    colors=color,
                    thickness=1.0,
                    thickness_units="screen",
                )
            else:
                self._scene.remove_by_name(f"/credits/{cid}")
        for cid in list(self._cameras):
            if cid not in seen_ids:
                for name in (f"/cameras/{cid}", f"/footprints/{cid}", f"/credits/{cid}"):
                    self._scene.remove_by_name(name)
                del self._cameras[cid]

    def _add_camera_nodes(self, camera_id: str) -> dict[str, object]:
        controls = self._scene.add_transform_controls(
            f"/cameras/{camera_id}",
            scale=0.8,
            disable_sliders=True,
            depth_test=False,
        )

        async def forward(event: viser.TransformControlsEvent) -> None:
            await self._on_camera_drag(camera_id, event)

        controls.on_update(forward)
        return {"controls": controls, "pitch": 0.0}

    def camera_pitch(self, camera_id: str) -> float:
        """The pitch drawn for a camera: its frustum's tilt inside the yaw-only drag frame."""
        with self._lock:
            nodes = self._cameras.get(camera_id)
            return float(nodes["pitch"]) if nodes else 0.0  # type: ignore[arg-type]
