"""The GUI panels: controls that edit the design and views of its results.

Each panel is a function `build(ctx)` in `PANELS`; it adds its controls to the shared GUI (every
browser sees and edits the same ones) and registers how it follows the state with
`ctx.on_snapshot`. A later panel (the issue-4 video panel) is one more function in the list.

Callbacks ignore events without a client: those are the panels' own programmatic updates when
the state changes elsewhere (another browser, an uploaded file), not user edits.
"""

from __future__ import annotations

import html
import logging
import math
import threading
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import viser

from vantage.app.state import DesignState, Snapshot
from vantage.core.model import distances_to_segments, floor_point
from vantage.core.model.margins import check_tolerance, with_tolerance

log = logging.getLogger(__name__)

# Sensor formats and their diagonals in mm (DESIGN.md section 3).
SENSOR_FORMATS: dict[str, float] = {
    '1/4" (4.5 mm)': 4.5,
    '1/3" (6.0 mm)': 6.0,
    '1/2.9" (6.2 mm)': 6.2,
    '1/2.8" (6.46 mm)': 6.46,
    '1/2.7" (6.59 mm)': 6.59,
    '1/2.5" (7.18 mm)': 7.18,
    '1/2" (8.0 mm)': 8.0,
    '1/1.8" (8.93 mm)': 8.93,
    '2/3" (11.0 mm)': 11.0,
}
CUSTOM_SENSOR = "Custom"
ASPECT_RATIOS: dict[str, float] = {"4:3": 4 / 3, "16:9": 16 / 9}
# Resolution presets: image height in lines per aspect ratio; width = height x aspect.
RESOLUTIONS: dict[str, dict[str, tuple[int, int]]] = {
    "720p": {"4:3": (960, 720), "16:9": (1280, 720)},
    "1080p": {"4:3": (1440, 1080), "16:9": (1920, 1080)},
    "4 MP": {"4:3": (2304, 1728), "16:9": (2560, 1440)},
    "4K": {"4:3": (3840, 2880), "16:9": (3840, 2160)},
}
OBJECTIVES: dict[str, str] = {"best camera": "best", "paper sum": "sum"}
FOCAL_RANGE_MM = (2.0, 25.0)
MOUNT_RANGE_M = (1.0, 10.0)
TOLERANCE_RANGE_M = (0.0, 0.5)  # installation tolerance sliders (the CLI allows up to 2 m, 20 deg)
TOLERANCE_RANGE_DEG = (0.0, 10.0)
WALK_PICK_RADIUS_M = 1.0


# Shown until the first optimised result when the numba kernels were not compiled yet.
COMPILING_NOTE = (
    "*First run: compiling the optimizer (about 2 minutes on two cores, once per install). "
    "The floor plan is ready to edit meanwhile.*"
)


@dataclass
class AppContext:
    """What a panel needs: the server, the state, the 3D view and a place to follow snapshots."""

    server: viser.ViserServer
    state: DesignState
    view: Any  # vantage.app.render.SceneView
    snapshot_hooks: list[Callable[[Snapshot], None]] = field(default_factory=list)
    busy_hooks: list[Callable[[bool], None]] = field(default_factory=list)
    close_hooks: list[Callable[[], None]] = field(default_factory=list)  # run on server stop
    handles: dict[str, Any] = field(default_factory=dict)  # by label, for tests and other panels
    walk_drafts: dict[int, tuple[float, float] | None] = field(default_factory=dict)
    drafts_lock: threading.Lock = field(default_factory=threading.Lock)
    cold_start: bool = False  # the kernels are not compiled yet: the first result takes minutes

    def on_snapshot(self, hook: Callable[[Snapshot], None]) -> None:
        self.snapshot_hooks.append(hook)

    def on_busy(self, hook: Callable[[bool], None]) -> None:
        self.busy_hooks.append(hook)


