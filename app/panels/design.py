"""The Design panel: lens, camera count and rules, installation tolerance, objective, when to run.

Each group of controls is a small class that adds its controls (in the panel's order) and holds
the callbacks that turn a browser's edit into a `DesignState` edit, and `show`, which sets the
controls from the design. viser already mirrors one browser's control changes to the others, so
`show` runs only when a file (or undo) replaced the design, or to undo an edit the design
refused.

Ranges come from `vantage.core.model.limits`, the file reader's: a slider offers exactly what a
scene file may hold. A value typed past them (viser's number boxes take any number) is refused
by the design's check, which is the reader's own (`check_scene`): the control shows the design's
value again and a red line under it says why (`ProblemNote`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import viser

from vantage.app.panels.context import AppContext, ProblemNote, clamp, guarded_edit, user_event
from vantage.app.panels.lens_presets import (
    ASPECT_RATIOS,
    CUSTOM_SENSOR,
    RESOLUTIONS,
    SENSOR_FORMATS,
    aspect_label,
    resolution_label,
    sensor_label,
)
from vantage.app.render import SceneView, legend_html, surface_peak
from vantage.app.state import DesignState, Snapshot
from vantage.app.viser_workarounds import set_value
from vantage.core import jit_cache
from vantage.core.io import VantageInputError
from vantage.core.model import limits
from vantage.core.model.margins import with_tolerance
from vantage.core.model.scene import CameraRules, InstallTolerance, ObjectiveKind, Scene, Sensor

OBJECTIVES: dict[str, ObjectiveKind] = {"best camera": "best", "paper sum": "sum"}
# The file reader's ranges (one set everywhere: vantage.core.model.limits).
FOCAL_RANGE_MM = limits.FOCAL_LENGTH_MM.bounds
DIAGONAL_RANGE_MM = limits.SENSOR_DIAGONAL_MM.bounds
CAMERA_COUNT_RANGE = (int(limits.CAMERA_COUNT.low), int(limits.CAMERA_COUNT.high))
MOUNT_RANGE_M = limits.MOUNT_HEIGHT_M.bounds
TOLERANCE_RANGE_M = limits.TOLERANCE_POSITION_M.bounds
TOLERANCE_RANGE_DEG = limits.TOLERANCE_ANGLE_DEG.bounds

# Shown until the first optimised result when the numba kernels were not compiled yet.
COMPILING_NOTE = (
    "*First run: compiling the optimizer (about 2 minutes on two cores, once per install). "
    "The floor plan is ready to edit meanwhile.*"
)
# Set-up compiles the mounted model's kernels only (docs/benchmarks.md "CI time").
PLANAR_COMPILING_NOTE = (
    "*First design in the paper's planar model (cameras at aim height, path check): compiling "
    "its kernels (1 to 2 minutes on two cores, once per install). The floor plan is ready to "
    "edit meanwhile.*"
)


def kernels_note(scene: Scene) -> str:
    """What the page says while optimising `scene` compiles kernels first ("" when the real
    engine has them all cached)."""
    from vantage.core.kernels.problem import is_planar

    if not jit_cache.is_warm():
        return COMPILING_NOTE
    if is_planar(scene) and not jit_cache.is_warm(jit_cache.PLANAR_APP):
        return PLANAR_COMPILING_NOTE
    return ""


class LensControls:
    """Focal length, sensor format and diagonal, aspect ratio and resolution."""

    def __init__(self, gui: viser.GuiApi, state: DesignState) -> None:
        self._state = state
        lens = state.scene.sensor
        self.focal = gui.add_slider(
            "Focal length (mm)",
            *FOCAL_RANGE_MM,
            step=0.1,
            initial_value=clamp(lens.focal_length_mm, *FOCAL_RANGE_MM),
        )
        self.focal_note = ProblemNote(gui)
        self.sensor = gui.add_dropdown(
            "Sensor",
            [*SENSOR_FORMATS, CUSTOM_SENSOR],
            initial_value=sensor_label(lens.sensor_diagonal_mm),
        )
        self.diagonal = gui.add_number(
            "Sensor diagonal (mm)",
            round(lens.sensor_diagonal_mm, 3),
            min=DIAGONAL_RANGE_MM[0],
            max=DIAGONAL_RANGE_MM[1],
            step=0.01,
        )
        self.diagonal_note = ProblemNote(gui)
        self.aspect = gui.add_dropdown(
            "Aspect ratio", list(ASPECT_RATIOS), initial_value=aspect_label(lens.aspect_ratio)
        )
        self.resolution = gui.add_dropdown(
            "Resolution", list(RESOLUTIONS), initial_value=resolution_label(lens.resolution_px)
        )
        self.format_note = ProblemNote(gui)
        self.focal.on_update(user_event(self.on_focal_change))
        self.sensor.on_update(user_event(self.on_sensor_change))
        self.diagonal.on_update(user_event(self.on_diagonal_change))
        self.aspect.on_update(user_event(self.on_image_format_change))
        self.resolution.on_update(user_event(self.on_image_format_change))

    def show(self, lens: Sensor) -> None:
        set_value(self.focal, clamp(round(lens.focal_length_mm, 1), *FOCAL_RANGE_MM))
        set_value(self.diagonal, round(lens.sensor_diagonal_mm, 3))
        set_value(self.sensor, sensor_label(lens.sensor_diagonal_mm))
        set_value(self.aspect, aspect_label(lens.aspect_ratio))
        set_value(self.resolution, resolution_label(lens.resolution_px))

    def on_focal_change(self, client: viser.ClientHandle) -> None:
        focal_mm = float(self.focal.value)
        self._edit(
            self.focal_note,
            lambda lens: replace(lens, focal_length_mm=focal_mm),
            "focal",
            lambda lens: f"{lens.focal_length_mm:g} mm",
        )

    def on_sensor_change(self, client: viser.ClientHandle) -> None:
        if self.sensor.value == CUSTOM_SENSOR:
            diagonal_mm = float(self.diagonal.value)
        else:
            diagonal_mm = SENSOR_FORMATS[self.sensor.value]
        self._edit(
            self.diagonal_note,
            lambda lens: replace(lens, sensor_diagonal_mm=diagonal_mm),
            "sensor",
            lambda lens: f"{lens.sensor_diagonal_mm:g} mm",
        )
        set_value(self.diagonal, round(self._state.scene.sensor.sensor_diagonal_mm, 3))

    def on_diagonal_change(self, client: viser.ClientHandle) -> None:
        diagonal_mm = float(self.diagonal.value)
        if self._edit(
            self.diagonal_note,
            lambda lens: replace(lens, sensor_diagonal_mm=diagonal_mm),
            "diagonal",
            lambda lens: f"{lens.sensor_diagonal_mm:g} mm",
        ):
            set_value(self.sensor, sensor_label(diagonal_mm))

    def on_image_format_change(self, client: viser.ClientHandle) -> None:
        aspect = ASPECT_RATIOS[self.aspect.value]
        resolution_px = RESOLUTIONS[self.resolution.value][self.aspect.value]
        self._edit(
            self.format_note,
            lambda lens: replace(lens, aspect_ratio=aspect, resolution_px=resolution_px),
            None,
            lambda lens: (
                f"{aspect_label(lens.aspect_ratio)}, {resolution_label(lens.resolution_px)}"
            ),
        )

    def _edit(
        self,
        note: ProblemNote,
        change: Callable[[Sensor], Sensor],
        key: str | None,
        kept: Callable[[Sensor], str],
    ) -> bool:
        """Apply a lens change; one the design refuses (a value out of range, a lens too narrow
        for the installation tolerance) changes nothing and shows the design's lens again."""
        state = self._state
        return guarded_edit(
            note,
            lambda: state.edit(lambda sc: replace(sc, sensor=change(sc.sensor)), key=key),
            lambda: self.show(state.scene.sensor),
            lambda: kept(state.scene.sensor),
        )


