"""The Results panel: the objective, per-camera and per-walk figures, a bar chart of walks.

The text is built from a `Snapshot` by plain functions (HTML tables and an HTML bar chart with
no plotting dependency), so tests check it without a server. The tables are HTML, not Markdown,
so that each column gets a header, a width and a tooltip: in the panel's 24 em the Markdown
tables ran their columns together and cut walk names off (issue 14). Walk and camera names wrap
instead of being cut; the full names and units are in each header's tooltip. A part is sent to
the page only when its text changed.
"""

from __future__ import annotations

import html
import math

from vantage.app.panels.context import AppContext
from vantage.app.state import Snapshot

STAGE_TEXT = {
    "waiting": "optimising…",
    "quick": "refining…",
    "global": "optimised",
    "drag": "placed by hand",
    "evaluate": "not re-optimised",
}


def results_panel(ctx: AppContext) -> None:
    """The objective, per-camera and per-walk figures, and a bar chart of walk observability."""
    gui = ctx.server.gui
    with gui.add_folder("Results"):
        summary = gui.add_markdown("Normalized observability: …")
        chart = gui.add_html("")
        cameras = gui.add_html("")
        walks = gui.add_html("")

    def show(handle: object, content: str) -> None:
        if handle.content != content:  # type: ignore[attr-defined]
            handle.content = content  # type: ignore[attr-defined]

    def show_results(snap: Snapshot) -> None:
        show(summary, summary_markdown(snap))
        show(chart, walk_chart_html(snap))
        show(cameras, camera_table(snap))
        show(walks, walk_table(snap))

    ctx.on_snapshot(show_results)
    ctx.handles.update({"summary": summary, "chart": chart})


def summary_markdown(snap: Snapshot) -> str:
    """The normalized observability, the objective, how the figures came about, the tolerance."""
    p = snap.placements
    if snap.stage == "waiting":  # no result yet: figures of the fixed cameras alone would mislead
        why = (
            "no result: the optimizer stopped (why: under the progress bar)"
            if snap.error
            else "optimising: the first result is on its way"
        )
        return f"**Normalized observability: …**  \n{why}"
    kind = "best camera" if p.objective_kind == "best" else "paper sum"
    stage = STAGE_TEXT[snap.stage]
    proof = p.extra.get("optimality") if snap.stage == "global" else None
    if proof:
        # The position search's certificate (one camera, or the sum objective).
        stage = (
            f"optimal: proven within {100 * proof['single_camera_gap']:.2f} % "
            f"(no single camera scores more than {proof['bound']:.3f})"
        )
    text = (
        f"**Normalized observability: {p.normalized:.3f}**  \n"
        f"Objective ({kind}): {p.objective_value:.3f} · {len(p.cameras)} "
        f"camera{'' if len(p.cameras) == 1 else 's'} · {stage}"
    )
    idle = [c.pose.id for c in p.cameras if c.adds_nothing]
    if idle:
        names = ", ".join(idle)
        text += (
            f"  \n**{names} {'adds' if len(idle) == 1 else 'add'} nothing**: every walk "
            f"{'it sees' if len(idle) == 1 else 'they see'} another camera sees at least as "
            "well (fewer cameras would do)"
        )
    block = p.extra.get("tolerance")
    if block:
        inst = block["installed"]
        text += (
            f"  \nInstalled within {block['position_m']:g} m / {block['angle_deg']:g}°: "
            f"mean {inst['mean_normalized']:.3f}, worst {inst['worst_normalized']:.3f} "
            f"({inst['trials']} simulated; planned {block['nominal']['normalized']:.3f})"
        )
    return text


# One style sheet per table, not a style per cell: the walk table of the demo was 40 KB of
# repeated inline styles, sent to every page on every result (issue 14's message budget).
TABLE_CSS = (
    ".vantage-table{width:100%;table-layout:fixed;border-collapse:collapse;font-size:0.75em;"
    "font-variant-numeric:tabular-nums}"
    ".vantage-table th,.vantage-table td{padding:1px 3px;border-bottom:1px solid #e4e4e4;"
    "vertical-align:top;text-align:right;white-space:nowrap}"
    ".vantage-table th{font-weight:600}"
    # Names wrap anywhere (a walk id has no spaces); headers and numbers never break inside a
    # word or a number (a review saw "Camer|a" and "13 / 0" at 1400 px).
    ".vantage-table th:first-child,.vantage-table td:first-child{text-align:left;"
    "white-space:normal;overflow-wrap:anywhere}"
)


def _table(caption: str, columns: list[tuple[str, str, str]], rows: list[list[str]]) -> str:
    """An HTML table: `columns` are (header, tooltip, width); the first column is text (left,
    wrapping), the others numbers (right). Cells are given as text and escaped here."""
    cols = "".join(f'<col style="width:{w}">' for _, _, w in columns)
    head = "".join(
        f'<th title="{html.escape(tip)}">{html.escape(name)}</th>' for name, tip, _ in columns
    )
    body = "".join(
        "<tr>" + "".join(f"<td>{html.escape(cell)}</td>" for cell in row) + "</tr>" for row in rows
    )
    return (
        f"<style>{TABLE_CSS}</style>"
        f'<div style="padding:0 0.5em 0.5em"><div style="font-size:0.8em;font-weight:600">'
        f"{html.escape(caption)}</div>"
        f'<table class="vantage-table"><colgroup>{cols}</colgroup><thead><tr>{head}</tr>'
        f"</thead><tbody>{body}</tbody></table></div>"
    )


