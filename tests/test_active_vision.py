"""`vantage active-vision`: the paper's experiment on the simulator, sim:// and over rosbridge."""

from __future__ import annotations

import json
import threading
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import pytest

from vantage.app.cli import main
from vantage.core.experiments.active_vision import (
    ExperimentSetup,
    make_trial,
    room_scene,
    run_experiment,
)
from vantage.core.objective import evaluate
from vantage.core.robot import SimOptions, connect
from vantage.core.robot.simulator import BackgroundSimulator

SEED = 7


def test_trials_are_reproducible_and_the_start_sees_every_walk() -> None:
    setup = ExperimentSetup(seed=SEED)
    a, b = make_trial(setup, 0), make_trial(setup, 0)
    assert a == b
    assert make_trial(setup, 1) != a
    assert len(a.true_walks) == setup.walks
    scene = room_scene(setup, a.true_walks, "true")
    from vantage.core.experiments.active_vision import camera_pose

    report = evaluate(scene, [camera_pose(a.start)])
    assert all(w.in_view and w.observability > 0 for w in report.walks)
    # The estimates are close to, not equal to, the truth (tracker noise, line fits).
    for true, est in zip(a.true_walks, a.estimated_walks, strict=True):
        assert 0 < abs(true.length - est.length) < 0.2


@pytest.fixture(scope="module")
def cli_run(tmp_path_factory) -> tuple[dict, str]:
    out = tmp_path_factory.mktemp("av") / "trials.json"
    import io
    from contextlib import redirect_stdout

    buffer = io.StringIO()
    with redirect_stdout(buffer):
        code = main(["active-vision", "--trials", "2", "--seed", str(SEED), "-o", str(out)])
    assert code == 0
    return json.loads(Path(out).read_text(encoding="utf-8")), buffer.getvalue()


def test_the_json_has_one_entry_per_trial_in_the_papers_normalisation(cli_run) -> None:
    doc, _ = cli_run
    for method in ("paper", "ours"):
        assert len(doc[method]) == 2
        for trial in doc[method]:
            assert trial["maximum"] == 1.0
            assert 0.0 <= trial["initial"] <= 1.001 and 0.0 <= trial["final"] <= 1.001
            raw = trial["raw"]
            assert trial["final"] == pytest.approx(raw["final"] / raw["maximum"])
            assert trial["difference"] == pytest.approx(1.0 - trial["final"])
    # Both methods start from the same pose.
    assert [t["initial"] for t in doc["paper"]] == [t["initial"] for t in doc["ours"]]
    # The paper's open loop: one goal, the odometry's error (5-25 cm on most moves).
    assert all(t["goals"] == 1 for t in doc["paper"])
    assert all(t["status"] == "succeeded" for m in ("paper", "ours") for t in doc[m])


def test_ours_keeps_what_the_paper_loses(cli_run) -> None:
    doc, _ = cli_run
    ours = [t["final"] for t in doc["ours"]]
    assert min(ours) >= 0.90, ours
    assert sum(ours) / len(ours) >= sum(t["final"] for t in doc["paper"]) / 2 - 1e-9
    assert all(t["position_error_m"] < 0.08 for t in doc["ours"])


def test_the_table_is_printed(cli_run) -> None:
    _, table = cli_run
    for row in ("Initial Position", "Final Position", "Percent Improvement",
                "Theoretical Maximum", "Diff. from Theoretical"):  # fmt: skip
        assert table.count(row) == 2, row
    assert "paper (open loop" in table and "ours (installation tolerance" in table


def test_over_rosbridge_the_same_table_within_noise(cli_run) -> None:
    doc, _ = cli_run
    setup = ExperimentSetup(trials=1, seed=SEED)
    options = SimOptions(time_scale=50, seed=SEED)
    with BackgroundSimulator(options, port=0) as sim, connect(sim.ws_url) as client:
        result = run_experiment(client, setup)
    paper, ours = result.results["paper"][0], result.results["ours"][0]
    # The robot's path is the same (same seed, same goals); only the localiser's draws can
    # differ (over rosbridge its fixes are also published while the robot moves).
    assert paper.final == pytest.approx(doc["paper"][0]["final"], abs=1e-6)
    assert ours.final == pytest.approx(doc["ours"][0]["final"], abs=0.05)


