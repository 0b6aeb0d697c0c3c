"""The app's state and worker without a browser: latest wins, no backlog, consistent snapshots."""

from __future__ import annotations

import threading
import time
from dataclasses import replace

import pytest

from vantage.app.state import DesignState, Engine, Snapshot
from vantage.app.worker import LatestWinsWorker
from vantage.core.io import VantageInputError
from vantage.core.model.placements import CameraReport, Placements
from vantage.core.model.scene import CameraPose, CameraRules, Scene, Sensor, Walk


def _scene(focal: float = 4.0, count: int = 2) -> Scene:
    return Scene(
        sensor=Sensor(focal_length_mm=focal),
        walks=(Walk("w1", (0.0, 0.0), (5.0, 0.0)), Walk("w2", (0.0, 4.0), (5.0, 4.0))),
        cameras=CameraRules(count=count),
    )


class FakeEngine:
    """Optimizer whose result encodes its input (focal length) and which takes real time."""

    def __init__(self, quick_s: float = 0.01, global_s: float = 0.05):
        self.quick_s, self.global_s = quick_s, global_s
        self.calls: list[tuple[str, float]] = []
        self.cancelled = 0
        self.lock = threading.Lock()

    def _placements(self, scene: Scene, stage: str) -> Placements:
        fixed = tuple(scene.cameras.fixed)
        taken = {p.id for p in fixed}
        ids = [f"cam{k}" for k in range(1, 20) if f"cam{k}" not in taken]
        free = [
            CameraPose(ids[i], (float(i), scene.sensor.focal_length_mm, 2.7), 0.0)
            for i in range(max(0, scene.cameras.count - len(fixed)))
        ]
        poses = (*fixed, *free)
        reports = tuple(CameraReport(p, scene.sensor, 60.0, 40.0, 0.1, ()) for p in poses)
        value = scene.sensor.focal_length_mm / 100.0
        return Placements(scene.name, stage, value, value, reports, ())

    def optimize(
        self, scene, *, quick=False, should_cancel=None, initial=None, seed=0, progress=None
    ):
        stage = "quick" if quick else "global"
        with self.lock:
            self.calls.append((stage, scene.sensor.focal_length_mm))
        if progress is not None:
            progress(f"working on f={scene.sensor.focal_length_mm:g}")
        end = time.perf_counter() + (self.quick_s if quick else self.global_s)
        while time.perf_counter() < end:
            if should_cancel is not None and should_cancel():
                with self.lock:
                    self.cancelled += 1
                raise RuntimeError("cancelled")
            time.sleep(0.001)
        return self._placements(scene, stage)

    def evaluate(self, scene, poses):
        reports = tuple(CameraReport(p, scene.sensor, 60.0, 40.0, 0.1, ()) for p in poses)
        return Placements(scene.name, "eval", 0.0, 0.0, reports, ())

    def engine(self) -> Engine:
        return Engine(optimize=self.optimize, evaluate=self.evaluate, surface=None)


@pytest.fixture
def fake():
    return FakeEngine()


@pytest.fixture
def state(fake):
    s = DesignState(_scene(), engine=fake.engine())
    seen: list[Snapshot] = []
    s.add_listener(seen.append)
    s.seen = seen  # type: ignore[attr-defined]
    yield s
    s.close()


def _set_focal(state: DesignState, f: float) -> None:
    state.edit(lambda sc: replace(sc, sensor=replace(sc.sensor, focal_length_mm=f)))


def test_worker_runs_only_the_newest_pending_job():
    worker = LatestWinsWorker()
    gate = threading.Event()
    ran: list[int] = []
    worker.submit(lambda stale: (gate.wait(5), ran.append(0)))
    time.sleep(0.05)  # the first job is now running and blocked
    for i in range(1, 20):
        worker.submit(lambda stale, i=i: ran.append(i))
    gate.set()
    assert worker.wait_idle(5)
    assert ran == [0, 19]
    assert worker.superseded == 18
    worker.stop()


