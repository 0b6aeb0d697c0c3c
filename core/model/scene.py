"""The design a user edits: floor, sensor, camera rules, subject and walks.

These are plain frozen dataclasses in SI units (metres, millimetres for optics, radians never appear
here: angles in this module are degrees because they mirror the file contract). Readers in
`vantage.core.io` build them from JSON and validate; everything downstream takes them as given.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, Literal

ViewCheck = Literal["body", "path"]
ObjectiveKind = Literal["best", "sum"]
MountRule = Literal["anywhere", "walls"]

DEFAULT_SUBJECT_HEIGHT_M = 1.8
DEFAULT_AIM_HEIGHT_M = 1.0
DEFAULT_MOUNT_HEIGHT_M = 2.7


@dataclass(frozen=True)
class Sensor:
    """Lens and imager. `sensor_diagonal_mm` is the paper's `w`, `aspect_ratio` its `r_a`."""

    focal_length_mm: float = 4.0
    sensor_diagonal_mm: float = 6.0
    aspect_ratio: float = 16 / 9
    resolution_px: tuple[int, int] = (1920, 1080)
    extra: dict[str, Any] = field(default_factory=dict, compare=False)  # unknown file keys, kept

    @property
    def sensor_width_mm(self) -> float:
        r = self.aspect_ratio
        return self.sensor_diagonal_mm * r / math.sqrt(1.0 + r * r)

    @property
    def sensor_height_mm(self) -> float:
        return self.sensor_width_mm / self.aspect_ratio

    @property
    def hfov_rad(self) -> float:
        return 2.0 * math.atan(self.sensor_width_mm / (2.0 * self.focal_length_mm))

    @property
    def vfov_rad(self) -> float:
        return 2.0 * math.atan(self.sensor_height_mm / (2.0 * self.focal_length_mm))

    def d0(self, walk_length_m: float) -> float:
        """The paper's eq. (3): closer than this the whole walk does not fit the image."""
        return self.aspect_ratio * walk_length_m * self.focal_length_mm / self.sensor_diagonal_mm


@dataclass(frozen=True)
class Walk:
    """A straight walk on the floor, walked `weight` times as often as a unit walk."""

    id: str
    start: tuple[float, float]
    end: tuple[float, float]
    weight: float = 1.0
    source: str = "user"  # "user" (drawn) or "video" (derived from motion); display only
    extra: dict[str, Any] = field(default_factory=dict, compare=False)

    @property
    def length(self) -> float:
        return math.hypot(self.end[0] - self.start[0], self.end[1] - self.start[1])

    @property
    def centre(self) -> tuple[float, float]:
        return ((self.start[0] + self.end[0]) / 2.0, (self.start[1] + self.end[1]) / 2.0)


@dataclass(frozen=True)
class Wall:
    """A wall segment a-b. `height_m` None: full height (it blocks every line of sight that
    crosses it). `transparent` (glazing): it blocks no view but still keeps cameras out."""

    a: tuple[float, float]
    b: tuple[float, float]
    height_m: float | None = None
    transparent: bool = False
    extra: dict[str, Any] = field(default_factory=dict, compare=False)


@dataclass(frozen=True)
class Obstacle:
    """A prism on the floor (a column, a counter). `height_m` None: full height; `transparent`
    as for walls."""

    polygon: tuple[tuple[float, float], ...]
    height_m: float | None = None
    transparent: bool = False
    extra: dict[str, Any] = field(default_factory=dict, compare=False)


def drawn_height(height_m: float | None, scene: Scene) -> float:
    """How tall to draw a blocker: its height, or for a full-height one (None) a storey that
    rises above the cameras and the subject."""
    if height_m is not None:
        return height_m
    return max(3.0, scene.cameras.mount_height_m + 0.5, scene.subject.height_m + 0.5)


@dataclass(frozen=True)
class Floor:
    """Outline (None: the walks' bounding box grown by twice the largest d0), walls, obstacles."""

    outline: tuple[tuple[float, float], ...] | None = None
    walls: tuple[Wall, ...] = ()
    obstacles: tuple[Obstacle, ...] = ()
    extra: dict[str, Any] = field(default_factory=dict, compare=False)


@dataclass(frozen=True)
class CameraPose:
    """A mounted camera. Angles in degrees (interface units); lens fields None = scene sensor."""

    id: str
    position: tuple[float, float, float]
    yaw_deg: float
    pitch_deg: float = 0.0
    sensor: Sensor | None = None
    extra: dict[str, Any] = field(default_factory=dict, compare=False)


@dataclass(frozen=True)
class InstallTolerance:
    """How far an installed camera may be off its planned pose: position in any direction
    (metres), yaw and pitch each (degrees). Zero: the nominal model
    (`vantage.core.model.margins`)."""

    position_m: float = 0.0
    angle_deg: float = 0.0

    @property
    def active(self) -> bool:
        return self.position_m > 0.0 or self.angle_deg > 0.0


@dataclass(frozen=True)
class CameraRules:
    count: int = 1
    mount_height_m: float = DEFAULT_MOUNT_HEIGHT_M
    mount: MountRule = "anywhere"
    zones: tuple[tuple[tuple[float, float], ...], ...] = ()
    fixed: tuple[CameraPose, ...] = ()
    tolerance: InstallTolerance = field(default_factory=InstallTolerance)
    extra: dict[str, Any] = field(default_factory=dict, compare=False)


@dataclass(frozen=True)
class Subject:
    height_m: float = DEFAULT_SUBJECT_HEIGHT_M
    aim_height_m: float = DEFAULT_AIM_HEIGHT_M
    extra: dict[str, Any] = field(default_factory=dict, compare=False)


@dataclass(frozen=True)
class Scene:
    """Everything the optimizer needs. Immutable: edits make a new Scene (`dataclasses.replace`)."""

    sensor: Sensor
    walks: tuple[Walk, ...]
    name: str = "Untitled"
    floor: Floor = field(default_factory=Floor)
    cameras: CameraRules = field(default_factory=CameraRules)
    subject: Subject = field(default_factory=Subject)
    view_check: ViewCheck = "body"
    objective: ObjectiveKind = "best"
    extra: dict[str, Any] = field(default_factory=dict, compare=False)

    def with_changes(self, **changes: Any) -> Scene:
        return replace(self, **changes)

    def outline(self) -> tuple[tuple[float, float], ...]:
        """The floor outline, or the documented default when the scene has none."""
        if self.floor.outline is not None:
            return self.floor.outline
        return default_outline(self.walks, self.sensor)


def default_outline(walks: tuple[Walk, ...], sensor: Sensor) -> tuple[tuple[float, float], ...]:
    """The walks' bounding box grown by twice the largest d0 (DESIGN.md section 4)."""
    if not walks:
        return ((0.0, 0.0), (10.0, 0.0), (10.0, 10.0), (0.0, 10.0))
    xs = [p[0] for w in walks for p in (w.start, w.end)]
    ys = [p[1] for w in walks for p in (w.start, w.end)]
    margin = 2.0 * max(sensor.d0(w.length) for w in walks)
    x0, x1 = min(xs) - margin, max(xs) + margin
    y0, y1 = min(ys) - margin, max(ys) + margin
    return ((x0, y0), (x1, y0), (x1, y1), (x0, y1))
