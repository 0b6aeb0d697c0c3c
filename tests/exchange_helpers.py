"""DXF drawings written with ezdxf the way CAD programs write them, for the import tests."""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

import ezdxf

Point = tuple[float, float]


def new_drawing(insunits: int | None = 4) -> ezdxf.document.Drawing:
    doc = ezdxf.new("R2010")
    if insunits is None:
        doc.header["$INSUNITS"] = 0
    else:
        doc.header["$INSUNITS"] = insunits
    return doc


def lines(msp, segments: Iterable[tuple[Point, Point]], layer: str, k: float = 1.0) -> None:
    for p, q in segments:
        msp.add_line((p[0] * k, p[1] * k), (q[0] * k, q[1] * k), dxfattribs={"layer": layer})


def room_segments(t: float = 0.3, door: tuple[float, float] = (4.0, 5.0)) -> list:
    """A 10 x 6 m room (outer faces), double-line walls t thick, a door in the south wall with
    jambs, and an interior wall 0.1 thick at x = 6 butting into the inner faces (T-junctions)."""
    d0, d1 = door
    return [
        ((0, 0), (d0, 0)), ((d1, 0), (10, 0)), ((10, 0), (10, 6)), ((10, 6), (0, 6)),
        ((0, 6), (0, 0)),
        ((t, t), (d0, t)), ((d1, t), (5.95, t)), ((6.05, t), (10 - t, t)),
        ((10 - t, t), (10 - t, 6 - t)), ((10 - t, 6 - t), (6.05, 6 - t)),
        ((5.95, 6 - t), (t, 6 - t)), ((t, 6 - t), (t, t)),
        ((d0, 0), (d0, t)), ((d1, 0), (d1, t)),
        ((5.95, t), (5.95, 6 - t)), ((6.05, t), (6.05, 6 - t)),
    ]  # fmt: skip


def room_drawing(path: Path, *, units: int | None = 4, k: float = 1000.0, layer="A-WALL") -> Path:
    doc = new_drawing(units)
    msp = doc.modelspace()
    lines(msp, room_segments(), layer, k)
    doc.saveas(path)
    return path
