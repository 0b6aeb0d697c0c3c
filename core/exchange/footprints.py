"""View footprints for drawings: cut to the real floor outline, and to what the walls leave seen.

`camera_footprint` clips to a box at most (the app passes the plan's bounding box); an L-shaped
hall or a concourse with a notch needs the outline itself, and a concave outline can cut one
convex footprint into several pieces. `seen_floor_parts` also removes the walls' and obstacles'
shadows (`vantage.core.floorplan.visible_region`, what the app draws), so that a printed or CAD
plan never shows a camera covering the room behind a wall.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import shapely
from shapely.geometry import Polygon

from vantage.core.floorplan.visible_region import visible_floor_region
from vantage.core.model.scene import CameraPose, Scene, Sensor

__all__ = ["MIN_PART_M2", "clip_to_outline", "seen_floor_parts"]

MIN_PART_M2 = 1e-3  # smaller pieces of seen floor are slivers along shadow edges


def clip_to_outline(
    polygon: np.ndarray | Sequence[Sequence[float]],
    outline: np.ndarray | Sequence[Sequence[float]],
) -> list[np.ndarray]:
    """The parts of `polygon` inside `outline`, each an (M, 2) counter-clockwise array without
    the closing repeat; empty when they do not meet (or `polygon` has under 3 points).

    Args:
        polygon: A floor polygon, e.g. `camera_footprint(...)`.
        outline: The floor outline (any orientation, closed or not).
    """
    pts = np.asarray(polygon, dtype=np.float64).reshape(-1, 2)
    if len(pts) < 3:
        return []
    view = shapely.make_valid(Polygon(pts))
    floor = shapely.make_valid(Polygon(np.asarray(outline, dtype=np.float64).reshape(-1, 2)))
    cut = shapely.intersection(view, floor)
    out = []
    for part in shapely.get_parts(cut):
        if not isinstance(part, Polygon) or part.is_empty or part.area <= 1e-12:
            continue
        ring = shapely.geometry.polygon.orient(part, sign=1.0).exterior
        out.append(np.asarray(ring.coords, dtype=np.float64)[:-1])
    return out


def seen_floor_parts(scene: Scene, pose: CameraPose, sensor: Sensor | None = None) -> list[Polygon]:
    """The floor `pose` sees, as counter-clockwise shapely polygons (holes clockwise): its
    footprint inside the outline minus the walls' and obstacles' shadows at the aim height, the
    rule the score and the app use. Empty when it sees no floor. Slivers under 10 cm² (where a
    shadow's edge grazes the footprint's) are left out: they are not floor anyone covers."""
    region = visible_floor_region(scene, pose, sensor)
    return [
        shapely.geometry.polygon.orient(part, sign=1.0)
        for part in shapely.get_parts(region)
        if isinstance(part, Polygon) and not part.is_empty and part.area >= MIN_PART_M2
    ]