def test_running_job_sees_itself_stale_once_superseded():
    worker = LatestWinsWorker()
    started, flags = threading.Event(), []

    def slow(is_stale):
        started.set()
        deadline = time.time() + 5
        while not is_stale() and time.time() < deadline:
            time.sleep(0.001)
        flags.append(is_stale())

    worker.submit(slow)
    started.wait(5)
    worker.submit(lambda is_stale: flags.append(is_stale()))
    assert worker.wait_idle(5)
    assert flags == [True, False]
    worker.stop()


def test_busy_indicator_turns_on_and_off_once_per_burst():
    events: list[bool] = []
    worker = LatestWinsWorker(on_busy=events.append)
    for _ in range(5):
        worker.submit(lambda stale: time.sleep(0.01))
    assert worker.wait_idle(5)
    assert events[0] is True and events[-1] is False
    assert events.count(True) == events.count(False)
    worker.stop()


def test_a_failing_job_does_not_kill_the_worker():
    worker = LatestWinsWorker()
    worker.submit(lambda stale: 1 / 0)
    assert worker.wait_idle(5)
    out = []
    worker.submit(lambda stale: out.append(1))
    assert worker.wait_idle(5)
    assert out == [1]
    worker.stop()


def test_edit_gives_quick_then_global_result(state, fake):
    state.recompute()
    assert state.wait_idle(5)
    state.seen.clear()
    _set_focal(state, 6.0)
    assert state.wait_idle(5)
    stages = [s.stage for s in state.seen]
    assert stages == ["quick", "global"]
    assert state.seen[-1].placements.cameras[0].pose.position[1] == 6.0


def test_continuous_slider_drag_ends_on_the_final_value_without_backlog(state, fake):
    """A 20 Hz drag for 1.5 s: the last result shown is the last value, and little work queued."""
    state.recompute()
    assert state.wait_idle(5)
    values = [2.0 + 0.1 * i for i in range(30)]
    for f in values:
        _set_focal(state, f)
        time.sleep(0.05)  # the browser sends at most one update per 50 ms
    t0 = time.perf_counter()
    assert state.wait_idle(5)
    drain = time.perf_counter() - t0
    final = state.shown()
    assert final.stage == "global"
    assert final.scene.sensor.focal_length_mm == values[-1]
    assert final.placements.cameras[0].pose.position[1] == values[-1]
    # No backlog: once the edits stop, at most one quick and one global run remain.
    assert drain < fake.quick_s + fake.global_s + 0.5
    # Results are never older than what was already shown.
    gens = [s.generation for s in state.seen]
    assert gens == sorted(gens)


def test_stale_results_are_never_published(state, fake):
    fake.global_s = 0.2
    state.recompute()
    time.sleep(0.02)
    _set_focal(state, 9.0)
    assert state.wait_idle(5)
    # Every snapshot shown after the second edit answers it.
    focal_shown = [
        s.placements.cameras[0].pose.position[1] for s in state.seen if s.stage == "global"
    ]
    assert focal_shown == [9.0]
    assert fake.cancelled >= 1


def test_live_off_rescores_and_optimize_button_runs(state, fake):
    state.recompute()
    assert state.wait_idle(5)
    state.set_live(False)
    fake.calls.clear()
    state.seen.clear()
    _set_focal(state, 8.0)
    assert state.wait_idle(5)
    assert fake.calls == []
    assert [s.stage for s in state.seen] == ["evaluate"]
    state.recompute()
    assert state.wait_idle(5)
    assert state.shown().stage == "global"


def test_walk_edits(state):
    wid = state.add_walk((1.0, 1.0), (4.0, 2.0))
    assert wid == "w3"
    assert state.selected_walk == "w3"
    state.set_walk_weight("w3", 2.5)
    assert next(w for w in state.scene.walks if w.id == "w3").weight == 2.5
    # Refused as the file reader refuses it (one validation path), not silently clamped.
    with pytest.raises(VantageInputError, match="weight: must be a number from 0 to 1000"):
        state.set_walk_weight("w3", -1)
    assert next(w for w in state.scene.walks if w.id == "w3").weight == 2.5
    state.delete_walk("w3")
    assert [w.id for w in state.scene.walks] == ["w1", "w2"]
    assert state.selected_walk is None
    state.clear_walks()
    assert state.scene.walks == ()
    assert state.wait_idle(5)


