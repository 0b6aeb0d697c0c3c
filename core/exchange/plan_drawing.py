"""A printable plan of a camera layout (matplotlib, no pyplot): PNG, SVG or a PDF with schedules.

The sheet (A3 landscape) is a top view: the underlay if the floor has one, the heatmap, the
outline, walls (glazing dashed), obstacles, the floor each camera sees (its footprint inside the
outline, minus the walls' and obstacles' shadows, as the app draws it), the walks coloured by
their observability, the cameras with their labels, a legend and a scale bar.

The heatmap is `vantage.core.objective.objective_surface` with the placed cameras as fixed:
at most what one more camera standing at each spot adds (walk weights scaled by what the placed
cameras leave to gain: (1 - b) q, an upper bound of the best-camera gain max(0, q - b), which
is lower where a placed camera sees a walk better than this one would). It shows where the
layout is thin, which is what a reviewer asks; the
placed cameras' own coverage is what the walks' colours show. The PDF adds pages with the camera
schedule (id, position, height, yaw, pitch, lens, field of view, pixel density at its walks) and
the per-walk table.
"""

from __future__ import annotations

import base64
import io
import math
import os
from typing import TYPE_CHECKING, Any

import numpy as np

from vantage.core.exchange.footprints import seen_floor_parts
from vantage.core.exchange.image_import import image_to_floor
from vantage.core.exchange.palette import camera_hex
from vantage.core.model.placements import Placements
from vantage.core.model.scene import Scene

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from vantage.core.objective import Surface

__all__ = ["DRAWING_FORMATS", "plan_drawing"]

DRAWING_FORMATS = ("png", "pdf", "svg")
SHEET_IN = (16.54, 11.69)  # A3 landscape
ROWS_PER_PAGE = 38


def plan_drawing(
    scene: Scene,
    placements: Placements,
    format: str = "pdf",
    *,
    surface: Surface | None = None,
    heatmap: bool = True,
    scene_dir: str | os.PathLike[str] | None = None,
    dpi: int = 150,
) -> bytes:
    """The plan drawing as PNG, PDF or SVG bytes.

    Args:
        scene: The scene drawn.
        placements: The cameras and their figures (`vantage.core.objective.evaluate`).
        format: "png", "pdf" (adds the schedule pages) or "svg".
        surface: A precomputed heatmap (e.g. the app's); None computes it when `heatmap`.
        heatmap: Draw the heatmap of one more camera.
        scene_dir: Where the scene file lives, to find a linked underlay image.
        dpi: Raster resolution (PNG).
    """
    if format not in DRAWING_FORMATS:
        raise ValueError(f"unknown drawing format {format!r} (png, pdf or svg)")
    from matplotlib.figure import Figure

    if heatmap and surface is None and scene.walks:
        from vantage.core.objective import objective_surface

        surface = objective_surface(scene, resolution=96, fixed=placements.poses)
    fig = Figure(figsize=SHEET_IN)
    _draw_plan(fig, scene, placements, surface if heatmap else None, scene_dir)
    buffer = io.BytesIO()
    if format != "pdf":
        fig.savefig(buffer, format=format, dpi=dpi)
        return buffer.getvalue()
    from matplotlib.backends.backend_pdf import PdfPages

    with PdfPages(
        buffer, metadata={"Title": f"{scene.name}: camera plan", "Creator": "Vantage"}
    ) as pdf:
        pdf.savefig(fig)
        for page in _schedule_pages(scene, placements):
            pdf.savefig(page)
    return buffer.getvalue()


# --- the plan -----------------------------------------------------------------------------------