def user_event(func: Callable[[Any], None]) -> Callable[[Any], None]:
    """Run a callback only for edits a browser made, and keep bad input from escaping it."""

    def wrapper(event: Any) -> None:
        if getattr(event, "client", None) is None:
            return
        try:
            func(event)
        except Exception as exc:
            log.exception("control callback failed")
            _notify(event, "Could not apply that change", str(exc), error=True)

    wrapper.__name__ = getattr(func, "__name__", "callback")
    return wrapper


def _notify(event: Any, title: str, body: str, *, error: bool = False) -> None:
    client = getattr(event, "client", None)
    if client is None:
        return
    client.add_notification(
        title, body, auto_close_seconds=None if error else 5.0, color="red" if error else None
    )


def _nearest_label(options: dict[str, float], value: float) -> str:
    return min(options, key=lambda k: abs(options[k] - value))


def _sensor_label(diagonal: float) -> str:
    for label, d in SENSOR_FORMATS.items():
        if abs(d - diagonal) < 1e-6:
            return label
    return CUSTOM_SENSOR


def _resolution_label(resolution: tuple[int, int]) -> str:
    height = resolution[1]
    return min(RESOLUTIONS, key=lambda k: abs(RESOLUTIONS[k]["16:9"][1] - height))


# --- panels ------------------------------------------------------------------------------------


