"""The `vantage-scene` file (DESIGN.md section 4): what the UI saves and the CLI reads.

Only `format`, `version`, `sensor` and `paths` are required; everything else takes the documented
default, which is also the dataclass default in `vantage.core.model.scene`. Unknown keys at any
object level are kept in the dataclasses' `extra` and written back, so newer or foreign tools'
additions survive a load/save by this version.
"""

from __future__ import annotations

import os
from typing import Any

from vantage.core.io._checks import (
    Node,
    as_bool,
    as_choice,
    as_number,
    as_object,
    as_point2,
    as_polygon,
    as_ranged,
    as_string,
    check_header,
    extras,
    optional,
    reject_non_finite,
    required,
    root,
)
from vantage.core.io._jsonfile import read_json_file, write_json_atomic
from vantage.core.io._shapes import (
    number,
    point,
    polygon,
    pose_to_dict,
    poses_from_node,
    sensor_from_node,
    sensor_to_dict,
    tolerance_from_node,
    tolerance_to_dict,
    walk_to_dict,
    walks_from_node,
    with_extras,
)
from vantage.core.io.errors import VantageInputError
from vantage.core.io.robot_settings import check_robot_node
from vantage.core.model import limits
from vantage.core.model.margins import ToleranceError, check_tolerance
from vantage.core.model.scene import (
    CameraRules,
    Floor,
    InstallTolerance,
    Obstacle,
    Scene,
    Sensor,
    Subject,
    Wall,
)

__all__ = [
    "SCENE_FORMAT",
    "SCENE_VERSION",
    "check_scene",
    "load_scene",
    "save_scene",
    "scene_from_dict",
    "scene_to_dict",
]

SCENE_FORMAT = "vantage-scene"
SCENE_VERSION = 1
MAX_CAMERAS = int(limits.CAMERA_COUNT.high)

_SCENE_FIELDS = frozenset(
    {"format", "version", "name", "floor", "sensor", "cameras", "subject", "view_check",
     "objective", "paths"}
)  # fmt: skip
_FLOOR_FIELDS = frozenset({"outline", "walls", "obstacles"})
_FLOOR_PROVENANCE = frozenset({"source", "underlay"})  # written by the floor-plan importers
_WALL_FIELDS = frozenset({"a", "b", "height_m", "transparent"})
_OBSTACLE_FIELDS = frozenset({"polygon", "height_m", "transparent"})
_CAMERA_FIELDS = frozenset({"count", "mount_height_m", "mount", "zones", "fixed", "tolerance"})
_SUBJECT_FIELDS = frozenset({"height_m", "aim_height_m"})


def load_scene(path: str | os.PathLike[str]) -> Scene:
    """Read and validate a scene file; any problem is a `VantageInputError` naming the field."""
    file = os.fspath(path)
    return scene_from_dict(read_json_file(file), file=file)


def save_scene(scene: Scene, path: str | os.PathLike[str]) -> None:
    """Write `scene` atomically (temp file beside `path`, then rename)."""
    write_json_atomic(scene_to_dict(scene), path)


def scene_from_dict(data: Any, *, file: str | None = None) -> Scene:
    """Validate a parsed scene document and build the `Scene`.

    Args:
        data: The decoded JSON (a dict).
        file: Where it came from, for messages; None for in-memory data.
    """
    doc = root(data, file)
    check_header(doc, SCENE_FORMAT, SCENE_VERSION)
    reject_non_finite(doc)
    sensor = sensor_from_node(
        required(doc, "sensor", 'give the lens, e.g. {"focal_length_mm": 4.0}')
    )
    walks = walks_from_node(required(doc, "paths", 'list the walks as [{"id", "start", "end"}]'))
    name_node = optional(doc, "name")
    scene = Scene(
        sensor=sensor,
        walks=walks,
        name="Untitled" if name_node is None else as_string(name_node),
        floor=_optional_part(doc, "floor", _floor, Floor()),
        cameras=_optional_part(doc, "cameras", lambda n: _camera_rules(n, sensor), CameraRules()),
        subject=_optional_part(doc, "subject", _subject, Subject()),
        view_check=_choice(doc, "view_check", ("body", "path")),  # type: ignore[arg-type]
        objective=_choice(doc, "objective", ("best", "sum")),  # type: ignore[arg-type]
        extra=extras(doc, _SCENE_FIELDS, also_known=frozenset({"robot"})),
    )
    _check_tolerance_fits(doc, scene)
    robot_node = optional(doc, "robot")  # kept as written in scene.extra; checked here
    if robot_node is not None:
        check_robot_node(robot_node)
    return scene


