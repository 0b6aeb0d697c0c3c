"""The scene's optional `robot` object (DESIGN.md section 4): where the floor plan lies in the
robot's map, where the camera sits on the robot, and which robot hosts Vantage may drive.

```json
"robot": {"map_from_scene": [12.5, -3.0, 90.0], "camera_offset": [0.20, 0.0, 0.0],
          "allowed_hosts": ["192.168.1.20", "robot.local"]}
```
- `map_from_scene` `[x, y, yaw_deg]`: the scene frame's origin and +x axis as seen in the robot's
  map frame, so a scene point p lands at R(yaw) p + (x, y) in the map. Default identity.
- `camera_offset` `[forward, left, yaw_deg]`: the camera's position on the robot base (metres
  ahead of and to the left of the base's origin) and its yaw relative to the base's heading.
  Default: the camera sits on the base's origin, looking ahead.
- `allowed_hosts`: robot hosts (names or IP literals) Vantage may send goals to besides loopback.

The object stays in `Scene.extra["robot"]` as written, so it round-trips untouched (foreign keys
included). `scene_from_dict` validates it on load (`check_robot_node`) and `robot_settings` reads
it; the frames' maths is `vantage.core.robot.frames`.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any

from vantage.core.io._checks import (
    Node,
    as_list,
    as_number,
    as_object,
    as_string,
    optional,
    root,
)
from vantage.core.model.scene import Scene

__all__ = ["MAX_CAMERA_OFFSET_M", "RobotSettings", "check_robot_node", "robot_settings"]

MAX_CAMERA_OFFSET_M = 10.0  # a camera farther than this from the base's origin is a typo
MAX_ALLOWED_HOSTS = 64
MAX_ROBOT_RADIUS_M = 5.0
_HOST_NAME = re.compile(r"^[A-Za-z0-9](?:[A-Za-z0-9._-]{0,251}[A-Za-z0-9])?$")
_HOST_IPV6 = re.compile(r"^\[?[0-9A-Fa-f:.]+(?:%[A-Za-z0-9._-]+)?\]?$")


@dataclass(frozen=True)
class RobotSettings:
    """The parsed `robot` object: metres and degrees, as in the file."""

    map_from_scene: tuple[float, float, float] = (0.0, 0.0, 0.0)  # x, y (m), yaw (deg)
    camera_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)  # forward, left (m), yaw (deg)
    allowed_hosts: tuple[str, ...] = ()
    # The base's footprint radius: a goal closer than this to a wall or the floor's edge cannot
    # be reached (said, not refused). 0.2 m: a small indoor base (TurtleBot 3 Waffle ~0.17 m).
    radius_m: float = 0.2


def _triple(node: Node, names: str, limit_m: float | None) -> tuple[float, float, float]:
    items = as_list(node)
    if len(items) != 3:
        raise node.error(f"expected {names} (3 numbers), got {len(items)} value(s)")
    x_node, y_node, yaw_node = node.items()
    x, y = as_number(x_node), as_number(y_node)
    if limit_m is not None:
        for part, value in ((x_node, x), (y_node, y)):
            if abs(value) > limit_m:
                raise part.error(
                    f"{value:g} m is farther than {limit_m:g} m from the robot's origin",
                    "give the camera's offset on the robot in metres",
                )
    yaw = as_number(yaw_node)
    if abs(yaw) > 360.0:
        raise yaw_node.error(f"yaw {yaw:g} deg is outside [-360, 360]", "give the angle in degrees")
    return (x, y, yaw)


def _host(node: Node) -> str:
    text = as_string(node, nonempty=True).strip()
    if "://" in text or "/" in text or "@" in text:
        raise node.error(f"{text!r} is not a host name", 'give the host alone, e.g. "192.168.1.20"')
    if not (_HOST_NAME.match(text) or _HOST_IPV6.match(text)):
        raise node.error(f"{text!r} is not a host name or an IP address")
    return text.strip("[]").lower()


def check_robot_node(node: Node) -> RobotSettings:
    """Validate a `robot` object; any problem is a `VantageInputError` naming the field."""
    as_object(node)
    defaults = RobotSettings()
    map_node = optional(node, "map_from_scene")
    offset_node = optional(node, "camera_offset")
    hosts_node = optional(node, "allowed_hosts")
    radius_node = optional(node, "radius_m")
    radius = defaults.radius_m
    if radius_node is not None:
        radius = as_number(radius_node, minimum=0.0, hint="the base's footprint radius in metres")
        if radius > MAX_ROBOT_RADIUS_M:
            raise radius_node.error(
                f"{radius:g} m is larger than {MAX_ROBOT_RADIUS_M:g} m",
                "give the base's footprint radius in metres",
            )
    hosts: tuple[str, ...] = ()
    if hosts_node is not None:
        if len(as_list(hosts_node)) > MAX_ALLOWED_HOSTS:
            raise hosts_node.error(f"more than {MAX_ALLOWED_HOSTS} hosts")
        hosts = tuple(_host(n) for n in hosts_node.items())
    return RobotSettings(
        map_from_scene=defaults.map_from_scene
        if map_node is None
        else _triple(map_node, "[x, y, yaw_deg]", None),
        camera_offset=defaults.camera_offset
        if offset_node is None
        else _triple(offset_node, "[forward, left, yaw_deg]", MAX_CAMERA_OFFSET_M),
        allowed_hosts=hosts,
        radius_m=radius,
    )


def robot_settings(scene: Scene, *, file: str | None = None) -> RobotSettings:
    """The scene's robot settings (defaults when it has no `robot` object).

    Args:
        scene: A scene; its `extra["robot"]` is validated again (in-memory scenes skip the reader).
        file: Where the scene came from, for messages.
    """
    data: Any = scene.extra.get("robot")
    if data is None:
        return RobotSettings()
    return check_robot_node(root({"robot": data}, file).key("robot"))