def design_panel(ctx: AppContext) -> None:
    """Lens, sensor, camera count and rules, objective, and when to optimise."""
    gui, state = ctx.server.gui, ctx.state
    scene = state.scene
    s = scene.sensor
    with gui.add_folder("Design"):
        focal = gui.add_slider(
            "Focal length (mm)",
            *FOCAL_RANGE_MM,
            step=0.1,
            initial_value=_clamp(s.focal_length_mm, *FOCAL_RANGE_MM),
        )
        sensor = gui.add_dropdown(
            "Sensor",
            [*SENSOR_FORMATS, CUSTOM_SENSOR],
            initial_value=_sensor_label(s.sensor_diagonal_mm),
        )
        diagonal = gui.add_number(
            "Sensor diagonal (mm)", round(s.sensor_diagonal_mm, 3), min=1.0, max=50.0, step=0.01
        )
        aspect = gui.add_dropdown(
            "Aspect ratio",
            list(ASPECT_RATIOS),
            initial_value=_nearest_label(ASPECT_RATIOS, s.aspect_ratio),
        )
        resolution = gui.add_dropdown(
            "Resolution", list(RESOLUTIONS), initial_value=_resolution_label(s.resolution_px)
        )
        count = gui.add_slider(
            "Cameras", 1, 8, step=1, initial_value=_clamp(scene.cameras.count, 1, 8)
        )
        mount = gui.add_slider(
            "Mount height (m)",
            *MOUNT_RANGE_M,
            step=0.1,
            initial_value=_clamp(scene.cameras.mount_height_m, *MOUNT_RANGE_M),
        )
        tol = scene.cameras.tolerance
        tol_m = gui.add_slider(
            "Install tolerance (m)",
            *TOLERANCE_RANGE_M,
            step=0.01,
            initial_value=_clamp(tol.position_m, *TOLERANCE_RANGE_M),
            hint="Cameras may end up this far from the plan: walks count from d0 + this on.",
        )
        tol_deg = gui.add_slider(
            "Install tolerance (°)",
            *TOLERANCE_RANGE_DEG,
            step=0.5,
            initial_value=_clamp(tol.angle_deg, *TOLERANCE_RANGE_DEG),
            hint="Yaw and pitch may each be this far off: walks keep a margin from the edges.",
        )
        objective = gui.add_dropdown(
            "Objective",
            list(OBJECTIVES),
            initial_value="paper sum" if scene.objective == "sum" else "best camera",
        )
        live = gui.add_checkbox("Live", state.live)
        run = gui.add_button("Optimize", icon=viser.Icon.PLAYER_PLAY)
        busy = gui.add_progress_bar(100.0, animated=True, visible=False)
        status = gui.add_markdown(COMPILING_NOTE if ctx.cold_start else "")
        show_surface = gui.add_checkbox("Show objective surface", True)
        from vantage.app.render import legend_html

        legend = gui.add_html(legend_html())

    def show_lens(sn: Any) -> None:
        focal.value = _clamp(round(sn.focal_length_mm, 1), *FOCAL_RANGE_MM)
        diagonal.value = round(sn.sensor_diagonal_mm, 3)
        sensor.value = _sensor_label(sn.sensor_diagonal_mm)
        aspect.value = _nearest_label(ASPECT_RATIOS, sn.aspect_ratio)
        resolution.value = _resolution_label(sn.resolution_px)

    def sensor_edit(**changes: Any) -> None:
        scene = state.scene
        try:
            check_tolerance(replace(scene, sensor=replace(scene.sensor, **changes)))
        except ValueError:
            # A lens too narrow for the design's installation tolerance: change nothing and
            # show the design's lens again.
            show_lens(scene.sensor)
            raise
        state.edit(lambda sc: replace(sc, sensor=replace(sc.sensor, **changes)))

    @focal.on_update
    @user_event
    def _(event: Any) -> None:
        sensor_edit(focal_length_mm=float(focal.value))

    @sensor.on_update
    @user_event
    def _(event: Any) -> None:
        if sensor.value == CUSTOM_SENSOR:
            sensor_edit(sensor_diagonal_mm=float(diagonal.value))
            return
        d = SENSOR_FORMATS[sensor.value]
        diagonal.value = d
        sensor_edit(sensor_diagonal_mm=d)

    @diagonal.on_update
    @user_event
    def _(event: Any) -> None:
        d = float(diagonal.value)
        if not math.isfinite(d) or d <= 0:
            raise ValueError("the sensor diagonal must be a positive number of millimetres")
        sensor.value = _sensor_label(d)
        sensor_edit(sensor_diagonal_mm=d)

    def aspect_and_resolution() -> None:
        sensor_edit(
            aspect_ratio=ASPECT_RATIOS[aspect.value],
            resolution_px=RESOLUTIONS[resolution.value][aspect.value],
        )

    aspect.on_update(user_event(lambda event: aspect_and_resolution()))
    resolution.on_update(user_event(lambda event: aspect_and_resolution()))

    @count.on_update
    @user_event
    def _(event: Any) -> None:
        n = int(count.value)
        state.edit(lambda sc: replace(sc, cameras=replace(sc.cameras, count=n)))

    @mount.on_update
    @user_event
    def _(event: Any) -> None:
        h = float(mount.value)
        state.edit(lambda sc: replace(sc, cameras=replace(sc.cameras, mount_height_m=h)))

    def tolerance_edit(**changes: float) -> None:
        # Only the moved slider's field: the other keeps the design's value, which a file may
        # give beyond the slider's range or finer than its step.
        wanted = replace(state.scene.cameras.tolerance, **changes)
        try:
            check_tolerance(state.scene, wanted)
        except ValueError:
            # A margin wider than the lens: keep the design's tolerance and show it again.
            kept = state.scene.cameras.tolerance
            tol_m.value = _clamp(round(kept.position_m, 2), *TOLERANCE_RANGE_M)
            tol_deg.value = _clamp(round(kept.angle_deg, 1), *TOLERANCE_RANGE_DEG)
            raise
        state.edit(lambda sc: with_tolerance(sc, wanted))

    tol_m.on_update(user_event(lambda event: tolerance_edit(position_m=float(tol_m.value))))
    tol_deg.on_update(user_event(lambda event: tolerance_edit(angle_deg=float(tol_deg.value))))

    @objective.on_update
    @user_event
    def _(event: Any) -> None:
        kind = OBJECTIVES[objective.value]
        state.edit(lambda sc: replace(sc, objective=kind))

    @live.on_update
    @user_event
    def _(event: Any) -> None:
        state.set_live(bool(live.value))

    @run.on_click
    @user_event
    def _(event: Any) -> None:
        state.recompute()

    @show_surface.on_update
    def _(event: Any) -> None:
        ctx.view.set_surface_visible(bool(show_surface.value))
        legend.visible = bool(show_surface.value)

    synced = [state.loaded_revision]

    compiling = [ctx.cold_start]

    def follow(snap: Snapshot) -> None:
        compiling[0] = compiling[0] and snap.stage != "global"
        note = COMPILING_NOTE if compiling[0] else ""
        status.content = f"*{snap.error}*" if snap.error else note
        # viser already mirrors one browser's control changes to the others; the controls need
        # setting only when a file replaced the design. Setting them on every result would pull
        # a slider that is being dragged back to a value the worker has not caught up with.
        if state.loaded_revision == synced[0]:
            return
        synced[0] = state.loaded_revision
        sc = state.scene
        show_lens(sc.sensor)
        count.value = _clamp(sc.cameras.count, 1, 8)
        mount.value = _clamp(round(sc.cameras.mount_height_m, 1), *MOUNT_RANGE_M)
        tol_m.value = _clamp(round(sc.cameras.tolerance.position_m, 2), *TOLERANCE_RANGE_M)
        tol_deg.value = _clamp(round(sc.cameras.tolerance.angle_deg, 1), *TOLERANCE_RANGE_DEG)
        objective.value = "paper sum" if sc.objective == "sum" else "best camera"
        live.value = state.live

    from vantage.app.render import surface_peak

    def follow_legend(snap: Snapshot) -> None:
        legend.content = legend_html(surface_peak(snap.surface))

    ctx.on_snapshot(follow_legend)

    def show_busy(is_busy: bool) -> None:
        busy.visible = is_busy

    def show_progress(text: str) -> None:
        # The global search's phase while it runs (a result's snapshot replaces it).
        if not compiling[0]:
            status.content = f"*Optimising: {text}…*"

    state.add_progress_listener(show_progress)

    ctx.on_snapshot(follow)
    ctx.on_busy(show_busy)
    ctx.handles.update(
        {
            "Focal length (mm)": focal,
            "Sensor": sensor,
            "Sensor diagonal (mm)": diagonal,
            "Aspect ratio": aspect,
            "Resolution": resolution,
            "Cameras": count,
            "Mount height (m)": mount,
            "Install tolerance (m)": tol_m,
            "Install tolerance (°)": tol_deg,
            "Objective": objective,
            "Live": live,
            "Optimize": run,
            "busy": busy,
            "status": status,
            "Show objective surface": show_surface,
        }
    )


