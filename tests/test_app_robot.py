"""The Robot panel's session without a browser: checks before sending, goals to `sim://` and to a
rosbridge simulator, live views, the localiser's final fix, cancel, faults as clear statuses."""

from __future__ import annotations

import contextlib
import math
from collections.abc import Iterator
from dataclasses import replace

import pytest
from robot_helpers import refused_port, silent_port, wait_until

from vantage.app.panels.robot import status_markdown
from vantage.app.robot_session import RobotRequestError, RobotSession, RobotView
from vantage.app.state import DesignState, Engine
from vantage.core.model.placements import Placements
from vantage.core.model.scene import CameraPose, CameraRules, Floor, Scene, Sensor, Walk
from vantage.core.objective import evaluate
from vantage.core.robot import (
    ClientOptions,
    GoalStatus,
    Pose2D,
    RobotFrames,
    SimOptions,
    check_goal_in_scene,
    connect,
)
from vantage.core.robot.simulator import BackgroundSimulator

PLANNED = CameraPose("cam1", (3.0, 2.0, 2.7), 30.0, -12.0)
FAST = "sim://?time_scale=50&start=1,1,0&seed=2"


def _scene(robot: dict | None = None) -> Scene:
    scene = Scene(
        sensor=Sensor(focal_length_mm=4.0),
        walks=(Walk("w1", (6.0, 4.0), (9.0, 4.5)), Walk("w2", (6.0, 6.0), (9.0, 6.0))),
        floor=Floor(outline=((0.0, 0.0), (12.0, 0.0), (12.0, 8.0), (0.0, 8.0))),
        cameras=CameraRules(count=1),
    )
    return replace(scene, extra={"robot": robot}) if robot is not None else scene


def _engine() -> Engine:
    """The optimizer's answer is always `PLANNED` (scored for real): the robot is the subject."""

    def optimize(scene: Scene, **_: object) -> Placements:
        return evaluate(scene, [PLANNED])

    return Engine(optimize=optimize, evaluate=evaluate, surface=None)


def _state(scene: Scene) -> DesignState:
    state = DesignState(scene, engine=_engine())
    state.recompute()
    assert state.wait_idle(60)
    assert state.placements.cameras[0].pose.id == "cam1"
    # The floor check's compiled kernel loads from numba's cache on first use (about a second):
    # load it here, so that the timings below measure what `send` itself waits for.
    check_goal_in_scene(scene, Pose2D(3.0, 2.0), Pose2D(3.0, 2.0))
    return state


OPTIONS = ClientOptions(connect_timeout_s=1.0, connect_attempts=2, backoff_s=0.05)


@pytest.fixture
def state() -> Iterator[DesignState]:
    s = _state(_scene())
    yield s
    s.close()


@pytest.fixture
def session(state) -> Iterator[RobotSession]:
    s = RobotSession(state, options=OPTIONS)
    yield s
    s.close()


def test_a_goal_on_the_wall_is_sent_with_a_caution_in_the_panel() -> None:
    on_wall = CameraPose("cam1", (3.0, 0.05, 2.7), 90.0, -12.0)  # 5 cm from the floor's edge

    def optimize(scene: Scene, **_: object) -> Placements:
        return evaluate(scene, [on_wall])

    state = DesignState(_scene(), engine=Engine(optimize=optimize, evaluate=evaluate, surface=None))
    state.recompute()
    assert state.wait_idle(60)
    session = RobotSession(state, options=OPTIONS)
    try:
        first = session.send(FAST, "cam1")
        assert first.caution is not None and "0.05 m from a wall or the floor's edge" in (
            first.caution
        )
        assert any(line.startswith("caution: the robot base's goal") for line in first.lines())
        assert session.wait(30).caution == first.caution  # kept while the goal is shown
    finally:
        session.close()
        state.close()