class CameraRuleControls:
    """How many cameras in total, and the height the optimised ones are mounted at."""

    def __init__(self, gui: viser.GuiApi, state: DesignState) -> None:
        self._state = state
        rules = state.scene.cameras
        self.count = gui.add_slider(
            "Cameras",
            *CAMERA_COUNT_RANGE,
            step=1,
            initial_value=clamp(rules.count, *CAMERA_COUNT_RANGE),
        )
        self.count_note = ProblemNote(gui)
        self.mount = gui.add_slider(
            "Mount height (m)",
            *MOUNT_RANGE_M,
            step=0.1,
            initial_value=clamp(rules.mount_height_m, *MOUNT_RANGE_M),
        )
        self.mount_note = ProblemNote(gui)
        self.count.on_update(user_event(self.on_count_change))
        self.mount.on_update(user_event(self.on_mount_height_change))

    def show(self, rules: CameraRules) -> None:
        set_value(self.count, clamp(rules.count, *CAMERA_COUNT_RANGE))
        set_value(self.mount, clamp(round(rules.mount_height_m, 1), *MOUNT_RANGE_M))

    def on_count_change(self, client: viser.ClientHandle) -> None:
        value = float(self.count.value)
        state = self._state

        def edit() -> None:
            # A scene file holds a whole number: 2.5 is refused (with the reader's words), not
            # rounded, and not passed on as a float the writer would truncate.
            problem = limits.CAMERA_COUNT.problem(int(value) if value.is_integer() else value)
            if problem is not None:
                raise VantageInputError(None, "cameras.count", problem)
            n = int(value)
            state.edit(lambda sc: replace(sc, cameras=replace(sc.cameras, count=n)), key="count")

        guarded_edit(
            self.count_note,
            edit,
            lambda: self.show(state.scene.cameras),
            lambda: f"{state.scene.cameras.count} cameras",
        )

    def on_mount_height_change(self, client: viser.ClientHandle) -> None:
        h = float(self.mount.value)
        state = self._state
        guarded_edit(
            self.mount_note,
            lambda: state.edit(
                lambda sc: replace(sc, cameras=replace(sc.cameras, mount_height_m=h)),
                key="mount",
            ),
            lambda: self.show(state.scene.cameras),
            lambda: f"{state.scene.cameras.mount_height_m:g} m",
        )