def _draw_plan(
    fig: Figure,
    scene: Scene,
    placements: Placements,
    surface: Surface | None,
    scene_dir: str | os.PathLike[str] | None,
) -> None:
    from matplotlib.collections import LineCollection, PolyCollection
    from matplotlib.colors import Normalize
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch, PathPatch
    from matplotlib.path import Path
    from matplotlib.patheffects import Normal, Stroke

    ax = fig.add_axes(PLAN_BOX)
    legend_ax = fig.add_axes((0.80, 0.12, 0.18, 0.80))  # the title block below it
    legend_ax.axis("off")
    outline = np.asarray(scene.outline(), dtype=np.float64)
    ax.set_aspect("equal")
    pad = 0.04 * float(np.ptp(outline, axis=0).max())
    scale = print_scale(outline, pad)
    (x0, x1), (y0, y1) = _limits_at_scale(outline, scale)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.tick_params(labelsize=8)
    outline_path = Path(np.vstack([outline, outline[:1]]), closed=True)
    ax.add_patch(PathPatch(outline_path, facecolor="white", edgecolor="none", zorder=0))
    _underlay(ax, scene, scene_dir)
    handles: list[Any] = []
    if surface is not None:
        value = np.where(surface.mask, surface.normalized, np.nan)
        half = surface.cell_m / 2.0
        extent = (
            surface.xs[0] - half,
            surface.xs[-1] + half,
            surface.ys[0] - half,
            surface.ys[-1] + half,
        )
        peak = float(np.nanmax(value)) if np.isfinite(value).any() else 0.0
        image = ax.imshow(
            value,
            origin="lower",
            extent=extent,
            cmap="Purples",  # white where nothing is to gain: the plan stays readable
            alpha=0.6,
            vmin=0.0,
            vmax=max(peak, 1e-9),
            interpolation="nearest",
            zorder=1,
        )
        image.set_clip_path(PathPatch(outline_path, transform=ax.transData))
        handles.append(
            Patch(
                facecolor="#6a51a3",
                alpha=0.6,
                label=f"at most what one more camera\nthere adds to these (peak {peak:.2f})",
            )
        )
    ax.add_patch(PathPatch(outline_path, facecolor="none", edgecolor="black", lw=1.4, zorder=5))
    handles.append(Line2D([], [], color="black", lw=1.4, label="outline"))
    walls = [w for w in scene.floor.walls if not w.transparent]
    glass = [w for w in scene.floor.walls if w.transparent]
    if walls:
        ax.add_collection(
            LineCollection(
                [(w.a, w.b) for w in walls],
                colors="#222222",
                linewidths=2.2,
                zorder=6,
                capstyle="projecting",
            )
        )
        handles.append(Line2D([], [], color="#222222", lw=2.2, label="wall"))
    if glass:
        ax.add_collection(
            LineCollection(
                [(w.a, w.b) for w in glass],
                colors="#3a8fd6",
                linewidths=2.0,
                linestyles="--",
                zorder=6,
            )
        )
        handles.append(Line2D([], [], color="#3a8fd6", lw=2.0, ls="--", label="glazing"))
    if scene.floor.obstacles:
        ax.add_collection(
            PolyCollection(
                [o.polygon for o in scene.floor.obstacles],
                facecolors="#9a9a9a",
                edgecolors="#444444",
                linewidths=0.8,
                zorder=6,
            )
        )
        handles.append(Patch(facecolor="#9a9a9a", edgecolor="#444444", label="obstacle"))

    span = float(np.ptp(outline, axis=0).max())
    for index, camera in enumerate(placements.cameras):
        colour = camera_hex(index)  # the app's colour for this camera
        pose = camera.pose
        for part in seen_floor_parts(scene, pose, camera.sensor):
            patch = PathPatch(
                _polygon_path(part),
                facecolor=colour,
                edgecolor=colour,
                alpha=0.12,  # the heatmap and the walks must read through several views
                linewidth=1.2,
                zorder=3,
            )
            patch.set_gid(f"seen-floor-{index}")
            ax.add_patch(patch)
        x, y = pose.position[0], pose.position[1]
        yaw = math.radians(pose.yaw_deg)
        reach = 0.035 * span
        ax.annotate(
            "",
            xy=(x + reach * math.cos(yaw), y + reach * math.sin(yaw)),
            xytext=(x, y),
            arrowprops={"arrowstyle": "-|>", "color": colour, "lw": 1.8},
            zorder=9,
        )
        ax.plot([x], [y], marker="o", ms=7, color=colour, mec="white", mew=1.2, zorder=10)
        ax.annotate(
            f"{_plain(pose.id)}\n{pose.position[2]:.1f} m, {camera.observability:.2f}",
            # Behind the camera, so that the label never covers its view arrow.
            (x, y),
            xytext=(-14 * math.cos(yaw), -14 * math.sin(yaw)),
            textcoords="offset points",
            ha="right" if math.cos(yaw) > 0.3 else "left" if math.cos(yaw) < -0.3 else "center",
            va="top" if math.sin(yaw) > 0.3 else "bottom" if math.sin(yaw) < -0.3 else "center",
            fontsize=7.5,
            zorder=11,
            bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": colour, "alpha": 0.9},
        )
        handles.append(
            Patch(
                facecolor=colour,
                alpha=0.35,
                edgecolor=colour,
                label=f"{_plain(pose.id)}: floor it sees",
            )
        )

    if placements.cameras:  # say once what a camera's mark and label mean
        handles.append(
            Line2D(
                [],
                [],
                marker="o",
                ms=7,
                color="#555555",
                ls="none",
                label="camera (arrow: view direction);\nlabel: id, mounting height,\nobservability",
            )
        )

    reports = {w.walk_id: w for w in placements.walks}
    if scene.walks:
        from matplotlib import colormaps

        # Red to green as a reviewer reads it; each walk has a dark casing, so that it reads
        # as a walk and not as one of the cameras' coloured areas (a review read a red walk as
        # the red camera's, when the plan's palette was not the app's).
        cmap = colormaps["RdYlGn"]
        norm = Normalize(0.0, 1.0)
        segments = [(w.start, w.end) for w in scene.walks]
        values = [reports[w.id].observability if w.id in reports else 0.0 for w in scene.walks]
        walks = LineCollection(segments, cmap=cmap, norm=norm, linewidths=2.6, zorder=7)
        walks.set_path_effects([Stroke(linewidth=4.2, foreground="#202020"), Normal()])
        walks.set_array(np.asarray(values))
        ax.add_collection(walks)
        starts = np.array([w.start for w in scene.walks])
        ax.scatter(starts[:, 0], starts[:, 1], s=6, c="#333333", zorder=8, linewidths=0)
        bar = fig.colorbar(
            walks, ax=legend_ax, location="bottom", fraction=0.05, pad=0.02, aspect=18
        )
        bar.set_label("walk observability (best camera)", fontsize=8)
        bar.ax.tick_params(labelsize=7)
    legend_ax.legend(
        handles=handles,
        loc="upper left",
        fontsize=8,
        frameon=False,
        title="Legend",
        title_fontsize=9,
    )
    _scale_bar(ax, span)
    _summary(legend_ax, scene, placements)
    _title_block(fig, scene, scale)
    fig.suptitle(
        f"{_plain(scene.name)}: {len(placements.cameras)} camera(s), {placements.objective_kind} "
        f"objective {placements.objective_value:.3f} (normalized {placements.normalized:.3f})",
        fontsize=12,
        x=0.04,
        ha="left",
    )


