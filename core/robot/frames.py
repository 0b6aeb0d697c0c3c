"""Planar poses and the three frames a robot goal passes through.

- **scene** (S): the floor plan's frame, where the walks and the planned camera poses are;
- **map** (M): the robot's map frame (ROS `map`), where its goals and reported poses are;
- **base** (B): the robot body: +x forward, +y left, origin at the point the robot navigates
  (ROS `base_link`).

A pose (x, y, ψ) is a rigid transform of the plane: it maps a point p given in the pose's own
frame to R(ψ) p + (x, y). Poses compose as transforms (`a.compose(b)`, read "b expressed in a"):

    p_M = map_from_scene ∘ p_S                 (scene -> map, `RobotFrames.scene_to_map`)
    camera_M = base_M ∘ camera_offset          (the camera is rigidly mounted on the base)

so the base goal that brings the camera to a planned pose c_S is
base_M = (map_from_scene ∘ c_S) ∘ camera_offset⁻¹, and a reported base pose b_M puts the camera
at map_from_scene⁻¹ ∘ b_M ∘ camera_offset in the scene. Units: metres, yaw in degrees at this
module's interface (counter-clockwise from +x), radians inside; yaw is wrapped to (-180, 180].
Quaternions are ROS's (x, y, z, w) about +z: z = sin(ψ/2), w = cos(ψ/2).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

__all__ = [
    "IDENTITY",
    "Pose2D",
    "RobotFrames",
    "quaternion_from_yaw",
    "wrap_deg",
    "yaw_from_quaternion",
]


def wrap_deg(angle_deg: float) -> float:
    """The same direction in (-180, 180]."""
    wrapped = math.remainder(angle_deg, 360.0)  # [-180, 180], exact
    return 180.0 if wrapped == -180.0 else wrapped


@dataclass(frozen=True)
class Pose2D:
    """A planar pose or rigid transform: position in metres, yaw in degrees."""

    x: float
    y: float
    yaw_deg: float = 0.0

    @property
    def yaw(self) -> float:
        """Yaw in radians."""
        return math.radians(self.yaw_deg)

    @classmethod
    def from_radians(cls, x: float, y: float, yaw: float) -> Pose2D:
        return cls(float(x), float(y), wrap_deg(math.degrees(yaw)))

    @classmethod
    def from_list(cls, values: Sequence[float]) -> Pose2D:
        """From `[x, y, yaw_deg]` (the file and command-line form)."""
        x, y, yaw = (float(v) for v in values)
        return cls(x, y, wrap_deg(yaw))

    def to_list(self) -> list[float]:
        return [self.x, self.y, self.yaw_deg]

    def is_finite(self) -> bool:
        return all(math.isfinite(v) for v in (self.x, self.y, self.yaw_deg))

    def compose(self, other: Pose2D) -> Pose2D:
        """self ∘ other: `other` given in this pose's frame, expressed in this pose's parent."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return Pose2D(
            self.x + c * other.x - s * other.y,
            self.y + s * other.x + c * other.y,
            wrap_deg(self.yaw_deg + other.yaw_deg),
        )

    def inverse(self) -> Pose2D:
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return Pose2D(-c * self.x - s * self.y, s * self.x - c * self.y, wrap_deg(-self.yaw_deg))

    def distance_to(self, other: Pose2D) -> float:
        return math.hypot(other.x - self.x, other.y - self.y)

    def yaw_error_deg(self, other: Pose2D) -> float:
        """Signed smallest turn (degrees) from this pose's yaw to `other`'s."""
        return wrap_deg(other.yaw_deg - self.yaw_deg)

    def as_dict(self) -> dict[str, float]:
        return {"x": self.x, "y": self.y, "yaw_deg": self.yaw_deg}


IDENTITY = Pose2D(0.0, 0.0, 0.0)


def quaternion_from_yaw(yaw_deg: float) -> tuple[float, float, float, float]:
    """ROS quaternion (x, y, z, w) of a rotation by `yaw_deg` about +z."""
    half = math.radians(yaw_deg) / 2.0
    return (0.0, 0.0, math.sin(half), math.cos(half))


def yaw_from_quaternion(x: float, y: float, z: float, w: float) -> float:
    """Yaw (degrees) of a ROS quaternion; roll and pitch are dropped (a ground robot has none).

    The second term is written w² + x² - y² - z² (= 1 - 2(y² + z²) for a unit quaternion) so
    that a quaternion that is not normalised gives the same yaw."""
    return wrap_deg(math.degrees(math.atan2(2.0 * (w * z + x * y), w * w + x * x - y * y - z * z)))


@dataclass(frozen=True)
class RobotFrames:
    """The scene-to-map transform and the camera's mount on the base (DESIGN.md section 4's
    `robot.map_from_scene` and `robot.camera_offset`); identity for both by default."""

    map_from_scene: Pose2D = IDENTITY
    camera_offset: Pose2D = IDENTITY  # x forward, y left, yaw relative to the base's heading

    def scene_to_map(self, pose: Pose2D) -> Pose2D:
        return self.map_from_scene.compose(pose)

    def map_to_scene(self, pose: Pose2D) -> Pose2D:
        return self.map_from_scene.inverse().compose(pose)

    def base_for_camera(self, camera_in_scene: Pose2D) -> Pose2D:
        """The base pose (map frame) that puts the camera at `camera_in_scene`."""
        return self.scene_to_map(camera_in_scene).compose(self.camera_offset.inverse())

    def camera_for_base(self, base_in_map: Pose2D) -> Pose2D:
        """Where the camera is (scene frame) when the base is at `base_in_map`."""
        return self.map_to_scene(base_in_map.compose(self.camera_offset))

    def base_in_scene(self, base_in_map: Pose2D) -> Pose2D:
        return self.map_to_scene(base_in_map)

    @classmethod
    def from_lists(
        cls, map_from_scene: Sequence[float], camera_offset: Sequence[float]
    ) -> RobotFrames:
        """From the file / command-line form: `[x, y, yaw_deg]`, `[forward, left, yaw_deg]`."""
        return cls(Pose2D.from_list(map_from_scene), Pose2D.from_list(camera_offset))
