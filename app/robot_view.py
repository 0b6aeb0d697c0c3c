"""The robot in the 3D scene: its body where it reports to be, the camera's frustum there, a
label with the observability the camera gives from that pose, and a line to the planned camera.

Drawing only, from a `RobotView` (`vantage.app.robot_session`): every number comes from the
session (poses in the scene frame, scores from `vantage.core.objective.evaluate`) or from core
(camera frames, the visible floor region). The scene nodes are viser's server-wide ones, so every
browser sees the same robot. The frustum is built as the planned cameras' are (`render`): a
yaw-only frame with the pitch inside it, so the two read alike side by side.
"""

from __future__ import annotations

import threading
import time

import numpy as np
import viser

from vantage.app.render import LABEL_HEIGHT_M, LABEL_STEP_M
from vantage.app.robot_session import RobotView
from vantage.core.floorplan.visible_region import region_mesh, visible_floor_region
from vantage.core.model import camera_rotation, rotation_to_wxyz, yaw_rotation
from vantage.core.model.scene import Scene
from vantage.core.robot import GoalStatus

ROBOT_NODE = "/robot"
BASE_NODE = "/robot/base"
MAST_NODE = "/robot/mast"
CAMERA_NODE = "/robot/camera"
FRUSTUM_NODE = "/robot/camera/frustum"
LABEL_NODE = "/robot/camera/label"
TO_PLAN_NODE = "/robot/to_plan"
FOOTPRINT_NODE = "/robot/footprint"

ROBOT_COLOR = (60, 60, 70)
ROBOT_CAMERA_COLOR = (200, 0, 130)  # apart from the planned cameras' Okabe-Ito colours
BASE_SIZE_M = (0.5, 0.4, 0.25)  # length, width, height: a small indoor platform
FOOTPRINT_INTERVAL_S = 0.25  # the visible floor region is recomputed at most this often


# Goals that ended without the robot's word on where it stopped.
LOST_STATUSES = frozenset({GoalStatus.FAILED, GoalStatus.TIMED_OUT})


def robot_label(view: RobotView) -> str:
    """The label over the robot's camera: "cam2 (robot): 0.412" (… while not yet scored; "robot,
    localised" once the localiser's final fix is drawn)."""
    value = "…" if view.observability is None else f"{view.observability:.3f}"
    where = "robot, localised" if view.localized else "robot"
    if view.status in LOST_STATUSES and not view.localized:
        where = "robot, last reported"  # the link or the goal failed: it may be elsewhere now
    return f"{view.camera_id} ({where}): {value}"


class RobotSceneView:
    """Keeps the robot's nodes in step with the session's view (thread-safe)."""

    def __init__(self, server: viser.ViserServer) -> None:
        self._server = server
        self._scene = server.scene
        self._lock = threading.Lock()
        self._drawn = False
        self._footprint_key: object = None
        self._footprint_at = -float("inf")

    def draw(self, view: RobotView, scene: Scene) -> None:
        """Draw the robot at `view`'s pose, or remove it when there is none to draw.

        Args:
            view: The session's view.
            scene: The scene the footprint is cut to (its outline, walls and obstacles).
        """
        with self._lock, self._server.atomic():
            if view.base is None or view.camera is None:
                if self._drawn:
                    self._scene.remove_by_name(ROBOT_NODE)
                    self._drawn = False
                    self._footprint_key = None
                return
            self._draw_body(view)
            self._draw_camera(view)
            self._draw_footprint(view, scene)
            self._drawn = True

    def _draw_body(self, view: RobotView) -> None:
        base, camera = view.base, view.camera
        assert base is not None and camera is not None
        length, width, height = BASE_SIZE_M
        self._scene.add_box(
            BASE_NODE,
            color=ROBOT_COLOR,
            dimensions=(length, width, height),
            position=(base.x, base.y, height / 2.0),
            wxyz=tuple(rotation_to_wxyz(yaw_rotation(base.yaw_deg))),
        )
        x, y, z = camera.position
        self._scene.add_line_segments(
            MAST_NODE,
            np.array([[[x, y, height], [x, y, z]]], dtype=np.float64),
            colors=ROBOT_COLOR,
            thickness=4.0,
            thickness_units="screen",
        )
        if view.planned is not None:
            self._scene.add_line_segments(
                TO_PLAN_NODE,
                np.array([[camera.position, view.planned.position]], dtype=np.float64),
                colors=ROBOT_CAMERA_COLOR,
                thickness=1.5,
                thickness_units="screen",
            )

    def _draw_camera(self, view: RobotView) -> None:
        camera, sensor = view.camera, view.sensor
        assert camera is not None
        self._scene.add_frame(
            CAMERA_NODE,
            show_axes=False,
            position=np.asarray(camera.position, dtype=np.float64),
            wxyz=tuple(rotation_to_wxyz(yaw_rotation(camera.yaw_deg))),
        )
        if sensor is not None:
            self._scene.add_camera_frustum(
                FRUSTUM_NODE,
                fov=sensor.vfov_rad,
                aspect=sensor.aspect_ratio,
                scale=1.2,
                color=ROBOT_CAMERA_COLOR,
                thickness=3.0,
                thickness_units="screen",
                wxyz=tuple(rotation_to_wxyz(camera_rotation(0.0, camera.pitch_deg))),
            )
        self._scene.add_label(
            # One step above a planned camera's label: the robot ends beside its camera.
            LABEL_NODE,
            robot_label(view),
            position=(0.0, 0.0, LABEL_HEIGHT_M + LABEL_STEP_M),
            anchor="bottom-center",
        )

    def _draw_footprint(self, view: RobotView, scene: Scene) -> None:
        # The floor the camera sees from the robot (walls' shadows cut out, shapely): at most
        # four times a second while it drives, and where it stops.
        camera = view.camera
        assert camera is not None
        key = (camera.position, camera.yaw_deg, scene.floor, scene.outline())
        now = time.monotonic()
        if key == self._footprint_key or (
            view.running and now - self._footprint_at < FOOTPRINT_INTERVAL_S
        ):
            return
        self._footprint_key, self._footprint_at = key, now
        region = visible_floor_region(scene, camera, view.sensor)
        points, faces = region_mesh(region, z=0.025)
        if len(faces):
            self._scene.add_mesh_simple(
                FOOTPRINT_NODE,
                points,
                faces,
                color=ROBOT_CAMERA_COLOR,
                opacity=0.15,
                side="double",
                cast_shadow=False,
                receive_shadow=False,
            )
        else:
            self._scene.remove_by_name(FOOTPRINT_NODE)


__all__ = ["ROBOT_NODE", "RobotSceneView", "robot_label"]
