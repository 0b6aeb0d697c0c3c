"""The plan with its cameras as a DXF drawing (ezdxf), for AutoCAD, LibreCAD or any viewer.

Written in the unit of the drawing the floor came from (`floor.source.units`, set by the DXF
import), else metres, with $INSUNITS saying which. Layers:

- VANTAGE-OUTLINE, VANTAGE-WALL, VANTAGE-GLAZING, VANTAGE-OBSTACLE: the floor plan (walls as
  LINEs, a wall's height as its DXF thickness, so 3D viewers extrude it). The names are the ones
  `dxf_import` reads back: an exported plan imports as the same floor.
- VANTAGE-CAMERA: each camera an INSERT of the block VANTAGE_CAMERA (a circle and the view
  direction, turned by the yaw) with attributes ID, HEIGHT, YAW, PITCH, LENS, SENSOR, RESOLUTION,
  OBSERVABILITY (only ID shows; the rest are in the insert's properties).
- VANTAGE-FOOTPRINT: the floor each camera sees: its view on the floor inside the outline, minus
  the walls' and obstacles' shadows at the aim height (what the app draws and the score counts).
  Each part is a closed polyline; a hole in it (the floor a column hides) is one more.
- VANTAGE-WALK and VANTAGE-WALK-LABEL: the walks, coloured by their DORI class, labelled with
  their id, observability and class.
"""

from __future__ import annotations

import io
import math
from typing import Any

import numpy as np

from vantage.core.exchange.footprints import seen_floor_parts
from vantage.core.exchange.palette import camera_color
from vantage.core.model.placements import Placements
from vantage.core.model.scene import Scene

__all__ = ["CAMERA_BLOCK", "CAMERA_ATTRIBUTES", "LAYERS", "drawing_units", "placements_dxf"]

CAMERA_BLOCK = "VANTAGE_CAMERA"
CAMERA_ATTRIBUTES = (
    "ID",
    "HEIGHT",
    "YAW",
    "PITCH",
    "LENS",
    "SENSOR",
    "RESOLUTION",
    "OBSERVABILITY",
)
# layer -> AutoCAD colour index
LAYERS = {
    "VANTAGE-OUTLINE": 8,
    "VANTAGE-WALL": 7,
    "VANTAGE-GLAZING": 4,
    "VANTAGE-OBSTACLE": 9,
    "VANTAGE-CAMERA": 1,
    "VANTAGE-FOOTPRINT": 3,
    "VANTAGE-WALK": 5,
    "VANTAGE-WALK-LABEL": 250,
}
DORI_COLOURS = {"identify": 3, "recognise": 4, "observe": 5, "detect": 2, "monitor": 30}
_UNITS = {
    "mm": (0.001, 4),
    "cm": (0.01, 5),
    "dm": (0.1, 14),
    "m": (1.0, 6),
    "in": (0.0254, 1),
    "ft": (0.3048, 2),
}


def drawing_units(scene: Scene) -> tuple[str, float, int]:
    """(unit name, metres per unit, $INSUNITS code): the floor's source drawing's, else m."""
    source = scene.floor.extra.get("source")
    name = source.get("units") if isinstance(source, dict) else None
    if name not in _UNITS:
        name = "m"
    metres, code = _UNITS[name]
    return name, metres, code