def test_lock_and_drag_make_fixed_cameras(state):
    state.recompute()
    assert state.wait_idle(5)
    state.set_camera_locked("cam1", True)
    assert [p.id for p in state.scene.cameras.fixed] == ["cam1"]
    assert state.wait_idle(5)
    state.drag_camera("cam2", (3.0, 3.0, 2.5), 45.0, -20.0)
    assert state.shown().stage == "drag"
    assert next(p for p in state.poses if p.id == "cam2").yaw_deg == 45.0
    state.end_drag("cam2")
    assert state.wait_idle(5)
    fixed = {p.id: p for p in state.scene.cameras.fixed}
    assert set(fixed) == {"cam1", "cam2"}
    assert fixed["cam2"].position == (3.0, 3.0, 2.5)
    # The optimizer keeps both where they are.
    assert next(p for p in state.poses if p.id == "cam2").position == (3.0, 3.0, 2.5)
    state.set_camera_locked("cam1", False)
    assert [p.id for p in state.scene.cameras.fixed] == ["cam2"]


def test_autosave_and_replace_scene(tmp_path, fake):
    save = tmp_path / "project.json"
    s = DesignState(_scene(), engine=fake.engine(), save_path=save)
    try:
        _set_focal(s, 7.5)
        assert s.wait_idle(5)
        from vantage.core.io import load_scene

        assert load_scene(save).sensor.focal_length_mm == 7.5
        rev = s.loaded_revision
        s.replace_scene(_scene(focal=3.3, count=1))
        assert s.wait_idle(5)
        assert s.loaded_revision == rev + 1
        assert load_scene(save).sensor.focal_length_mm == 3.3
        assert len(s.shown().placements.cameras) == 1
    finally:
        s.close()


def test_optimizer_failure_is_reported_not_raised(fake):
    def broken(*args, **kwargs):
        raise ValueError("no room for a camera")

    engine = fake.engine()
    engine.optimize = broken
    s = DesignState(_scene(), engine=engine)
    try:
        s.recompute()
        assert s.wait_idle(5)
        assert "no room for a camera" in s.shown().error
    finally:
        s.close()


def test_a_tolerance_a_fixed_cameras_lens_cannot_hold_is_reported_not_raised(fake):
    """A scene whose fixed camera has a lens too narrow for its installation tolerance still
    opens: its poses are scored without the tolerance, and the page says why."""
    from vantage.core.model.scene import InstallTolerance
    from vantage.core.objective.evaluate import evaluate

    narrow = CameraPose("old", (1.0, 8.0, 2.7), -90.0, -10.0, sensor=Sensor(focal_length_mm=50))
    base = _scene(count=2)
    scene = replace(
        base,
        cameras=replace(base.cameras, fixed=(narrow,), tolerance=InstallTolerance(0.0, 6.0)),
    )
    engine = Engine(optimize=fake.optimize, evaluate=evaluate, surface=None)
    state = DesignState(scene, engine=engine, live=False)
    try:
        assert state.placements.cameras[0].pose.id == "old"
        state.drag_camera("old", (2.0, 8.0, 2.7), -90.0, -10.0)  # re-scored the same way
        shown = state.shown()
        assert shown is not None and shown.error is not None
        assert shown.error.startswith("Installation tolerance not applied")
        assert "wider lens" in shown.error
    finally:
        state.close()


def test_the_global_runs_phases_reach_progress_listeners(state):
    heard: list[str] = []
    state.add_progress_listener(heard.append)
    _set_focal(state, 6.0)
    assert state.wait_idle(10)
    assert heard == ["working on f=6"]
