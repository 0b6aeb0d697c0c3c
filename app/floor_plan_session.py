"""The Floor plan panel's work without viser: open a DXF, image or mesh plan; draw the plan out.

`FloorPlanSession` is shared by every browser on the server. Opening a file reads it with
`vantage.core.exchange.read_floor_plan` and puts the floor into the design with
`scene_with_floor(floor, into=scene)` (walks, lens and cameras kept; the warnings name what now
falls outside). Nothing touches the design until a file has been read whole: a bad file is one
`VantageInputError` line and the design stays as it was.

**Which format.** The file's name says what the user meant, its first bytes what it is. When
the suffix names a format (`.dxf`, `.png`, `.obj`, ...) that format is read, and content of
another known kind is refused by name ("plan.dxf: (file): is a PNG image, not a DXF drawing"),
as `vantage import --format` does; an unknown suffix falls back to the content.

**Images need a scale** ("click two points, type the distance"): an image upload is held as a
`PendingImage` and drawn beside the floor plan (`ImagePlane.beside`), where two clicks give two
pixels; with their distance on the floor, `apply_scale` imports it (embedded in the scene, as
uploads have no path). Once imported, the same can be done again on the scene's own underlay
(its pixels are `floor.underlay`'s, which an embedded upload may have downscaled).

**Drawings out** come from one `Snapshot` (`DesignState.shown()`), so the figures drawn belong
to the scene drawn: `placements_dxf` for CAD, `plan_drawing(..., "pdf")` to print (its heatmap
is computed there with the placed cameras fixed, as `vantage export` does).
"""

from __future__ import annotations

import base64
import logging
import math
import threading
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from vantage.app.state import DesignState, Snapshot
from vantage.core.exchange import read_floor_plan, scene_with_floor
from vantage.core.exchange.image_import import image_size, image_to_floor
from vantage.core.exchange.plan_import import FILE_FIELD, plan_format
from vantage.core.exchange.sources import MAX_PLAN_BYTES
from vantage.core.io import VantageInputError
from vantage.core.model.scene import Floor, Scene

log = logging.getLogger(__name__)

DRAWING_UNITS = ("mm", "cm", "m", "in", "ft")
PREVIEW_GAP_M = 2.0  # between the floor plan and an image waiting for its scale
MIN_PREVIEW_M = 6.0


@dataclass(frozen=True)
class ImagePlane:
    """Where an image lies on the floor, as `floor.underlay` places it.

    Pixels are corner-based, x right and y down from the image's top-left corner (the
    convention of `vantage import --scale-points`): pixel (u, v) lies at
    origin + m_per_px (u e_u + v e_v), e_u = (cos r, sin r), e_v = (sin r, -cos r).
    """

    size_px: tuple[int, int]
    origin: tuple[float, float]  # the image's top-left corner on the floor (m)
    m_per_px: float
    rotation_deg: float = 0.0

    @classmethod
    def of_underlay(cls, underlay: Mapping[str, Any]) -> ImagePlane:
        w, h = (int(v) for v in underlay["size_px"])
        ox, oy = (float(v) for v in underlay["origin"])
        return cls(
            (w, h), (ox, oy), float(underlay["m_per_px"]), float(underlay.get("rotation_deg", 0))
        )

    @classmethod
    def beside(cls, scene: Scene, size_px: tuple[int, int]) -> ImagePlane:
        """Left (-x) of the floor plan, as tall as the plan (at least 6 m): a preview of an
        image that has no scale yet (the video's first frame lies on the right)."""
        outline = np.asarray(scene.outline(), dtype=np.float64)
        x0, y0 = outline.min(axis=0)
        _, y1 = outline.max(axis=0)
        w, h = size_px
        s = max(float(y1 - y0), MIN_PREVIEW_M) / h
        centre_y = float(y0 + y1) / 2.0
        return cls((int(w), int(h)), (float(x0) - PREVIEW_GAP_M - s * w, centre_y + s * h / 2.0), s)

    def as_underlay(self) -> dict[str, Any]:
        return {
            "size_px": list(self.size_px),
            "origin": list(self.origin),
            "m_per_px": self.m_per_px,
            "rotation_deg": self.rotation_deg,
        }

    def point(self, u: float, v: float) -> tuple[float, float]:
        """The floor point of pixel (u, v)."""
        m = image_to_floor(self.as_underlay())
        x, y = m @ np.array([u, v, 1.0])
        return float(x), float(y)

    def pixel(self, x: float, y: float) -> tuple[float, float] | None:
        """The pixel at floor point (x, y), or None off the image."""
        m = image_to_floor(self.as_underlay())
        u, v = np.linalg.solve(m[:, :2], np.array([x, y]) - m[:, 2])
        w, h = self.size_px
        if not (0.0 <= u <= w and 0.0 <= v <= h):
            return None
        return float(u), float(v)

    @property
    def size_m(self) -> tuple[float, float]:
        return self.size_px[0] * self.m_per_px, self.size_px[1] * self.m_per_px

    @property
    def centre(self) -> tuple[float, float]:
        return self.point(self.size_px[0] / 2.0, self.size_px[1] / 2.0)

    def camera_view(
        self, fov_rad: float, aspect: float
    ) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """(position, look_at) of a view from above that shows the whole image left of the
        control panel (which covers the right of the page)."""
        w_m, h_m = self.size_m
        extent = math.hypot(w_m, h_m)
        tan_v = math.tan(max(fov_rad, 0.1) / 2.0)
        tan_h = tan_v * max(aspect, 0.2)
        height = max(extent / (2.0 * 0.55 * tan_h), extent / (1.8 * tan_v))
        cx, cy = self.centre
        aim = cx + 0.2 * height * tan_h  # the image sits left of the page's centre
        return (aim, cy - 0.02 * height, height), (aim, cy, 0.0)