def placements_dxf(scene: Scene, placements: Placements, *, units: str | None = None) -> bytes:
    """The DXF drawing (bytes, UTF-8 text) of the scene's plan with `placements`.

    Args:
        scene: The scene (floor, walks).
        placements: Cameras and figures, e.g. `vantage.core.objective.evaluate(scene, poses)`.
        units: "mm", "cm", "m", "in" or "ft" to override the floor's drawing unit.
    """
    import ezdxf
    from ezdxf.colors import rgb2int

    name, metres, code = drawing_units(scene) if units is None else (units, *_UNITS[units])
    k = 1.0 / metres  # metres -> drawing units

    def xy(p: Any) -> tuple[float, float]:
        return (float(p[0]) * k, float(p[1]) * k)

    doc = ezdxf.new("R2010", setup=True)
    doc.header["$INSUNITS"] = code
    doc.header["$MEASUREMENT"] = 0 if name in ("in", "ft") else 1
    doc.header["$LUNITS"] = 2
    for layer, colour in LAYERS.items():
        doc.layers.add(layer, color=colour)
    msp = doc.modelspace()
    floor = scene.floor
    outline = scene.outline()
    msp.add_lwpolyline(
        [xy(p) for p in outline], close=True, dxfattribs={"layer": "VANTAGE-OUTLINE"}
    )
    for wall in floor.walls:
        attribs: dict[str, Any] = {
            "layer": "VANTAGE-GLAZING" if wall.transparent else "VANTAGE-WALL"
        }
        if wall.height_m is not None:
            attribs["thickness"] = wall.height_m * k
        msp.add_line(xy(wall.a), xy(wall.b), dxfattribs=attribs)
    for obstacle in floor.obstacles:
        attribs = {"layer": "VANTAGE-OBSTACLE"}
        if obstacle.height_m is not None:
            attribs["thickness"] = obstacle.height_m * k
        msp.add_lwpolyline([xy(p) for p in obstacle.polygon], close=True, dxfattribs=attribs)

    _camera_block(doc, k)
    for index, camera in enumerate(placements.cameras):
        pose, lens = camera.pose, camera.sensor
        ref = msp.add_blockref(
            CAMERA_BLOCK,
            xy(pose.position),
            dxfattribs={"layer": "VANTAGE-CAMERA", "rotation": float(pose.yaw_deg)},
        )
        ref.add_auto_attribs(
            {
                "ID": pose.id,
                "HEIGHT": f"{pose.position[2]:.2f} m",
                "YAW": f"{pose.yaw_deg:.1f} deg",
                "PITCH": f"{pose.pitch_deg:.1f} deg",
                "LENS": f"{lens.focal_length_mm:g} mm",
                "SENSOR": f"{lens.sensor_diagonal_mm:g} mm diagonal, {lens.aspect_ratio:.4g}:1",
                "RESOLUTION": f"{lens.resolution_px[0]}x{lens.resolution_px[1]}",
                "OBSERVABILITY": f"{camera.observability:.3f}",
            }
        )
        colour = 1 + index % 6
        true_colour = rgb2int(camera_color(index))
        for part in seen_floor_parts(scene, pose, lens):
            for ring in [part.exterior, *part.interiors]:
                msp.add_lwpolyline(
                    [xy(p) for p in ring.coords[:-1]],
                    close=True,
                    dxfattribs={
                        "layer": "VANTAGE-FOOTPRINT",
                        "color": colour,  # for viewers without true colour
                        "true_color": true_colour,  # the app's and the plan's colour
                    },
                )

    reports = {w.walk_id: w for w in placements.walks}
    text_height = 0.2 * k
    for walk in scene.walks:
        report = reports.get(walk.id)
        dori = report.dori if report else "none"
        msp.add_line(
            xy(walk.start),
            xy(walk.end),
            dxfattribs={"layer": "VANTAGE-WALK", "color": DORI_COLOURS.get(dori, 1)},
        )
        angle = math.degrees(math.atan2(walk.end[1] - walk.start[1], walk.end[0] - walk.start[0]))
        if angle > 90.0 or angle <= -90.0:
            angle -= 180.0 * np.sign(angle)  # keep labels readable, never upside down
        label = f"{walk.id} {report.observability:.2f} {dori}" if report else walk.id
        text = msp.add_text(
            label,
            height=text_height,
            dxfattribs={"layer": "VANTAGE-WALK-LABEL", "rotation": float(angle)},
        )
        text.set_placement(xy(walk.centre), align=ezdxf.enums.TextEntityAlignment.BOTTOM_CENTER)
    stream = io.StringIO()
    doc.write(stream)
    return stream.getvalue().encode("utf-8")


def _camera_block(doc: Any, k: float) -> None:
    """A camera symbol drawn pointing along +x (the insert turns it by the yaw), 0.3 m across,
    with its attribute definitions."""
    block = doc.blocks.new(CAMERA_BLOCK)
    block.add_circle((0.0, 0.0), 0.15 * k)
    block.add_lwpolyline([(0.15 * k, 0.0), (0.6 * k, 0.18 * k), (0.6 * k, -0.18 * k)], close=True)
    for row, tag in enumerate(CAMERA_ATTRIBUTES):
        block.add_attdef(
            tag,
            insert=(0.25 * k, (0.25 - 0.3 * row) * k),
            dxfattribs={
                "height": 0.25 * k if row == 0 else 0.15 * k,
                "flags": 0 if row == 0 else 1,
            },
        )