class ToleranceControls:
    """The installation tolerance: how far off the plan cameras may end up (metres, degrees)."""

    def __init__(self, gui: viser.GuiApi, state: DesignState) -> None:
        self._state = state
        tolerance = state.scene.cameras.tolerance
        self.position = gui.add_slider(
            "Install tolerance (m)",
            *TOLERANCE_RANGE_M,
            step=0.01,
            initial_value=clamp(tolerance.position_m, *TOLERANCE_RANGE_M),
            hint="Cameras may end up this far from the plan: walks count from d0 + this on.",
        )
        self.position_note = ProblemNote(gui)
        self.angle = gui.add_slider(
            "Install tolerance (°)",
            *TOLERANCE_RANGE_DEG,
            step=0.5,
            initial_value=clamp(tolerance.angle_deg, *TOLERANCE_RANGE_DEG),
            hint="Yaw and pitch may each be this far off: walks keep a margin from the edges.",
        )
        self.angle_note = ProblemNote(gui)
        self.position.on_update(user_event(self.on_position_change))
        self.angle.on_update(user_event(self.on_angle_change))

    def show(self, tolerance: InstallTolerance) -> None:
        set_value(self.position, clamp(round(tolerance.position_m, 2), *TOLERANCE_RANGE_M))
        set_value(self.angle, clamp(round(tolerance.angle_deg, 1), *TOLERANCE_RANGE_DEG))

    # Only the moved slider's field changes: the other keeps the design's value, which a file may
    # give finer than its step.

    def on_position_change(self, client: viser.ClientHandle) -> None:
        current = self._state.scene.cameras.tolerance
        self._edit(self.position_note, replace(current, position_m=float(self.position.value)))

    def on_angle_change(self, client: viser.ClientHandle) -> None:
        current = self._state.scene.cameras.tolerance
        self._edit(self.angle_note, replace(current, angle_deg=float(self.angle.value)))

    def _edit(self, note: ProblemNote, wanted: InstallTolerance) -> None:
        # A margin wider than the lens is refused by the design's check (the reader's): the
        # design keeps its tolerance and the sliders show it again.
        state = self._state

        def kept() -> str:
            t = state.scene.cameras.tolerance
            return f"{t.position_m:g} m / {t.angle_deg:g}°"

        guarded_edit(
            note,
            lambda: state.edit(lambda sc: with_tolerance(sc, wanted), key="tolerance"),
            lambda: self.show(state.scene.cameras.tolerance),
            kept,
        )