def check_scene(scene: Scene) -> None:
    """Refuse an in-memory design that this reader would refuse as a file.

    The app checks every edit with this before the design, the optimizer or the autosave sees
    it: the edited scene is written and read back, so exactly the reader's checks run (ranges
    from `vantage.core.model.limits`, ids, polygons, the tolerance's fit) and the message is
    the reader's, naming the field (`sensor.focal_length_mm: must be ...`). One validation
    path: a value the app takes, a file may hold, and a saved project always opens again.

    Raises:
        VantageInputError: the first problem found (no file: the message starts at the field).
    """
    try:
        data = scene_to_dict(scene)
    except ValueError as exc:  # a NaN or infinity cannot even be written
        raise VantageInputError(None, "(design)", str(exc).split(":")[0]) from None
    scene_from_dict(data)


def _check_tolerance_fits(doc: Node, scene: Scene) -> None:
    """An installation tolerance whose margin leaves the lens no image is an input error."""
    try:
        check_tolerance(scene)
    except ToleranceError as exc:
        cameras = required(doc, "cameras")  # a tolerance is set, so cameras is there
        raise required(cameras, "tolerance").error(str(exc)) from None


def scene_to_dict(scene: Scene) -> dict[str, Any]:
    """The scene as a JSON-ready dict: every field written, keys in contract order."""
    known = {
        "format": SCENE_FORMAT,
        "version": SCENE_VERSION,
        "name": scene.name,
        "floor": _floor_to_dict(scene.floor),
        "sensor": sensor_to_dict(scene.sensor),
        "cameras": _camera_rules_to_dict(scene.cameras),
        "subject": with_extras(
            {
                "height_m": number(scene.subject.height_m),
                "aim_height_m": number(scene.subject.aim_height_m),
            },
            scene.subject.extra,
        ),
        "view_check": scene.view_check,
        "objective": scene.objective,
        "paths": [walk_to_dict(w) for w in scene.walks],
    }
    return with_extras(known, scene.extra)


# --- reading parts ------------------------------------------------------------------------------


def _optional_part(doc: Node, name: str, parse: Any, default: Any) -> Any:
    node = optional(doc, name)
    return default if node is None else parse(node)


def _choice(doc: Node, name: str, choices: tuple[str, ...]) -> str:
    node = optional(doc, name)
    return choices[0] if node is None else as_choice(node, choices)


def _mount_height(node: Node | None, default: float) -> float:
    return default if node is None else float(as_ranged(node, limits.MOUNT_HEIGHT_M))


def _floor(node: Node) -> Floor:
    as_object(node)
    outline_node = optional(node, "outline")
    walls_node = optional(node, "walls")
    obstacles_node = optional(node, "obstacles")
    return Floor(
        outline=None if outline_node is None else as_polygon(outline_node),
        walls=() if walls_node is None else tuple(_wall(n) for n in walls_node.items()),
        obstacles=()
        if obstacles_node is None
        else tuple(_obstacle(n) for n in obstacles_node.items()),
        extra=extras(node, _FLOOR_FIELDS, also_known=_FLOOR_PROVENANCE),
    )


def _blocker_height(node: Node) -> float | None:
    """A wall's or obstacle's height; absent: full height (None)."""
    height = optional(node, "height_m")
    return None if height is None else as_number(height, minimum=0.0)


def _transparent(node: Node) -> bool:
    flag = optional(node, "transparent")
    return False if flag is None else as_bool(flag)


