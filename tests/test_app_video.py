"""The Video panel without a browser: upload, calibrate, analyse, cancel, refuse, import tracks."""

from __future__ import annotations

import asyncio
import json
import threading
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
import pytest

from vantage.app.state import DesignState, Engine
from vantage.app.video_session import (
    FramePlane,
    Outcome,
    VideoPanelError,
    VideoSession,
    parse_markers,
    with_video_walks,
)
from vantage.core.io import load_scene
from vantage.core.model.placements import CameraReport, Placements
from vantage.core.model.scene import CameraPose, CameraRules, Floor, Scene, Sensor, Walk
from vantage.core.video import (
    AnalysisCancelled,
    CalibrationError,
    TrackFileError,
    VideoError,
    VideoTooLargeError,
)
from vantage.core.video.evaluation import match_segments
from vantage.core.video.synthetic import Walker, make_synthetic_video

WALKER = Walker((1.0, 2.0), (5.0, 5.0), 1.4, 0.3)


def _engine() -> Engine:
    """An instant optimizer: the panel's logic is under test, not the optimizer."""

    def placements(scene: Scene, poses) -> Placements:
        reports = tuple(CameraReport(p, scene.sensor, 60.0, 40.0, 0.1, ()) for p in poses)
        return Placements(scene.name, "best", 0.0, 0.0, reports, ())

    def optimize(scene, *, quick=False, should_cancel=None, initial=None, seed=0, progress=None):
        n = scene.cameras.count
        return placements(scene, [CameraPose(f"cam{k}", (0.0, 0.0, 2.7), 0.0) for k in range(n)])

    return Engine(optimize=optimize, evaluate=placements, surface=None)


def _scene() -> Scene:
    return Scene(
        sensor=Sensor(),
        walks=(
            Walk("w1", (0.0, 0.0), (4.0, 0.0)),
            Walk("v1", (0.0, 3.0), (4.0, 3.0), source="video"),
        ),
        cameras=CameraRules(count=1),
    )


@pytest.fixture(scope="module")
def clip(tmp_path_factory) -> tuple[bytes, dict, object]:
    """A 45-frame 640x480 MJPG clip of one person walking (1, 2) -> (5, 5), and its truth."""
    video = make_synthetic_video(seed=5, walkers=[WALKER], n_frames=45)
    path = tmp_path_factory.mktemp("clip") / "walk.avi"
    frames = list(video.frames())
    h, w = frames[0].shape[:2]
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), video.fps, (w, h))
    for f in frames:
        writer.write(f)
    writer.release()
    calibration = {
        "format": "vantage-calibration",
        "version": 1,
        "homography": video.camera.homography.tolist(),
    }
    return path.read_bytes(), calibration, video


@pytest.fixture
def state():
    s = DesignState(_scene(), engine=_engine())
    yield s
    s.close()


@pytest.fixture
def session(state):
    s = VideoSession(state)
    yield s
    s.close()


def _analyse(session: VideoSession, timeout: float = 60.0) -> Outcome:
    done: list[Outcome] = []
    session.start_analysis(on_finished=done.append)
    assert session.wait(timeout)
    assert len(done) == 1
    return done[0]


def test_analysis_adds_video_walks_to_the_design(tmp_path, clip) -> None:
    content, calibration, _ = clip
    save = tmp_path / "project.json"
    state = DesignState(_scene(), engine=_engine(), save_path=save)
    session = VideoSession(state)
    info = session.load_video("walk.avi", content)
    assert (info.width, info.height) == (640, 480) and info.frame_count == 45
    assert info.first_frame.shape == (480, 640, 3)
    session.load_calibration("cal.json", json.dumps(calibration).encode())
    assert "file cal.json" in session.calibration_text()
    changes = []
    session.on_change(lambda: changes.append(session.progress))
    outcome = _analyse(session)
    assert outcome.kind == "done" and outcome.walks == 1, outcome
    assert any(p is not None and p.frames_done > 0 for p in changes)  # progress was reported
    assert state.wait_idle(30)
    walks = state.scene.walks
    video = [w for w in walks if w.source == "video"]
    assert len(video) == 1
    assert [w.id for w in walks if w.source == "user"] == ["w1"]
    w = video[0]  # it replaced the earlier video walk
    assert w.start != (0.0, 3.0)
    match = match_segments([(WALKER.start, WALKER.end)], [(w.start, w.end)])
    assert match.matched_share == 1.0  # the walk the person walked (a 4 s MJPG clip)
    assert len(session.tracks) >= 1 and session.tracks[0].xy.shape[1] == 2
    assert session.progress is None and not session.running
    assert load_scene(save).walks == walks  # autosaved, video walks and all
    session.close()
    state.close()


