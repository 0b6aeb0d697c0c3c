"""The one design every browser edits: a Scene, the camera poses shown, and what they score.

State lives here and only here. GUI callbacks (any client, any thread) call the edit methods, which
change the Scene under a lock, autosave it, and hand recomputation to the latest-wins worker.
Results come back as `Snapshot`s pushed to listeners (the renderer and panels), in order, never
older than what is already shown. Nothing in this module knows about viser, so tests and the
benchmark drive it directly.

Three promises the page relies on (issue 14):

- **Nothing the file reader would refuse enters the design.** Every edit is checked with
  `vantage.core.io.check_scene` (the reader's own checks, its message) before the scene, the
  optimizer or the autosave sees it, so a saved project always opens again.
- **Edits can be undone.** A bounded history of designs (`HISTORY_DEPTH`); a run of edits of
  one control (a slider drag) is one step.
- **Cameras keep their names and the result never gets worse for the same design.** A new
  result's cameras take the names of the nearest cameras shown (`keep_camera_ids`), and the
  global search's answer is kept only if it is at least as good as the best already shown for
  that design.
"""

from __future__ import annotations

import logging
import threading
import time
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Literal

from threadpoolctl import threadpool_limits

from vantage.app.worker import LatestWinsWorker
from vantage.core.io import check_scene
from vantage.core.model.camera_identity import keep_camera_ids
from vantage.core.model.margins import with_tolerance
from vantage.core.model.placements import Placements
from vantage.core.model.scene import CameraPose, Scene, Walk

log = logging.getLogger(__name__)

# "waiting": the design before its first result (floor, walls, walks and fixed cameras only).
Stage = Literal["waiting", "evaluate", "quick", "global", "drag"]

SURFACE_RESOLUTION = 64  # cells on the floor's long side with the global result
QUICK_SURFACE_RESOLUTION = 24  # with the quick first result: ~20 ms on the demo
HISTORY_DEPTH = 100  # designs kept for undo (a design is kilobytes)
# Consecutive edits of one control within this many seconds are one undo step (a slider drag
# sends an edit per tick); the step boundary is the only thing that depends on time.
COALESCE_S = 2.0


@dataclass(frozen=True)
class Snapshot:
    """Everything a view needs to draw the design at one moment."""

    scene: Scene
    placements: Placements
    surface: Any | None  # vantage.core.objective.surface.Surface
    stage: Stage
    generation: int
    selected_walk: str | None
    error: str | None = None  # why the last recompute failed, shown to users
    requested_at: float = 0.0  # perf_counter() of the edit this answers (latency measurement)


Listener = Callable[[Snapshot], None]
HistoryStep = tuple[Scene, tuple[CameraPose, ...]]  # a design, and its cameras as last shown


@dataclass
class Engine:
    """The core functions the state calls; tests substitute fakes."""

    optimize: Callable[..., Placements]
    evaluate: Callable[[Scene, Sequence[CameraPose]], Placements]
    surface: Callable[..., Any] | None
    # Adds the installation tolerance's report to a global result (None: no report).
    report: Callable[[Scene, Placements], Placements] | None = None

    @classmethod
    def default(cls) -> Engine:
        from vantage.core.objective.evaluate import evaluate
        from vantage.core.objective.simulated_installs import with_tolerance_report
        from vantage.core.objective.surface import objective_surface
        from vantage.core.optimize.placement import optimize

        return cls(
            optimize=optimize,
            evaluate=evaluate,
            surface=objective_surface,
            report=with_tolerance_report,
        )


