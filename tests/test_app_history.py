"""The design state's promises of issue 14, without a browser: every edit checked by the file
reader's rules, undo and redo, camera names kept across results, and a global result that never
ends below what was already shown for the same design."""

from __future__ import annotations

import json
from dataclasses import replace

import pytest
from test_app_state import FakeEngine, _scene

from vantage.app.state import DesignState, Engine
from vantage.core.io import VantageInputError, check_scene, load_scene
from vantage.core.model.placements import CameraReport, Placements
from vantage.core.model.scene import CameraPose


@pytest.fixture
def fake():
    return FakeEngine(quick_s=0.0, global_s=0.0)


def _focal(f: float):
    return lambda sc: replace(sc, sensor=replace(sc.sensor, focal_length_mm=f))


def test_a_value_the_reader_refuses_never_reaches_design_optimizer_or_autosave(tmp_path, fake):
    save = tmp_path / "project.json"
    state = DesignState(_scene(), engine=fake.engine(), save_path=save)
    try:
        state.edit(_focal(6.0))
        assert state.wait_idle(5)
        calls = len(fake.calls)
        for bad in (0.0, -4.0, 51.0, float("nan")):
            with pytest.raises(VantageInputError) as info:
                state.edit(_focal(bad))
            assert info.value.field in ("sensor.focal_length_mm", "(design)")
        with pytest.raises(VantageInputError, match="cameras.mount_height_m: must be a number"):
            state.edit(lambda sc: replace(sc, cameras=replace(sc.cameras, mount_height_m=25.0)))
        with pytest.raises(VantageInputError, match="cameras.count: must be a whole number"):
            state.edit(lambda sc: replace(sc, cameras=replace(sc.cameras, count=17)))
        assert state.wait_idle(5)
        assert state.scene.sensor.focal_length_mm == 6.0
        assert len(fake.calls) == calls  # the optimizer never saw them
        assert load_scene(save).sensor.focal_length_mm == 6.0  # nor the autosave
        assert json.loads(save.read_text())["sensor"]["focal_length_mm"] == 6.0
    finally:
        state.close()


def test_the_app_and_the_reader_take_the_same_camera_counts(fake):
    """One set of limits: 12 (refused by the app before, accepted by the reader) and 16 are
    designs; 17 is neither."""
    state = DesignState(_scene(), engine=fake.engine())
    try:
        for n in (12, 16):
            state.edit(lambda sc, n=n: replace(sc, cameras=replace(sc.cameras, count=n)))
            assert state.wait_idle(5)
            assert len(state.shown().placements.cameras) == n
            check_scene(state.scene)
    finally:
        state.close()


def test_undo_and_redo_step_through_designs(fake):
    state = DesignState(_scene(), engine=fake.engine())
    try:
        assert not state.can_undo and not state.can_redo
        heard: list[tuple[bool, bool]] = []
        state.add_history_listener(lambda u, r: heard.append((u, r)))
        start = state.scene
        state.edit(_focal(6.0))
        walks = state.scene.walks
        state.clear_walks()
        assert state.scene.walks == ()
        assert state.undo()
        assert state.scene.walks == walks and state.scene.sensor.focal_length_mm == 6.0
        assert state.undo()
        assert state.scene == start
        assert not state.undo()  # nothing before the start
        assert state.redo() and state.scene.sensor.focal_length_mm == 6.0
        assert state.redo() and state.scene.walks == ()
        assert not state.redo()
        state.undo()
        state.edit(_focal(7.0))  # a new edit forgets what was undone
        assert not state.can_redo
        assert heard[-1] == (True, False)
        assert state.wait_idle(5)
        assert state.shown().scene == state.scene  # undo re-runs the optimizer
    finally:
        state.close()


def test_a_slider_drag_is_one_undo_step(fake):
    state = DesignState(_scene(), engine=fake.engine())
    try:
        for f in (4.5, 5.0, 5.5, 6.0):
            state.edit(_focal(f), key="focal")
        state.edit(lambda sc: replace(sc, cameras=replace(sc.cameras, count=3)), key="count")
        assert state.undo() and state.scene.cameras.count == 2
        assert state.undo() and state.scene.sensor.focal_length_mm == 4.0
        assert not state.can_undo
    finally:
        state.close()


def test_undo_brings_back_a_scene_an_upload_replaced(fake):
    state = DesignState(_scene(), engine=fake.engine())
    try:
        before = state.scene
        revision = state.loaded_revision
        state.replace_scene(_scene(focal=3.3, count=1))
        assert state.undo()
        assert state.scene == before
        assert state.loaded_revision > revision + 1  # the controls follow the undone design
    finally:
        state.close()


class RenamingEngine(FakeEngine):
    """An optimizer that names its cameras in a different order every time (as the real one
    does when it places them in another order) and may end worse than the quick stage."""

    def __init__(self, *, global_worse: bool = False):
        super().__init__(quick_s=0.0, global_s=0.0)
        self.global_worse = global_worse
        self.runs = 0

    def _placements(self, scene, stage):
        self.runs += 1
        spots = [(1.0, 1.0), (9.0, 1.0), (5.0, 8.0)][: scene.cameras.count]
        names = [f"cam{k + 1}" for k in range(len(spots))]
        if self.runs % 2:
            names.reverse()
        poses = [
            CameraPose(n, (x + 0.01 * self.runs, y, 2.7), 10.0 * k, -20.0)
            for k, (n, (x, y)) in enumerate(zip(names, spots, strict=True))
        ]
        value = 0.3 if stage == "global" and self.global_worse else 0.5
        reports = tuple(CameraReport(p, scene.sensor, 60.0, 40.0, value, ("w1",)) for p in poses)
        return Placements(scene.name, "best", value, value, reports, ())

    def evaluate(self, scene, poses):
        reports = tuple(CameraReport(p, scene.sensor, 60.0, 40.0, 0.5, ("w1",)) for p in poses)
        return Placements(scene.name, "best", 0.5, 0.5, reports, ())