def test_analysis_can_add_to_earlier_video_walks(session, state, clip) -> None:
    content, calibration, _ = clip
    session.load_video("walk.avi", content)
    session.load_calibration("cal.json", json.dumps(calibration).encode())
    session.replace_video_walks = False
    assert _analyse(session).kind == "done"
    ids = [w.id for w in state.scene.walks]
    assert len(ids) == 3 and len(set(ids)) == 3
    assert sum(w.source == "video" for w in state.scene.walks) == 2


def test_cancel_leaves_the_design_untouched(state, clip) -> None:
    content, calibration, _ = clip
    started = threading.Event()

    def slow_analyze(path, cal, *, should_cancel, progress, **kw):
        started.set()
        for k in range(10_000):
            if should_cancel():
                raise AnalysisCancelled(f"cancelled after {k} frames")
            progress(k, 10_000)
            threading.Event().wait(0.005)
        raise AssertionError("not cancelled")

    session = VideoSession(state, analyze=slow_analyze)
    try:
        session.load_video("walk.avi", content)
        session.load_calibration("cal.json", json.dumps(calibration).encode())
        before = state.scene
        done: list[Outcome] = []
        session.start_analysis(on_finished=done.append)
        assert started.wait(10)
        assert session.running
        with pytest.raises(VideoPanelError, match="already running"):
            session.start_analysis()
        with pytest.raises(VideoPanelError, match="cancel it"):
            session.load_video("walk.avi", content)
        assert session.cancel()
        assert session.wait(10)
        assert [o.kind for o in done] == ["cancelled"]
        assert state.scene == before
        assert not session.cancel()  # nothing left to cancel
    finally:
        session.close()


def test_real_analysis_cancels_at_once(session, state, clip) -> None:
    content, calibration, _ = clip
    session.load_video("walk.avi", content)
    session.load_calibration("cal.json", json.dumps(calibration).encode())
    before = state.scene
    done: list[Outcome] = []
    session.start_analysis(on_finished=done.append)
    session.cancel()
    assert session.wait(30)
    assert done[0].kind == "cancelled" and state.scene == before


def test_invalid_video_is_refused_and_changes_nothing(session, state) -> None:
    before = state.scene
    with pytest.raises(VideoError) as ei:
        session.load_video("junk.mp4", b"this is not a video" * 50)
    message = str(ei.value)
    assert message.startswith("junk.mp4: ") and "vantage-video-" not in message
    assert session.video is None and state.scene == before
    with pytest.raises(VideoPanelError, match="upload a video first"):
        session.start_analysis()


def test_oversize_upload_is_refused(state, clip) -> None:
    content, _, _ = clip
    session = VideoSession(state, max_bytes=len(content) - 1)
    try:
        with pytest.raises(VideoTooLargeError, match="limit"):
            session.check_size("big.avi", len(content))
        with pytest.raises(VideoTooLargeError, match=r"^big\.avi: "):
            session.load_video("big.avi", content)
        assert session.video is None
        session.max_bytes = len(content)
        assert session.load_video("big.avi", content).name == "big.avi"
    finally:
        session.close()


def test_bad_calibration_is_refused(session, state, clip) -> None:
    content, calibration, _ = clip
    session.load_video("walk.avi", content)
    with pytest.raises(CalibrationError, match=r"^cal\.json: \(file\): not JSON"):
        session.load_calibration("cal.json", b"{nope")
    mirrored = dict(calibration, homography=(np.diag([1.0, 1.0, 1.0])).tolist())
    with pytest.raises(CalibrationError, match="mirror"):
        session.load_calibration("m.json", json.dumps(mirrored).encode())
    with pytest.raises(CalibrationError, match="format"):
        session.load_calibration("x.json", b'{"format": "vantage-scene", "version": 1}')
    assert session.calibration is None
    with pytest.raises(VideoPanelError, match="calibrate first"):
        session.start_analysis()


def test_a_calibration_wrong_for_the_video_fails_the_analysis_cleanly(state, clip) -> None:
    content, calibration, _ = clip
    session = VideoSession(state)
    try:
        session.load_calibration("cal.json", json.dumps(calibration).encode())
        session.load_video("walk.avi", content)
        before = state.scene

        def failing(path, cal, **kw):
            raise VideoError("decoding failed (broken frame)", file=str(path), field="(file)")

        session._analyze = failing
        outcome = _analyse(session)
        assert outcome.kind == "failed" and outcome.message.startswith("walk.avi: ")
        assert state.scene == before
        session._analyze = lambda *a, **k: 1 / 0  # a bug: reported, server and design kept
        outcome = _analyse(session)
        assert outcome.kind == "failed" and "division by zero" in outcome.message
        assert state.scene == before
    finally:
        session.close()