class DesignState:
    """The shared design and its recompute loop.

    Args:
        scene: the design to start from.
        save_path: where every change is autosaved atomically (None: no autosave).
        live: re-optimise on every edit (the page's "Live" checkbox).
        engine: optimize/evaluate/surface functions (default: vantage.core's).
        surface_resolution: cells on the long side of the objective surface.
    """

    def __init__(
        self,
        scene: Scene,
        *,
        save_path: Path | None = None,
        live: bool = True,
        engine: Engine | None = None,
        surface_resolution: int = SURFACE_RESOLUTION,
    ):
        self._lock = threading.RLock()
        self._publish_lock = threading.Lock()
        self._engine = engine or Engine.default()
        self._scene = scene
        self._save_path = save_path
        self._save_problem: str | None = None  # why the last autosave failed (None: it worked)
        self._save_listeners: list[Callable[[str | None], None]] = []
        self._live = live
        self._surface_resolution = surface_resolution
        self._quick_surface_resolution = min(QUICK_SURFACE_RESOLUTION, surface_resolution)
        self._surface_cache: tuple[Any, Any, bool] | None = None  # (key, surface, coarse)
        self._poses: tuple[CameraPose, ...] = tuple(scene.cameras.fixed)
        self._error: str | None = None
        self._placements = self._score(scene, self._poses)
        self._selected_walk: str | None = None
        self._listeners: list[Listener] = []
        self._busy_listeners: list[Callable[[bool], None]] = []
        self._progress_listeners: list[Callable[[str], None]] = []
        self._shown: Snapshot | None = None
        self._loaded_revision = 0  # bumped when a whole scene is swapped in (upload, undo)
        # Each step: a design and the camera poses (with their names) last shown for it, so that
        # going back to a design gives its cameras their names again. Matched only against the
        # poses shown just before, an Undo past a 5-camera step swapped cam2 and cam3 of the
        # design it came back to (a review), and the robot was sent to the other camera.
        self._undo: deque[HistoryStep] = deque(maxlen=HISTORY_DEPTH)
        self._redo: list[HistoryStep] = []
        self._last_edit: tuple[str, float] | None = None  # (key, time) of the last edit
        self._history_listeners: list[Callable[[bool, bool], None]] = []
        # The best result shown for the current design (the global search must not end below).
        self._best: tuple[Scene, Placements] | None = None
        self._worker = LatestWinsWorker(on_busy=self._notify_busy)

    # --- reading -------------------------------------------------------------------------------

    @property
    def scene(self) -> Scene:
        with self._lock:
            return self._scene

    @property
    def placements(self) -> Placements:
        with self._lock:
            return self._placements

    @property
    def poses(self) -> tuple[CameraPose, ...]:
        with self._lock:
            return self._poses

    @property
    def selected_walk(self) -> str | None:
        with self._lock:
            return self._selected_walk

    @property
    def generation(self) -> int:
        """The newest edit's job number: the snapshots that answer it carry it."""
        return self._worker.generation

    @property
    def loaded_revision(self) -> int:
        """Changes when a whole new scene is loaded: controls must then follow the file."""
        with self._lock:
            return self._loaded_revision

    @property
    def live(self) -> bool:
        with self._lock:
            return self._live

    @property
    def busy(self) -> bool:
        return self._worker.busy

    @property
    def worker(self) -> LatestWinsWorker:
        return self._worker

    def shown(self) -> Snapshot | None:
        """The last snapshot pushed to listeners (what a late-joining browser must see)."""
        with self._publish_lock:
            return self._shown

    def add_listener(self, listener: Listener) -> None:
        self._listeners.append(listener)

    def add_busy_listener(self, listener: Callable[[bool], None]) -> None:
        self._busy_listeners.append(listener)

    def add_save_listener(self, listener: Callable[[str | None], None]) -> None:
        """`listener(problem)` hears when autosaving starts failing (why) or works again
        (None): a failed autosave must reach the user, not only the server's log."""
        self._save_listeners.append(listener)

    @property
    def save_problem(self) -> str | None:
        """Why the last autosave failed (None: it worked, or there is no autosave)."""
        return self._save_problem

    def add_history_listener(self, listener: Callable[[bool, bool], None]) -> None:
        """`listener(can_undo, can_redo)` hears every change of the undo history."""
        self._history_listeners.append(listener)

    @property
    def can_undo(self) -> bool:
        with self._lock:
            return bool(self._undo)

    @property
    def can_redo(self) -> bool:
        with self._lock:
            return bool(self._redo)

    def add_progress_listener(self, listener: Callable[[str], None]) -> None:
        """`listener(text)` hears the global optimisation's phases (a big floor takes seconds)."""
        self._progress_listeners.append(listener)

    def wait_idle(self, timeout: float | None = None) -> bool:
        return self._worker.wait_idle(timeout)

    def close(self) -> None:
        self._worker.stop()

    # --- editing -------------------------------------------------------------------------------

    def edit(self, change: Callable[[Scene], Scene], *, key: str | None = None) -> bool:
        """Apply `change` to the scene; re-run when Live, else re-score the current poses.

        Args:
            change: the edit, old scene -> new scene.
            key: which control made it; consecutive edits with one key (a slider being
                dragged) are one undo step. None: always a step of its own.

        Returns:
            Whether the scene changed.

        Raises:
            VantageInputError: the edited design is one the file reader refuses (the reader's
                message, naming the field); nothing changed.
        """
        requested = time.perf_counter()
        with self._lock:
            old = self._scene
            new = change(old)
            if new == old:
                return False
            check_scene(new)
            self._remember(old, key)
            self._scene = new
            self._save(new)
            if self._selected_walk not in {w.id for w in new.walks}:
                self._selected_walk = None
            full = self._live
        self._notify_history()
        self._submit(full=full, requested=requested)
        return True

    def replace_scene(self, scene: Scene) -> None:
        """Swap in a whole new design (an uploaded file): poses start over, always optimised.
        The design it replaces can be had back with `undo`."""
        requested = time.perf_counter()
        with self._lock:
            if scene != self._scene:
                self._remember(self._scene, None)
            self._scene = scene
            self._poses = tuple(scene.cameras.fixed)
            self._selected_walk = None
            self._loaded_revision += 1
            self._save(scene)
        self._notify_history()
        self._submit(full=True, requested=requested, fresh=True)

    def undo(self) -> bool:
        """Go back to the design before the last edit (step); False when there is none."""
        return self._step_history(self._undo, self._redo)

    def redo(self) -> bool:
        """Re-apply the last undone edit; False when there is none."""
        return self._step_history(self._redo, self._undo)

    def _step_history(self, source, target) -> bool:
        requested = time.perf_counter()
        with self._lock:
            if not source:
                return False
            target.append((self._scene, self._poses))
            self._scene, poses = source.pop()
            # The names of the poses last shown for this design; a pose of a camera the design
            # no longer has (fixed ones differ) is left to the matching.
            self._poses = poses
            self._last_edit = None  # the next edit starts a step of its own
            if self._selected_walk not in {w.id for w in self._scene.walks}:
                self._selected_walk = None
            self._loaded_revision += 1  # the controls follow the design, as after an upload
            self._save(self._scene)
            full = self._live
        self._notify_history()
        self._submit(full=full, requested=requested)
        return True

    def _remember(self, scene: Scene, key: str | None) -> None:
        """Record `scene` as an undo step before an edit replaces it (lock held)."""
        now = time.monotonic()
        last = self._last_edit
        coalesce = (
            key is not None
            and last is not None
            and last[0] == key
            and now - last[1] < COALESCE_S
            and self._undo
        )
        if not coalesce:
            self._undo.append((scene, self._poses))
        self._redo.clear()
        self._last_edit = (key, now) if key is not None else None

    def _notify_history(self) -> None:
        with self._lock:
            can = (bool(self._undo), bool(self._redo))
        for listener in list(self._history_listeners):
            try:
                listener(*can)
            except Exception:
                log.exception("history update failed")

    def set_live(self, live: bool) -> None:
        with self._lock:
            changed = live != self._live
            self._live = live
        if changed and live:
            self.recompute()

    def recompute(self) -> int:
        """Run the optimizer now (the "Optimize" button); returns the job's generation."""
        return self._submit(full=True, requested=time.perf_counter())

    # walks

    def add_walk(self, start: Sequence[float], end: Sequence[float], *, weight: float = 1.0) -> str:
        with self._lock:
            ids = {w.id for w in self._scene.walks}
            n = len(ids) + 1
            while f"w{n}" in ids:
                n += 1
            walk = Walk(id=f"w{n}", start=_pt(start), end=_pt(end), weight=float(weight))
            self.edit(lambda s: replace(s, walks=(*s.walks, walk)))
            self._selected_walk = walk.id
            return walk.id

    def delete_walk(self, walk_id: str) -> None:
        self.edit(lambda s: replace(s, walks=tuple(w for w in s.walks if w.id != walk_id)))

    def clear_walks(self) -> None:
        self.edit(lambda s: replace(s, walks=()))

    def set_walk_weight(self, walk_id: str, weight: float) -> None:
        """Set one walk's weight; a weight the file reader refuses (below 0, above the limit)
        raises `VantageInputError` and changes nothing."""
        weight = float(weight)
        self.edit(
            lambda s: replace(
                s, walks=tuple(replace(w, weight=weight) if w.id == walk_id else w for w in s.walks)
            ),
            key=f"weight {walk_id}",
        )

    def select_walk(self, walk_id: str | None) -> None:
        with self._lock:
            if walk_id is not None and walk_id not in {w.id for w in self._scene.walks}:
                walk_id = None
            if walk_id == self._selected_walk:
                return
            self._selected_walk = walk_id
        self._republish()

    # cameras

    def is_locked(self, camera_id: str) -> bool:
        with self._lock:
            return any(p.id == camera_id for p in self._scene.cameras.fixed)

    def set_camera_locked(self, camera_id: str, locked: bool) -> None:
        """Locked cameras become `cameras.fixed` poses: kept as they are while others move."""
        with self._lock:
            pose = next((p for p in self._poses if p.id == camera_id), None)
            if pose is None or locked == self.is_locked(camera_id):
                return
        if locked:
            self.edit(lambda s: _with_fixed(s, pose))
        else:
            self.edit(lambda s: _without_fixed(s, camera_id))

    def drag_camera(
        self, camera_id: str, position: Sequence[float], yaw_deg: float, pitch_deg: float
    ) -> None:
        """Move one camera by hand and re-score at once (exact figures while dragging)."""
        requested = time.perf_counter()
        pose = None
        with self._lock:
            poses = list(self._poses)
            for i, p in enumerate(poses):
                if p.id == camera_id:
                    pose = replace(
                        p,
                        position=_pt3(position),
                        yaw_deg=float(yaw_deg),
                        pitch_deg=max(-90.0, min(90.0, float(pitch_deg))),
                    )
                    poses[i] = pose
            if pose is None:
                return
            scene = self._scene
        placements = self._score(scene, poses)
        with self._publish_lock:
            # A newer generation makes any running optimisation stale, so it cannot snap the
            # camera back from under the pointer.
            generation = self._worker.submit(lambda is_stale: None)
            with self._lock:
                self._poses = tuple(poses)
                self._placements = placements
                snap = self._snapshot_locked("drag", generation, requested)
            self._push(snap)

    def place_camera(
        self,
        camera_id: str,
        *,
        position: Sequence[float] | None = None,
        yaw_deg: float | None = None,
        pitch_deg: float | None = None,
    ) -> bool:
        """Put one camera where the user says (a floor click, typed angles) and lock it there;
        the others re-optimise around it. Unspecified fields keep the camera's current ones.

        Returns:
            False when there is no such camera.

        Raises:
            VantageInputError: a pose the file reader refuses (e.g. a pitch beyond 90°).
        """
        with self._lock:
            pose = next((p for p in self._poses if p.id == camera_id), None)
        if pose is None:
            return False
        x, y, z = pose.position
        if position is not None:
            x, y = float(position[0]), float(position[1])
            z = float(position[2]) if len(position) > 2 else z
        placed = replace(
            pose,
            position=(x, y, z),
            yaw_deg=pose.yaw_deg if yaw_deg is None else float(yaw_deg),
            pitch_deg=pose.pitch_deg if pitch_deg is None else float(pitch_deg),
        )
        check_scene(_with_fixed(self.scene, placed))  # refused before anything is shown
        # Shown at once, exactly scored, before the others' re-optimisation comes back.
        self.drag_camera(camera_id, placed.position, placed.yaw_deg, placed.pitch_deg)
        self.edit(lambda s: _with_fixed(s, placed), key=f"place {camera_id}")
        return True

    def end_drag(self, camera_id: str) -> None:
        """A camera placed by hand stays put: it is locked, and the others re-optimise around it."""
        with self._lock:
            pose = next((p for p in self._poses if p.id == camera_id), None)
        if pose is not None:
            self.edit(lambda s: _with_fixed(s, pose))

    # --- recomputing ---------------------------------------------------------------------------

    def _score(self, scene: Scene, poses: Sequence[CameraPose]) -> Placements:
        """`evaluate`, falling back to the nominal model (and saying why) when the scene's
        installation tolerance cannot be applied, e.g. to a camera's own narrow lens."""
        try:
            return self._engine.evaluate(scene, poses)
        except ValueError as exc:
            if not scene.cameras.tolerance.active:
                raise
            self._error = f"Installation tolerance not applied: {exc}"
            return self._engine.evaluate(with_tolerance(scene), poses)

    def _submit(self, *, full: bool, requested: float, fresh: bool = False) -> int:
        with self._lock:
            scene = self._scene
            fixed_ids = {p.id for p in scene.cameras.fixed}
            movable = tuple(p for p in self._poses if p.id not in fixed_ids)
            initial = () if fresh else (*scene.cameras.fixed, *movable)

        def job(is_stale: Callable[[], bool]) -> None:
            self._run(scene, initial, full, requested, is_stale)

        return self._worker.submit(job)

    def _run(
        self,
        scene: Scene,
        initial: tuple[CameraPose, ...],
        full: bool,
        requested: float,
        is_stale: Callable[[], bool],
    ) -> None:
        engine = self._engine
        try:
            # After SciPy's SLSQP idle OpenBLAS threads spin and halve numba's speed (DESIGN 8).
            with threadpool_limits(limits=1, user_api="blas"):
                if not full:
                    kept = tuple(initial)[: max(scene.cameras.count, len(scene.cameras.fixed))]
                    placements = engine.evaluate(scene, kept)
                    surface = self._surface(scene, coarse=True)
                    self._accept(scene, placements, surface, "evaluate", requested, is_stale)
                    return
                if initial and scene.walks:
                    # Two stages: a local refinement from the poses on screen and a coarse
                    # surface come back within ~0.1 s; the global optimum and the fine surface
                    # follow. A newer edit cancels whichever stage is running.
                    quick = engine.optimize(
                        scene, initial=initial, quick=True, seed=0, should_cancel=is_stale
                    )
                    if is_stale():
                        return
                    surface = self._surface(scene, coarse=True)
                    self._accept(scene, quick, surface, "quick", requested, is_stale)
                    if is_stale():
                        return
                best = engine.optimize(
                    scene, seed=0, should_cancel=is_stale, progress=self._progress(is_stale)
                )
                if is_stale():
                    return
                best = self._no_worse(scene, best)
                if engine.report is not None:
                    best = engine.report(scene, best)
                surface = self._surface(scene, coarse=False)
                self._accept(scene, best, surface, "global", requested, is_stale)
        except Exception as exc:  # bad input must not take the server down; say what happened
            if is_stale():
                return  # cancelled (core raises Cancelled) or overtaken: nothing to report
            log.exception("recompute failed")
            with self._lock:
                self._error = f"Could not optimise: {exc}"
            self._republish()

    def _surface(self, scene: Scene, *, coarse: bool) -> Any | None:
        """The objective surface, reused while nothing it depends on has changed.

        `coarse` asks for the quick stage's grid; a cached fine one is better and is returned.
        """
        if self._engine.surface is None:
            return None
        key = replace(scene, name="", cameras=replace(scene.cameras, count=0), objective="best")
        cached = self._surface_cache
        if cached is not None and cached[0] == key and (coarse or not cached[2]):
            return cached[1]
        resolution = self._quick_surface_resolution if coarse else self._surface_resolution
        surface = self._engine.surface(scene, resolution=resolution, fixed=scene.cameras.fixed)
        self._surface_cache = (key, surface, coarse)
        return surface

    def _accept(
        self,
        scene: Scene,
        placements: Placements,
        surface: Any | None,
        stage: Stage,
        requested: float,
        is_stale: Callable[[], bool],
    ) -> None:
        with self._publish_lock:
            if is_stale():
                return  # a newer edit is already on its way; never show an older answer
            with self._lock:
                fixed_ids = {p.id for p in scene.cameras.fixed}
                placements = keep_camera_ids(self._poses, placements, fixed_ids=fixed_ids)
                self._placements = placements
                self._poses = placements.poses
                self._error = None
                best = self._best
                if (
                    best is None
                    or best[0] != scene
                    or (placements.objective_value > best[1].objective_value)
                ):
                    self._best = (scene, placements)
                snap = self._snapshot_locked(stage, self._worker.generation, requested, surface)
            self._push(snap)

    def _no_worse(self, scene: Scene, result: Placements) -> Placements:
        """The global search's `result`, or the best result already shown for this very design
        when that scores more (a search from scratch can end in a worse basin than the quick
        refinement of the cameras on screen: 22.620 after a quick 23.115, issue 14)."""
        with self._lock:
            best = self._best
        if best is None or best[0] != scene:
            return result
        shown = best[1]
        if shown.objective_value > result.objective_value and len(shown.cameras) == len(
            result.cameras
        ):
            log.info(
                "global search ended at %.6g below the %.6g shown; keeping the shown poses",
                result.objective_value,
                shown.objective_value,
            )
            # Re-scored as a fresh result: the quick stage's report has no tolerance block.
            return self._engine.evaluate(scene, shown.poses)
        return result

    def show_design(self) -> None:
        """Push the design as it stands before its first result, if nothing is shown yet.

        Why: with no cameras on screen the first result is a global search, seconds on a warm
        server and minutes while the kernels compile; until then a page showed an empty 3D view.
        The floor, walls, walks and fixed cameras need no optimizer.
        """
        with self._publish_lock:
            if self._shown is not None:
                return
            with self._lock:
                now = time.perf_counter()
                snap = self._snapshot_locked("waiting", self._worker.generation, now)
            self._push(snap)

    def _republish(self) -> None:
        """Push the current state again (selection or error changed, nothing to recompute)."""
        with self._publish_lock:
            with self._lock:
                prev = self._shown
                snap = self._snapshot_locked(
                    prev.stage if prev else "evaluate",
                    self._worker.generation,
                    time.perf_counter(),
                    prev.surface if prev else None,
                )
            self._push(snap)

    def _snapshot_locked(
        self, stage: Stage, generation: int, requested: float, surface: Any | None = None
    ) -> Snapshot:
        if surface is None and self._shown is not None:
            surface = self._shown.surface
        return Snapshot(
            scene=self._scene,
            placements=self._placements,
            surface=surface,
            stage=stage,
            generation=generation,
            selected_walk=self._selected_walk,
            error=self._error,
            requested_at=requested,
        )

    def _push(self, snap: Snapshot) -> None:
        # Called with the publish lock held: listeners see snapshots one at a time, in order.
        self._shown = snap
        for listener in list(self._listeners):
            try:
                listener(snap)
            except Exception:
                log.exception("view update failed")

    def _progress(self, is_stale: Callable[[], bool]) -> Callable[[str], None]:
        def tell(text: str) -> None:
            if is_stale():
                return  # a newer edit's run speaks now
            for listener in list(self._progress_listeners):
                try:
                    listener(text)
                except Exception:
                    log.exception("progress update failed")

        return tell

    def _notify_busy(self, busy: bool) -> None:
        for listener in list(self._busy_listeners):
            listener(busy)

    def _save(self, scene: Scene) -> None:
        if self._save_path is None:
            return
        from vantage.core.io import save_scene

        problem: str | None = None
        try:
            save_scene(scene, self._save_path)
        except Exception as exc:  # a full disk must not stop the design session
            log.warning("autosave to %s failed: %s", self._save_path, exc)
            problem = f"autosave to {self._save_path} failed: {exc}"
        if problem != self._save_problem:
            self._save_problem = problem
            for listener in list(self._save_listeners):
                try:
                    listener(problem)
                except Exception:
                    log.exception("autosave listener failed")


def _with_fixed(scene: Scene, pose: CameraPose) -> Scene:
    fixed = tuple(p for p in scene.cameras.fixed if p.id != pose.id) + (pose,)
    return replace(scene, cameras=replace(scene.cameras, fixed=fixed))


def _without_fixed(scene: Scene, camera_id: str) -> Scene:
    fixed = tuple(p for p in scene.cameras.fixed if p.id != camera_id)
    return replace(scene, cameras=replace(scene.cameras, fixed=fixed))


def _pt(p: Sequence[float]) -> tuple[float, float]:
    return (float(p[0]), float(p[1]))


def _pt3(p: Sequence[float]) -> tuple[float, float, float]:
    return (float(p[0]), float(p[1]), float(p[2]))


__all__ = ["DesignState", "Engine", "Snapshot"]