class OptimizeControls:
    """The objective, "Live" (re-optimise on every edit) and the "Optimize" button."""

    def __init__(self, gui: viser.GuiApi, state: DesignState) -> None:
        self._state = state
        self.objective = gui.add_dropdown(
            "Objective", list(OBJECTIVES), initial_value=objective_label(state.scene.objective)
        )
        self.live = gui.add_checkbox("Live", state.live)
        self.run = gui.add_button("Optimize", icon=viser.Icon.PLAYER_PLAY)
        self.objective.on_update(user_event(self.on_objective_change))
        self.live.on_update(user_event(self.on_live_change))
        self.run.on_click(user_event(self.on_optimize_click))

    def show(self, objective: ObjectiveKind, *, live: bool) -> None:
        set_value(self.objective, objective_label(objective))
        set_value(self.live, live)

    def on_objective_change(self, client: viser.ClientHandle) -> None:
        kind = OBJECTIVES[self.objective.value]
        self._state.edit(lambda sc: replace(sc, objective=kind))

    def on_live_change(self, client: viser.ClientHandle) -> None:
        self._state.set_live(bool(self.live.value))

    def on_optimize_click(self, client: viser.ClientHandle) -> None:
        self._state.recompute()


class StatusLine:
    """The progress bar while the worker is busy, and the line under it.

    The line says, in this order of precedence: why the last recompute failed; that the kernels
    are compiling (until the first optimised result after a cold start); the global search's
    phase while it runs (a result's snapshot replaces it).
    """

    def __init__(
        self,
        gui: viser.GuiApi,
        *,
        cold_start: bool,
        note_for_design: Callable[[], str] | None = None,
    ) -> None:
        """`note_for_design()`: the compiling note the current design needs, asked as each
        computation starts ("" when none: the real engine's `kernels_note`; None for fakes)."""
        self._note_for_design = note_for_design
        first = (note_for_design() if note_for_design else "") or COMPILING_NOTE
        self._note = first if cold_start else ""
        self.busy = gui.add_progress_bar(100.0, animated=True, visible=False)
        self.text = gui.add_markdown(self._note)

    @property
    def _compiling(self) -> bool:
        return bool(self._note)

    def follow(self, snap: Snapshot) -> None:
        if snap.stage == "global":
            self._note = ""
        self.text.content = f"*{snap.error}*" if snap.error else self._note

    def show_busy(self, is_busy: bool) -> None:
        self.busy.visible = is_busy
        if is_busy and not self._note and self._note_for_design is not None:
            # E.g. the first planar design after set-up, which warmed the mounted kernels.
            self._note = self._note_for_design()
            if self._note:
                self.text.content = self._note

    def show_progress(self, phase: str) -> None:
        if not self._compiling:
            self.text.content = f"*Optimising: {phase}…*"