def walks_panel(ctx: AppContext) -> None:
    """Draw walks on the floor, select them by clicking, weigh and delete them."""
    gui, state = ctx.server.gui, ctx.state
    with gui.add_folder("Walks"):
        add = gui.add_button("Add walk", icon=viser.Icon.PLUS)
        selected = gui.add_dropdown("Walk", ["(none)"], initial_value="(none)")
        weight = gui.add_slider("Weight", 0.0, 10.0, step=0.1, initial_value=1.0, disabled=True)
        delete = gui.add_button("Delete walk", disabled=True, icon=viser.Icon.TRASH)
        clear = gui.add_button("Clear walks", color="red")

    @add.on_click
    @user_event
    def _(event: Any) -> None:
        with ctx.drafts_lock:
            ctx.walk_drafts[event.client.client_id] = None
        _notify(event, "Add walk", "Click the walk's start on the floor, then its end.")

    @ctx.server.scene.on_click()
    def _(event: viser.SceneClickEvent) -> None:
        try:
            point = floor_point(event.ray_origin, event.ray_direction)
            if point is None:
                return
            with ctx.drafts_lock:
                drafting = event.client_id in ctx.walk_drafts
                start = ctx.walk_drafts.get(event.client_id)
                if drafting and start is None:
                    ctx.walk_drafts[event.client_id] = point
                elif drafting:
                    del ctx.walk_drafts[event.client_id]
            if drafting and start is None:
                _notify(
                    event,
                    "Add walk",
                    f"Start at ({point[0]:.1f}, {point[1]:.1f}); now click its end.",
                )
                return
            if drafting:
                if math.dist(start, point) < 0.1:
                    _notify(event, "Add walk", "Start and end are the same point; walk not added.")
                    return
                state.add_walk(start, point)
                return
            walks = state.scene.walks
            if not walks:
                return
            d = distances_to_segments(point, [w.start for w in walks], [w.end for w in walks])
            i = int(d.argmin())
            state.select_walk(walks[i].id if d[i] <= WALK_PICK_RADIUS_M else None)
        except Exception:
            log.exception("floor click failed")

    @selected.on_update
    @user_event
    def _(event: Any) -> None:
        state.select_walk(None if selected.value == "(none)" else selected.value)

    @weight.on_update
    @user_event
    def _(event: Any) -> None:
        walk_id = state.selected_walk
        if walk_id is not None:
            state.set_walk_weight(walk_id, float(weight.value))

    @delete.on_click
    @user_event
    def _(event: Any) -> None:
        walk_id = state.selected_walk
        if walk_id is not None:
            state.delete_walk(walk_id)

    @clear.on_click
    @user_event
    def _(event: Any) -> None:
        state.clear_walks()

    shown_walk: list[object] = [object()]

    def follow(snap: Snapshot) -> None:
        sc = state.scene
        ids = [w.id for w in sc.walks]
        options = ("(none)", *ids)
        if tuple(selected.options) != options:
            selected.options = options
        current = state.selected_walk
        selected.value = current if current in ids else "(none)"
        walk = next((w for w in sc.walks if w.id == current), None)
        weight.disabled = walk is None
        delete.disabled = walk is None
        # The weight slider follows a newly selected walk only (not its own drags, see above).
        if walk is not None and shown_walk[0] != (current, state.loaded_revision):
            weight.value = _clamp(round(walk.weight, 1), 0.0, 10.0)
        shown_walk[0] = (current, state.loaded_revision)

    ctx.on_snapshot(follow)
    ctx.handles.update(
        {
            "Add walk": add,
            "Walk": selected,
            "Weight": weight,
            "Delete walk": delete,
            "Clear walks": clear,
        }
    )


