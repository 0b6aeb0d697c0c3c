"""`vantage send` and `vantage robot-sim` (DESIGN.md section 5): outputs, exit codes, bad input."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest
from robot_helpers import refused_port

from vantage.app.cli import main
from vantage.app.cli.send import (
    EXIT_FAILED,
    EXIT_REJECTED,
    EXIT_TIMED_OUT,
)

SCENE = {
    "format": "vantage-scene",
    "version": 1,
    "floor": {
        "outline": [[0, 0], [10, 0], [10, 8], [0, 8]],
        "obstacles": [{"polygon": [[6, 5], [8, 5], [8, 7], [6, 7]]}],
    },
    "sensor": {"focal_length_mm": 4.0},
    "paths": [{"id": "p", "start": [2, 6], "end": [6, 6]}],
    "robot": {"camera_offset": [0.25, 0.0, 0.0]},
}
PLACEMENTS = {
    "format": "vantage-placements",
    "version": 1,
    "cameras": [
        {"id": "c1", "position": [1.5, 1.0, 1.0], "yaw_deg": 60.0},
        {"id": "c2", "position": [7.0, 6.0, 1.0], "yaw_deg": 0.0},  # inside the obstacle
        {"id": "c3", "position": [0.1, 4.0, 1.0], "yaw_deg": 0.0},  # base outside the floor
    ],
}
FAST = "sim://?time_scale=50"


def write(path: Path, doc: dict) -> str:
    path.write_text(json.dumps(doc), encoding="utf-8")
    return str(path)


@pytest.fixture
def files(tmp_path: Path) -> tuple[str, str]:
    return write(tmp_path / "scene.json", SCENE), write(tmp_path / "placements.json", PLACEMENTS)


def test_send_drives_the_camera_to_its_planned_pose(files, capsys) -> None:
    scene, placements = files
    code = main(["send", placements, "--camera", "c1", "--scene", scene, "--endpoint", FAST])
    out, err = capsys.readouterr()
    assert code == 0, err
    result = json.loads(out)
    assert result["status"] == "succeeded" and result["camera"] == "c1"
    assert result["endpoint"] == "sim://"
    # The base goal sits 0.25 m behind the camera (the scene's robot.camera_offset).
    goal = result["goal"]["map"]
    assert goal["x"] == pytest.approx(1.5 - 0.25 * 0.5) and goal["yaw_deg"] == pytest.approx(60)
    final = result["final"]["camera_in_scene"]
    assert abs(final["x"] - 1.5) < 0.03 and abs(final["y"] - 1.0) < 0.03  # believed pose
    assert "succeeded" in err and "base goal" in err
    assert "warning" not in err  # its base stands 0.78 m from the nearest edge


def test_a_goal_closer_to_the_wall_than_the_robot_is_wide_is_warned_and_sent(
    tmp_path: Path, capsys
) -> None:
    # Facing +y, 0.25 m ahead of its base: the base's goal is 0.10 m from the floor's edge.
    near = {"id": "c4", "position": [2.0, 0.35, 1.0], "yaw_deg": 90.0}
    placements = write(tmp_path / "p.json", {**PLACEMENTS, "cameras": [near]})
    scene = write(tmp_path / "scene.json", SCENE)
    code = main(["send", placements, "--scene", scene, "--endpoint", FAST])
    out, err = capsys.readouterr()
    assert code == 0 and json.loads(out)["status"] == "succeeded"
    assert (
        "warning: camera c4: the robot base's goal (2.00, 0.10) is 0.10 m from a wall or the "
        "floor's edge, closer than the robot's radius 0.20 m (robot.radius_m)"
    ) in err
    small = {**SCENE, "robot": {**SCENE["robot"], "radius_m": 0.05}}
    assert main(["send", placements, "--scene", write(tmp_path / "s2.json", small),
                 "--endpoint", FAST]) == 0  # fmt: skip
    assert "warning" not in capsys.readouterr().err  # a 5 cm robot fits there


def test_send_with_frames_on_the_command_line(tmp_path: Path, capsys) -> None:
    placements = write(tmp_path / "p.json", {**PLACEMENTS, "cameras": PLACEMENTS["cameras"][:1]})
    code = main(["send", placements, "--endpoint", FAST, "--map-from-scene", "2", "-1", "90",
                 "--camera-offset", "0.3", "0.1", "90"])  # fmt: skip
    result = json.loads(capsys.readouterr().out)
    assert code == 0
    # Scene (1.5, 1.0) -> map (2 - 1.0, -1 + 1.5) = (1.0, 0.5), camera yaw 60 + 90 = 150;
    # base yaw 150 - 90 = 60, base = camera - R(60) (0.3, 0.1).
    goal = result["goal"]["map"]
    c, s = 0.5, 3**0.5 / 2
    assert goal["x"] == pytest.approx(1.0 - (c * 0.3 - s * 0.1))
    assert goal["y"] == pytest.approx(0.5 - (s * 0.3 + c * 0.1))
    assert goal["yaw_deg"] == pytest.approx(60.0)
    final = result["final"]["camera_in_scene"]
    assert abs(final["x"] - 1.5) < 0.03 and abs(final["y"] - 1.0) < 0.03
    assert abs(final["yaw_deg"] - 60.0) < 1.0


@pytest.mark.parametrize(
    ("args", "message"),
    [
        ([], "placements.json: cameras: 3 cameras (pick one with --camera (c1, c2, c3))"),
        (["--camera", "c9"], "placements.json: cameras: no camera 'c9'"),
        (["--camera", "c2"], "placements.json: cameras[1].position: the robot base would be"),
        (["--camera", "c3"], "placements.json: cameras[2].position: the robot base would be"),
    ],
)
def test_bad_input_is_one_line_naming_file_and_field(files, capsys, args, message) -> None:
    scene, placements = files
    code = main(["send", placements, "--scene", scene, "--endpoint", FAST, *args])
    err = capsys.readouterr().err
    assert code == 2
    assert message in err, err
    assert err.count("\n") == 1


def test_other_hosts_are_refused_unless_allowed(files, capsys) -> None:
    _, placements = files
    code = main(["send", placements, "--camera", "c1", "--endpoint", "ws://192.168.1.20:9090"])
    err = capsys.readouterr().err
    assert code == 2 and "--allow-host 192.168.1.20" in err


def test_exit_codes_of_a_rejected_a_stalled_and_an_unreachable_robot(files, capsys) -> None:
    _, placements = files
    base = ["send", placements, "--camera", "c1"]
    assert main([*base, "--endpoint", "sim://?fault=reject"]) == EXIT_REJECTED
    assert json.loads(capsys.readouterr().out)["status"] == "rejected"
    assert main([*base, "--endpoint", FAST + "&fault=stall", "--timeout", "0.5"]) == EXIT_TIMED_OUT
    assert json.loads(capsys.readouterr().out)["status"] == "timed_out"
    with refused_port() as port:
        code = main([*base, "--endpoint", f"ws://127.0.0.1:{port}", "--connect-timeout", "1"])
    out, err = capsys.readouterr()
    assert code == EXIT_FAILED and json.loads(out)["status"] == "failed"
    assert "connection refused" in err


@pytest.fixture
def robot_sim() -> Iterator[tuple[subprocess.Popen, str]]:
    """`vantage robot-sim` as a real process on a free port (stopped by the test)."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "vantage.app.cli", "robot-sim", "--port", "0", "--time-scale",
         "50", "--seed", "4"],
        stderr=subprocess.PIPE, text=True, env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )  # fmt: skip
    try:
        assert proc.stderr is not None
        line = proc.stderr.readline()
        match = re.search(r"listening on (ws://127\.0\.0\.1:\d+)", line)
        assert match, line
        yield proc, match.group(1)
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.wait(10)