def test_sim_goal_succeeds_with_live_views_and_a_localised_end(session) -> None:
    views: list[RobotView] = []
    session.on_change(views.append)
    first = session.send(FAST, "cam1")
    assert first.caution is None  # 2 m from the nearest edge
    # send must not wait on the robot: the drive takes a while even at 50x, so a send that
    # waited would return it settled.
    assert first.status in (GoalStatus.PENDING, GoalStatus.ACTIVE, GoalStatus.ACCEPTED)
    assert not first.settled
    assert first.camera_id == "cam1" and first.planned == PLANNED
    view = session.wait(30)
    assert view.status is GoalStatus.SUCCEEDED and view.settled
    # On the way: distance left shrinking, the robot drawn and scored where it reports to be.
    moving = [v for v in views if v.status is GoalStatus.ACTIVE and v.distance_remaining_m]
    assert moving, "no live view while the robot drove"
    assert any(v.camera is not None and v.observability is not None for v in moving)
    assert "m to go" in moving[0].status_line()
    # The end: the localiser's fix (the simulator's AMCL stand-in), 5-25 cm-ish off the plan
    # after a 2.2 m drive, the camera's height and pitch as planned, and its figure there.
    assert view.localized
    assert view.camera is not None and view.base is not None
    assert view.camera.position[2] == PLANNED.position[2]
    assert view.camera.pitch_deg == PLANNED.pitch_deg
    assert view.off_plan_m is not None and view.off_plan_m < 0.5
    assert view.planned_observability == pytest.approx(
        evaluate(session._state.scene, [PLANNED]).cameras[0].observability
    )
    team = [view.camera]
    assert view.observability == pytest.approx(
        evaluate(session._state.scene, team).cameras[0].observability
    )
    line = view.status_line()
    assert line.startswith("cam1: succeeded, ") and "m from plan" in line and "localised" in line
    assert "planned" in view.observability_line()
    assert views[-1] == view  # the settled view reached the listeners


def test_frames_put_the_camera_not_the_base_on_the_plan() -> None:
    robot = {"map_from_scene": [10.0, 5.0, 90.0], "camera_offset": [0.3, 0.1, 90.0]}
    state = _state(_scene(robot))
    sent: list[Pose2D] = []

    def recording_connect(url: str, options: ClientOptions | None = None):
        client = connect(url, options)
        original = client.send_goal

        def send_goal(pose: Pose2D, **kwargs):
            sent.append(pose)
            return original(pose, **kwargs)

        client.send_goal = send_goal  # type: ignore[method-assign]
        return client

    session = RobotSession(state, options=OPTIONS, connect_client=recording_connect)
    try:
        # The robot starts at the map pose of the scene's (1, 1), facing the scene's +x.
        session.send("sim://?time_scale=50&seed=2&start=9,6,90", "cam1")
        view = session.wait(30)
    finally:
        session.close()
        state.close()
    frames = RobotFrames.from_lists([10.0, 5.0, 90.0], [0.3, 0.1, 90.0])
    planned = Pose2D(3.0, 2.0, 30.0)
    (goal,) = sent
    assert goal.distance_to(frames.base_for_camera(planned)) < 1e-9
    # By hand: scene (3, 2) is map (10 - 2, 5 + 3) = (8, 8), heading 120; the base heads 30 and
    # sits 0.3 m behind and 0.1 m right of the camera.
    yaw = math.radians(30.0)
    expected = (
        8.0 - 0.3 * math.cos(yaw) + 0.1 * math.sin(yaw),
        8.0 - 0.3 * math.sin(yaw) - 0.1 * math.cos(yaw),
    )
    assert goal.x == pytest.approx(expected[0]) and goal.y == pytest.approx(expected[1])
    assert goal.yaw_deg == pytest.approx(30.0)
    # What the robot reports comes back into the scene frame: the camera near its plan.
    assert view.status is GoalStatus.SUCCEEDED
    assert view.camera is not None and view.off_plan_m is not None and view.off_plan_m < 0.5
    assert abs(view.off_plan_deg or 0.0) < 5.0