def _underlay(ax: Axes, scene: Scene, scene_dir: str | os.PathLike[str] | None) -> None:
    underlay = scene.floor.extra.get("underlay")
    if not isinstance(underlay, dict):
        return
    from matplotlib.transforms import Affine2D

    image = _underlay_pixels(underlay, scene_dir)
    if image is None:
        return
    h, w = image.shape[:2]
    m = image_to_floor({**underlay, "size_px": [w, h]})
    shown = ax.imshow(
        image, cmap="gray", extent=(0, w, h, 0), zorder=0.5, alpha=0.6, interpolation="bilinear"
    )
    shown.set_transform(Affine2D(np.vstack([m, [0.0, 0.0, 1.0]])) + ax.transData)


def _underlay_pixels(
    underlay: dict[str, Any], scene_dir: str | os.PathLike[str] | None
) -> np.ndarray | None:
    """The underlay's pixels (RGB), or None when its image cannot be found or read."""
    import cv2

    data: bytes | None = None
    if isinstance(underlay.get("data"), str):
        try:
            data = base64.b64decode(underlay["data"])
        except ValueError:
            return None
    elif isinstance(underlay.get("image"), str):
        path = underlay["image"]
        if not os.path.isabs(path) and scene_dir is not None:
            path = os.path.join(os.fspath(scene_dir), path)
        try:
            with open(path, "rb") as handle:
                data = handle.read()
        except OSError:
            return None
    if not data:
        return None
    image = cv2.imdecode(np.frombuffer(data, dtype=np.uint8), cv2.IMREAD_COLOR)
    return None if image is None else image[:, :, ::-1]


