"""The result of optimize/evaluate: camera poses with per-camera and per-walk figures.

Mirrors the `vantage-placements` file (DESIGN.md section 4). Built by
`vantage.core.objective.evaluate`; read and written by `vantage.core.io.placements_file`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from vantage.core.model.scene import CameraPose, Sensor


@dataclass(frozen=True)
class CameraReport:
    pose: CameraPose
    sensor: Sensor  # the lens actually used (pose.sensor or the scene's)
    hfov_deg: float
    vfov_deg: float
    observability: float  # this camera's credited share: sum of w_j q_ij over its walks / sum w
    walk_ids: tuple[str, ...]  # walks credited to this camera (best objective) or seen (sum)
    # A fixed camera of the scene (the app's "locked"): the optimizer kept it where it is.
    locked: bool = False
    # Credited with nothing while there are walks to see: removing it would change no figure
    # (every walk it sees, another camera sees at least as well), so it is hardware for nothing.
    adds_nothing: bool = False


@dataclass(frozen=True)
class WalkReport:
    walk_id: str
    camera_id: str | None  # the camera credited with the walk; None if no camera sees it
    observability: float  # q of that camera for this walk (0..1)
    distance_m: float
    theta_deg: float
    phi_deg: float
    in_view: bool
    pixels_per_m: float
    dori: str  # EN 62676-4 class: identify/recognise/observe/detect/monitor/none
    # The share of the walk's length that camera sees past the walls (1: nothing in the way).
    visible_share: float = 1.0


@dataclass(frozen=True)
class Placements:
    scene_name: str
    objective_kind: str
    objective_value: float
    normalized: float
    cameras: tuple[CameraReport, ...]
    walks: tuple[WalkReport, ...]
    extra: dict[str, Any] = field(default_factory=dict, compare=False)

    @property
    def poses(self) -> tuple[CameraPose, ...]:
        return tuple(c.pose for c in self.cameras)