def test_points_clicked_on_the_frame_calibrate(session, clip) -> None:
    content, _, video = clip
    session.load_video("walk.avi", content)
    floor = np.array([[0.0, 1.0], [6.0, 1.0], [6.0, 6.0], [0.0, 6.0], [3.0, 3.5]])
    image = video.camera.floor_to_image(floor)
    for k in range(3):
        session.add_point(image[k], floor[k])
    assert session.calibration is None
    assert "3 of at least 4 points" in session.calibration_text()
    session.add_point(image[3], floor[3])
    cal = session.calibration
    assert cal is not None and cal.method == "correspondences"
    assert np.allclose(cal.image_to_floor(image[4:]), floor[4:], atol=1e-3)
    assert "points on the frame, 4 points" in session.calibration_text()
    saved = json.loads(session.calibration_bytes())
    assert saved["format"] == "vantage-calibration"
    session.remove_point(0)
    assert session.calibration is None and len(session.points) == 3
    with pytest.raises(VideoPanelError, match="outside"):
        session.add_point((700.0, 10.0), (1.0, 1.0))
    with pytest.raises(VideoPanelError, match="no point 9"):
        session.remove_point(8)
    session.clear_points()
    assert session.points == ()


def test_chessboard_on_the_first_frame_calibrates(session, clip) -> None:
    content, _, video = clip
    with pytest.raises(VideoPanelError, match="upload a video first"):
        session.calibrate_chessboard((9, 6), 0.3)
    session.load_video("walk.avi", content)
    board = video.extra["chessboard"]
    cal = session.calibrate_chessboard((9, 6), 0.3, origin_m=board["origin_m"])
    uv = video.camera.floor_to_image(np.array([[3.0, 3.0]]))
    assert np.allclose(cal.image_to_floor(uv), [[3.0, 3.0]], atol=0.05)
    with pytest.raises(CalibrationError, match="chessboard"):
        session.calibrate_chessboard((7, 4), 0.3)
    assert session.calibration is cal  # a failed attempt keeps the last good calibration


def test_marker_list_parsing() -> None:
    assert parse_markers("0: 1, 2; 3: 4.5, 2, 90") == {0: (1.0, 2.0), 3: (4.5, 2.0, 90.0)}
    with pytest.raises(CalibrationError, match="id: x, y"):
        parse_markers("0: 1")
    with pytest.raises(CalibrationError, match="list the markers"):
        parse_markers("  ")


def test_import_tracks_adds_walks(session, state) -> None:
    rows = [(6 * k, 1, 1.0 + 0.5 * k, 0.0, 2.0, 0, 0, 0) for k in range(12)]
    rows += [(6 * k, 2, 8.0, 0.0, 1.0 + 0.5 * k, 0, 0, 0) for k in range(10)]
    text = "\n".join("  ".join(f"{v:.7e}" for v in r) for r in rows).encode()
    outcome = session.import_tracks("obsmat.txt", text, "eth")
    assert outcome.kind == "done" and outcome.walks == 2
    video = [w for w in state.scene.walks if w.source == "video"]
    assert len(video) == 2 and len(session.tracks) == 2
    with pytest.raises(TrackFileError, match=r"^bad\.txt: "):
        session.import_tracks("bad.txt", b"1 2 3\n", "eth")
    assert [w for w in state.scene.walks if w.source == "video"] == video


def test_imported_walks_off_the_floor_are_named_in_the_outcome() -> None:
    floor = Floor(outline=((-1.0, -1.0), (10.0, -1.0), (10.0, 6.0), (-1.0, 6.0)))
    s = DesignState(replace(_scene(), floor=floor), engine=_engine())
    session = VideoSession(s)
    try:
        rows = [(6 * k, 1, 1.0 + 0.5 * k, 0.0, 2.0, 0, 0, 0) for k in range(12)]  # on the floor
        rows += [(6 * k, 2, 1.0 + 0.5 * k, 0.0, -9.0, 0, 0, 0) for k in range(12)]  # beside it
        text = "\n".join("  ".join(f"{v:.7e}" for v in r) for r in rows).encode()
        outcome = session.import_tracks("obsmat.txt", text, "eth")
        assert outcome.kind == "done" and outcome.walks == 2
        assert "1 walk(s) of 2 fall outside the floor" in outcome.message
        assert outcome.warning  # the panel keeps it on screen until closed
        # On the floor only: no warning.
        on = "\n".join("  ".join(f"{v:.7e}" for v in r) for r in rows[:12]).encode()
        clean = session.import_tracks("on.txt", on, "eth")
        assert "outside" not in clean.message and not clean.warning
    finally:
        session.close()
        s.close()


