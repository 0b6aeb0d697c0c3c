"""Draws a `Snapshot` into viser's 3D scene: floor, walls, obstacles, walks, surface, cameras.

Drawing only: every number comes from core (footprints, camera frames, prisms, scores). Nodes are
kept by name and updated in place where viser allows, and a layer is redrawn only when what it
shows has changed, so a camera drag or a slider tick sends a few small messages, not the scene.
Per camera, each part (frame, frustum, label, lock mark, footprint, credit lines) is keyed by
what it shows and sent again only when that changed: a re-optimisation that leaves a camera
where it was sends nothing for it (issue 14 measured the page's cost of every message).

Cameras are shown, not grabbed: only the camera picked in the Cameras panel gets handles, a
move control (arrows and a square on the floor plane, no rotation) and, apart from it, a larger
ring that turns it about the vertical. Everywhere else a drag orbits or pans the view and never
edits (viser's handles would take any mouse button, so a pan over a camera used to turn it).
A camera keeps its colour as long as it keeps its name (`keep_camera_ids` keeps the names).
"""

from __future__ import annotations

import html
import math
import threading
from collections.abc import Awaitable, Callable, Sequence

import numpy as np
import viser

from vantage.app.state import Snapshot
from vantage.core.exchange.palette import camera_color
from vantage.core.floorplan.visible_region import region_mesh, visible_floor_region
from vantage.core.model import (
    camera_rotation,
    prism_mesh,
    rotation_to_wxyz,
    yaw_rotation,
)
from vantage.core.model.scene import CameraPose, Scene, drawn_height

# Distinct camera colours: Okabe-Ito's colour-blind-friendly eight, then Paul Tol's "muted" set (its
# cyan and rose, too near Okabe-Ito's sky blue and pink, swapped for a brown and a sand), one
# per camera up to the 16 a design may hold (eight were cycled: cam2 and cam10 were both orange).
USER_WALK_LOW, USER_WALK_HIGH = np.array([253, 190, 60]), np.array([200, 20, 30])  # weight 0 -> max
VIDEO_WALK_LOW, VIDEO_WALK_HIGH = np.array([150, 210, 250]), np.array([20, 60, 170])
SELECTED_COLOR = (30, 200, 60)
TRACK_COLOR = (150, 60, 170)  # raw video tracks: thin purple lines, apart from both walk ramps
SURFACE_ALPHA = 150  # of 255: the floor plan stays readable under the heatmap
# By "See-through walls" (on by default): solid walls hid the walks behind them as soon as the
# view tilted (a review's finding); see-through, the walls still read as walls.
WALL_OPACITY = {True: 0.35, False: 0.85}
OBSTACLE_OPACITY = {True: 0.5, False: 0.9}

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


def legend_title(locked: int) -> str:
    """What the heatmap shows, in words: the map holds only the locked cameras fixed (the
    optimizer's others move with every edit), which the old "one more camera" did not say (a
    review saw its peak stay 0.16 with 3 cameras and with 6)."""
    if locked <= 0:
        return "Objective surface: the normalized observability of one camera placed there alone"
    cameras = "camera" if locked == 1 else "cameras"
    return (
        f"Objective surface: at most what a camera placed there adds to the {locked} locked "
        f"{cameras} (the optimised ones not counted), normalized: walks they see count for "
        "what they leave"
    )


def legend_html(peak: float = 1.0, locked: int = 0) -> str:
    """The heatmap's colour bar, as a CSS gradient over the same stops, scaled 0..peak."""
    stops = ", ".join(f"rgb({r:.0f},{g:.0f},{b:.0f})" for r, g, b in _VIRIDIS)
    return (
        '<div style="font-size:0.8em;padding:0 0.5em">'
        f"{html.escape(legend_title(locked))}"
        f'<div style="height:10px;border-radius:3px;background:linear-gradient(to right, {stops})">'
        "</div>"
        '<div style="display:flex;justify-content:space-between"><span>0</span>'
        f"<span>{tick_label(peak / 2, peak)}</span><span>{tick_label(peak, peak)}</span></div>"
        "</div>"
    )


LABEL_HEIGHT_M = 0.45  # a camera's label above it
LABEL_STEP_M = 0.4  # ... and one more step up per camera nearer than LABEL_NEAR_M before it
LABEL_NEAR_M = 2.0


