"""A DXF floor plan (ezdxf) turned into a `Floor`: walls, obstacles, outline, with a report.

Read: LINE, LWPOLYLINE and POLYLINE (bulges become arcs), ARC, CIRCLE, ELLIPSE and SPLINE
(flattened), and INSERT: block references exploded with their transforms, nested, and MINSERT
grids. Entities on layer "0" inside a block take the layer of the insert that places them (the
DXF rule plans rely on: a column block drawn on "0" and inserted on A-COLS is a column). Arcs
become chords of at most 5 degrees, the same angular steps for concentric arcs, so that the two
faces of a curved wall stay parallel piece by piece and pair.

Layers say what a line is (`LayerRules`): walls, glazing (transparent walls), columns
(obstacles), the outline, or nothing (doors, furniture, annotation). Units come from $INSUNITS
unless the caller says otherwise; coordinates are scaled to metres, the scene's unit. Walls go
through `walls.merge_wall_lines` (double lines to centre lines); the outline is the largest
closed polyline on an outline layer, else on a wall layer if it encloses the walls, else the
walls' outer boundary, else their bounding box.

A file that ezdxf cannot read is handed to `ezdxf.recover`, which repairs what it can (the
report says so); what it cannot read either is one `VantageInputError` line.
"""

from __future__ import annotations

import fnmatch
import io
import math
import os
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import shapely
from shapely.geometry import Polygon

from vantage.core.exchange.report import ImportReport
from vantage.core.exchange.sources import (
    FILE_FIELD,
    PlanSource,
    Source,
    describe_content,
    read_source,
    sniff,
)
from vantage.core.exchange.walls import (
    enclosed_share,
    merge_wall_lines,
    outline_from_walls,
    polygon_points,
)
from vantage.core.io import VantageInputError
from vantage.core.model.scene import Floor, Obstacle, Wall

if TYPE_CHECKING:
    from ezdxf.document import Drawing

__all__ = [
    "DEFAULT_LAYER_RULES",
    "UNIT_METRES",
    "LayerRules",
    "parse_layer_rules",
    "read_dxf",
]

# Metres per unit for the units a user may name.
UNIT_METRES = {"mm": 0.001, "cm": 0.01, "dm": 0.1, "m": 1.0, "in": 0.0254, "ft": 0.3048}
# $INSUNITS codes (DXF reference) to names and metres per unit.
_INSUNITS = {
    1: ("in", 0.0254),
    2: ("ft", 0.3048),
    3: ("mi", 1609.344),
    4: ("mm", 0.001),
    5: ("cm", 0.01),
    6: ("m", 1.0),
    7: ("km", 1000.0),
    8: ("microinch", 0.0254e-6),
    9: ("mil", 0.0254e-3),
    10: ("yd", 0.9144),
    11: ("angstrom", 1e-10),
    12: ("nm", 1e-9),
    13: ("micron", 1e-6),
    14: ("dm", 0.1),
    15: ("dam", 10.0),
    16: ("hm", 100.0),
    21: ("us-ft", 1200.0 / 3937.0),
}
_INSUNITS_CODE = {"in": 1, "ft": 2, "mm": 4, "cm": 5, "m": 6, "dm": 14}

ARC_STEP_RAD = math.radians(5.0)
MAX_NESTING = 16
PLAUSIBLE_EXTENT_M = (1.0, 2000.0)  # a floor plan's longer side

ROLES = ("walls", "glazing", "columns", "outline", "ignored")


@dataclass(frozen=True)
class LayerRules:
    """Which layers are what, first matching rule wins.

    Attributes:
        rules: (role, reason, patterns); a pattern is a case-insensitive substring of the
            layer's name (`contains=True`) or an fnmatch glob matched against the whole name.
        contains: Substring matching (the default filter) or whole-name globs (`--layers`).
        what_else: The role of layers no rule matches, and why.
    """

    rules: tuple[tuple[str, str, tuple[str, ...]], ...]
    contains: bool = True
    what_else: tuple[str, str] = ("unknown", "not a wall, column or outline layer name")

    def role(self, layer: str) -> tuple[str, str]:
        key = _fold(layer)
        for role, reason, patterns in self.rules:
            for pattern in patterns:
                if (pattern in key) if self.contains else fnmatch.fnmatchcase(key, pattern):
                    return role, reason
        return self.what_else


