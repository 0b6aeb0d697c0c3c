"""A raster floor plan (PNG or JPG, scanned or exported) as a scaled underlay, optionally with
walls traced along its dark lines (OpenCV).

**Scale and placement.** Two image points (pixels from the image's top-left corner, x right,
y down) a known distance apart give metres per pixel; the first point lands on `origin_m`, and
the image may be turned by `rotation_deg` (counter-clockwise) on the floor. A pixel (u, v) then
sits at O + s (u e_u + v e_v), e_u = (cos r, sin r), e_v = (sin r, -cos r): image down is floor
"south" when r = 0.

**The underlay** is stored in the scene as `floor.underlay` (an extra key, kept on round trip):
`{"image": path relative to the scene file | "data": base64, "media_type", "size_px": [w, h],
"origin": [x, y] (the image's top-left corner on the floor), "m_per_px", "rotation_deg"}`.
Files are linked, not copied (a scanned plan is megabytes); an upload has no path, so it is
embedded, re-encoded smaller when over `EMBED_LIMIT_BYTES`.

**Walls from dark lines** (`extract_walls`): Otsu threshold, blobs under a metre across (text,
symbols) dropped, a 3x3 opening when the walls are drawn thick (it removes door swings and
dimension lines, which are thin), blob contours simplified to segments, then
`walls.merge_wall_lines` twice: the two edges of each blob into its centre line, then
double-line walls into one. A heuristic: the report says how many it found, and the user keeps
or discards them.
"""

from __future__ import annotations

import base64
import io
import math
import os
from collections.abc import Sequence
from typing import Any

import numpy as np

from vantage.core.exchange.report import ImportReport
from vantage.core.exchange.sources import (
    FILE_FIELD,
    Source,
    describe_content,
    read_source,
    sniff,
)
from vantage.core.exchange.walls import merge_wall_lines, outline_from_walls, polygon_points
from vantage.core.io import VantageInputError
from vantage.core.model.scene import Floor, Wall

__all__ = [
    "EMBED_LIMIT_BYTES",
    "MAX_PIXELS",
    "image_size",
    "image_to_floor",
    "read_image",
    "underlay_corners",
]

MAX_PIXELS = 100_000_000  # 10 000 x 10 000: a plan scanned at 600 dpi on A0 is ~ 28 000 x 20 000
EMBED_LIMIT_BYTES = 1024 * 1024
MIN_WALL_M = 0.3
MIN_BLOB_M = 1.0  # letters and symbols are smaller; a wall, or walls joined, is longer


def image_to_floor(underlay: dict[str, Any]) -> np.ndarray:
    """The 2x3 affine map of an underlay: pixel (u, v) (corner-based) -> floor (x, y)."""
    s = float(underlay["m_per_px"])
    r = math.radians(float(underlay.get("rotation_deg", 0.0)))
    ox, oy = (float(v) for v in underlay["origin"])
    eu = np.array([math.cos(r), math.sin(r)])
    ev = np.array([math.sin(r), -math.cos(r)])
    return np.array([[s * eu[0], s * ev[0], ox], [s * eu[1], s * ev[1], oy]])


def underlay_corners(underlay: dict[str, Any]) -> np.ndarray:
    """The image's four corners on the floor: top-left, top-right, bottom-right, bottom-left."""
    w, h = underlay["size_px"]
    m = image_to_floor(underlay)
    px = np.array([[0, 0, 1], [w, 0, 1], [w, h, 1], [0, h, 1]], dtype=np.float64)
    return px @ m.T


