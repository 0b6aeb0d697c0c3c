"""The Video panel in a real browser: its controls, an upload refused for size, and a tiny
synthetic video with a calibration file turned into video walks in the design."""

from __future__ import annotations

import json
import threading
from dataclasses import replace

import cv2
import pytest

from e2e.helpers import (
    ARTIFACTS,
    click_button,
    close_notifications,
    open_folder,
    settled_screenshot,
    wait_for,
)
from vantage.app.viser_workarounds import upload_button_id
from vantage.core.io.demo import demo_scene
from vantage.core.model.scene import Scene
from vantage.core.video.synthetic import Walker, make_synthetic_video

pytestmark = pytest.mark.browser


def SCENE() -> Scene:  # noqa: N802 - the e2e fixtures' per-module scene hook
    """The demo hall with two walks and one camera: the optimizer runs after a video stay short."""
    scene = demo_scene()
    return replace(scene, walks=scene.walks[:2], cameras=replace(scene.cameras, count=1))


@pytest.fixture(scope="module")
def clip(tmp_path_factory) -> tuple[bytes, bytes]:
    """A 45-frame 640x480 MJPG clip of one walk, and its true calibration as a file."""
    video = make_synthetic_video(
        seed=5, walkers=[Walker((1.0, 2.0), (5.0, 5.0), 1.4, 0.3)], n_frames=45
    )
    path = tmp_path_factory.mktemp("clip") / "walk.avi"
    frames = list(video.frames())
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), video.fps, (640, 480))
    for frame in frames:
        writer.write(frame)
    writer.release()
    calibration = {
        "format": "vantage-calibration",
        "version": 1,
        "homography": video.camera.homography.tolist(),
    }
    return path.read_bytes(), json.dumps(calibration).encode()


def _file_input(page, design, label: str):
    """The hidden file input behind an upload button (viser names it after the button's id)."""
    uuid = upload_button_id(design.ctx.handles[label])
    return page.locator(f"input[id='file_upload_{uuid}']")


def _open_video_panel(page) -> None:
    open_folder(page, "Video", page.get_by_role("button", name="Upload video").first)


def test_video_panel_renders_its_controls(open_page, design):
    page, _ = open_page()
    _open_video_panel(page)
    for name in ("Upload video", "Open calibration", "Analyze video"):
        assert page.get_by_role("button", name=name).count() >= 1, name
    open_folder(page, "Trajectory file", page.get_by_role("button", name="Import tracks").first)
    assert page.get_by_text("No video yet").count() >= 1


def test_oversize_video_is_refused(open_page, design):
    page, _ = open_page()
    _open_video_panel(page)
    session = design.ctx.handles["video"]
    limit = session.max_bytes
    session.max_bytes = 1000
    try:
        _file_input(page, design, "Upload video").set_input_files(
            files=[{"name": "big.avi", "mimeType": "video/x-msvideo", "buffer": b"x" * 5000}]
        )
        page.get_by_text("Video not loaded").first.wait_for(timeout=20_000)
        assert page.get_by_text("over the").count() >= 1
        assert session.video is None
    finally:
        session.max_bytes = limit


def test_video_and_calibration_upload_yield_video_walks(open_page, design, clip):
    page, client = open_page()
    _open_video_panel(page)
    content, calibration = clip
    session = design.ctx.handles["video"]
    _file_input(page, design, "Upload video").set_input_files(
        files=[{"name": "walk.avi", "mimeType": "video/x-msvideo", "buffer": content}]
    )
    page.get_by_text("Video loaded").first.wait_for(timeout=30_000)
    assert session.video is not None and session.video.name == "walk.avi"
    _file_input(page, design, "Open calibration").set_input_files(
        files=[{"name": "cal.json", "mimeType": "application/json", "buffer": calibration}]
    )
    page.get_by_text("Calibration loaded").first.wait_for(timeout=20_000)
    before = {w.id for w in design.state.scene.walks if w.source == "video"}
    assert not before
    click_button(page, "Analyze video")
    page.get_by_text("Video analysed").first.wait_for(timeout=60_000)
    video = wait_for(lambda: [w for w in design.state.scene.walks if w.source == "video"])
    assert len(video) == 1
    assert design.server.scene.get_handle_by_name("/video/tracks") is not None
    assert design.state.wait_idle(120)

    # The first frame lies in front of the floor plan: look at it and click on it; the click ray
    # gives a pixel of the frame (the artifact shows the frame, which must read upright).
    open_folder(page, "Points on the frame", page.get_by_role("button", name="View frame").first)
    moved = threading.Event()
    # The frame lies in front of the plan (its -y side, clear of the control panel): the view
    # of it looks at a point there, not on the floor plan.
    client.camera.on_update(lambda cam: moved.set() if cam.look_at[1] < -1.0 else None)
    click_button(page, "View frame")
    assert moved.wait(30), "the browser did not take the view of the frame"
    assert design.server.scene.get_handle_by_name("/video/frame").visible
    close_notifications(page)  # they stack over the left of the page
    settled_screenshot(page, ARTIFACTS / "video_frame.png")
    page.mouse.click(120, 180)  # the frame fills the left of the page, left of the panel
    page.get_by_text("Point on the frame").first.wait_for(timeout=20_000)
    u, v = design.ctx.handles["Image point (px)"].value
    assert 100 < u < 400 and 150 < v < 330, (u, v)