def _fold(name: str) -> str:
    """Upper case with German umlauts spelled out (WÄNDE and WAENDE are one name)."""
    out = name.upper()
    for umlaut, spelled in (("Ä", "AE"), ("Ö", "OE"), ("Ü", "UE"), ("ß", "SS")):
        out = out.replace(umlaut, spelled)
    return out


# Names real plans use (AIA/NCS "A-WALL", German "MAUER/WAND/WAENDE", French "MUR").
# Glazing and doors come before walls: "A-WALL-GLAZ" is glazing, "A-WALL-DOOR" a door.
DEFAULT_LAYER_RULES = LayerRules(
    rules=(
        ("ignored", "doors are openings", ("DOOR", "TUER", "PORTE", "A-DOOR")),
        ("ignored", "furniture", ("FURN", "MOEBEL", "MOBILIER", "EQUIP", "EQPM")),
        ("glazing", "glazing: transparent walls", ("WINDOW", "GLAZ", "FENSTER", "FENETRE")),
        ("columns", "columns", ("COLUMN", "STUETZE", "A-COLS", "S-COLS", "PILLAR", "PFEILER")),
        ("columns", "obstacles", ("OBSTACLE",)),
        ("outline", "outline", ("OUTLINE", "BOUNDARY", "BNDY", "PERIMETER", "UMRISS")),
        ("walls", "walls", ("WALL", "MAUER", "WAND", "WAENDE", "MUR", "A-WALL")),
        ("ignored", "annotation", ("TEXT", "DIM", "ANNO", "HATCH", "DEFPOINTS", "VIEWPORT")),
    )
)


def parse_layer_rules(specs: Sequence[str]) -> LayerRules:
    """Rules from `--layers` items: `ROLE=NAME[,NAME...]` or a bare `NAME` (walls).

    Roles: walls, glazing, columns, outline. Names are whole layer names, case-insensitive,
    with `*` and `?` wildcards. Only the named layers are read.

    Raises:
        VantageInputError: an unknown role or an empty name, with the item named.
    """
    rules = []
    for spec in specs:
        role, _, names = spec.rpartition("=")
        role = role.strip().lower() or "walls"
        if role in ("column", "obstacles", "obstacle"):
            role = "columns"
        if role not in ROLES[:4]:
            raise VantageInputError(
                None, "--layers", f"{spec}: unknown role {role!r}",
                "use walls=, glazing=, columns= or outline=",
            )  # fmt: skip
        patterns = tuple(_fold(n.strip()) for n in names.split(",") if n.strip())
        if not patterns:
            raise VantageInputError(None, "--layers", f"{spec}: no layer name given")
        rules.append((role, f"{role} (--layers)", patterns))
    return LayerRules(tuple(rules), contains=False, what_else=("unknown", "not in --layers"))


# --- geometry of entities -----------------------------------------------------------------------


@dataclass
class _Curve:
    layer: str
    kind: str  # the entity type it came from
    points: np.ndarray  # (n, 3) in the space it was read in
    closed: bool
    thickness: float = 0.0  # the entity's extrusion (drawing units): a wall's or column's height


@dataclass
class _Block:
    curves: list[_Curve] = field(default_factory=list)
    skipped: list[tuple[str, str, str]] = field(default_factory=list)  # (layer, type, reason)
    counts: list[tuple[str, str]] = field(default_factory=list)  # (layer, type) per entity


_SKIP_REASONS = {
    "TEXT": "text",
    "MTEXT": "text",
    "ATTRIB": "text",
    "ATTDEF": "text",
    "DIMENSION": "dimensions",
    "ARC_DIMENSION": "dimensions",
    "LEADER": "annotation",
    "MULTILEADER": "annotation",
    "MLEADER": "annotation",
    "HATCH": "fills are not read (the lines around them are)",
    "SOLID": "fills are not read (the lines around them are)",
    "WIPEOUT": "fills are not read (the lines around them are)",
    "POINT": "points",
    "IMAGE": "raster images",
    "3DFACE": "3D geometry",
    "3DSOLID": "3D geometry",
    "MESH": "3D geometry",
    "REGION": "3D geometry",
    "BODY": "3D geometry",
    "VIEWPORT": "viewports",
}


