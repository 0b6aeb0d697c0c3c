"""The Results panel: the objective, per-camera and per-walk figures, a bar chart of walks.

The text is built from a `Snapshot` by plain functions (Markdown tables, an HTML bar chart with
no plotting dependency), so tests check it without a server.
"""

from __future__ import annotations

import html
import math

from vantage.app.panels.context import AppContext
from vantage.app.state import Snapshot

STAGE_TEXT = {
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
        cameras = gui.add_markdown("")
        walks = gui.add_markdown("")

    def show_results(snap: Snapshot) -> None:
        summary.content = summary_markdown(snap)
        chart.content = walk_chart_html(snap)
        cameras.content = camera_table(snap)
        walks.content = walk_table(snap)

    ctx.on_snapshot(show_results)
    ctx.handles.update({"summary": summary, "chart": chart})


def summary_markdown(snap: Snapshot) -> str:
    """The normalized observability, the objective, how the figures came about, the tolerance."""
    p = snap.placements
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
    block = p.extra.get("tolerance")
    if block:
        inst = block["installed"]
        text += (
            f"  \nInstalled within {block['position_m']:g} m / {block['angle_deg']:g}°: "
            f"mean {inst['mean_normalized']:.3f}, worst {inst['worst_normalized']:.3f} "
            f"({inst['trials']} simulated; planned {block['nominal']['normalized']:.3f})"
        )
    return text


def camera_table(snap: Snapshot) -> str:
    """One row per camera: position, yaw, pitch, hfov, observability, credited walks."""
    rows = [
        "| Camera | x, y, z (m) | Yaw ° | Pitch ° | hfov ° | Obs. | Walks |",
        "|---|---|---|---|---|---|---|",
    ]
    for c in snap.placements.cameras:
        x, y, z = c.pose.position
        rows.append(
            f"| {_cell(c.pose.id)} | {x:.1f}, {y:.1f}, {z:.1f} | {c.pose.yaw_deg:.0f} | "
            f"{c.pose.pitch_deg:.0f} | {c.hfov_deg:.0f} | {c.observability:.3f} | "
            f"{_cell(', '.join(c.walk_ids)) or '–'} |"
        )
    return "\n".join(rows)


def walk_table(snap: Snapshot) -> str:
    """One row per walk: its camera, observability, the share of it seen past walls, distance,
    angles, px/m, EN 62676-4 class."""
    rows = [
        "| Walk | Camera | Obs. | Seen | Dist. (m) | θ ° | φ ° | px/m | EN 62676-4 |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for w in snap.placements.walks:
        rows.append(
            f"| {_cell(w.walk_id)} | {_cell(w.camera_id or '–')} | {w.observability:.3f} | "
            f"{_number(100.0 * w.visible_share, 0)} % | {_number(w.distance_m, 1)} | "
            f"{_number(w.theta_deg, 0)} | {_number(w.phi_deg, 0)} | "
            f"{_number(w.pixels_per_m, 0)} | {w.dori} |"
        )
    return "\n".join(rows)


def walk_chart_html(snap: Snapshot) -> str:
    """Per-walk observability as labelled horizontal bars (plain HTML: no plotting dependency)."""
    if not snap.placements.walks:
        return '<div style="font-size:0.8em;padding:0 0.5em">No walks yet: use "Add walk".</div>'
    bars = []
    for w in snap.placements.walks:
        pct = max(0.0, min(1.0, w.observability)) * 100.0
        bars.append(
            '<div style="display:flex;align-items:center;gap:4px;margin:1px 0">'
            f'<span style="width:3.5em;overflow:hidden">{html.escape(w.walk_id)}</span>'
            '<span style="flex:1;background:#eee;height:10px;border-radius:2px">'
            f'<span style="display:block;width:{pct:.1f}%;height:10px;background:#2c7fb8;'
            'border-radius:2px"></span></span>'
            f'<span style="width:3em;text-align:right">{w.observability:.2f}</span></div>'
        )
    return (
        '<div style="font-size:0.8em;padding:0 0.5em"><div>Observability per walk</div>'
        + "".join(bars)
        + "</div>"
    )


def _cell(text: str) -> str:
    """Text safe in a Markdown table cell."""
    return text.replace("|", "\\|")


def _number(value: float | None, digits: int) -> str:
    return "–" if value is None or not math.isfinite(value) else f"{value:.{digits}f}"


__all__ = ["camera_table", "results_panel", "summary_markdown", "walk_chart_html", "walk_table"]