def test_send_to_robot_sim_over_rosbridge(robot_sim, files) -> None:
    proc, url = robot_sim
    _, placements = files
    done = subprocess.run(
        [sys.executable, "-m", "vantage.app.cli", "send", placements, "--camera", "c1",
         "--endpoint", url],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    result = json.loads(done.stdout)
    assert result["status"] == "succeeded"
    assert "NavigateToPose succeeded" in result["message"]


def test_robot_sim_stops_cleanly_on_sigterm(robot_sim) -> None:
    proc, _ = robot_sim
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(10) == 0
    assert proc.stderr is not None and "stopped" in proc.stderr.read()


@pytest.mark.parametrize("flag", ["--port", "--http-port"])
def test_robot_sim_on_a_busy_port_exits_2_naming_the_option(capsys, flag) -> None:
    import socket
    import threading

    codes: list[int] = []
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        argv = ["robot-sim", "--port", str(port)] if flag == "--port" else [
            "robot-sim", "--port", "0", "--http-port", str(port)]  # fmt: skip
        # On its own thread: the command runs its own asyncio loop, and the browser tests'
        # playwright may have left one running on the main thread of this process.
        runner = threading.Thread(target=lambda: codes.append(main(argv)))
        runner.start()
        runner.join(30.0)
    assert codes == [2]
    err = capsys.readouterr().err
    # The taken one, not "port 0" (a review: --http-port taken was reported as port 0).
    assert f"{flag}: port {port} on 127.0.0.1 is already in use" in err, err


def test_robot_sim_requires_its_token_variable(monkeypatch, capsys) -> None:
    monkeypatch.delenv("VANTAGE_ROBOT_TOKEN", raising=False)
    assert main(["robot-sim", "--port", "0", "--require-token"]) == 2
    assert "VANTAGE_ROBOT_TOKEN is not set" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("endpoint", "message"),
    [
        ("ws://127.0.0.1:9090?foo=1", "unknown rosbridge option(s) foo"),
        ("sim://?time_scale=0", "time scale must be in (0, 1000]"),
        ("ws://127.0.0.1", "names no port: rosbridge listens on 9090"),
    ],
)
def test_a_bad_endpoint_is_refused_before_anything_is_said_to_be_sent(
    files, capsys, endpoint, message
) -> None:
    scene, placements = files
    code = main(["send", placements, "--scene", scene, "--endpoint", endpoint, "--camera", "c1"])
    err = capsys.readouterr().err
    assert code == 2, err
    assert message in err, err
    assert "sending to" not in err  # a review saw "sending to ..." printed before the refusal