def _arc_points(
    centre: tuple[float, float], radius: float, start: float, sweep: float
) -> np.ndarray:
    n = max(1, math.ceil(abs(sweep) / ARC_STEP_RAD - 1e-9))
    angles = start + sweep * np.arange(n + 1) / n
    return np.stack(
        [centre[0] + radius * np.cos(angles), centre[1] + radius * np.sin(angles)], axis=1
    )


def _bulged(points: np.ndarray, bulges: np.ndarray, closed: bool) -> np.ndarray:
    """Polyline vertices (n, 2) with bulges: arcs become chords."""
    n = len(points)
    if not np.any(bulges) or n < 2:
        return points
    out = [points[:1]]
    count = n if closed else n - 1
    for k in range(count):
        p, q, bulge = points[k], points[(k + 1) % n], float(bulges[k])
        if bulge == 0.0:
            out.append(q[None, :])
            continue
        chord = q - p
        half = float(np.hypot(*chord)) / 2.0
        if half == 0.0:
            continue
        left = np.array([-chord[1], chord[0]]) / (2.0 * half)
        centre = (p + q) / 2.0 + left * half * (1.0 - bulge * bulge) / (2.0 * bulge)
        radius = half * (1.0 + bulge * bulge) / (2.0 * abs(bulge))
        start = math.atan2(p[1] - centre[1], p[0] - centre[0])
        arc = _arc_points((centre[0], centre[1]), radius, start, 4.0 * math.atan(bulge))
        arc[-1] = q
        out.append(arc[1:])
    result = np.concatenate(out)
    if closed and len(result) > 1 and np.allclose(result[0], result[-1]):
        result = result[:-1]
    return result


def _to_wcs(points2: np.ndarray, elevation: float, extrusion: Any) -> np.ndarray:
    """OCS points (planar entities) to the space's 3D coordinates."""
    pts = np.concatenate([points2, np.full((len(points2), 1), float(elevation))], axis=1)
    ex = tuple(float(v) for v in extrusion)
    if abs(ex[0]) < 1e-12 and abs(ex[1]) < 1e-12 and ex[2] > 0:
        return pts
    from ezdxf.math import OCS

    ocs = OCS(ex)
    return np.array([tuple(v) for v in ocs.points_to_wcs(pts.tolist())], dtype=np.float64)


def _entity_curves(entity: Any, flatten_distance: float) -> list[tuple[np.ndarray, bool]] | str:
    """The entity's curves in its space's coordinates, or the reason it is not read."""
    kind = entity.dxftype()
    dxf = entity.dxf
    if kind == "LINE":
        return [(np.array([tuple(dxf.start), tuple(dxf.end)], dtype=np.float64), False)]
    if kind == "LWPOLYLINE":
        xyb = np.array(list(entity.get_points("xyb")), dtype=np.float64).reshape(-1, 3)
        closed = bool(entity.closed)
        pts = _bulged(xyb[:, :2], xyb[:, 2], closed)
        return [(_to_wcs(pts, dxf.elevation, dxf.extrusion), closed)]
    if kind == "POLYLINE":
        if entity.is_poly_face_mesh or entity.is_polygon_mesh:
            return "polyface and polygon meshes are 3D geometry"
        rows = [(*v.dxf.location, v.dxf.bulge) for v in entity.vertices]
        if not rows:
            return "a polyline without vertices"
        data = np.array(rows, dtype=np.float64).reshape(-1, 4)
        closed = bool(entity.is_closed)
        if entity.is_3d_polyline:
            return [(data[:, :3], closed)]
        pts = _bulged(data[:, :2], data[:, 3], closed)
        elevation = float(dxf.elevation[2]) if dxf.hasattr("elevation") else 0.0
        return [(_to_wcs(pts, elevation, dxf.extrusion), closed)]
    if kind in ("ARC", "CIRCLE"):
        c = dxf.center
        if kind == "CIRCLE":
            start, sweep, closed = 0.0, 2.0 * math.pi, True
        else:
            start = math.radians(dxf.start_angle)
            sweep = (math.radians(dxf.end_angle) - start) % (2.0 * math.pi) or 2.0 * math.pi
            closed = False
        pts = _arc_points((c[0], c[1]), float(dxf.radius), start, sweep)
        if closed:
            pts = pts[:-1]
        return [(_to_wcs(pts, c[2], dxf.extrusion), closed)]
    if kind in ("ELLIPSE", "SPLINE"):
        from ezdxf import path

        try:
            curve = path.make_path(entity)
            pts = np.array([tuple(v) for v in curve.flattening(flatten_distance)])
        except Exception as exc:  # ezdxf raises several types on broken curve data
            return f"curve could not be flattened ({type(exc).__name__})"
        if len(pts) < 2:
            return "degenerate curve"
        closed = bool(np.allclose(pts[0], pts[-1]))
        return [(pts[:-1] if closed else pts, closed)]
    return _SKIP_REASONS.get(
        kind, "not plan geometry (read: lines, polylines, arcs, circles, block inserts)"
    )