def cameras_panel(ctx: AppContext) -> None:
    """Pick a camera and lock it where it is; dragging one in the view locks it too."""
    gui, state = ctx.server.gui, ctx.state
    with gui.add_folder("Cameras"):
        gui.add_markdown("Drag a camera's handles to move or turn it; it is then locked.")
        chosen = gui.add_dropdown("Camera", ["(none)"], initial_value="(none)")
        lock = gui.add_checkbox("Lock camera", False, disabled=True)

    @chosen.on_update
    @user_event
    def _(event: Any) -> None:
        follow(None)

    @lock.on_update
    @user_event
    def _(event: Any) -> None:
        if chosen.value != "(none)":
            state.set_camera_locked(chosen.value, bool(lock.value))

    def follow(snap: Snapshot | None) -> None:
        ids = tuple(p.id for p in state.poses)
        options = ("(none)", *ids)
        if tuple(chosen.options) != options:
            value = chosen.value
            chosen.options = options
            chosen.value = value if value in ids else (ids[0] if ids else "(none)")
        has = chosen.value in ids
        lock.disabled = not has
        lock.value = has and state.is_locked(chosen.value)

    ctx.on_snapshot(follow)
    ctx.handles.update({"Camera": chosen, "Lock camera": lock})


def results_panel(ctx: AppContext) -> None:
    """The objective, per-camera and per-walk figures, and a bar chart of walk observability."""
    gui = ctx.server.gui
    with gui.add_folder("Results"):
        summary = gui.add_markdown("Normalized observability: …")
        chart = gui.add_html("")
        cameras = gui.add_markdown("")
        walks = gui.add_markdown("")

    def follow(snap: Snapshot) -> None:
        summary.content = summary_markdown(snap)
        chart.content = walk_chart_html(snap)
        cameras.content = camera_table(snap)
        walks.content = walk_table(snap)

    ctx.on_snapshot(follow)
    ctx.handles.update({"summary": summary, "chart": chart})


