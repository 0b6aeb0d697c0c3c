"""The 3D view's toggles: see-through walls (the walks behind a wall stay visible)."""

from __future__ import annotations

import math
from dataclasses import replace

from hypothesis import given, settings
from hypothesis import strategies as st
from robot_helpers import wait_until

from vantage.app.render import OBSTACLE_OPACITY, WALL_OPACITY
from vantage.app.server import VantageApp
from vantage.app.state import Engine
from vantage.core.model.placements import CameraReport, Placements
from vantage.core.model.scene import (
    CameraPose,
    CameraRules,
    Floor,
    Obstacle,
    Scene,
    Sensor,
    Walk,
    Wall,
)

ROOM = Scene(
    sensor=Sensor(),
    floor=Floor(
        outline=((0.0, 0.0), (10.0, 0.0), (10.0, 8.0), (0.0, 8.0)),
        walls=(Wall((5.0, 0.0), (5.0, 5.0), height_m=3.0),),
        obstacles=(Obstacle(((2.0, 6.0), (2.4, 6.0), (2.4, 6.4), (2.0, 6.4))),),
    ),
    walks=(Walk("w1", (6.0, 2.0), (9.0, 2.0)),),
    cameras=CameraRules(count=1),
)


def _engine() -> Engine:
    def placements(scene: Scene, poses) -> Placements:
        reports = tuple(CameraReport(p, scene.sensor, 60.0, 40.0, 0.1, ()) for p in poses)
        return Placements(scene.name, "best", 0.0, 0.0, reports, ())

    def optimize(scene, *, quick=False, should_cancel=None, initial=None, seed=0, progress=None):
        return placements(scene, [CameraPose("cam1", (1.0, 1.0, 2.7), 0.0)])

    return Engine(optimize=optimize, evaluate=placements, surface=None)


def _opacities(app: VantageApp) -> tuple[float, float] | None:
    """The first wall's and column's opacities; None while the floor is being (re)drawn (the
    renderer's thread removes and adds them one by one; browsers see it in one message)."""
    wall = app.server.scene.get_handle_by_name("/floor/walls/0")
    column = app.server.scene.get_handle_by_name("/floor/obstacles/0")
    if wall is None or column is None:
        return None
    return wall.opacity, column.opacity


def _drawn_see_through(app: VantageApp, see_through: bool) -> bool:
    return _opacities(app) == (WALL_OPACITY[see_through], OBSTACLE_OPACITY[see_through])


def _wall_length(app: VantageApp) -> float | None:
    wall = app.server.scene.get_handle_by_name("/floor/walls/0")
    return None if wall is None else float(wall.dimensions[0])


def test_walls_are_see_through_by_default_and_solid_on_request() -> None:
    app = VantageApp(ROOM, port=0, env_map=False, engine=_engine())
    try:
        assert app.state.wait_idle(60)
        toggle = app.ctx.handles["See-through walls"]
        assert toggle.value is True
        assert _drawn_see_through(app, True)
        assert WALL_OPACITY[True] < 0.5 < WALL_OPACITY[False]
        toggle.value = False
        wait_until(lambda: _drawn_see_through(app, False), 30, "solid walls")
        # A new floor is drawn the way the toggle says, not the default way.
        taller = replace(ROOM.floor, walls=(Wall((5.0, 0.0), (5.0, 6.0), height_m=3.0),))
        app.state.edit(lambda sc: replace(sc, floor=taller))
        assert app.state.wait_idle(60)
        wait_until(
            lambda: _wall_length(app) == 6.0 and _opacities(app) is not None, 30, "new floor drawn"
        )
        assert _drawn_see_through(app, False)
        toggle.value = True
        wait_until(lambda: _drawn_see_through(app, True), 30, "see-through walls")
    finally:
        app.stop()


@settings(deadline=None)  # pure Python, but a loaded CI machine stalls it
@given(st.lists(st.tuples(st.floats(0.0, 12.0), st.floats(0.0, 12.0)), min_size=1, max_size=16))
def test_labels_of_cameras_close_together_never_share_a_height(xys) -> None:
    """Crowded cameras (a long lens puts them in one corner) printed their labels over each
    other (a review); each camera within 2 m of another now has its label on its own step."""
    from vantage.app.render import LABEL_HEIGHT_M, LABEL_NEAR_M, stacked_label_heights

    poses = [CameraPose(f"cam{k + 1}", (x, y, 2.7), 0.0) for k, (x, y) in enumerate(xys)]
    heights = stacked_label_heights(poses)
    assert heights[poses[0].id] == LABEL_HEIGHT_M
    for i, a in enumerate(poses):
        for b in poses[i + 1 :]:
            if math.dist(a.position[:2], b.position[:2]) < LABEL_NEAR_M:
                assert heights[a.id] != heights[b.id]