def _thickness(entity: Any) -> float:
    """DXF's thickness (group code 39): how far a line or polyline is extruded, i.e. the
    height of the wall or column it draws (what `dxf_export` writes; 0 or absent: none)."""
    try:
        value = float(entity.dxf.thickness) if entity.dxf.hasattr("thickness") else 0.0
    except (TypeError, ValueError, AttributeError):
        return 0.0
    return abs(value) if math.isfinite(value) else 0.0


class _Reader:
    """Walks model space, exploding block references, and collects curves per layer."""

    def __init__(self, doc: Drawing, flatten_distance: float):
        self.doc = doc
        self.flatten_distance = flatten_distance
        self.blocks: dict[str, _Block | str] = {}

    def read(self, entities: Iterable[Any]) -> _Block:
        return self._read_space(entities, depth=0)

    def _read_space(self, entities: Iterable[Any], depth: int) -> _Block:
        out = _Block()
        for entity in entities:
            kind = entity.dxftype()
            layer = str(entity.dxf.layer) if entity.dxf.hasattr("layer") else "0"
            out.counts.append((layer, kind))
            if kind == "INSERT":
                self._insert(entity, layer, out, depth)
                continue
            curves = _entity_curves(entity, self.flatten_distance)
            if isinstance(curves, str):
                out.skipped.append((layer, kind, curves))
                continue
            thickness = _thickness(entity)
            for points, closed in curves:
                out.curves.append(_Curve(layer, kind, points, closed, thickness))
        return out

    def _block(self, name: str, depth: int) -> _Block | str:
        cached = self.blocks.get(name)
        if cached is not None:
            return cached
        if depth >= MAX_NESTING:
            return f"block inserts nested deeper than {MAX_NESTING} levels"
        layout = self.doc.blocks.get(name)
        if layout is None:
            return f"block {name!r} is not defined in the file"
        if layout.block is not None and (layout.block.is_xref or layout.block.is_xref_overlay):
            return f"block {name!r} is an external reference (not in this file)"
        self.blocks[name] = f"block {name!r} inserts itself"  # a cycle meets this marker
        block = self._read_space(layout, depth + 1)
        self.blocks[name] = block
        return block

    def _insert(self, insert: Any, layer: str, out: _Block, depth: int) -> None:
        name = str(insert.dxf.name)
        block = self._block(name, depth)
        if isinstance(block, str):
            out.skipped.append((layer, "INSERT", block))
            return
        inserts = list(insert.multi_insert()) if insert.mcount > 1 else [insert]
        for placed in inserts:
            matrix = np.array(list(placed.matrix44()), dtype=np.float64).reshape(4, 4)
            for curve in block.curves:
                pts = curve.points @ matrix[:3, :3] + matrix[3, :3]
                own = layer if curve.layer == "0" else curve.layer
                out.curves.append(_Curve(own, curve.kind, pts, curve.closed, curve.thickness))
            for item_layer, kind in block.counts:
                out.counts.append((layer if item_layer == "0" else item_layer, kind))
            for item_layer, kind, reason in block.skipped:
                out.skipped.append((layer if item_layer == "0" else item_layer, kind, reason))