def stacked_label_heights(poses: Sequence[CameraPose]) -> dict[str, float]:
    """How high above each camera its label sits: cameras crowded together (a long lens puts
    them in one corner; a review saw three labels printed over each other) stack their labels,
    in the design's order, so that each reads on its own line."""
    steps: list[int] = []
    for i, pose in enumerate(poses):
        taken = {
            steps[j]
            for j, other in enumerate(poses[:i])
            if math.dist(pose.position[:2], other.position[:2]) < LABEL_NEAR_M
        }
        steps.append(next(k for k in range(len(poses) + 1) if k not in taken))  # lowest free
    return {p.id: LABEL_HEIGHT_M + LABEL_STEP_M * k for p, k in zip(poses, steps, strict=True)}


def tick_label(value: float, peak: float) -> str:
    """A colour-bar tick with the decimals the peak needs: 0.16 has two, 0.012 three (with two
    a small peak read "0 / 0.01 / 0.01", a review's finding)."""
    if peak <= 0 or not math.isfinite(peak):
        return f"{value:.2f}"
    decimals = max(2, 1 - math.floor(math.log10(peak)))
    return f"{value:.{decimals}f}"


def walk_color(weight: float, max_weight: float, source: str) -> tuple[int, int, int]:
    t = 1.0 if max_weight <= 0 else max(0.0, min(1.0, weight / max_weight))
    low, high = (
        (VIDEO_WALK_LOW, VIDEO_WALK_HIGH) if source == "video" else (USER_WALK_LOW, USER_WALK_HIGH)
    )
    c = low * (1 - t) + high * t
    return (int(c[0]), int(c[1]), int(c[2]))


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


CameraDragHandler = Callable[[str, str, viser.TransformControlsEvent], Awaitable[None]]
"""Awaited with (camera id, "move" or "turn", the handle's event)."""

MOVE_HANDLE = "/handles/move"
TURN_HANDLE = "/handles/turn"
MOVE_HANDLE_PX = 110  # the handles keep this size on screen (viser's `fixed`), not in metres
TURN_HANDLE_PX = 190  # larger than the move arrows, so the two never overlap
LOCK_COLOR = (25, 25, 25)


