"""JSON shapes shared by several formats: sensor, walk and camera pose, read and written.

A scene's fixed cameras and a placements file's cameras have the same shape, and a paths file's
walks are a scene's walks, so each is parsed and written in exactly one place.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping
from typing import Any

from vantage.core.io._checks import (
    MIN_WALK_LENGTH_M,
    Node,
    as_choice,
    as_list,
    as_number,
    as_object,
    as_point,
    as_point2,
    as_ranged,
    as_string,
    check_unique_ids,
    extras,
    optional,
    required,
)
from vantage.core.model import limits
from vantage.core.model.scene import CameraPose, InstallTolerance, Sensor, Walk

LENS_FIELDS = ("focal_length_mm", "sensor_diagonal_mm", "aspect_ratio", "resolution_px")
WALK_FIELDS = frozenset({"id", "start", "end", "weight", "source"})
WALK_PROVENANCE = frozenset({"tracks", "spread_m"})  # what the video pipeline writes per walk
WALK_SOURCES = ("user", "video")
LENS_LIMITS = {
    "focal_length_mm": limits.FOCAL_LENGTH_MM,
    "sensor_diagonal_mm": limits.SENSOR_DIAGONAL_MM,
    "aspect_ratio": limits.ASPECT_RATIO,
}
POSE_FIELDS = frozenset({"id", "position", "yaw_deg", "pitch_deg", *LENS_FIELDS})
# What a placements file adds per camera: derived from the pose, so recomputed, never kept.
POSE_DERIVED_FIELDS = frozenset(
    {"hfov_deg", "vfov_deg", "observability", "paths", "locked", "adds_nothing"}
)


def with_extras(known: dict[str, Any], extra: Mapping[str, Any]) -> dict[str, Any]:
    """Known keys in contract order, then extras sorted; a known key always wins over an extra."""
    out = dict(known)
    for name in sorted(extra):
        if name not in out:
            out[name] = copy.deepcopy(extra[name])  # the dict is the caller's to edit
    return out


def number(value: float) -> float:
    """A plain float for writing (numpy scalars from the maths become ordinary JSON numbers)."""
    result = float(value)
    if not math.isfinite(result):
        raise ValueError(f"cannot write non-finite number {value!r}: a bug upstream")
    return result


def point(values: tuple[float, ...]) -> list[float]:
    return [number(v) for v in values]


def polygon(points: tuple[tuple[float, float], ...]) -> list[list[float]]:
    return [point(p) for p in points]


# --- sensor -------------------------------------------------------------------------------------


def _resolution(node: Node) -> tuple[int, int]:
    items = as_list(node)
    if len(items) != 2:
        raise node.error(
            f"expected [width, height] in pixels (2 whole numbers), got {len(items)} values"
        )
    width, height = (int(as_ranged(item, limits.RESOLUTION_PX)) for item in node.items())
    return (width, height)


def _lens_values(node: Node, base: Sensor) -> dict[str, Any]:
    """Lens fields present in an object, validated; absent ones taken from `base`."""
    values: dict[str, Any] = {}
    for name, allowed in LENS_LIMITS.items():
        child = optional(node, name)
        values[name] = getattr(base, name) if child is None else float(as_ranged(child, allowed))
    child = optional(node, "resolution_px")
    values["resolution_px"] = base.resolution_px if child is None else _resolution(child)
    return values


def sensor_from_node(node: Node) -> Sensor:
    """A scene's sensor object; every lens field defaults to `Sensor()`'s."""
    as_object(node)
    return Sensor(**_lens_values(node, Sensor()), extra=extras(node, frozenset(LENS_FIELDS)))


def sensor_to_dict(sensor: Sensor) -> dict[str, Any]:
    return with_extras(lens_dict(sensor), sensor.extra)


def lens_dict(sensor: Sensor) -> dict[str, Any]:
    width, height = sensor.resolution_px
    return {
        "focal_length_mm": number(sensor.focal_length_mm),
        "sensor_diagonal_mm": number(sensor.sensor_diagonal_mm),
        "aspect_ratio": number(sensor.aspect_ratio),
        "resolution_px": [int(width), int(height)],
    }


# --- walk ---------------------------------------------------------------------------------------


def walk_from_node(node: Node) -> Walk:
    as_object(node)
    ident = as_string(
        required(node, "id", 'give each path a unique "id", e.g. "p1"'), nonempty=True
    )
    start = as_point2(required(node, "start"))
    end = as_point2(required(node, "end"))
    if math.hypot(end[0] - start[0], end[1] - start[1]) < MIN_WALK_LENGTH_M:
        raise node.key("end").error("path has zero length", "start and end must differ")
    weight_node = optional(node, "weight")
    weight = 1.0 if weight_node is None else float(as_ranged(weight_node, limits.WALK_WEIGHT))
    source_node = optional(node, "source")
    source = "user" if source_node is None else as_choice(source_node, WALK_SOURCES)
    return Walk(
        ident, start, end, weight, source, extras(node, WALK_FIELDS, also_known=WALK_PROVENANCE)
    )


def walks_from_node(node: Node) -> tuple[Walk, ...]:
    items = list(node.items())
    walks = tuple(walk_from_node(item) for item in items)
    check_unique_ids([item.key("id") for item in items], [w.id for w in walks], "path")
    return walks


def walk_to_dict(walk: Walk) -> dict[str, Any]:
    known = {
        "id": walk.id,
        "start": point(walk.start),
        "end": point(walk.end),
        "weight": number(walk.weight),
        "source": walk.source,
    }
    return with_extras(known, walk.extra)


# --- camera pose --------------------------------------------------------------------------------


def pose_from_node(node: Node, default_sensor: Sensor | None) -> CameraPose:
    """A camera pose; lens fields, if any, make its own sensor with the rest from the default."""
    as_object(node)
    ident = as_string(
        required(node, "id", 'give each camera a unique "id", e.g. "cam1"'), nonempty=True
    )
    position = as_point(
        required(node, "position"), 3, "position is [x, y, z]: add the mount height as z"
    )
    if position[2] < 0:
        raise node.key("position").error(
            f"camera height z must be at least 0, got {position[2]!r}", "the floor is z = 0"
        )
    yaw = as_number(required(node, "yaw_deg"))
    pitch_node = optional(node, "pitch_deg")
    pitch = 0.0 if pitch_node is None else float(as_ranged(pitch_node, limits.PITCH_DEG))
    sensor = None
    if any(name in node.value for name in LENS_FIELDS):
        sensor = Sensor(**_lens_values(node, default_sensor or Sensor()))
    extra = extras(node, POSE_FIELDS | POSE_DERIVED_FIELDS)
    return CameraPose(ident, (position[0], position[1], position[2]), yaw, pitch, sensor, extra)


def poses_from_node(node: Node, default_sensor: Sensor | None) -> tuple[CameraPose, ...]:
    items = list(node.items())
    poses = tuple(pose_from_node(item, default_sensor) for item in items)
    check_unique_ids([item.key("id") for item in items], [p.id for p in poses], "camera")
    return poses


def pose_dict(pose: CameraPose, sensor: Sensor | None) -> dict[str, Any]:
    """Pose fields, then the lens when there is one (no extras: callers add their own)."""
    known: dict[str, Any] = {
        "id": pose.id,
        "position": point(pose.position),
        "yaw_deg": number(pose.yaw_deg),
        "pitch_deg": number(pose.pitch_deg),
    }
    if sensor is not None:
        known.update(lens_dict(sensor))
    return known


def pose_to_dict(pose: CameraPose) -> dict[str, Any]:
    return with_extras(pose_dict(pose, pose.sensor), pose.extra)


# Installation tolerance (`cameras.tolerance` of a scene, `tolerance` of a placements file).
MAX_TOLERANCE_M = limits.TOLERANCE_POSITION_M.high
MAX_TOLERANCE_DEG = limits.TOLERANCE_ANGLE_DEG.high
TOLERANCE_LIMITS = {
    "position_m": limits.TOLERANCE_POSITION_M,
    "angle_deg": limits.TOLERANCE_ANGLE_DEG,
}
TOLERANCE_FIELDS = tuple(TOLERANCE_LIMITS)


def tolerance_from_node(node: Node) -> InstallTolerance:
    """{"position_m": S, "angle_deg": A}, each optional (0), non-negative and bounded."""
    as_object(node)
    values = {}
    hint = "an installation tolerance is a few centimetres and degrees"
    for name, allowed in TOLERANCE_LIMITS.items():
        field_node = optional(node, name)
        values[name] = 0.0 if field_node is None else float(as_ranged(field_node, allowed, hint))
    return InstallTolerance(**values)


def tolerance_to_dict(tolerance: InstallTolerance) -> dict[str, Any]:
    return {"position_m": number(tolerance.position_m), "angle_deg": number(tolerance.angle_deg)}