# --- the document -------------------------------------------------------------------------------


def _load_document(source: PlanSource, report: ImportReport) -> Drawing:
    import ezdxf
    from ezdxf import recover
    from ezdxf.lldxf.const import DXFError

    kind = sniff(source.data)
    if kind not in ("dxf", "dxf-binary"):
        hint = {
            "png": "use --format image",
            "jpeg": "use --format image",
            "dwg": "export it from the CAD program as DXF",
            "glb": "use --format mesh",
            "ply": "use --format mesh",
            "stl": "use --format mesh",
            "obj": "use --format mesh",
        }.get(kind, "give a DXF file (ASCII or binary)")
        if kind == "unknown" and b"SECTION" in source.data[:4096]:
            kind = "dxf"  # a header mangled in front of a DXF body: let recover try
        else:
            raise VantageInputError(
                source.name, FILE_FIELD, f"is {describe_content(kind)}, not a DXF file", hint
            )
    try:
        if kind == "dxf-binary":
            from ezdxf.document import Drawing
            from ezdxf.lldxf.tagger import binary_tags_loader

            return Drawing.load(binary_tags_loader(source.data, errors="surrogateescape"))
        from ezdxf.filemanagement import dxf_stream_info

        info = dxf_stream_info(io.StringIO(source.data[:65536].decode("utf-8", "ignore")))
        text = source.data.decode(info.encoding, errors="surrogateescape")
        return ezdxf.read(io.StringIO(text))
    # StopIteration: ezdxf's header sniffing runs off the end of a file cut inside its header.
    except (
        DXFError,
        ValueError,
        IndexError,
        KeyError,
        TypeError,
        UnicodeError,
        EOFError,
        StopIteration,
    ):
        pass
    try:
        doc, auditor = recover.read(io.BytesIO(source.data))
    except Exception as exc:  # recover gives up with several types; all mean "unreadable"
        raise VantageInputError(
            source.name,
            FILE_FIELD,
            f"is not a readable DXF file, and ezdxf.recover could not repair it "
            f"({type(exc).__name__}: {str(exc)[:120]})",
            "open it in the CAD program and save it again as DXF",
        ) from None
    fixes = len(auditor.fixes) + len(auditor.errors)
    report.warn(
        f"the file is damaged; ezdxf.recover read it and repaired {fixes} problem(s): check "
        "that nothing is missing"
    )
    return doc


def _units(doc: Drawing, units: str | None, report: ImportReport, source: PlanSource) -> float:
    if units is not None:
        if units not in UNIT_METRES:
            raise VantageInputError(
                source.name, "--units", f"unknown unit {units!r}", "use mm, cm, m, in or ft"
            )
        report.units, report.units_source = units, "--units"
        return UNIT_METRES[units]
    code = int(doc.header.get("$INSUNITS", 0) or 0)
    if code in _INSUNITS:
        name, scale = _INSUNITS[code]
        report.units, report.units_source = name, f"$INSUNITS {code}"
        return scale
    report.units = "m"
    report.units_source = (
        "assumed: the file gives no units ($INSUNITS 0)"
        if code == 0
        else f"assumed: $INSUNITS {code} is not a length unit"
    )
    return 1.0


def _likely_unit(extent_units: float) -> str | None:
    """The unit under which a drawing `extent_units` long is a plausible floor (5-500 m)."""
    for name in ("mm", "cm", "m", "in", "ft"):
        size = extent_units * UNIT_METRES[name]
        if 5.0 <= size <= 500.0:
            return name
    return None


