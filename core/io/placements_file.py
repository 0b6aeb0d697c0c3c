"""The `vantage-placements` file (DESIGN.md section 4): what optimize/evaluate write.

Writing turns a `Placements` into the documented shape. Reading is for `evaluate`: only the camera
poses are taken (`id`, `position`, `yaw_deg`, optional `pitch_deg` and lens fields); the figures
beside them are outputs and are recomputed, never trusted.
"""

from __future__ import annotations

import math
import os
from typing import Any

from vantage.core.io._checks import (
    as_choice,
    as_list,
    as_object,
    as_string,
    check_header,
    optional,
    reject_non_finite,
    required,
    root,
)
from vantage.core.io._jsonfile import read_json_file, write_json_atomic
from vantage.core.io._shapes import (
    number,
    pose_dict,
    poses_from_node,
    tolerance_from_node,
    with_extras,
)
from vantage.core.model.placements import CameraReport, Placements, WalkReport
from vantage.core.model.scene import CameraPose, InstallTolerance, Sensor

__all__ = [
    "PLACEMENTS_FORMAT",
    "PLACEMENTS_VERSION",
    "camera_poses_from_dict",
    "load_camera_poses",
    "load_placements_input",
    "placements_to_dict",
    "save_placements",
]

PLACEMENTS_FORMAT = "vantage-placements"
PLACEMENTS_VERSION = 1


def placements_to_dict(placements: Placements) -> dict[str, Any]:
    """The placements as a JSON-ready dict in the documented shape and key order.

    Per-path figures that are not finite (a walk no camera sees has no distance) are written as
    null, because JSON has no NaN or Infinity.
    """
    known = {
        "format": PLACEMENTS_FORMAT,
        "version": PLACEMENTS_VERSION,
        "scene": placements.scene_name,
        "objective": {
            "kind": placements.objective_kind,
            "value": number(placements.objective_value),
            "normalized": number(placements.normalized),
        },
        "cameras": [_camera_to_dict(c) for c in placements.cameras],
        "paths": [_walk_report_to_dict(w) for w in placements.walks],
    }
    return with_extras(known, placements.extra)


def save_placements(placements: Placements, path: str | os.PathLike[str]) -> None:
    """Write `placements` atomically (temp file beside `path`, then rename)."""
    write_json_atomic(placements_to_dict(placements), path)


def load_camera_poses(
    path: str | os.PathLike[str], *, default_sensor: Sensor | None = None
) -> tuple[CameraPose, ...]:
    """The camera poses of a placements file, validated, for `evaluate`."""
    file = os.fspath(path)
    return camera_poses_from_dict(read_json_file(file), file=file, default_sensor=default_sensor)


def load_placements_input(
    path: str | os.PathLike[str], *, default_sensor: Sensor | None = None
) -> tuple[tuple[CameraPose, ...], str | None, InstallTolerance | None, str | None]:
    """What `evaluate` takes from a placements file, read once: the camera poses, the
    objective kind and installation tolerance it was scored with (None when it does not say),
    so that evaluating it reproduces it, and the name of the scene it was made for (None when
    it does not say), so that a file made for another design can be pointed out."""
    file = os.fspath(path)
    data = read_json_file(file)
    poses = camera_poses_from_dict(data, file=file, default_sensor=default_sensor)
    doc = root(data, file)
    node = optional(doc, "tolerance")
    tolerance = None if node is None else tolerance_from_node(node)
    kind = None
    objective = optional(doc, "objective")
    if objective is not None:
        as_object(objective)
        kind_node = optional(objective, "kind")
        if kind_node is not None:
            kind = as_choice(kind_node, ("best", "sum"))
    name_node = optional(doc, "scene")
    scene_name = None if name_node is None else as_string(name_node)
    return poses, kind, tolerance, scene_name


def camera_poses_from_dict(
    data: Any, *, file: str | None = None, default_sensor: Sensor | None = None
) -> tuple[CameraPose, ...]:
    """Validate a placements document and return its camera poses.

    Args:
        data: The decoded JSON (a dict).
        file: Where it came from, for messages.
        default_sensor: Fills lens fields a camera leaves out when it gives some; usually the
            scene's sensor. A camera with no lens fields gets `sensor=None` (use the scene's).
    """
    doc = root(data, file)
    check_header(doc, PLACEMENTS_FORMAT, PLACEMENTS_VERSION)
    reject_non_finite(doc)
    cameras = required(doc, "cameras", 'list the cameras as [{"id", "position", "yaw_deg"}]')
    if not as_list(cameras):
        raise cameras.error("no cameras", 'add at least one {"id", "position", "yaw_deg"}')
    return poses_from_node(cameras, default_sensor)


def _camera_to_dict(report: CameraReport) -> dict[str, Any]:
    known = pose_dict(report.pose, report.sensor)
    known.update(
        {
            "hfov_deg": number(report.hfov_deg),
            "vfov_deg": number(report.vfov_deg),
            "observability": number(report.observability),
            "paths": list(report.walk_ids),
        }
    )
    # Written only when true, so files without locked or idle cameras read as they always did.
    if report.locked:
        known["locked"] = True
    if report.adds_nothing:
        known["adds_nothing"] = True
    return with_extras(known, report.pose.extra)


def _finite_or_null(value: float) -> float | None:
    result = float(value)
    return result if math.isfinite(result) else None


def _walk_report_to_dict(report: WalkReport) -> dict[str, Any]:
    return {
        "id": report.walk_id,
        "camera": report.camera_id,
        "observability": number(report.observability),
        "distance_m": _finite_or_null(report.distance_m),
        "theta_deg": _finite_or_null(report.theta_deg),
        "phi_deg": _finite_or_null(report.phi_deg),
        "in_view": bool(report.in_view),
        "pixels_per_m": _finite_or_null(report.pixels_per_m),
        "dori": report.dori,
        "visible_share": _finite_or_null(report.visible_share),
    }