def _wall(node: Node) -> Wall:
    as_object(node)
    return Wall(
        a=as_point2(required(node, "a")),
        b=as_point2(required(node, "b")),
        height_m=_blocker_height(node),
        transparent=_transparent(node),
        extra=extras(node, _WALL_FIELDS),
    )


def _obstacle(node: Node) -> Obstacle:
    as_object(node)
    return Obstacle(
        polygon=as_polygon(required(node, "polygon")),
        height_m=_blocker_height(node),
        transparent=_transparent(node),
        extra=extras(node, _OBSTACLE_FIELDS),
    )


def _camera_rules(node: Node, sensor: Sensor) -> CameraRules:
    as_object(node)
    defaults = CameraRules()
    count_node = optional(node, "count")
    zones_node = optional(node, "zones")
    fixed_node = optional(node, "fixed")
    tolerance_node = optional(node, "tolerance")
    return CameraRules(
        count=defaults.count
        if count_node is None
        else int(as_ranged(count_node, limits.CAMERA_COUNT)),
        mount_height_m=_mount_height(optional(node, "mount_height_m"), defaults.mount_height_m),
        mount=_choice(node, "mount", ("anywhere", "walls")),  # type: ignore[arg-type]
        zones=() if zones_node is None else tuple(as_polygon(n) for n in zones_node.items()),
        fixed=() if fixed_node is None else poses_from_node(fixed_node, sensor),
        tolerance=InstallTolerance()
        if tolerance_node is None
        else tolerance_from_node(tolerance_node),
        extra=extras(node, _CAMERA_FIELDS),
    )


def _subject(node: Node) -> Subject:
    as_object(node)
    defaults = Subject()
    height_node = optional(node, "height_m")
    height = defaults.height_m if height_node is None else as_number(height_node, positive=True)
    aim_node = optional(node, "aim_height_m")
    aim = defaults.aim_height_m if aim_node is None else as_number(aim_node)
    if not 0.0 <= aim <= height:
        # Blame the aim even when it is the default (1.0 m) that does not fit a short subject.
        aim_field = aim_node or Node(None, node.key_path("aim_height_m"), node.file)
        raise aim_field.error(
            f"aim height {aim!r} m is outside the subject's body [0, {height!r}]",
            "the aim point must lie on the body",
        )
    return Subject(height_m=height, aim_height_m=aim, extra=extras(node, _SUBJECT_FIELDS))


# --- writing parts ------------------------------------------------------------------------------


def _floor_to_dict(floor: Floor) -> dict[str, Any]:
    known: dict[str, Any] = {}
    if floor.outline is not None:
        known["outline"] = polygon(floor.outline)
    known["walls"] = [
        with_extras(_blocker_dict({"a": point(w.a), "b": point(w.b)}, w), w.extra)
        for w in floor.walls
    ]
    known["obstacles"] = [
        with_extras(_blocker_dict({"polygon": polygon(o.polygon)}, o), o.extra)
        for o in floor.obstacles
    ]
    return with_extras(known, floor.extra)


def _camera_rules_to_dict(rules: CameraRules) -> dict[str, Any]:
    known: dict[str, Any] = {
        "count": int(rules.count),
        "mount_height_m": number(rules.mount_height_m),
        "mount": rules.mount,
        "zones": [polygon(z) for z in rules.zones],
        "fixed": [pose_to_dict(p) for p in rules.fixed],
    }
    if rules.tolerance.active:  # written only when set: files without one stay as they were
        known["tolerance"] = tolerance_to_dict(rules.tolerance)
    return with_extras(known, rules.extra)


def _blocker_dict(known: dict[str, Any], blocker: Wall | Obstacle) -> dict[str, Any]:
    """A wall's or obstacle's fields: the height only when it has one (absent: full height),
    `transparent` only when set, so that files written before these fields read the same."""
    if blocker.height_m is not None:
        known["height_m"] = number(blocker.height_m)
    if blocker.transparent:
        known["transparent"] = True
    return known