class SceneView:
    """Keeps viser's scene in step with the design state.

    Args:
        server: the viser server whose (shared) scene is drawn; every client sees it.
        on_camera_drag: awaited on viser's event loop for each event of the picked camera's
            handles, with the camera id and which handle ("move", "turn"), in order: start,
            updates, end.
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
        self._see_through = True  # walls and columns let the walks behind them show
        self._floor_scene: Scene | None = None  # the scene whose floor is drawn
        self._cameras: dict[str, dict[str, object]] = {}  # per camera: its nodes' keys
        self._colors: dict[str, int] = {}  # camera id -> colour index, kept while it is shown
        self._dragging: set[str] = set()
        self._picked: str | None = None  # the camera with handles
        self._handles_key: tuple[str, tuple[float, ...], float] | None = None
        self._poses: dict[str, CameraPose] = {}  # camera id -> the pose drawn

    # --- toggles -------------------------------------------------------------------------------

    def set_surface_visible(self, visible: bool) -> None:
        with self._lock:
            self._surface_visible = visible
            handle = self._scene.get_handle_by_name("/surface")
            if handle is not None:
                handle.visible = visible

    def set_walls_see_through(self, see_through: bool) -> None:
        """Walls and columns drawn see-through (the walks and heatmap behind them show) or
        solid (the room's massing reads better)."""
        with self._lock:
            if see_through == self._see_through:
                return
            self._see_through = see_through
            if self._floor_scene is not None:
                with self._server.atomic():
                    self._draw_blockers(self._floor_scene)

    @property
    def walls_opacity(self) -> float:
        return WALL_OPACITY[self._see_through]

    def set_dragging(self, camera_id: str, dragging: bool) -> None:
        """While a camera is dragged its handles are left alone: re-posing them fights the user."""
        with self._lock:
            if dragging:
                self._dragging.add(camera_id)
            else:
                self._dragging.discard(camera_id)
                self._handles_key = None  # put the handles on the camera's final pose

    def pick(self, camera_id: str | None) -> None:
        """Give `camera_id` (None: no camera) the move and turn handles; the next `draw` puts
        them on it."""
        with self._lock:
            if camera_id == self._picked:
                return
            self._picked = camera_id
            self._handles_key = None
            self._scene.remove_by_name(MOVE_HANDLE)
            self._scene.remove_by_name(TURN_HANDLE)
            self._draw_handles()

    @property
    def picked(self) -> str | None:
        with self._lock:
            return self._picked

    def camera_color_of(self, camera_id: str) -> tuple[int, int, int]:
        """The colour a camera is drawn in (the results table uses the same)."""
        with self._lock:
            return camera_color(self._colors.get(camera_id, 0))

    # --- drawing -------------------------------------------------------------------------------

    def draw(self, snap: Snapshot) -> None:
        with self._lock, self._server.atomic():
            scene = snap.scene
            floor_key = (scene.outline(), scene.floor)
            if floor_key != self._floor_key:
                self._draw_floor(scene)
                self._floor_key = floor_key
                self._floor_scene = scene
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
        self._draw_blockers(scene)

    def _draw_blockers(self, scene: Scene) -> None:
        """The walls and obstacles, at the opacity of the "See-through walls" toggle."""
        self._scene.remove_by_name("/floor/walls")
        self._scene.remove_by_name("/floor/obstacles")
        wall_opacity = WALL_OPACITY[self._see_through]
        obstacle_opacity = OBSTACLE_OPACITY[self._see_through]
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
                opacity=wall_opacity,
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
                    opacity=obstacle_opacity,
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
        # Only the selected walk is labelled: one node, not one per walk (a hidden label is
        # still a node every page holds and lays out).
        walk = next((w for w in scene.walks if w.id == selected), None)
        if walk is not None:
            cx, cy = walk.centre
            self._scene.add_label(
                "/walks/label",
                f"{walk.id} (weight {walk.weight:g}{', video' if walk.source == 'video' else ''})",
                position=(cx, cy, 0.3),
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

    def _color_index(self, shown: list[str]) -> dict[str, int]:
        """Colour indices by camera id: a camera keeps its colour while it is shown; a new one
        takes the first colour no shown camera has."""
        self._colors = {cid: k for cid, k in self._colors.items() if cid in shown}
        for cid in shown:
            if cid not in self._colors:
                used = set(self._colors.values())
                self._colors[cid] = next(k for k in range(len(shown) + 1) if k not in used)
        return self._colors

    def _draw_cameras(self, snap: Snapshot) -> None:
        scene = snap.scene
        reports = snap.placements.cameras
        locked = {p.id for p in scene.cameras.fixed}
        centres = {w.id: (*w.centre, scene.subject.aim_height_m) for w in scene.walks}
        colors = self._color_index([r.pose.id for r in reports])
        label_heights = stacked_label_heights([r.pose for r in reports])
        floor_key = (scene.outline(), scene.floor, scene.subject, scene.cameras.mount)
        seen_ids = set()
        for report in reports:
            pose = report.pose
            cid = pose.id
            seen_ids.add(cid)
            color = camera_color(colors[cid])
            is_locked = cid in locked
            nodes = self._cameras.get(cid)
            if nodes is None:
                nodes = self._cameras[cid] = {}
            self._poses[cid] = pose
            frame_key = (pose.position, pose.yaw_deg)
            if nodes.get("frame") != frame_key:
                # The camera's frame carries its position and yaw (moved in place: its children
                # stay), the frustum the pitch.
                position = np.asarray(pose.position, dtype=np.float64)
                wxyz = rotation_to_wxyz(yaw_rotation(pose.yaw_deg))
                frame = nodes.get("frame_handle")
                if frame is None:
                    nodes["frame_handle"] = self._scene.add_frame(
                        f"/cameras/{cid}", show_axes=False, position=position, wxyz=wxyz
                    )
                else:
                    frame.position = position  # type: ignore[attr-defined]
                    frame.wxyz = wxyz  # type: ignore[attr-defined]
                nodes["frame"] = frame_key
            frustum_key = (report.sensor, pose.pitch_deg, color, is_locked)
            if nodes.get("frustum") != frustum_key:
                self._scene.add_camera_frustum(
                    f"/cameras/{cid}/frustum",
                    fov=report.sensor.vfov_rad,
                    aspect=report.sensor.aspect_ratio,
                    scale=1.2,
                    color=color,
                    thickness=5.0 if is_locked else 3.0,
                    thickness_units="screen",
                    wxyz=tuple(rotation_to_wxyz(camera_rotation(0.0, pose.pitch_deg))),
                )
                nodes["frustum"] = frustum_key
            tag = " (locked)" if is_locked else ""
            idle = " adds nothing" if report.adds_nothing else ""
            text = f"{cid}{tag}: {report.observability:.3f}{idle}"
            label_at = (0.0, 0.0, label_heights[cid])
            if nodes.get("label") != (text, label_at):
                label = nodes.get("label_handle")
                if label is None:
                    nodes["label_handle"] = self._scene.add_label(
                        f"/cameras/{cid}/label",
                        text,
                        position=label_at,
                        anchor="bottom-center",
                    )
                else:
                    label.text = text  # type: ignore[attr-defined]
                    label.position = label_at  # type: ignore[attr-defined]
                nodes["label"] = (text, label_at)
            if nodes.get("lock") != is_locked:
                # A locked camera carries a dark pin at its centre (and a thicker frustum).
                if is_locked:
                    self._scene.add_icosphere(
                        f"/cameras/{cid}/lock", radius=0.22, color=LOCK_COLOR, subdivisions=1
                    )
                else:
                    self._scene.remove_by_name(f"/cameras/{cid}/lock")
                nodes["lock"] = is_locked
            footprint_key = (pose, report.sensor, color, floor_key)
            if nodes.get("footprint") != footprint_key:
                nodes["footprint"] = footprint_key
                # What the camera sees of the floor: its footprint inside the outline, minus
                # the shadows of walls and obstacles (core.floorplan.visible_region).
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
            credits_key = (tuple(map(tuple, (tuple(p) for line in lines for p in line))), color)
            if nodes.get("credits") != credits_key:
                nodes["credits"] = credits_key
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
                self._poses.pop(cid, None)
        self._draw_handles()

    def _draw_handles(self) -> None:
        """The picked camera's move control and turn ring, at its pose (not while dragged)."""
        cid = self._picked
        pose = self._poses.get(cid) if cid is not None else None
        if cid is None or pose is None:
            if self._handles_key is not None or cid is not None:
                self._scene.remove_by_name(MOVE_HANDLE)
                self._scene.remove_by_name(TURN_HANDLE)
                self._handles_key = None
            return
        if cid in self._dragging:
            return
        key = (cid, pose.position, pose.yaw_deg)
        if key == self._handles_key:
            return
        position = np.asarray(pose.position, dtype=np.float64)
        yaw = rotation_to_wxyz(yaw_rotation(pose.yaw_deg))
        if self._handles_key is None or self._handles_key[0] != cid:
            self._add_handles(cid, position, yaw)
        else:
            move = self._scene.get_handle_by_name(MOVE_HANDLE)
            turn = self._scene.get_handle_by_name(TURN_HANDLE)
            if move is not None:
                move.position = position
            if turn is not None:
                turn.position = position
                turn.wxyz = yaw
        self._handles_key = key

    def _add_handles(
        self,
        camera_id: str,
        position: np.ndarray,
        yaw: np.ndarray,
    ) -> None:
        # Move: arrows along x and y and the square between them; no rotation, no height.
        move = self._scene.add_transform_controls(
            MOVE_HANDLE,
            scale=MOVE_HANDLE_PX,
            fixed=True,
            line_width=4.0,
            active_axes=(True, True, False),
            disable_rotations=True,
            depth_test=False,
            position=position,
        )
        # Turn: only the ring about the vertical (it needs the x and y axes active; the arrows
        # and squares are off), drawn larger than the move arrows.
        turn = self._scene.add_transform_controls(
            TURN_HANDLE,
            scale=TURN_HANDLE_PX,
            fixed=True,
            line_width=5.0,
            active_axes=(True, True, False),
            disable_axes=True,
            disable_sliders=True,
            depth_test=False,
            position=position,
            wxyz=yaw,
        )

        async def on_move(event: viser.TransformControlsEvent) -> None:
            await self._on_camera_drag(camera_id, "move", event)

        async def on_turn(event: viser.TransformControlsEvent) -> None:
            await self._on_camera_drag(camera_id, "turn", event)

        move.on_update(on_move)
        turn.on_update(on_turn)

    def camera_pose(self, camera_id: str) -> CameraPose | None:
        """The pose a camera is drawn at (a `CameraPose`), or None."""
        with self._lock:
            return self._poses.get(camera_id)