def read_image(
    source: Source,
    *,
    scale_points: Sequence[float] | None,
    distance_m: float | None,
    name: str | None = None,
    origin_m: Sequence[float] = (0.0, 0.0),
    rotation_deg: float = 0.0,
    extract_walls: bool = False,
    embed: bool | None = None,
    scene_dir: str | os.PathLike[str] | None = None,
    wall_height_m: float | None = None,
    max_wall_thickness_m: float = 0.6,
) -> tuple[Floor, ImportReport]:
    """Read a PNG or JPG floor plan as an underlay (and optionally its walls).

    Args:
        source: A path, or the image's bytes (an upload).
        scale_points: (x1, y1, x2, y2), two image points in pixels from the top-left corner.
        distance_m: Their distance on the floor, metres.
        name: The name to report it by.
        origin_m: Where the first scale point lies on the floor.
        rotation_deg: The image's turn on the floor, counter-clockwise.
        extract_walls: Trace walls along dark lines.
        embed: Embed the image in the scene (None: embed uploads, link files).
        scene_dir: The folder the scene will be saved in; a linked image's path is written
            relative to it (default: the absolute path).
        wall_height_m: The traced walls' height; None: full height.
        max_wall_thickness_m: The thickest traced wall merged into one centre line.

    Returns:
        The floor (underlay, outline = the image's extent or the traced walls' boundary, walls
        when traced) and the report.
    """
    plan = read_source(source, name=name)
    kind = sniff(plan.data)
    if kind not in ("png", "jpeg"):
        hint = "use --format dxf" if kind.startswith("dxf") else "give a PNG or JPG image"
        if kind in ("glb", "ply", "stl", "obj"):
            hint = "use --format mesh"
        raise VantageInputError(
            plan.name, FILE_FIELD, f"is {describe_content(kind)}, not a PNG or JPG image", hint
        )
    if scale_points is None or distance_m is None:
        raise VantageInputError(
            plan.name,
            "--scale-points",
            "an image needs a scale",
            "give two pixel points and their distance: --scale-points X1 Y1 X2 Y2 --distance-m D",
        )
    width, height = image_size(plan.data, plan.name)
    x1, y1, x2, y2 = (float(v) for v in scale_points)
    pixels = math.hypot(x2 - x1, y2 - y1)
    if not all(math.isfinite(v) for v in (x1, y1, x2, y2)) or pixels < 1.0:
        raise VantageInputError(
            plan.name,
            "--scale-points",
            f"the two points are {pixels:.3g} pixels apart",
            "pick two points at least a pixel apart, e.g. the ends of a dimension line",
        )
    for px, py in ((x1, y1), (x2, y2)):
        if not (0.0 <= px <= width and 0.0 <= py <= height):
            raise VantageInputError(
                plan.name,
                "--scale-points",
                f"({px:g}, {py:g}) lies outside the {width} x {height} px image",
                "pick both points on the image (pixels from its top-left corner)",
            )
    if not (math.isfinite(distance_m) and distance_m > 0):
        raise VantageInputError(plan.name, "--distance-m", "must be a positive distance")
    s = float(distance_m) / pixels
    r = math.radians(rotation_deg)
    eu = np.array([math.cos(r), math.sin(r)])
    ev = np.array([math.sin(r), -math.cos(r)])
    origin = np.asarray(origin_m, dtype=np.float64) - s * (x1 * eu + y1 * ev)
    report = ImportReport(
        source=plan.name,
        format="image",
        units="m",
        units_source=f"scale points: {distance_m:g} m over {pixels:.1f} px",
        metres_per_unit=s,
    )
    entry = report.layer("image", "underlay")
    entry.reason = f"{width} x {height} px, {s * 1000:.3g} mm per pixel"
    entry.count("pixels", width * height)
    underlay: dict[str, Any] = {
        "media_type": "image/png" if kind == "png" else "image/jpeg",
        "size_px": [width, height],
        "origin": [float(origin[0]), float(origin[1])],
        "m_per_px": s,
        "rotation_deg": float(rotation_deg),
    }
    if embed or (embed is None and plan.path is None):
        _embed(underlay, plan.data, report)
    else:
        assert plan.path is not None
        target = os.path.abspath(plan.path)
        underlay["image"] = (
            os.path.relpath(target, os.path.abspath(scene_dir)) if scene_dir else target
        ).replace(os.sep, "/")
        report.notes.append(f"underlay linked as {underlay['image']} (relative to the scene)")

    walls: tuple[Wall, ...] = ()
    corners = underlay_corners({**underlay, "size_px": [width, height], "m_per_px": s})
    outline = tuple((float(x), float(y)) for x, y in corners[::-1])  # counter-clockwise
    report.outline = "the image's extent"
    if extract_walls:
        walls, traced_outline = _trace_walls(
            plan.data, plan.name, s, origin, eu, ev, wall_height_m, max_wall_thickness_m, report
        )
        if traced_outline is not None:
            outline = traced_outline
    else:
        entry.reason += "; walls not traced (use --extract-walls)"
    size = corners.max(axis=0) - corners.min(axis=0)
    report.extent_m = (float(size[0]), float(size[1]))
    report.walls = len(walls)
    floor = Floor(
        outline=outline,
        walls=walls,
        extra={
            "underlay": underlay,
            "source": {"file": os.path.basename(plan.name), "format": "image", "units": "m"},
        },
    )
    return floor, report


def image_size(data: bytes, name: str) -> tuple[int, int]:
    """Width and height from the header, before decoding (a decompression bomb stops here)."""
    from PIL import Image

    try:
        with Image.open(io.BytesIO(data)) as image:
            width, height = image.size
    except Exception as exc:  # Pillow raises several types on broken headers
        raise VantageInputError(
            name, FILE_FIELD, f"is not a readable image ({type(exc).__name__})"
        ) from None
    if width * height > MAX_PIXELS:
        raise VantageInputError(
            name,
            FILE_FIELD,
            f"{width} x {height} pixels is over the {MAX_PIXELS / 1e6:g}-megapixel limit",
            "scale the scan down; 100 dpi is plenty for an underlay",
        )
    if width < 1 or height < 1:
        raise VantageInputError(name, FILE_FIELD, "has no pixels")
    return int(width), int(height)


def _decode(data: bytes, name: str, flags: int) -> np.ndarray:
    import cv2

    image = cv2.imdecode(np.frombuffer(data, dtype=np.uint8), flags)
    if image is None:
        raise VantageInputError(
            name, FILE_FIELD, "the image cannot be decoded (truncated or damaged?)"
        )
    return image