def test_cameras_keep_their_names_across_results():
    engine = RenamingEngine()
    state = DesignState(_scene(count=3), engine=engine.engine())
    try:
        state.recompute()
        assert state.wait_idle(5)
        first = {p.id: p.position[:2] for p in state.poses}
        for f in (5.0, 6.0, 7.0):
            state.edit(_focal(f))
            assert state.wait_idle(5)
            now = {p.id: p.position[:2] for p in state.poses}
            for cid, (x, y) in first.items():  # the same camera (by place) keeps its name
                assert abs(now[cid][0] - x) < 0.1 and now[cid][1] == y
    finally:
        state.close()


def test_the_global_result_never_ends_below_the_quick_one():
    engine = RenamingEngine(global_worse=True)
    state = DesignState(_scene(count=3), engine=engine.engine())
    try:
        state.recompute()
        assert state.wait_idle(5)
        state.edit(_focal(5.0))
        assert state.wait_idle(5)
        assert state.shown().stage == "global"
        # The quick stage showed 0.5 for this design; the global search found 0.3 and is
        # replaced by the better poses already shown.
        assert state.shown().placements.objective_value == 0.5
    finally:
        state.close()


def test_place_camera_moves_locks_and_shows_at_once(fake):
    state = DesignState(_scene(), engine=fake.engine())
    try:
        state.recompute()
        assert state.wait_idle(5)
        state.place_camera("cam1", position=(7.0, 2.0))
        pose = next(p for p in state.poses if p.id == "cam1")
        assert pose.position[:2] == (7.0, 2.0)
        assert "cam1" in {p.id for p in state.scene.cameras.fixed}
        with pytest.raises(VantageInputError, match="pitch_deg"):
            state.place_camera("cam1", pitch_deg=120.0)
        assert state.wait_idle(5)
        assert next(p for p in state.poses if p.id == "cam1").pitch_deg != 120.0
    finally:
        state.close()


def test_engine_default_is_a_real_engine():
    assert isinstance(Engine.default(), Engine)


class SlotEngine:
    """The global optimum of a design is a fixed set of slots; the quick refinement keeps the
    cameras shown where they are (a local search started from them), the last ones when there
    are more than the design has: a stand-in for the real one, whose quick result depends on
    the poses it starts from."""

    SLOTS = {
        (4.0, 3): ((9.56, 9.48), (0.57, 0.85), (8.35, 7.36)),
        (4.0, 5): ((6.70, 3.08), (6.06, 6.07), (5.81, 1.58), (4.31, 3.94), (7.23, 9.95)),
        (12.0, 5): ((9.49, 5.44), (4.45, 2.68), (0.36, 0.27), (4.65, 3.18), (3.80, 8.92)),
    }

    @staticmethod
    def _poses(xys) -> tuple[CameraPose, ...]:
        return tuple(CameraPose(f"cam{k + 1}", (x, y, 2.7), 0.0) for k, (x, y) in enumerate(xys))

    def evaluate(self, scene, poses) -> Placements:
        reports = tuple(CameraReport(p, scene.sensor, 60.0, 40.0, 0.1, ()) for p in poses)
        return Placements(scene.name, "best", 1.0, 1.0, reports, ())

    def optimize(self, scene, *, quick=False, initial=(), **_):
        slots = self.SLOTS[(scene.sensor.focal_length_mm, scene.cameras.count)]
        if quick and initial:
            kept = [p.position[:2] for p in initial][-scene.cameras.count :]
            return self.evaluate(scene, self._poses([*kept, *slots[len(kept) :]]))
        return self.evaluate(scene, self._poses(slots))

    def engine(self) -> Engine:
        return Engine(optimize=self.optimize, evaluate=self.evaluate, surface=None)


def _named(state: DesignState) -> dict[str, tuple[float, float]]:
    return {c.pose.id: c.pose.position[:2] for c in state.placements.cameras}


def test_undo_gives_a_design_its_cameras_names_back():
    """Names are what installers label hardware with and what the robot is sent to: going
    back to a design must give each camera the name it had there, whatever was shown between.
    The review's steps: 3 -> 5 cameras, a lens change, Undo, Undo, Redo, Undo (cam2 and cam3
    had swapped: each result was named after the one shown just before, and the quick result
    after an Undo started from the other design's cameras)."""
    three = replace(_scene(), cameras=replace(_scene().cameras, count=3))
    state = DesignState(three, engine=SlotEngine().engine())
    try:
        state.recompute()
        assert state.wait_idle(5)
        first = _named(state)
        assert sorted(first) == ["cam1", "cam2", "cam3"]
        state.edit(lambda sc: replace(sc, cameras=replace(sc.cameras, count=5)))
        assert state.wait_idle(5)
        five = _named(state)
        state.edit(_focal(12.0))
        assert state.wait_idle(5)
        for step, expected in ((state.undo, five), (state.undo, first), (state.redo, five),
                               (state.undo, first)):  # fmt: skip
            assert step() and state.wait_idle(5)
            assert _named(state) == expected
    finally:
        state.close()