def test_with_video_walks_renames_colliding_ids() -> None:
    scene = _scene()
    new = [Walk("v1", (0, 0), (3, 0)), Walk("w1", (0, 1), (3, 1))]
    out = with_video_walks(scene, new, replace_earlier=False)
    ids = [w.id for w in out.walks]
    assert ids == ["w1", "v1", "v2", "v3"] and all(w.source == "video" for w in out.walks[1:])
    out = with_video_walks(scene, new)
    assert [w.id for w in out.walks] == ["w1", "v1", "v2"]


def test_frame_plane_maps_clicks_to_pixels() -> None:
    plane = FramePlane.beside(_scene(), (640, 480))
    assert plane.centre[1] < 0.0  # in front of the floor plan (its -y side), not on it
    for u, v in [(0.0, 0.0), (639.0, 479.0), (100.5, 300.25)]:
        x, y, _ = plane.point(u, v)
        assert plane.pixel(x, y) == pytest.approx((u, v))
    top = plane.point(320, 0)
    bottom = plane.point(320, 479)
    assert top[1] > bottom[1]  # the photo's top row is at +y: upright from the default view
    assert plane.pixel(plane.centre[0] + 100.0, plane.centre[1]) is None


# --- the panel on a real viser server (no browser) --------------------------------------------


@pytest.fixture
def app(tmp_path):
    from vantage.app.server import VantageApp

    server = VantageApp(_scene(), port=0, env_map=False, engine=_engine())
    assert server.state.wait_idle(30)
    yield server
    server.stop()


def test_panel_draws_frame_and_tracks(app, clip) -> None:
    content, calibration, _ = clip
    session = app.ctx.handles["video"]
    scene = app.server.scene
    assert app.ctx.handles["Cancel"].visible is False
    session.load_video("walk.avi", content)
    assert scene.get_handle_by_name("/video/frame") is not None
    session.load_calibration("cal.json", json.dumps(calibration).encode())
    session.add_point((10.0, 20.0), (1.0, 1.0))
    assert scene.get_handle_by_name("/video/frame_points") is not None
    assert _analyse(session).kind == "done"
    assert scene.get_handle_by_name("/video/tracks") is not None
    assert app.ctx.handles["video progress"].visible is False
    assert app.state.wait_idle(30)
    assert any(w.source == "video" for w in app.state.shown().scene.walks)


def _run_in_fresh_loop(coro) -> None:
    """asyncio.run on its own thread: playwright's sync API (browser tests earlier in the same
    session) leaves an event loop running on the main thread, where asyncio.run refuses."""
    errors: list[BaseException] = []

    def target() -> None:
        try:
            asyncio.run(coro)
        except BaseException as exc:  # re-raised below, in the test's thread
            errors.append(exc)

    thread = threading.Thread(target=target)
    thread.start()
    thread.join(timeout=30)
    assert not thread.is_alive(), "message handler did not finish"
    if errors:
        raise errors[0]


def test_oversize_upload_refused_as_it_starts(app) -> None:
    """The size announced at the start of an upload is checked before any part is kept.

    This drives viser's own message handlers, as a browser would: the check sits on them
    (`vantage.app.viser_workarounds`).
    """
    from viser import _messages

    from vantage.app.viser_workarounds import upload_button_id

    session = app.ctx.handles["video"]
    session.max_bytes = 1000
    button = app.ctx.handles["Upload video"]
    gui = app.server.gui
    message = _messages.FileTransferStartUpload(
        source_component_uuid=upload_button_id(button),
        transfer_uuid="t-1",
        filename="huge.mp4",
        mime_type="video/mp4",
        part_count=3,
        size_bytes=2000,
    )
    _run_in_fresh_loop(gui._websock_interface._handle_incoming_message(0, message))
    assert "t-1" not in gui._current_file_upload_states
    small = _messages.FileTransferStartUpload(
        source_component_uuid=upload_button_id(button),
        transfer_uuid="t-2",
        filename="small.mp4",
        mime_type="video/mp4",
        part_count=1,
        size_bytes=500,
    )
    _run_in_fresh_loop(gui._websock_interface._handle_incoming_message(0, small))
    assert "t-2" in gui._current_file_upload_states


def test_limit_from_environment(monkeypatch) -> None:
    from vantage.app.video_session import max_video_bytes_from_env

    monkeypatch.setenv("VANTAGE_MAX_VIDEO_MB", "2")
    assert max_video_bytes_from_env() == 2 * 1024 * 1024
    monkeypatch.setenv("VANTAGE_MAX_VIDEO_MB", "lots")
    assert max_video_bytes_from_env(123) == 123


def test_temporary_files_are_removed(state, clip) -> None:
    content, _, _ = clip
    session = VideoSession(state)
    first = session.load_video("a.avi", content).path
    second = session.load_video("b.avi", content).path
    assert not first.exists() and second.exists()
    session.close()
    assert not Path(second).exists()