def _embed(underlay: dict[str, Any], data: bytes, report: ImportReport) -> None:
    """Put the image into the underlay, re-encoded smaller (JPEG) when over the limit."""
    if len(data) > EMBED_LIMIT_BYTES:
        import cv2

        image = _decode(data, report.source, cv2.IMREAD_COLOR)
        h, w = image.shape[:2]
        factor = 1.0
        while True:
            factor *= 0.8 if factor < 1.0 else math.sqrt(EMBED_LIMIT_BYTES / len(data))
            size = (max(1, round(w * factor)), max(1, round(h * factor)))
            small = cv2.resize(image, size, interpolation=cv2.INTER_AREA)
            ok, encoded = cv2.imencode(".jpg", small, [cv2.IMWRITE_JPEG_QUALITY, 85])
            if ok and (len(encoded) <= EMBED_LIMIT_BYTES or min(size) <= 16):
                break
        data = encoded.tobytes()
        underlay["media_type"] = "image/jpeg"
        underlay["m_per_px"] = float(underlay["m_per_px"]) * w / size[0]
        underlay["size_px"] = [size[0], size[1]]
        report.notes.append(
            f"underlay embedded, downscaled to {size[0]} x {size[1]} px to stay under "
            f"{EMBED_LIMIT_BYTES // 1024} kB"
        )
    else:
        report.notes.append("underlay embedded in the scene")
    underlay["data"] = base64.b64encode(data).decode("ascii")


def _trace_walls(
    data: bytes,
    name: str,
    s: float,
    origin: np.ndarray,
    eu: np.ndarray,
    ev: np.ndarray,
    wall_height_m: float | None,
    max_thickness: float,
    report: ImportReport,
) -> tuple[tuple[Wall, ...], tuple[tuple[float, float], ...] | None]:
    import cv2

    gray = _decode(data, name, cv2.IMREAD_GRAYSCALE)
    _, mask = cv2.threshold(gray, 0, 255, cv2.THRESH_BINARY_INV + cv2.THRESH_OTSU)
    if mask.mean() > 127:  # light lines on a dark ground
        mask = 255 - mask
    entry = report.layer("dark lines", "walls")
    entry.reason = "traced walls: check them against the underlay"
    min_px = max(8.0, MIN_BLOB_M / s)
    count, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    big = np.maximum(stats[:, cv2.CC_STAT_WIDTH], stats[:, cv2.CC_STAT_HEIGHT]) >= min_px
    big[0] = False
    entry.skip(
        f"dark blobs under {MIN_BLOB_M:g} m across (text, symbols, dots)",
        int(count - 1 - big[1:].sum()),
    )
    mask = np.where(big[np.asarray(labels, dtype=np.intp)], 255, 0).astype(np.uint8)
    opened = cv2.morphologyEx(mask, cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))
    if opened.sum() >= 0.1 * max(1, mask.sum()):
        report.notes.append("walls drawn thick: thin lines (door swings, dimensions) dropped")
        mask = opened
    contours, _ = cv2.findContours(mask, cv2.RETR_LIST, cv2.CHAIN_APPROX_SIMPLE)
    eps = max(1.0, 0.02 / s)
    starts, ends = [], []
    for contour in contours:
        poly = cv2.approxPolyDP(contour, eps, True).reshape(-1, 2).astype(np.float64) + 0.5
        if len(poly) < 2:
            continue
        starts.append(poly)
        ends.append(np.roll(poly, -1, axis=0))
    entry.count("contours", len(contours))
    if not starts:
        report.warn("no dark lines long enough to be walls were found")
        return (), None

    def to_floor(px: np.ndarray) -> np.ndarray:
        return origin + s * (px[:, :1] * eu + px[:, 1:2] * ev)

    a, b = to_floor(np.concatenate(starts)), to_floor(np.concatenate(ends))
    # Each blob's two edges into its centre line, then double-line walls into one.
    first = merge_wall_lines(
        a, b, min_thickness_m=0.0, max_thickness_m=max_thickness, angle_tol_deg=3.0, snap_m=0.0
    )
    merged = merge_wall_lines(
        first.a, first.b, min_thickness_m=0.03, max_thickness_m=max_thickness, angle_tol_deg=3.0
    )
    length = np.hypot(*(merged.b - merged.a).T)
    keep = length >= MIN_WALL_M
    entry.skip(f"traced pieces under {MIN_WALL_M:g} m", int((~keep).sum()))
    walls = tuple(
        Wall(
            a=(round(float(p[0]), 6), round(float(p[1]), 6)),
            b=(round(float(q[0]), 6), round(float(q[1]), 6)),
            height_m=wall_height_m,
        )
        for p, q in zip(merged.a[keep], merged.b[keep], strict=True)
    )
    entry.walls = len(walls)
    report.double_line_walls = int(np.count_nonzero(merged.thickness[keep] > 0))
    if not walls:
        return (), None
    boundary, how = outline_from_walls(merged.a[keep], merged.b[keep])
    if boundary is None:
        return walls, None
    report.outline = how + " (traced)"
    return walls, polygon_points(boundary, tolerance_m=2.0 * s)
