"""An imported floor in a scene: a new scene around it, or an existing scene's floor replaced
(`vantage import --into`), keeping its walks, sensor and cameras and naming what no longer fits.
"""

from __future__ import annotations

import shapely
from shapely.geometry import LineString, Polygon

from vantage.core.model.scene import Floor, Scene, Sensor
from vantage.core.model.walk_merge import FIT_TOLERANCE_M, off_floor_warning

__all__ = ["off_floor_warnings", "scene_with_floor"]


def scene_with_floor(
    floor: Floor, *, into: Scene | None = None, name: str = "Imported floor"
) -> tuple[Scene, list[str]]:
    """The scene with `floor`, and warnings naming walks, fixed cameras and zones outside it.

    Args:
        floor: The imported floor.
        into: The scene whose floor to replace (walks, sensor, cameras kept); None makes a new
            scene with the default sensor and no walks.
        name: The new scene's name (ignored with `into`).
    """
    if into is None:
        return Scene(sensor=Sensor(), walks=(), name=name, floor=floor), []
    scene = into.with_changes(floor=floor)
    if floor.outline is None:
        return scene, []
    return scene, off_floor_warnings(scene, now=True, slack_m=FIT_TOLERANCE_M)


OFF_FLOOR_SLACK_M = 0.5  # a walk entering by a door starts a step outside (the demo's: 6-9 cm)


def off_floor_warnings(
    scene: Scene, *, now: bool = False, slack_m: float = OFF_FLOOR_SLACK_M
) -> list[str]:
    """Walks, fixed cameras, camera zones and walls outside the scene's floor, a line each.

    Said, not refused (a what-if may mean it), but never silent: a review's walk 150 m off the
    demo's floor was credited 0.01 and lowered the score, and a fixed camera there used up one
    of the design's cameras, without a word. `now`: the floor was just replaced (the import's
    wording). `slack_m`: how far outside the outline still counts as on it."""
    if scene.floor.outline is None:
        return []
    region = Polygon(scene.floor.outline).buffer(slack_m)
    warnings = []
    outside = [
        w.id
        for w in scene.walks
        if not shapely.contains_xy(region, [w.start[0], w.end[0]], [w.start[1], w.end[1]]).all()
    ]
    if outside:
        warnings.append(off_floor_warning(outside, len(scene.walks), now=now))
    cams = [
        p.id
        for p in scene.cameras.fixed
        if not shapely.contains_xy(region, p.position[0], p.position[1])
    ]
    if cams:
        warnings.append(f"fixed camera(s) outside the floor: {', '.join(cams)}")
    zones = [str(k) for k, z in enumerate(scene.cameras.zones) if not Polygon(z).intersects(region)]
    if zones:
        warnings.append(f"camera zone(s) outside the floor: cameras.zones[{'], ['.join(zones)}]")
    walls = [
        str(k)
        for k, w in enumerate(scene.floor.walls)
        if not LineString([w.a, w.b]).intersects(region)
    ]
    if walls:
        shown = ", ".join(walls[:12]) + (f" and {len(walls) - 12} more" if len(walls) > 12 else "")
        warnings.append(f"wall(s) wholly outside the floor: floor.walls[{shown}]")
    return warnings