def test_hosts_other_than_loopback_need_allowing(state) -> None:
    made: list[tuple[str, tuple[str, ...]]] = []

    def fake_connect(url: str, options: ClientOptions | None = None):
        assert options is not None
        made.append((url, options.allowed_hosts))
        return connect("sim://?time_scale=50&start=1,1,0", options)

    session = RobotSession(state, options=OPTIONS, connect_client=fake_connect)
    try:
        with pytest.raises(RobotRequestError, match="host '10.1.2.3' is not allowed"):
            session.send("ws://10.1.2.3:9090", "cam1")
        assert not made, "nothing may be made for a host that is not allowed"
        assert session.view().refused is not None
        assert session.view().refused_line().startswith("Not sent: host '10.1.2.3'")
        # The panel's own way to allow it, not the command line's flag.
        assert 'add 10.1.2.3 to "Allowed hosts" in this panel' in session.view().refused_line()
        assert "--allow-host" not in session.view().refused_line()
        # Listed by the user (the panel's field): allowed, and passed on to the client.
        session.send("ws://10.1.2.3:9090", "cam1", allowed_hosts=[" 10.1.2.3 "])
        assert made == [("ws://10.1.2.3:9090", ("10.1.2.3",))]
        assert session.wait(30).status is GoalStatus.SUCCEEDED
        assert session.view().refused is None
    finally:
        session.close()


def test_the_scenes_allowed_hosts_count_too() -> None:
    state = _state(_scene({"allowed_hosts": ["robot.lab"]}))
    made: list[tuple[str, ...]] = []

    def fake_connect(url: str, options: ClientOptions | None = None):
        assert options is not None
        made.append(options.allowed_hosts)
        return connect("sim://?time_scale=50&start=1,1,0", options)

    session = RobotSession(state, options=OPTIONS, connect_client=fake_connect)
    try:
        session.send("http://robot.lab:8000", "cam1")
        assert made == [("robot.lab",)]
        session.wait(30)
    finally:
        session.close()
        state.close()


@pytest.mark.parametrize(
    ("endpoint", "camera", "message"),
    [
        ("sim://", "cam9", "no camera 'cam9' in the design (cameras: cam1)"),
        ("ftp://127.0.0.1", "cam1", "unknown scheme 'ftp'"),
        ("ws://user:pw@127.0.0.1:9090", "cam1", "must not carry credentials"),
        ("sim://?warp=9", "cam1", "does not know the option 'warp'"),
        ("ws://", "cam1", "names no host"),
    ],
)
def test_bad_requests_are_refused_in_one_line(session, endpoint, camera, message) -> None:
    with pytest.raises(RobotRequestError, match=message.replace("(", r"\(").replace(")", r"\)")):
        session.send(endpoint, camera)
    assert message in (session.view().refused or "")
    assert session.view().status is None  # nothing was sent


def test_a_goal_off_the_floor_is_refused() -> None:
    # The camera sits 4 m ahead of the base: behind cam1 (at (3, 2), yaw 30°) the base would
    # stand at (-0.46, 0.0), off the floor.
    state = _state(_scene({"camera_offset": [4.0, 0.0, 0.0]}))
    session = RobotSession(state, options=OPTIONS)
    try:
        with pytest.raises(RobotRequestError, match="cam1: "):
            session.send(FAST, "cam1")
        assert "outside" in (session.view().refused or "") or "floor" in (
            session.view().refused or ""
        )
        assert session.view().status is None
    finally:
        session.close()
        state.close()


def test_send_to_a_robot_that_never_answers_returns_pending_then_times_out(session) -> None:
    # The endpoint accepts the connection and says nothing: the client waits its connect
    # timeout (1 s) on each of two attempts. A send that waited on the network would return
    # the goal settled.
    with silent_port() as port:
        first = session.send(f"ws://127.0.0.1:{port}", "cam1")
        assert first.status is GoalStatus.PENDING and not first.settled
        view = session.wait(20)
    assert view.status is GoalStatus.FAILED and view.settled
    assert "after 2 attempt(s): timed out" in view.message


def test_refused_connection_ends_failed_with_a_clear_message(session) -> None:
    with refused_port() as port:
        session.send(f"ws://127.0.0.1:{port}", "cam1")
        view = session.wait(20)
    assert view.status is GoalStatus.FAILED and view.settled
    assert "connection refused" in view.message
    assert view.status_line().startswith("cam1: failed: could not connect to ws://127.0.0.1:")
    assert not view.localized and view.camera is None


