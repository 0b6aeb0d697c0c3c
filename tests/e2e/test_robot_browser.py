"""The Robot panel in a real browser: a planned camera sent to a `sim://` robot and to a real
`vantage robot-sim` rosbridge server (a process started here), the robot live in the scene,
cancel, and a refused endpoint and a host not allowed as clear messages."""

from __future__ import annotations

import math
import os
import re
import subprocess
import sys
from collections.abc import Iterator
from dataclasses import replace

import pytest
from robot_helpers import refused_port

from e2e.helpers import (
    ARTIFACTS,
    click_button,
    control_input,
    open_folder,
    settled_screenshot,
    wait_for,
)
from vantage.core.io.demo import demo_scene
from vantage.core.model.scene import Scene
from vantage.core.robot import GoalStatus

pytestmark = pytest.mark.browser

# The demo's camera is some 27 m from the simulated robot's start (the map's origin): at 50x
# real time the drive takes a couple of seconds.
FAST_SIM = "sim://?time_scale=50&seed=1"


def SCENE() -> Scene:  # noqa: N802 - the e2e fixtures' per-module scene hook
    """The demo hall with four walks and one camera."""
    scene = demo_scene()
    return replace(scene, walks=scene.walks[:4], cameras=replace(scene.cameras, count=1))


@pytest.fixture
def robot_sim(tmp_path) -> Iterator[str]:
    """`vantage robot-sim` as a real process on 127.0.0.1, on a port the system picks (its
    banner says which; stopped here)."""
    log_path = tmp_path / "robot-sim.log"
    log = log_path.open("w")
    proc = subprocess.Popen(
        [sys.executable, "-m", "vantage.app.cli", "robot-sim", "--host", "127.0.0.1",
         "--port", "0", "--time-scale", "50", "--seed", "3"],
        stdout=log, stderr=subprocess.STDOUT, env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )  # fmt: skip

    def banner() -> re.Match[str] | None:
        assert proc.poll() is None, log_path.read_text()
        return re.search(r"listening on (ws://127\.0\.0\.1:\d+)", log_path.read_text())

    try:
        wait_for(banner, timeout=60)
        match = banner()
        assert match is not None
        yield match.group(1)
    finally:
        proc.terminate()
        proc.wait(15)
        log.close()


@pytest.fixture
def robot(design):
    """The module's robot session, idle, with the panel's fields at their defaults."""
    session = design.ctx.handles["robot"]
    if session.running:
        session.cancel()
        session.wait(20)
    yield session
    if session.running:
        session.cancel()
        session.wait(20)
    design.ctx.handles["Allowed hosts"].value = ""


def _send(page, robot) -> str:
    """Click "Send to robot"; the new goal's id as the panel shows it (8 characters)."""
    before = robot.view().goal_id
    click_button(page, "Send to robot")
    goal_id = wait_for(lambda: robot.view().goal_id != before and robot.view().goal_id, 20)
    return goal_id[:8]


def _shows(page, pattern: str, goal: str, timeout_s: float = 60.0) -> None:
    """Wait until the status shows `pattern` for this goal (not an earlier one's words)."""
    page.get_by_text(re.compile(rf"{pattern}.*\(goal {goal}\)", re.S)).first.wait_for(
        timeout=timeout_s * 1000
    )


def _open_robot_panel(page) -> None:
    open_folder(page, "Robot", page.get_by_role("button", name="Send to robot").first)


def _set_text(page, design, label: str, value: str) -> None:
    box = control_input(page, label)
    box.fill(value)
    box.press("Enter")
    wait_for(lambda: design.ctx.handles[label].value == value, timeout=20)