PLAN_BOX = (0.04, 0.06, 0.74, 0.86)  # the plan's axes on the sheet (figure fractions)
# Architectural scales (1:N): the plan is drawn at the largest that fits the sheet.
STANDARD_SCALES = (1, 2, 5, 10, 20, 25, 50, 75, 100, 125, 150, 200, 250, 300, 500, 750, 1000,
                   1250, 1500, 2000, 2500, 5000)  # fmt: skip


def print_scale(outline: np.ndarray, pad: float) -> int:
    """The 1:N the plan is printed at on A3 (the largest standard scale at which the outline
    and its margin fit the plan's box; past 1:5000, the next multiple of 1000)."""
    width_in, height_in = PLAN_BOX[2] * SHEET_IN[0], PLAN_BOX[3] * SHEET_IN[1]
    span = np.ptp(outline, axis=0) + 2.0 * pad
    needed = max(span[0] / (width_in * 0.0254), span[1] / (height_in * 0.0254))
    for n in STANDARD_SCALES:
        if n >= needed * (1.0 - 1e-9):
            return n
    return int(math.ceil(needed / 1000.0) * 1000)


def _limits_at_scale(outline: np.ndarray, scale: int) -> tuple[tuple[float, float], ...]:
    """Axis limits that fill the plan's box at exactly 1:`scale`, centred on the outline."""
    width_m = PLAN_BOX[2] * SHEET_IN[0] * 0.0254 * scale
    height_m = PLAN_BOX[3] * SHEET_IN[1] * 0.0254 * scale
    cx, cy = (outline.min(axis=0) + outline.max(axis=0)) / 2.0
    return (cx - width_m / 2, cx + width_m / 2), (cy - height_m / 2, cy + height_m / 2)


def _title_block(fig: Figure, scene: Scene, scale: int) -> None:
    """What a drawing sheet says in its corner: the project, the scale it prints at, the units,
    the date and what made it."""
    import datetime
    from importlib import metadata

    try:
        version = metadata.version("vantage")
    except metadata.PackageNotFoundError:  # run from a source tree that is not installed
        version = "(source)"

    lines = [
        _plain(scene.name),
        f"Scale 1:{scale} at A3 (print at 100 %)",
        "Units: metres; plan axes x, y as in the scene",
        f"{datetime.date.today().isoformat()} · Vantage {version}",
    ]
    fig.text(
        0.80,
        0.015,
        "\n".join(lines),
        fontsize=7.5,
        va="bottom",
        ha="left",
        bbox={"boxstyle": "square,pad=0.5", "fc": "white", "ec": "#444444", "lw": 0.8},
    )


def _scale_bar(ax: Axes, span: float) -> None:
    from mpl_toolkits.axes_grid1.anchored_artists import AnchoredSizeBar

    target = span / 5.0
    length = max(
        v for v in (0.5, 1, 2, 5, 10, 20, 50, 100, 200, 500, 1000) if v <= max(target, 0.5)
    )
    bar = AnchoredSizeBar(
        ax.transData,
        length,
        f"{length:g} m",
        "lower left",  # above the plan's top left corner: inside, it covered cameras' labels
        bbox_to_anchor=(0.0, 1.0),
        bbox_transform=ax.transAxes,
        borderpad=0.3,
        pad=0.6,
        sep=4,
        frameon=True,
        size_vertical=length / 25.0,
        fontproperties={"size": 8},
    )
    bar.patch.set_alpha(0.85)
    ax.add_artist(bar)