def test_cancel_stops_the_robot_and_a_second_send_waits_for_it(session) -> None:
    session.send("sim://?start=1,1,0&seed=2", "cam1")  # real time: 2 m take several seconds
    wait_until(lambda: session.view().status is GoalStatus.ACTIVE, 10, "the goal to run")
    assert session.running
    with pytest.raises(RobotRequestError, match="still running: cancel it first"):
        session.send(FAST, "cam1")
    assert session.view().status is GoalStatus.ACTIVE  # the running goal stays in view
    assert session.view().lines()[0].startswith("Not sent: a goal for cam1")
    assert session.cancel()
    view = session.wait(15)
    assert view.status is GoalStatus.CANCELED, view
    assert view.localized and view.off_plan_m is not None and view.off_plan_m > 0.2
    assert not session.cancel()  # nothing runs any more
    # The same robot, again: it drives on from where it stopped.
    session.send(FAST, "cam1")
    assert session.wait(30).status is GoalStatus.SUCCEEDED


def test_a_robot_that_never_arrives_times_out() -> None:
    state = _state(_scene())
    options = replace(OPTIONS, goal_timeout_s=1.5)
    session = RobotSession(state, options=options)
    try:
        session.send("sim://?fault=stall&fault_after=0.2&start=1,1,0", "cam1")
        view = session.wait(20)
    finally:
        session.close()
        state.close()
    assert view.status is GoalStatus.TIMED_OUT, view
    assert "timed out" in view.status_line()


def test_close_cancels_a_running_goal(state) -> None:
    session = RobotSession(state, options=OPTIONS)
    session.send("sim://?start=1,1,0", "cam1")
    wait_until(lambda: session.view().status is GoalStatus.ACTIVE, 10, "the goal to run")
    handle = session._handle
    assert handle is not None
    session.close()
    assert handle.state().status is GoalStatus.CANCELED
    with pytest.raises(RobotRequestError, match="shutting down"):
        session.send(FAST, "cam1")


def test_a_rosbridge_robot_round_trip(session) -> None:
    with BackgroundSimulator(
        SimOptions(time_scale=50, seed=3, start=Pose2D(1.0, 1.0, 0.0)), port=0
    ) as sim:
        session.send(sim.ws_url, "cam1")
        view = session.wait(30)
        true = sim.call(sim.robot.true_pose)
    assert view.status is GoalStatus.SUCCEEDED, view
    assert view.endpoint.startswith("ws://127.0.0.1:")
    # /amcl_pose: within a few centimetres of the truth, unlike the odometry.
    assert view.localized and view.base is not None
    assert view.base.distance_to(true) < 0.1


def test_status_lines_read_as_the_issue_shows() -> None:
    planned = CameraPose("cam2", (1.0, 1.0, 2.7), 0.0)
    running = RobotView(
        camera_id="cam2", status=GoalStatus.ACTIVE, distance_remaining_m=3.44, planned=planned
    )
    assert running.status_line() == "cam2: active, 3.4 m to go"
    at = replace(planned, position=(1.12, 1.0, 2.7), yaw_deg=-2.0)
    done = replace(running, status=GoalStatus.SUCCEEDED, camera=at, settled=True, localized=True)
    assert done.status_line() == "cam2: succeeded, 0.12 m from plan (2.0° in yaw, localised)"
    asking = replace(done, settled=False, localized=False)
    assert asking.status_line() == "cam2: succeeded, asking the localiser where it stopped"
    timed = replace(done, status=GoalStatus.TIMED_OUT, message="no result within 40 s")
    assert timed.status_line().startswith("cam2: timed out, ")
    assert timed.status_line().endswith(": no result within 40 s")
    assert RobotView().status_line() == "No goal sent yet."
    scored = replace(done, observability=0.41234, planned_observability=0.45)
    assert scored.observability_line() == (
        "Observability where the localiser puts the robot: 0.412 (planned 0.450)"
    )
    # The panel's markdown escapes what the robot says.
    odd = replace(timed, message="a_b *c* | d")
    assert "a\\_b \\*c\\* \\| d" in status_markdown(odd)