def read_dxf(
    source: Source,
    *,
    name: str | None = None,
    units: str | None = None,
    layers: LayerRules | Sequence[str] | None = None,
    wall_height_m: float | None = None,
    max_wall_thickness_m: float = 0.6,
) -> tuple[Floor, ImportReport]:
    """Read a DXF floor plan.

    Args:
        source: A path, or the file's bytes (an upload).
        name: The name to report it by (default: the path, or "upload").
        units: "mm", "cm", "m", "in" or "ft" to override $INSUNITS.
        layers: Which layers are what (`parse_layer_rules` items or `LayerRules`); default
            `DEFAULT_LAYER_RULES`.
        wall_height_m: The height of walls the drawing gives none (DXF thickness 0, or absent);
            None: full height. A line's or polyline's thickness is its wall's or column's height.
        max_wall_thickness_m: The thickest wall whose two faces are merged into a centre line.

    Returns:
        The floor (metres) and the report of what was read, used and skipped.

    Raises:
        VantageInputError: the file is not a DXF, cannot be read or repaired, is empty, or has
            no wall layer (the message lists the layers there are).
    """
    plan = read_source(source, name=name)
    try:
        rules = (
            DEFAULT_LAYER_RULES
            if layers is None
            else layers
            if isinstance(layers, LayerRules)
            else parse_layer_rules(layers)
        )
    except VantageInputError as exc:
        raise exc.with_file(plan.name) from None
    report = ImportReport(source=plan.name, format="dxf")
    doc = _load_document(plan, report)
    scale = _units(doc, units, report, plan)
    report.metres_per_unit = scale
    reader = _Reader(doc, flatten_distance=0.01 / scale)
    space = reader.read(doc.modelspace())
    if not space.counts:
        raise VantageInputError(
            plan.name, FILE_FIELD, "the drawing is empty (no entities in model space)"
        )

    roles: dict[str, tuple[str, str]] = {}

    def role_of(layer: str) -> tuple[str, str]:
        if layer not in roles:
            roles[layer] = rules.role(layer)
            entry = report.layer(layer, roles[layer][0])
            entry.reason = roles[layer][1]
        return roles[layer]

    for layer, kind in space.counts:
        role_of(layer)
        report.layer(layer).count(kind)
    for layer, kind, reason in space.skipped:
        report.layer(layer).skip(f"{kind}: {reason}")

    wall_pts: list[np.ndarray] = []  # each curve's points, closed curves with the first again
    wall_group: list[int] = []
    wall_layer: list[int] = []
    wall_thickness: list[float] = []
    layer_index: dict[str, int] = {}
    closed_outline: list[tuple[Polygon, str]] = []
    closed_walls: list[tuple[np.ndarray, str]] = []
    column_polygons: list[tuple[Polygon, str]] = []
    column_lines: list[tuple[np.ndarray, str]] = []
    column_heights: list[float] = []  # per closed column shape (0: none drawn)
    for curve in space.curves:
        role, _ = role_of(curve.layer)
        if role in ("ignored", "unknown"):
            entry = report.layer(curve.layer)
            entry.skip(f"{curve.kind}: {role} layer ({entry.reason})")
            continue
        pts = curve.points[:, :2]
        if len(pts) < 2:
            report.layer(curve.layer).skip(f"{curve.kind}: a single point")
            continue
        if role in ("walls", "glazing"):
            wall_pts.append(np.concatenate([pts, pts[:1]]) if curve.closed else pts)
            wall_group.append(1 if role == "glazing" else 0)
            wall_layer.append(layer_index.setdefault(curve.layer, len(layer_index)))
            wall_thickness.append(curve.thickness * scale)
            if curve.closed and len(pts) >= 3:
                closed_walls.append((pts * scale, curve.layer))
        elif role == "columns":
            if curve.closed and len(pts) >= 3:
                column_polygons.append((_polygon(pts * scale), curve.layer))
                column_heights.append(curve.thickness * scale)
            else:
                column_lines.append((pts * scale, curve.layer))
        elif role == "outline":
            if curve.closed and len(pts) >= 3:
                closed_outline.append((_polygon(pts * scale), curve.layer))
            else:
                report.layer(curve.layer).skip(f"{curve.kind}: open line on an outline layer")

    if not wall_pts:
        existing = ", ".join(sorted({layer for layer, _ in space.counts})) or "none"
        raise VantageInputError(
            plan.name,
            "layers",
            f"no wall layer found (layers in the file: {existing})",
            "name the wall layers with --layers walls=NAME[,NAME]",
        )

    # All wall curves' segments at once: consecutive points, none across two curves.
    points = np.concatenate(wall_pts) * scale
    sizes = np.array([len(p) for p in wall_pts])
    last = np.cumsum(sizes) - 1
    inner = np.ones(len(points), dtype=bool)
    inner[last] = False
    a, b = points[inner], points[np.flatnonzero(inner) + 1]
    group = np.repeat(np.array(wall_group), sizes - 1)
    src_layer = np.repeat(np.array(wall_layer), sizes - 1)
    src_height = np.repeat(np.array(wall_thickness), sizes - 1)
    merged = merge_wall_lines(a, b, group, max_thickness_m=max_wall_thickness_m)
    names = {i: n for n, i in layer_index.items()}
    heights: list[float | None] = [wall_height_m] * merged.count
    if merged.count:
        tree = shapely.STRtree(shapely.linestrings(np.stack([a, b], axis=1)))
        mids = shapely.points((merged.a + merged.b) / 2.0)
        nearest = tree.query_nearest(mids, all_matches=False)[1]
        for i, k in enumerate(nearest):
            report.layer(names[int(src_layer[k])]).walls += 1
            if src_height[k] > 0:  # the drawing's own height wins over the default
                heights[i] = _round(src_height[k])
    walls = tuple(
        Wall(
            a=(_round(p[0]), _round(p[1])),
            b=(_round(q[0]), _round(q[1])),
            height_m=h,
            transparent=bool(g == 1),
        )
        for p, q, g, h in zip(merged.a, merged.b, merged.group, heights, strict=True)
    )
    drawn_heights = int(np.count_nonzero(src_height[nearest] > 0)) if merged.count else 0
    report.walls = len(walls)
    report.double_line_walls = int(np.count_nonzero(merged.thickness > 0))
    report.notes.append(
        f"{merged.pairs} double-line pair(s) merged into centre lines; {merged.caps} cap(s) "
        f"and {merged.short} piece(s) under 1 cm dropped"
    )

    if drawn_heights:
        report.notes.append(
            f"{drawn_heights} wall(s) took their height from the drawing's thickness"
        )
    obstacles = _columns(column_polygons, column_lines, report, column_heights)
    outline = _outline(
        closed_outline, closed_walls, merged, obstacles, max_wall_thickness_m, report
    )
    _check_extent(outline, report, scale)
    floor = Floor(
        outline=outline,
        walls=walls,
        obstacles=obstacles,
        extra={
            "source": {
                "file": os.path.basename(plan.name),
                "format": "dxf",
                "units": report.units if report.units in _INSUNITS_CODE else "m",
            }
        },
    )
    return floor, report