CAMERA_COLUMNS = [
    ("Camera", "Camera id; locked: placed by hand or fixed in the scene", "19%"),
    ("x, y, z m", "Position in metres", "23%"),
    ("Yaw°", "Yaw in degrees, counter-clockwise from +x", "10%"),
    ("Pitch°", "Pitch in degrees (negative looks down)", "11%"),
    ("hfov°", "Horizontal field of view in degrees", "10%"),
    ("Obs.", "The camera's credited share of the normalized observability", "11%"),
    ("Walks", "Walks credited to this camera", "16%"),
]


def camera_table(snap: Snapshot) -> str:
    """One row per camera: position, yaw, pitch, hfov, observability, credited walks."""
    rows = []
    for c in snap.placements.cameras:
        x, y, z = c.pose.position
        tags = " (locked)" if c.locked else ""
        tags += " (adds nothing)" if c.adds_nothing else ""
        rows.append(
            [
                c.pose.id + tags,
                f"{x:.1f}, {y:.1f}, {z:.1f}",
                f"{c.pose.yaw_deg:.0f}",
                f"{c.pose.pitch_deg:.0f}",
                f"{c.hfov_deg:.0f}",
                f"{c.observability:.3f}",
                str(len(c.walk_ids)) if c.walk_ids else "–",
            ]
        )
    return _table("Cameras", CAMERA_COLUMNS, rows)


WALK_COLUMNS = [
    ("Walk", "Walk id", "17%"),
    ("Camera", "The camera credited with the walk (the one that sees it best)", "13%"),
    ("Obs.", "Observability of the walk by that camera (0 to 1)", "10%"),
    ("Seen", "The share of the walk that camera sees past walls and obstacles", "9%"),
    ("Dist. m", "Distance from the camera to the walk's centre, metres", "9%"),
    ("θ°", "Angle between the line of sight and the walk's normal", "7%"),
    ("φ°", "Angle between the line of sight and the camera's axis", "7%"),
    ("px/m", "Horizontal pixels per metre at the walk", "9%"),
    ("EN 62676-4", "The EN 62676-4 class the pixel density reaches", "19%"),
]


# Rows of the per-walk chart and table: a video gives hundreds of walks, and 660 rows pushed
# the Video, Floor plan and Robot panels thousands of pixels down (a review, 2026-12-25). The
# placements download has every walk.
MAX_WALK_ROWS = 60


def _more_walks(snap: Snapshot) -> str:
    extra = len(snap.placements.walks) - MAX_WALK_ROWS
    if extra <= 0:
        return ""
    return (
        '<div style="font-size:0.75em;padding:0 0.5em 0.4em;color:#666">'
        f"... and {extra} more walks (Download placements has them all)</div>"
    )


def walk_table(snap: Snapshot) -> str:
    """One row per walk: its camera, observability, the share of it seen past walls, distance,
    angles, px/m, EN 62676-4 class (the first `MAX_WALK_ROWS`)."""
    rows = [
        [
            w.walk_id,
            w.camera_id or "–",
            f"{w.observability:.3f}",
            f"{_number(100.0 * w.visible_share, 0)} %",
            _number(w.distance_m, 1),
            _number(w.theta_deg, 0),
            _number(w.phi_deg, 0),
            _number(w.pixels_per_m, 0),
            w.dori,
        ]
        if w.camera_id is not None
        # No camera sees it: no camera's distance, angles or pixels to show.
        else [w.walk_id, "–", f"{w.observability:.3f}", "–", "–", "–", "–", "–", "–"]
        for w in snap.placements.walks[:MAX_WALK_ROWS]
    ]
    return _table("Walks", WALK_COLUMNS, rows) + _more_walks(snap)


def walk_chart_html(snap: Snapshot) -> str:
    """Per-walk observability as labelled horizontal bars (plain HTML: no plotting dependency)."""
    if not snap.placements.walks:
        return '<div style="font-size:0.8em;padding:0 0.5em">No walks yet: use "Add walk".</div>'
    bars = []
    for w in snap.placements.walks[:MAX_WALK_ROWS]:
        pct = max(0.0, min(1.0, w.observability)) * 100.0
        bars.append(
            '<div style="display:flex;align-items:center;gap:4px;margin:1px 0">'
            # The whole name on hover; a long one ends in "..." instead of being cut mid-word.
            f'<span title="{html.escape(w.walk_id)}" style="width:8em;overflow:hidden;'
            f'white-space:nowrap;text-overflow:ellipsis">{html.escape(w.walk_id)}</span>'
            '<span style="flex:1;background:#eee;height:10px;border-radius:2px">'
            f'<span style="display:block;width:{pct:.1f}%;height:10px;background:#2c7fb8;'
            'border-radius:2px"></span></span>'
            f'<span style="width:3em;text-align:right">{w.observability:.2f}</span></div>'
        )
    return (
        '<div style="font-size:0.8em;padding:0 0.5em"><div>Observability per walk</div>'
        + "".join(bars)
        + "</div>"
        + _more_walks(snap)
    )


def _number(value: float | None, digits: int) -> str:
    return "–" if value is None or not math.isfinite(value) else f"{value:.{digits}f}"


__all__ = ["camera_table", "results_panel", "summary_markdown", "walk_chart_html", "walk_table"]