@contextlib.contextmanager
def _app_with_a_stopped_robot():
    """An app whose robot drove to cam1 and stopped, drawn: (app, session, handle lookup)."""
    from vantage.app.robot_view import ROBOT_NODE
    from vantage.app.server import VantageApp

    app = VantageApp(_scene(), port=0, env_map=False, engine=_engine())
    try:
        assert app.state.wait_idle(60)
        session: RobotSession = app.ctx.handles["robot"]  # type: ignore[assignment]
        session.send(FAST, "cam1")
        assert session.wait(30).settled
        drawn = app.server.scene.get_handle_by_name
        wait_until(lambda: drawn(ROBOT_NODE + "/base") is not None, 10, "the robot drawn")
        yield app, session, drawn
    finally:
        app.stop()


def _another_floor_plan() -> Scene:
    return replace(_scene(), floor=Floor(outline=((0.0, 0.0), (30.0, 0.0), (30.0, 20.0),
                                                   (0.0, 20.0))))  # fmt: skip


def test_a_stopped_robot_is_not_drawn_on_another_floor_plan() -> None:
    """Its map coordinates belong to the floor it drove on: a review found the demo's robot
    standing beside the office plan after "Open scene", with a line to the office's cam3."""
    from vantage.app.robot_view import ROBOT_NODE

    with _app_with_a_stopped_robot() as (app, session, drawn):
        # An edit of the same floor keeps it ...
        app.state.edit(lambda sc: replace(sc, walks=sc.walks[:1]))
        assert app.state.wait_idle(60)
        assert drawn(ROBOT_NODE + "/base") is not None
        # ... another floor plan does not.
        app.state.replace_scene(_another_floor_plan())
        assert app.state.wait_idle(60)
        wait_until(lambda: drawn(ROBOT_NODE + "/base") is None, 10, "the robot removed")
        # A late report of the stopped goal (the session's thread) does not draw it again.
        session.wait(1)
        session._publish_now()
        assert drawn(ROBOT_NODE + "/base") is None
        assert "cam1: succeeded" in app.ctx.handles["Robot status"].content  # still said


def test_a_late_report_racing_the_new_floor_plan_does_not_draw_the_robot_there() -> None:
    """CI once saw the robot stay on the new floor plan: the session's thread published a last
    report of the stopped goal after the scene was replaced but before the panel heard of the
    new design, and drew it there. Replayed here: a report published just before the panel's
    own snapshot hook runs."""
    from vantage.app.robot_view import ROBOT_NODE

    with _app_with_a_stopped_robot() as (app, session, drawn):
        app.ctx.snapshot_hooks.insert(0, lambda _snap: session._publish_now())
        app.state.replace_scene(_another_floor_plan())
        assert app.state.wait_idle(60)
        wait_until(lambda: drawn(ROBOT_NODE + "/base") is None, 10, "the robot removed")


def test_a_stopped_robot_belongs_to_the_floor_plan_its_goal_was_planned_on() -> None:
    from vantage.app.panels.robot import drawn_on

    scene = _scene()
    other = replace(scene, floor=Floor(outline=((0.0, 0.0), (5.0, 0.0), (5.0, 5.0))))
    stopped = RobotView(goal_id="g", status=GoalStatus.SUCCEEDED, outline=scene.outline())
    assert drawn_on(stopped, scene)
    assert drawn_on(stopped, replace(scene, walks=scene.walks[:1]))  # same floor, other walks
    assert not drawn_on(stopped, other)
    assert drawn_on(replace(stopped, status=GoalStatus.ACTIVE), other)  # still driving
    assert drawn_on(RobotView(), other)  # nothing sent: nothing to keep off


def test_a_robot_whose_goal_failed_is_labelled_last_reported() -> None:
    from vantage.app.robot_view import robot_label

    base = RobotView(camera_id="cam3", status=GoalStatus.ACTIVE, observability=0.4)
    assert robot_label(base) == "cam3 (robot): 0.400"
    failed = replace(base, status=GoalStatus.FAILED)
    assert robot_label(failed) == "cam3 (robot, last reported): 0.400"
    assert robot_label(replace(failed, localized=True)) == "cam3 (robot, localised): 0.400"