def _round(value: float) -> float:
    # Micrometres: below any drawing's precision, and the files read without float noise.
    return round(float(value), 6) + 0.0


def _polygon(pts: np.ndarray) -> Polygon:
    poly = Polygon(pts)
    if not poly.is_valid:
        poly = shapely.make_valid(poly)
        parts = [g for g in shapely.get_parts(poly) if isinstance(g, Polygon)]
        poly = max(parts, key=lambda g: g.area) if parts else Polygon()
    return poly


def _columns(
    polygons: list[tuple[Polygon, str]],
    lines: list[tuple[np.ndarray, str]],
    report: ImportReport,
    drawn_heights: Sequence[float] = (),
) -> tuple[Obstacle, ...]:
    """Closed shapes on column layers, and what their open lines enclose, as obstacles
    (overlapping outlines, e.g. a square drawn around a circle, become one). A column drawn
    with a thickness has that height (the tallest of its shapes); otherwise full height."""
    heights = list(drawn_heights) + [0.0] * (len(polygons) - len(drawn_heights))
    kept = [k for k, (p, _) in enumerate(polygons) if p.area > 1e-6]
    shapes = [polygons[k] for k in kept]
    shape_heights = [heights[k] for k in kept]
    if lines:
        strings = shapely.linestrings([pts for pts, _ in lines]) if len(lines) else []
        faces = shapely.get_parts(
            shapely.polygonize(shapely.get_parts(shapely.unary_union(strings)))
        )
        tree = shapely.STRtree(strings)
        used = np.zeros(len(lines), dtype=bool)
        for face in faces:
            hits = tree.query(face.boundary, predicate="intersects")
            used[hits] = True
            shapes.append((face, lines[int(hits[0])][1] if len(hits) else lines[0][1]))
            shape_heights.append(0.0)
        for k in np.flatnonzero(~used):
            report.layer(lines[k][1]).skip("open lines on a column layer that enclose nothing")
    if not shapes:
        return ()
    union = shapely.unary_union([p for p, _ in shapes])
    tree = shapely.STRtree([p for p, _ in shapes])
    obstacles = []
    for part in shapely.get_parts(union):
        if not isinstance(part, Polygon) or part.area < 1e-4:
            continue
        layer = shapes[int(tree.query(part.representative_point())[0])][1]
        report.layer(layer).obstacles += 1
        inside = tree.query(part, predicate="intersects")
        height = max((shape_heights[int(k)] for k in inside), default=0.0)
        obstacles.append(
            Obstacle(
                polygon=polygon_points(Polygon(part.exterior)),
                height_m=_round(height) if height > 0 else None,
            )
        )
    report.obstacles = len(obstacles)
    return tuple(obstacles)


