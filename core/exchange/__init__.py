"""Floor plans in, drawings out: other formats turned into Vantage's objects and back.

One format, one module (like trimesh's `exchange/`), each returning what it read together with
a report of what it used and skipped:

- `dxf_import.read_dxf`: a DXF drawing's layers into walls, obstacles and the outline;
- `image_import.read_image`: a PNG/JPG plan as a scaled underlay, walls traced on request;
- `mesh_import.read_mesh`: a building mesh (OBJ, GLB, STL, PLY) sliced into walls and obstacles;
- `plan_import.read_floor_plan`: any of them, the format from the content;
- `floor_swap.scene_with_floor`: a new scene around a floor, or a scene's floor replaced;
- `dxf_export.placements_dxf`: the plan with cameras, footprints and walks as DXF;
- `plan_drawing.plan_drawing`: a printable plan (PNG, PDF with schedules, SVG);
- `footprints.clip_to_outline`: a view footprint cut to the real floor outline;
  `footprints.seen_floor_parts`: the floor a camera sees, walls' shadows removed.

Readers take a path or bytes (an upload) and return `(Floor, ImportReport)`; writers return
bytes. Heavy libraries (ezdxf, OpenCV, trimesh, matplotlib) load when a function needs them.
"""

from __future__ import annotations

from vantage.core.exchange.floor_swap import off_floor_warnings, scene_with_floor
from vantage.core.exchange.footprints import clip_to_outline, seen_floor_parts
from vantage.core.exchange.plan_import import read_floor_plan
from vantage.core.exchange.report import ImportReport, LayerReport

__all__ = [
    "ImportReport",
    "LayerReport",
    "clip_to_outline",
    "seen_floor_parts",
    "read_floor_plan",
    "off_floor_warnings",
    "scene_with_floor",
]