class RealRobotApi(BaseHTTPRequestHandler):
    """A robot's JSON API with no simulator routes (no /sim/reset, no /sim/true_pose)."""

    def log_message(self, format: str, *args: object) -> None:  # noqa: A002
        return

    def _reply(self, status: int, body: dict) -> None:
        data = json.dumps(body).encode()
        self.send_response(status)
        self.send_header("Content-Type", "application/json")
        self.send_header("Content-Length", str(len(data)))
        self.end_headers()
        self.wfile.write(data)

    def do_GET(self) -> None:  # noqa: N802
        if self.path == "/pose":
            self._reply(200, {"pose": {"x": 0.0, "y": 0.0, "yaw_deg": 0.0}, "frame": "map"})
        else:
            self._reply(404, {"error": "no such route"})

    def do_POST(self) -> None:  # noqa: N802
        self._reply(404, {"error": "no such route"})


def test_a_robot_that_is_not_a_simulator_is_refused(capsys) -> None:
    server = ThreadingHTTPServer(("127.0.0.1", 0), RealRobotApi)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        url = f"http://127.0.0.1:{server.server_address[1]}"
        code = main(["active-vision", "--trials", "1", "--endpoint", url])
    finally:
        server.shutdown()
        server.server_close()
        thread.join(5.0)
    assert code == 2
    assert "not a Vantage simulator" in capsys.readouterr().err


def test_ctrl_c_cancels_the_goal_the_robot_is_driving() -> None:
    """An operator's Ctrl-C (the command's `should_cancel`) must stop the robot, not only the
    program: the running goal is canceled and the robot confirms it before the experiment ends."""
    from vantage.core.experiments.active_vision import ExperimentInterrupted
    from vantage.core.robot import GoalStatus

    setup = ExperimentSetup(trials=1, seed=SEED)
    options = SimOptions(time_scale=1, seed=SEED)  # real time: the goal takes seconds
    handles = []
    with BackgroundSimulator(options, port=0) as sim, connect(sim.ws_url) as client:
        send_goal = client.send_goal

        def recording_send(*args, **kwargs):
            handles.append(send_goal(*args, **kwargs))
            return handles[-1]

        client.send_goal = recording_send  # type: ignore[method-assign]

        def pressed() -> bool:  # Ctrl-C once the robot drives its first goal
            return bool(handles) and handles[0].state().status == GoalStatus.ACTIVE

        with pytest.raises(ExperimentInterrupted, match="canceled on the robot"):
            run_experiment(client, setup, should_cancel=pressed)
        assert len(handles) == 1
        assert handles[0].state().status == GoalStatus.CANCELED  # the robot's own report


def test_ctrl_c_in_the_command_stops_the_robot_and_exits_130() -> None:
    """The whole path: a real SIGINT to `vantage active-vision` while the robot drives a goal."""
    import signal
    import subprocess
    import sys
    import time

    from vantage.core.robot import GoalStatus

    with BackgroundSimulator(SimOptions(time_scale=1, seed=SEED), port=0) as sim:

        def goal_statuses() -> list[GoalStatus]:
            return sim.call(lambda: [g.status for g in sim.robot.goals.values()])  # type: ignore[return-value]

        cmd = [sys.executable, "-m", "vantage.app.cli", "active-vision", "--trials", "1",
               "--endpoint", sim.ws_url]  # fmt: skip
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            deadline = time.monotonic() + 120.0
            while GoalStatus.ACTIVE not in goal_statuses():  # the robot is driving now
                assert proc.poll() is None, proc.communicate()
                assert time.monotonic() < deadline, "no goal reached the robot in 120 s"
                time.sleep(0.05)
            proc.send_signal(signal.SIGINT)
            out, err = proc.communicate(timeout=60)
        finally:
            if proc.poll() is None:
                proc.kill()
        assert proc.returncode == 130, err
        assert "canceled on the robot" in err.strip().splitlines()[-1], err
        assert "Traceback" not in err and out == ""
        assert goal_statuses() == [GoalStatus.CANCELED]
