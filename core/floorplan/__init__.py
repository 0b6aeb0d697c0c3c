"""The floor plan as the engine uses it: where a camera may stand.

- `mounting`: inside the outline, out of walls and obstacles, in a zone when zones exist, on a
  wall when cameras mount on walls; compiled tests the optimizer calls per probe.
"""

from __future__ import annotations

from vantage.core.floorplan.mounting import (
    BOUNDARY_TOLERANCE_M,
    MountArrays,
    MountRegion,
    NoMountPosition,
    allowed_positions,
    bounding_box,
    boxes_may_be_allowed,
    legal_points,
    mount_region,
    no_mount_position_message,
    points_in_polygon,
)

__all__ = [
    "BOUNDARY_TOLERANCE_M",
    "MountArrays",
    "MountRegion",
    "NoMountPosition",
    "allowed_positions",
    "bounding_box",
    "boxes_may_be_allowed",
    "legal_points",
    "mount_region",
    "no_mount_position_message",
    "points_in_polygon",
]