def _outline(
    closed_outline: list[tuple[Polygon, str]],
    closed_walls: list[tuple[np.ndarray, str]],
    merged: Any,
    obstacles: tuple[Obstacle, ...],
    max_thickness: float,
    report: ImportReport,
) -> tuple[tuple[float, float], ...]:
    usable = [(p, layer) for p, layer in closed_outline if p.area > 1.0]
    if usable:
        poly, layer = max(usable, key=lambda item: item[0].area)
        report.outline = f"largest closed polyline on outline layer {layer!r}"
        report.layer(layer).outline = True
        return polygon_points(poly)
    if closed_walls:
        polygons = [(_polygon(pts), layer) for pts, layer in closed_walls]
        poly, layer = max(polygons, key=lambda item: item[0].area)
        if poly.area > 1.0 and enclosed_share(poly, merged.a, merged.b, max_thickness) >= 0.9:
            report.outline = f"largest closed polyline on wall layer {layer!r}"
            report.layer(layer).outline = True
            return polygon_points(poly)
    poly, how = outline_from_walls(merged.a, merged.b)
    if poly is not None:
        report.outline = how
        return polygon_points(poly)
    pts = np.concatenate([merged.a, merged.b, *[np.asarray(o.polygon) for o in obstacles]]).reshape(
        -1, 2
    )
    x0, y0 = pts.min(axis=0)
    x1, y1 = pts.max(axis=0)
    if x1 - x0 < 1e-3 or y1 - y0 < 1e-3:
        x0, y0, x1, y1 = x0 - 0.5, y0 - 0.5, x1 + 0.5, y1 + 0.5
    report.outline = "bounding box of the walls (no closed outline found)"
    return ((x0, y0), (x1, y0), (x1, y1), (x0, y1))


def _check_extent(
    outline: tuple[tuple[float, float], ...], report: ImportReport, scale: float
) -> None:
    pts = np.asarray(outline)
    size = pts.max(axis=0) - pts.min(axis=0)
    report.extent_m = (float(size[0]), float(size[1]))
    longest = float(size.max())
    low, high = PLAUSIBLE_EXTENT_M
    if low <= longest <= high:
        return
    likely = _likely_unit(longest / scale)
    guess = (
        f"; the drawing is probably in {likely} (re-import with --units {likely})"
        if likely and likely != report.units
        else ""
    )
    report.warn(
        f"the floor is {size[0]:.6g} x {size[1]:.6g} m with units {report.units} "
        f"({report.units_source}), implausible for a floor plan{guess}"
    )