@dataclass(frozen=True)
class PendingImage:
    """An uploaded image plan waiting for its scale."""

    name: str
    content: bytes
    plane: ImagePlane  # where its preview lies

    @property
    def size_px(self) -> tuple[int, int]:
        return self.plane.size_px


@dataclass(frozen=True)
class ImportOutcome:
    """A floor plan read into the design: the importer's report and what no longer fits."""

    name: str
    format: str
    report_lines: tuple[str, ...]
    warnings: tuple[str, ...]  # walks, fixed cameras or zones now outside the floor
    walls: int
    obstacles: int
    floor: Floor | None = field(default=None, compare=False, repr=False)  # what was put in

    def summary(self) -> str:
        text = f"{self.name}: {self.walls} wall segment(s), {self.obstacles} obstacle(s)"
        if self.warnings:
            text += f"; {len(self.warnings)} warning(s)"
        return text

    def lines(self) -> tuple[str, ...]:
        return (*self.report_lines, *(f"warning: {w}" for w in self.warnings))


Listener = Callable[[], None]


class FloorPlanSession:
    """Floor plans in and drawings out for one design, shared by every browser.

    Args:
        state: The design whose floor is replaced.
        max_bytes: Larger files are refused (`vantage.core.exchange`'s cap by default: viser
            holds an upload whole in memory, so the panel also refuses it as it starts).
    """

    def __init__(self, state: DesignState, *, max_bytes: int = MAX_PLAN_BYTES) -> None:
        self._state = state
        self.max_bytes = max_bytes
        self._lock = threading.Lock()
        self._pending: PendingImage | None = None
        self._last: ImportOutcome | None = None
        self._listeners: list[Listener] = []

    # --- reading -------------------------------------------------------------------------------

    @property
    def pending(self) -> PendingImage | None:
        with self._lock:
            return self._pending

    @property
    def last_import(self) -> ImportOutcome | None:
        with self._lock:
            return self._last

    def current_import(self) -> ImportOutcome | None:
        """The last import while its floor is still the design's (None once another floor,
        e.g. from an opened scene file, replaced it: its report no longer describes the plan)."""
        last = self.last_import
        if last is None or last.floor is None or last.floor != self._state.scene.floor:
            return None
        return last

    def on_change(self, listener: Listener) -> None:
        """Call `listener()` when the pending image or the last import changed."""
        self._listeners.append(listener)

    def image_plane(self) -> ImagePlane | None:
        """The image scale points are picked on: the pending image, else the scene's underlay."""
        pending = self.pending
        if pending is not None:
            return pending.plane
        underlay = self._state.scene.floor.extra.get("underlay")
        if isinstance(underlay, dict) and isinstance(underlay.get("data"), str):
            try:
                return ImagePlane.of_underlay(underlay)
            except (KeyError, TypeError, ValueError):
                return None
        return None

    # --- opening a plan ------------------------------------------------------------------------

    def check_size(self, name: str, size: int) -> None:
        """Raise `VantageInputError` for a file over the limit (before it is read)."""
        if size > self.max_bytes:
            raise VantageInputError(
                name or "upload",
                FILE_FIELD,
                f"{byte_size(size)} is over the {byte_size(self.max_bytes)} limit",
                "export the plan without raster images, or split it",
            )

    def open(
        self, name: str, content: bytes, *, units: str | None = None
    ) -> ImportOutcome | PendingImage:
        """Read an uploaded floor plan.

        A DXF drawing or a mesh replaces the design's floor at once; an image is held until
        its scale is given (`apply_scale`).

        Args:
            name: The file's name (it picks the format, see the module docstring).
            content: Its bytes.
            units: The DXF's or mesh's unit over what the file says (None: the file's).

        Raises:
            VantageInputError: the file cannot be read; the design is unchanged.
        """
        name = Path(name or "upload").name
        self.check_size(name, len(content))
        fmt = plan_format(name, content)
        if fmt == "image":
            size = image_size(content, name)
            pending = PendingImage(name, content, ImagePlane.beside(self._state.scene, size))
            with self._lock:
                self._pending = pending
            self._changed()
            return pending
        floor, report = read_floor_plan(
            content, name=name, format=fmt, units=units if units in DRAWING_UNITS else None
        )
        return self._use_floor(floor, report, name, fmt)

    def apply_scale(
        self,
        scale_points: Sequence[float],
        distance_m: float,
        *,
        origin_m: Sequence[float] = (0.0, 0.0),
        extract_walls: bool = False,
    ) -> ImportOutcome:
        """Import the pending image (else re-scale the scene's underlay) with its scale.

        Args:
            scale_points: (x1, y1, x2, y2): two pixels of the image, x right, y down.
            distance_m: Their distance on the floor.
            origin_m: Where the first point lies on the floor.
            extract_walls: Trace walls along the image's dark lines (a heuristic to check).

        Raises:
            VantageInputError: no image, or a scale that makes no sense; the design is unchanged.
        """
        pending = self.pending
        if pending is not None:
            name, content, rotation = pending.name, pending.content, 0.0
        else:
            name, content, rotation = self._underlay_image()
        floor, report = read_floor_plan(
            content,
            name=name,
            format="image",
            scale_points=[float(v) for v in scale_points],
            distance_m=float(distance_m),
            origin_m=(float(origin_m[0]), float(origin_m[1])),
            rotation_deg=rotation,
            extract_walls=extract_walls,
            embed=True,
        )
        with self._lock:
            self._pending = None
        return self._use_floor(floor, report, name, "image")

    def discard_pending(self) -> None:
        with self._lock:
            self._pending = None
        self._changed()

    def _underlay_image(self) -> tuple[str, bytes, float]:
        underlay = self._state.scene.floor.extra.get("underlay")
        if not isinstance(underlay, dict) or not isinstance(underlay.get("data"), str):
            raise VantageInputError(
                "floor plan",
                "image",
                "there is no image to scale",
                "open a PNG or JPG floor plan first",
            )
        try:
            content = base64.b64decode(underlay["data"], validate=True)
        except ValueError:
            raise VantageInputError(
                "floor plan", "floor.underlay.data", "is not valid base64"
            ) from None
        source = self._state.scene.floor.extra.get("source")
        name = source.get("file") if isinstance(source, dict) else None
        return str(name or "underlay"), content, float(underlay.get("rotation_deg", 0.0))

    def _use_floor(self, floor: Any, report: Any, name: str, fmt: str) -> ImportOutcome:
        scene, warnings = scene_with_floor(floor, into=self._state.scene)
        # A new floor is a new design for the optimizer: poses start over (locked cameras stay).
        self._state.replace_scene(scene)
        outcome = ImportOutcome(
            name=name,
            format=fmt,
            report_lines=tuple(report.lines()),
            warnings=tuple(warnings),
            walls=len(floor.walls),
            obstacles=len(floor.obstacles),
            floor=scene.floor,
        )
        with self._lock:
            self._last = outcome
            if fmt != "image":
                self._pending = None
        self._changed()
        return outcome

    # --- drawings out --------------------------------------------------------------------------

    def dxf_bytes(self) -> bytes:
        """The plan with its cameras as DXF (`vantage export --format dxf`)."""
        from vantage.core.exchange.dxf_export import placements_dxf

        snap = self._snapshot()
        return placements_dxf(snap.scene, snap.placements)

    def pdf_bytes(self) -> bytes:
        """The printable plan with the camera schedule and the walk table (PDF)."""
        from vantage.core.exchange.plan_drawing import plan_drawing

        snap = self._snapshot()
        # The app's surface counts only the locked cameras as placed; the drawing's heatmap is
        # what one more camera would add to *all* of them, so it is computed there.
        return plan_drawing(snap.scene, snap.placements, "pdf", surface=None)

    def _snapshot(self) -> Snapshot:
        snap = self._state.shown()
        if snap is None:
            raise VantageInputError(
                "plan", "(design)", "no result to draw yet", "wait for the first result"
            )
        return snap

    def _changed(self) -> None:
        for listener in list(self._listeners):
            try:
                listener()
            except Exception:
                log.exception("floor plan listener failed")


def byte_size(n: int) -> str:
    """A file size as people read it: "812 bytes", "5.0 kB", "52.4 MB" (powers of 1024)."""
    if n < 1024:
        return f"{n} bytes"
    if n < 1024**2:
        return f"{n / 1024:.1f} kB"
    return f"{n / 1024**2:.1f} MB"


__all__ = [
    "DRAWING_UNITS",
    "byte_size",
    "FloorPlanSession",
    "ImagePlane",
    "ImportOutcome",
    "PendingImage",
    "image_size",
    "plan_format",
]