def file_panel(ctx: AppContext) -> None:
    """Download the placements and the scene; open a scene file."""
    gui, state = ctx.server.gui, ctx.state
    with gui.add_folder("File"):
        placements_button = gui.add_button("Download placements", icon=viser.Icon.DOWNLOAD)
        scene_button = gui.add_button("Download scene", icon=viser.Icon.DOWNLOAD)
        upload = gui.add_upload_button(
            "Open scene", icon=viser.Icon.UPLOAD, mime_type="application/json"
        )

    @placements_button.on_click
    @user_event
    def _(event: Any) -> None:
        from vantage.app.files import placements_bytes

        event.client.send_file_download(
            "placements.json", placements_bytes(state.placements), save_immediately=True
        )

    @scene_button.on_click
    @user_event
    def _(event: Any) -> None:
        from vantage.app.files import scene_bytes

        event.client.send_file_download(
            "scene.json", scene_bytes(state.scene), save_immediately=True
        )

    @upload.on_upload
    @user_event
    def _(event: Any) -> None:
        from vantage.app.files import scene_from_upload
        from vantage.core.io import VantageInputError

        uploaded = upload.value
        try:
            scene = scene_from_upload(uploaded.name, uploaded.content)
        except VantageInputError as exc:
            _notify(event, "Scene not opened", str(exc), error=True)
            return
        state.replace_scene(scene)
        _notify(event, "Scene opened", f"{scene.name}: {len(scene.walks)} walks.")

    ctx.handles.update(
        {
            "Download placements": placements_button,
            "Download scene": scene_button,
            "Open scene": upload,
        }
    )


PANELS: list[Callable[[AppContext], None]] = [
    design_panel,
    walks_panel,
    cameras_panel,
    results_panel,
    file_panel,
]
"""Built in this order; add a panel by appending its builder."""


def video_panel(ctx: AppContext) -> None:
    """Video (or trajectory file) -> walks: upload, calibrate, analyse (vantage.app.video_panel)."""
    from vantage.app.video_panel import build_video_panel

    session = build_video_panel(ctx)
    ctx.close_hooks.append(session.close)  # removes the uploaded video's temporary folder


PANELS.append(video_panel)


# --- result text -------------------------------------------------------------------------------


def summary_markdown(snap: Snapshot) -> str:
    p = snap.placements
    kind = "best camera" if p.objective_kind == "best" else "paper sum"
    stage = {
        "quick": "refining…",
        "global": "optimised",
        "drag": "placed by hand",
        "evaluate": "not re-optimised",
    }[snap.stage]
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
    rows = [
        "| Camera | x, y, z (m) | Yaw ° | Pitch ° | hfov ° | Obs. | Walks |",
        "|---|---|---|---|---|---|---|",
    ]
    for c in snap.placements.cameras:
        x, y, z = c.pose.position
        rows.append(
            f"| {_md(c.pose.id)} | {x:.1f}, {y:.1f}, {z:.1f} | {c.pose.yaw_deg:.0f} | "
            f"{c.pose.pitch_deg:.0f} | {c.hfov_deg:.0f} | {c.observability:.3f} | "
            f"{_md(', '.join(c.walk_ids)) or '–'} |"
        )
    return "\n".join(rows)


def walk_table(snap: Snapshot) -> str:
    rows = [
        "| Walk | Camera | Obs. | Dist. (m) | θ ° | φ ° | px/m | EN 62676-4 |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for w in snap.placements.walks:
        rows.append(
            f"| {_md(w.walk_id)} | {_md(w.camera_id or '–')} | {w.observability:.3f} | "
            f"{_num(w.distance_m, 1)} | {_num(w.theta_deg, 0)} | {_num(w.phi_deg, 0)} | "
            f"{_num(w.pixels_per_m, 0)} | {w.dori} |"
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


def _md(text: str) -> str:
    return text.replace("|", "\\|")


def _num(value: float, digits: int) -> str:
    return "–" if value is None or not math.isfinite(value) else f"{value:.{digits}f}"


def _clamp(value: float, lo: float, hi: float) -> Any:
    out = min(max(value, lo), hi)
    return type(lo)(out) if isinstance(lo, int) and not isinstance(lo, bool) else float(out)


__all__ = ["PANELS", "AppContext"]
