"""The design model: what a user edits (scene), what the engine answers (placements), and the
paper's pair score that connects them.

- `scene`: frozen dataclasses of the design (floor, sensor, camera rules, subject, walks);
- `observability`: the pair score q_ij and the scene objectives, as plain numpy (the reference
  every compiled kernel is checked against);
- `margins`: an installation tolerance turned into margins on the score's two cliffs;
- `placements`: the result of optimize/evaluate;
- `frames`, `footprint`, `floor_geometry`: camera rotations and quaternions, the view's floor
  footprint, and the floor geometry the app draws and picks on.
"""

from __future__ import annotations

from vantage.core.model.floor_geometry import distances_to_segments, floor_point, prism_mesh
from vantage.core.model.footprint import DEFAULT_MAX_RANGE_M, camera_footprint, footprint_area
from vantage.core.model.frames import (
    camera_rotation,
    rotation_to_wxyz,
    wxyz_to_rotation,
    yaw_pitch_from_rotation,
    yaw_rotation,
)
from vantage.core.model.margins import (
    Margins,
    ToleranceError,
    check_tolerance,
    narrowed_tangents,
    rotation_error,
    scene_margins,
    with_tolerance,
)
from vantage.core.model.observability import (
    IN_VIEW_TOLERANCE,
    PairTerms,
    WalkArrays,
    camera_axes,
    dori_class,
    pair_terms,
    scene_objective,
    scene_pair_terms,
    walk_arrays,
)
from vantage.core.model.placements import CameraReport, Placements, WalkReport
from vantage.core.model.scene import (
    DEFAULT_AIM_HEIGHT_M,
    DEFAULT_MOUNT_HEIGHT_M,
    DEFAULT_SUBJECT_HEIGHT_M,
    CameraPose,
    CameraRules,
    Floor,
    InstallTolerance,
    MountRule,
    ObjectiveKind,
    Obstacle,
    Scene,
    Sensor,
    Subject,
    ViewCheck,
    Walk,
    Wall,
    default_outline,
)

__all__ = [
    "DEFAULT_AIM_HEIGHT_M",
    "DEFAULT_MAX_RANGE_M",
    "DEFAULT_MOUNT_HEIGHT_M",
    "DEFAULT_SUBJECT_HEIGHT_M",
    "IN_VIEW_TOLERANCE",
    "CameraPose",
    "CameraReport",
    "CameraRules",
    "Floor",
    "InstallTolerance",
    "Margins",
    "MountRule",
    "ObjectiveKind",
    "Obstacle",
    "PairTerms",
    "Placements",
    "Scene",
    "Sensor",
    "Subject",
    "ToleranceError",
    "ViewCheck",
    "Walk",
    "WalkArrays",
    "WalkReport",
    "Wall",
    "camera_axes",
    "camera_footprint",
    "camera_rotation",
    "check_tolerance",
    "default_outline",
    "distances_to_segments",
    "dori_class",
    "floor_point",
    "footprint_area",
    "narrowed_tangents",
    "pair_terms",
    "prism_mesh",
    "rotation_error",
    "rotation_to_wxyz",
    "scene_margins",
    "scene_objective",
    "scene_pair_terms",
    "walk_arrays",
    "with_tolerance",
    "wxyz_to_rotation",
    "yaw_pitch_from_rotation",
    "yaw_rotation",
]