def _summary(ax: Axes, scene: Scene, placements: Placements) -> None:
    counts: dict[str, int] = {}
    for walk in placements.walks:
        counts[walk.dori] = counts.get(walk.dori, 0) + 1
    classes = ("identify", "recognise", "observe", "detect", "monitor", "none")
    lines = [
        f"{len(scene.walks)} walks, {len(scene.floor.walls)} walls, "
        f"{len(scene.floor.obstacles)} obstacles",
        "DORI (EN 62676-4) of the walks:",
        *(f"  {c}: {counts.get(c, 0)}" for c in classes if counts.get(c, 0)),
        f"subject {scene.subject.height_m:g} m, aim {scene.subject.aim_height_m:g} m",
    ]
    ax.text(
        0.0,
        0.30,
        "\n".join(lines),
        fontsize=8,
        va="top",
        family="monospace",
        transform=ax.transAxes,
    )


# --- the schedule pages ---------------------------------------------------------------------------


def _camera_rows(placements: Placements) -> list[list[str]]:
    density: dict[str, list[float]] = {}
    for walk in placements.walks:
        if walk.camera_id is not None and math.isfinite(walk.pixels_per_m):
            density.setdefault(walk.camera_id, []).append(walk.pixels_per_m)
    rows = []
    for camera in placements.cameras:
        pose, lens = camera.pose, camera.sensor
        px = density.get(pose.id, [])
        rows.append(
            [
                _plain(pose.id),
                f"{pose.position[0]:.2f}, {pose.position[1]:.2f}",
                f"{pose.position[2]:.2f}",
                f"{pose.yaw_deg:.1f}",
                f"{pose.pitch_deg:.1f}",
                f"{lens.focal_length_mm:g} mm / {lens.sensor_diagonal_mm:g} mm",
                f"{camera.hfov_deg:.1f} x {camera.vfov_deg:.1f}",
                f"{lens.resolution_px[0]}x{lens.resolution_px[1]}",
                f"{min(px):.0f}-{max(px):.0f}" if px else "-",
                f"{len(camera.walk_ids)}",
                f"{camera.observability:.3f}",
            ]
        )
    return rows


def _walk_rows(placements: Placements) -> list[list[str]]:
    def fmt(value: float, spec: str) -> str:
        return format(value, spec) if math.isfinite(value) else "-"

    rows = []
    for w in placements.walks:
        seen = w.camera_id is not None  # figures of an unseen walk are the nearest camera's
        rows.append(
            [
                _plain(w.walk_id),
                _plain(w.camera_id) if seen else "(none)",
                f"{w.observability:.3f}",
                fmt(w.distance_m, ".1f") if seen else "-",
                fmt(w.theta_deg, ".0f") if seen else "-",
                fmt(w.pixels_per_m, ".0f") if seen else "-",
                w.dori,
            ]
        )
    return rows


def _polygon_path(polygon: Any) -> Any:
    """A matplotlib path of a shapely polygon with its holes (a column inside a view)."""
    from matplotlib.path import Path

    rings = [np.asarray(polygon.exterior.coords)]
    rings += [np.asarray(hole.coords) for hole in polygon.interiors]
    return Path.make_compound_path(*(Path(ring, closed=True) for ring in rings))


def _plain(text: str | None) -> str:
    """Text that matplotlib draws as written: a "$" would start its maths mode."""
    return (text or "").replace("$", r"\$")