class SurfaceControls:
    """The "Show objective surface" checkbox and the heatmap's colour bar (0 to the peak)."""

    def __init__(self, gui: viser.GuiApi, view: SceneView) -> None:
        self._view = view
        self.show_surface = gui.add_checkbox("Show objective surface", True)
        self.legend = gui.add_html(legend_html())
        self.show_surface.on_update(self.on_show_surface_change)
        self.see_through = gui.add_checkbox(
            "See-through walls", True, hint="Draw walls and columns see-through, so that the "
            "walks and heatmap behind them show; off: solid."
        )  # fmt: skip
        self.see_through.on_update(self.on_see_through_change)

    def follow(self, snap: Snapshot) -> None:
        self.legend.content = legend_html(
            surface_peak(snap.surface), locked=len(snap.scene.cameras.fixed)
        )

    def on_see_through_change(self, _event: object) -> None:
        # The 3D view is shared by every browser, as the checkbox is.
        self._view.set_walls_see_through(bool(self.see_through.value))

    def on_show_surface_change(self, _event: object) -> None:
        # Not a `user_event`: the view follows the checkbox, whoever sets it.
        visible = bool(self.show_surface.value)
        self._view.set_surface_visible(visible)
        self.legend.visible = visible


class DesignPanel:
    """The "Design" folder: its control groups, following the state's snapshots."""

    def __init__(self, ctx: AppContext) -> None:
        gui, self._state = ctx.server.gui, ctx.state
        with gui.add_folder("Design"):
            self.lens = LensControls(gui, ctx.state)
            self.rules = CameraRuleControls(gui, ctx.state)
            self.tolerance = ToleranceControls(gui, ctx.state)
            self.optimize = OptimizeControls(gui, ctx.state)
            note_for = ctx.compile_note
            self.status = StatusLine(
                gui,
                cold_start=ctx.cold_start,
                note_for_design=None if note_for is None else lambda: note_for(ctx.state.scene),
            )
            self.surface = SurfaceControls(gui, ctx.view)
        self._synced_revision = ctx.state.loaded_revision
        ctx.on_snapshot(self.surface.follow)
        ctx.state.add_progress_listener(self.status.show_progress)
        ctx.on_snapshot(self.follow)
        ctx.on_busy(self.status.show_busy)

    def follow(self, snap: Snapshot) -> None:
        self.status.follow(snap)
        # viser already mirrors one browser's control changes to the others; the controls need
        # setting only when a file replaced the design. Setting them on every result would pull
        # a slider that is being dragged back to a value the worker has not caught up with.
        if self._state.loaded_revision == self._synced_revision:
            return
        self._synced_revision = self._state.loaded_revision
        scene = self._state.scene
        self.lens.show(scene.sensor)
        self.rules.show(scene.cameras)
        self.tolerance.show(scene.cameras.tolerance)
        self.optimize.show(scene.objective, live=self._state.live)

    def handles(self) -> dict[str, object]:
        """The controls by label (and the status line's two parts), for tests."""
        return {
            "Focal length (mm)": self.lens.focal,
            "Sensor": self.lens.sensor,
            "Sensor diagonal (mm)": self.lens.diagonal,
            "Aspect ratio": self.lens.aspect,
            "Resolution": self.lens.resolution,
            "Cameras": self.rules.count,
            "Mount height (m)": self.rules.mount,
            "Install tolerance (m)": self.tolerance.position,
            "Install tolerance (°)": self.tolerance.angle,
            "Objective": self.optimize.objective,
            "Live": self.optimize.live,
            "Optimize": self.optimize.run,
            "busy": self.status.busy,
            "status": self.status.text,
            "Show objective surface": self.surface.show_surface,
            "See-through walls": self.surface.see_through,
        }


def design_panel(ctx: AppContext) -> None:
    """Lens, sensor, camera count and rules, objective, and when to optimise."""
    ctx.handles.update(DesignPanel(ctx).handles())


def objective_label(kind: ObjectiveKind) -> str:
    return "paper sum" if kind == "sum" else "best camera"


__all__ = ["COMPILING_NOTE", "DesignPanel", "design_panel"]
