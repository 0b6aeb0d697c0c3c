"""Adding walks found in a video (or a trajectory file) to a design: the one merge rule.

The app's Video panel and `vantage paths ... --into SCENE` both add walks this way, so that a
scene grown on the command line is the scene the app would have made from the same file:

- the new walks are marked as source "video" (drawn in the video colours);
- with `replace_earlier` (the default) the design's earlier video walks are dropped first, so
  a re-analysis replaces them instead of doubling them; walks drawn by hand always stay;
- an id already taken (or empty) is renamed to the first free `v1`, `v2`, ..., so no walk of
  the design is overwritten and ids stay unique.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

from vantage.core.model.scene import Scene, Walk

FIT_TOLERANCE_M = 0.01  # an end this close outside the outline still counts as on the floor

__all__ = ["off_floor_warning", "walks_off_floor", "with_video_walks"]


def with_video_walks(scene: Scene, walks: Sequence[Walk], *, replace_earlier: bool = True) -> Scene:
    """`scene` with `walks` added (as source "video"), ids renamed where they collide.

    Args:
        replace_earlier: drop the scene's earlier video walks first (a re-analysis replaces
            them rather than doubling them).
    """
    kept = [w for w in scene.walks if not (replace_earlier and w.source == "video")]
    taken = {w.id for w in kept}
    added = []
    n = 1
    for w in walks:
        ident = w.id
        if not ident or ident in taken:
            while f"v{n}" in taken:
                n += 1
            ident = f"v{n}"
        taken.add(ident)
        added.append(replace(w, id=ident, source="video"))
    return replace(scene, walks=(*kept, *added))


def walks_off_floor(scene: Scene, walks: Sequence[Walk] | None = None) -> list[str]:
    """Ids of `walks` (default: the scene's) with an end outside the scene's floor outline.

    Video walks land where their calibration's floor frame says; a calibration made in another
    frame than the plan's puts them beside the plan, where no camera sees them. A scene without
    an outline has none to be outside of.
    """
    if scene.floor.outline is None:
        return []
    import numpy as np
    import shapely
    from shapely.geometry import Polygon

    region = Polygon(scene.floor.outline).buffer(FIT_TOLERANCE_M)
    return [
        w.id
        for w in (scene.walks if walks is None else walks)
        if not shapely.contains_xy(region, *np.array([w.start, w.end]).T).all()
    ]


def off_floor_warning(ids: Sequence[str], total: int, *, now: bool = False) -> str:
    """'N walk(s) of M fall outside the floor: a, b, ...', naming at most 12."""
    shown = ", ".join(ids[:12]) + (f" and {len(ids) - 12} more" if len(ids) > 12 else "")
    fall = "now fall" if now else "fall"
    return f"{len(ids)} walk(s) of {total} {fall} outside the floor: {shown}"