def test_send_to_a_sim_robot_shows_it_arrive_and_its_observability(open_page, design, robot):
    page, _ = open_page()
    _open_robot_panel(page)
    assert design.ctx.handles["Endpoint"].value == "sim://"  # the default
    assert design.ctx.handles["Robot camera"].value == "cam1"
    _set_text(page, design, "Endpoint", FAST_SIM)
    goal = _send(page, robot)
    _shows(page, r"cam1: succeeded, \d+\.\d\d m from plan \(.*localised\)", goal)
    _shows(page, r"Observability .*: \d\.\d{3} \(planned \d\.\d{3}\)", goal, 20)
    assert page.get_by_text(re.compile(rf"Sent to sim:// \(goal {goal}\)")).count() >= 1
    view = robot.view()
    assert view.status is GoalStatus.SUCCEEDED and view.localized
    # The robot is drawn where it stopped, with its camera's frustum and footprint.
    base = design.server.scene.get_handle_by_name("/robot/base")
    assert base is not None
    assert tuple(base.position[:2]) == pytest.approx((view.base.x, view.base.y))
    assert design.server.scene.get_handle_by_name("/robot/camera/frustum") is not None
    settled_screenshot(page, ARTIFACTS / "robot_panel.png")


def test_send_to_a_rosbridge_robot_sim(open_page, design, robot, robot_sim):
    page, _ = open_page()
    _open_robot_panel(page)
    _set_text(page, design, "Endpoint", robot_sim)
    goal = _send(page, robot)
    _shows(page, r"cam1: succeeded, \d+\.\d\d m from plan", goal, 90)
    assert page.get_by_text(re.compile(rf"Sent to {robot_sim}/ \(goal {goal}\)")).count() >= 1
    view = robot.view()
    assert view.status is GoalStatus.SUCCEEDED
    assert view.endpoint == robot_sim + "/"
    assert "NavigateToPose succeeded" in view.message


def test_live_pose_and_cancel(open_page, design, robot):
    page, _ = open_page()
    _open_robot_panel(page)
    _set_text(page, design, "Endpoint", "sim://?seed=1")  # real time: 27 m take over a minute
    goal = _send(page, robot)
    _shows(page, r"cam1: active, \d+\.\d m to go", goal, 30)

    # The robot moves in the scene while the page shows it going.
    # (Each update replaces the node, so its handle is looked up again; the robot first turns
    # on the spot, then drives.)
    def drawn_at() -> tuple[float, ...] | None:
        base = design.server.scene.get_handle_by_name("/robot/base")
        return None if base is None else tuple(base.position[:2])

    start = wait_for(drawn_at, timeout=20)
    wait_for(lambda: math.dist(drawn_at(), start) > 0.05, timeout=30)
    assert page.get_by_role("button", name="Send to robot").first.is_disabled()
    click_button(page, "Cancel")
    _shows(page, r"cam1: canceled, \d+\.\d\d m from plan", goal, 30)
    assert robot.view().status is GoalStatus.CANCELED
    wait_for(lambda: not page.get_by_role("button", name="Send to robot").first.is_disabled())


def test_refused_connection_and_host_not_allowed_are_clear_messages(open_page, design, robot):
    page, _ = open_page()
    _open_robot_panel(page)
    with refused_port() as closed:  # bound, not listening: nobody can take it meanwhile
        _set_text(page, design, "Endpoint", f"ws://127.0.0.1:{closed}")
        goal = _send(page, robot)
        _shows(
            page, rf"cam1: failed: could not connect to ws://127\.0\.0\.1:{closed}/ .*refused", goal
        )
    # Another machine, not listed: refused before anything goes out, said in the panel and in
    # a notification to this browser.
    _set_text(page, design, "Endpoint", "ws://192.0.2.7:9090")
    click_button(page, "Send to robot")
    page.get_by_text("Not sent", exact=True).first.wait_for(timeout=20_000)
    page.get_by_text(re.compile(r"Not sent: host '192\.0\.2\.7' is not allowed")).first.wait_for(
        timeout=20_000
    )
    assert robot.view().status is GoalStatus.FAILED  # the last goal's end, still shown
    assert robot.view().goal_id[:8] == goal
