"""View footprints cut to the real floor outline.

`camera_footprint` clips to a box at most (the app passes the plan's bounding box); an L-shaped
hall or a concourse with a notch needs the outline itself, and a concave outline can cut one
convex footprint into several pieces.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import shapely
from shapely.geometry import Polygon

__all__ = ["clip_to_outline"]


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