def _schedule_pages(scene: Scene, placements: Placements) -> list[Figure]:
    from matplotlib.figure import Figure

    camera_head = [
        "camera",
        "x, y (m)",
        "height (m)",
        "yaw (deg)",
        "pitch (deg)",
        "lens / sensor",
        "fov (deg)",
        "resolution",
        "px/m at walks",
        "walks",
        "observability",
    ]
    walk_head = [
        "walk",
        "camera",
        "observability",
        "distance (m)",
        "angle (deg)",
        "px/m",
        "DORI class",
    ]
    cameras = _camera_rows(placements)
    walks = _walk_rows(placements)
    pages = []
    chunks = [walks[i : i + ROWS_PER_PAGE] for i in range(0, max(len(walks), 1), ROWS_PER_PAGE)]
    for number, chunk in enumerate(chunks):
        fig = Figure(figsize=SHEET_IN)
        top = 0.93
        if number == 0:
            fig.text(
                0.04, 0.96, f"{_plain(scene.name)}: camera schedule", fontsize=13, weight="bold"
            )
            height = 0.03 * (len(cameras) + 1)
            _table(fig, (0.04, top - height, 0.92, height), camera_head, cameras)
            top -= height + 0.07
        fig.text(
            0.04,
            top + 0.02,
            f"Walks ({len(walks)})" + (f", page {number + 1}" if len(chunks) > 1 else ""),
            fontsize=11,
            weight="bold",
        )
        if chunk:
            height = min(top - 0.04, 0.022 * (len(chunk) + 1))
            _table(fig, (0.04, top - height, 0.6, height), walk_head, chunk)
        if number == 0:
            fig.text(0.67, top, _notes(scene), fontsize=8, va="top", ha="left", linespacing=1.35)
        pages.append(fig)
    return pages


SCHEDULE_NOTES = (
    ("Observability", "the path observability of Bodor et al. for the walk's best camera: "
     "(d0 / d)² × cos θ × cos φ, where d is the distance, θ the angle between the walk's normal "
     "and the line of sight, φ the camera's angle off its view axis, and d0 the distance at "
     "which the walk fills the image width. It is 0 when the walk is not in view ({check}), "
     "nearer than d0, or hidden by a wall; 1 is the walk seen face-on filling the image."),
    ("Distance, angle", "from the camera to the walk's centre at the aim height ({aim} m); "
     "the angle is θ."),
    ("px/m", "horizontal pixel density there: image width in pixels / (2 d tan(hfov / 2))."),
    ("DORI class", "EN 62676-4 by px/m: identify ≥ 250, recognise ≥ 125, observe ≥ 62.5, "
     "detect ≥ 25, monitor ≥ 12.5. It says how sharp the picture is; observability also says how "
     "much of the walk is seen, and from which side: a walk can be sharp (observe) and still "
     "score low, seen end-on or from far along its length."),
    ("Camera", "\"(none)\": no camera sees the walk."),
)  # fmt: skip


def _notes(scene: Scene) -> str:
    """The schedule's notes: what each column means (a review found none)."""
    import textwrap

    check = (
        "its four body corners inside the image"
        if scene.view_check == "body"
        else "its two ends inside the horizontal field of view"
    )
    lines = ["Notes"]
    for term, text in SCHEDULE_NOTES:
        body = text.format(check=check, aim=f"{scene.subject.aim_height_m:g}")
        lines += textwrap.wrap(f"{term}: {body}", 70, subsequent_indent="   ")
    return "\n".join(_plain(line) for line in lines)


def _table(
    fig: Figure, box: tuple[float, float, float, float], head: list[str], rows: list[list[str]]
) -> None:
    from matplotlib.transforms import Bbox

    ax = fig.add_axes(box)
    ax.axis("off")
    table = ax.table(
        cellText=rows or [["-"] * len(head)],
        colLabels=head,
        loc="upper left",
        cellLoc="left",
        bbox=Bbox.from_bounds(0.0, 0.0, 1.0, 1.0),
    )
    table.auto_set_font_size(False)
    table.set_fontsize(8)
    for (row, _), cell in table.get_celld().items():
        cell.set_linewidth(0.4)
        if row == 0:
            cell.set_facecolor("#e8e8e8")
            cell.set_text_props(weight="bold")
