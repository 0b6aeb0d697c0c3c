"""What an import read, used and skipped, returned beside the floor it built.

A user must be able to see why a wall is missing: every importer fills one `ImportReport` with
the entities it found per layer, what each layer became (walls, obstacles, the outline) and what
was skipped and why. The CLI prints `report.lines()` to stderr; the app shows the same lines or
`report.to_dict()`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

__all__ = ["ImportReport", "LayerReport"]


@dataclass
class LayerReport:
    """One layer (DXF) or one source of geometry (a mesh slice, an image's dark lines).

    Attributes:
        name: The layer's name as written in the file.
        role: What the layer was read as: "walls", "glazing", "columns", "outline", or
            "ignored" / "unknown" (not read).
        entities: Entity counts by type, block contents included (e.g. {"LINE": 40}).
        walls: Wall segments made from this layer.
        obstacles: Obstacles made from this layer.
        skipped: Entities not used, with the reason (reason -> count).
        reason: Why the layer has its role (the rule that matched).
        outline: Whether the floor's outline came from this layer.
    """

    name: str
    role: str
    entities: dict[str, int] = field(default_factory=dict)
    walls: int = 0
    obstacles: int = 0
    skipped: dict[str, int] = field(default_factory=dict)
    reason: str = ""
    outline: bool = False  # the floor's outline came from this layer

    def count(self, entity_type: str, n: int = 1) -> None:
        self.entities[entity_type] = self.entities.get(entity_type, 0) + n

    def skip(self, reason: str, n: int = 1) -> None:
        if n > 0:
            self.skipped[reason] = self.skipped.get(reason, 0) + n


@dataclass
class ImportReport:
    """The account of one import.

    Attributes:
        source: The file (or upload) name.
        format: "dxf", "image" or "mesh".
        units: The drawing's unit as used ("mm", "m", ...), and where it came from in
            `units_source` ("$INSUNITS", "--units", "assumed").
        metres_per_unit: The scale applied to the file's coordinates.
        layers: Per layer (or source), in the order first seen.
        walls: Wall segments in the floor; `double_line_walls` of them are centre lines of two
            parallel lines, the rest single lines.
        obstacles: Obstacles in the floor.
        outline: How the outline was found, in words (e.g. "largest closed polyline on layer
            A-AREA-BNDY", "outer boundary of the walls (polygonize)", "bounding box").
        warnings: Things the user should check (implausible extents, a repaired file, ...).
        notes: Further facts (caps dropped, short pieces dropped, slices taken).
    """

    source: str
    format: str
    units: str = "m"
    units_source: str = "assumed"
    metres_per_unit: float = 1.0
    layers: list[LayerReport] = field(default_factory=list)
    walls: int = 0
    double_line_walls: int = 0
    obstacles: int = 0
    outline: str = ""
    extent_m: tuple[float, float] = (0.0, 0.0)
    warnings: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    def layer(self, name: str, role: str = "unknown") -> LayerReport:
        """The report of layer `name`, created on first use."""
        for entry in self.layers:
            if entry.name == name:
                return entry
        entry = LayerReport(name, role)
        self.layers.append(entry)
        return entry

    def warn(self, message: str) -> None:
        if message not in self.warnings:
            self.warnings.append(message)

    def lines(self) -> list[str]:
        """The report as short lines for a terminal or a panel."""
        out = [
            f"{self.source}: {self.format}, units {self.units} ({self.units_source}; "
            f"1 unit = {self.metres_per_unit:g} m), extent {self.extent_m[0]:.1f} x "
            f"{self.extent_m[1]:.1f} m",
            f"floor: {self.walls} wall segment(s) ({self.double_line_walls} from double lines), "
            f"{self.obstacles} obstacle(s); outline: {self.outline or 'none'}",
        ]
        for entry in self.layers:
            counts = ", ".join(f"{n} {t}" for t, n in sorted(entry.entities.items()))
            made = []
            if entry.walls:
                made.append(f"{entry.walls} wall(s)")
            if entry.obstacles:
                made.append(f"{entry.obstacles} obstacle(s)")
            if entry.outline:
                made.append("the outline")
            role = entry.role + (f" ({entry.reason})" if entry.reason else "")
            line = f"  layer {entry.name!r}: {role}; {counts or 'no entities'}"
            if made:
                line += " -> " + ", ".join(made)
            out.append(line)
            for reason, n in sorted(entry.skipped.items()):
                out.append(f"    skipped {n}: {reason}")
        out += [f"  note: {n}" for n in self.notes]
        out += [f"warning: {w}" for w in self.warnings]
        return out

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready copy (for the app, or a `--report` file)."""
        return {
            "source": self.source,
            "format": self.format,
            "units": self.units,
            "units_source": self.units_source,
            "metres_per_unit": self.metres_per_unit,
            "extent_m": list(self.extent_m),
            "walls": self.walls,
            "double_line_walls": self.double_line_walls,
            "obstacles": self.obstacles,
            "outline": self.outline,
            "layers": [
                {
                    "name": e.name,
                    "role": e.role,
                    "reason": e.reason,
                    "entities": dict(e.entities),
                    "walls": e.walls,
                    "obstacles": e.obstacles,
                    "skipped": dict(e.skipped),
                    "outline": e.outline,
                }
                for e in self.layers
            ],
            "warnings": list(self.warnings),
            "notes": list(self.notes),
        }
