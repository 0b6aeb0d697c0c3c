"""The JSON API (DESIGN.md section 6) between our client and the simulator's server."""

from __future__ import annotations

import json
import urllib.error
import urllib.request
from collections.abc import Iterator

import pytest
from robot_helpers import refused_port, wait_until

from vantage.core.robot import ClientOptions, GoalStatus, Pose2D, Secret, SimOptions, connect
from vantage.core.robot.simulator import BackgroundSimulator

TOKEN = Secret("http-t0ken")


@pytest.fixture
def sim() -> Iterator[BackgroundSimulator]:
    with BackgroundSimulator(SimOptions(time_scale=50), port=0, http_port=0) as running:
        yield running


def request(url: str, method: str, body=None, headers=None) -> tuple[int, dict]:
    data = None if body is None else json.dumps(body).encode()
    req = urllib.request.Request(url, data=data, method=method, headers=headers or {})
    opener = urllib.request.build_opener(urllib.request.ProxyHandler({}))
    try:
        with opener.open(req, timeout=5) as response:
            return response.status, json.loads(response.read())
    except urllib.error.HTTPError as exc:
        return exc.code, json.loads(exc.read())


def test_a_goal_over_http(sim: BackgroundSimulator) -> None:
    with connect(sim.http_url + "?poll=0.05") as client:
        state = client.send_goal(Pose2D(1.5, 0.5, 30.0)).wait(30.0)
        fix = client.localize()
        true = client.sim_true_pose()
    assert state.status == GoalStatus.SUCCEEDED, state
    assert state.pose is not None and state.pose.distance_to(Pose2D(1.5, 0.5)) <= 0.02
    assert fix is not None and fix.distance_to(true) < 0.1
    assert [g.source for g in sim.robot.goals.values()] == ["http"]


def test_cancel_over_http(sim: BackgroundSimulator) -> None:
    with connect(sim.http_url + "?poll=0.05") as client:
        handle = client.send_goal(Pose2D(8.0, 0.0, 0.0))
        wait_until(lambda: handle.state().status == GoalStatus.ACTIVE, what="active")
        handle.cancel()
        assert handle.wait(10.0).status == GoalStatus.CANCELED
    assert sim.robot.active is None


def test_the_idempotency_key_makes_a_retry_the_same_goal(sim: BackgroundSimulator) -> None:
    url = sim.http_url + "/goals"
    body = {"goal_id": "k1", "pose": {"x": 3.0, "y": 0.0, "yaw_deg": 0.0}, "frame": "map"}
    first = request(url, "POST", body, {"Idempotency-Key": "k1"})
    again = request(url, "POST", body, {"Idempotency-Key": "k1"})
    assert (first[0], again[0]) == (201, 200)
    assert again[1]["goal_id"] == "k1" and len(sim.robot.goals) == 1
    other = {**body, "pose": {"x": 1.0, "y": 0.0, "yaw_deg": 0.0}}
    assert request(url, "POST", other, {"Idempotency-Key": "k1"})[0] == 409
    assert request(url, "POST", body)[0] == 400  # no key
    status, state = request(f"{url}/k1", "GET")
    assert status == 200 and state["status"] == "active"
    assert set(state) == {"goal_id", "status", "pose", "distance_remaining_m", "message"}
    status, state = request(f"{url}/k1", "DELETE")
    assert status == 200 and state["status"] == "canceled"
    assert request(f"{url}/nope", "GET")[0] == 404
    status, pose = request(sim.http_url + "/pose", "GET")
    assert status == 200 and set(pose) == {"pose", "frame", "localization"}


def test_a_token_is_required_when_configured() -> None:
    options = SimOptions(time_scale=50)
    with BackgroundSimulator(options, port=0, http_port=0, token=TOKEN) as sim:
        assert request(sim.http_url + "/pose", "GET")[0] == 401
        with connect(sim.http_url, ClientOptions(token=TOKEN)) as client:
            assert client.send_goal(Pose2D(0.5, 0.0)).wait(30.0).status == GoalStatus.SUCCEEDED
        with connect(sim.http_url, ClientOptions(connect_attempts=1)) as client:
            state = client.send_goal(Pose2D(0.5, 0.0)).wait(10.0)
        assert state.status == GoalStatus.FAILED and "401" in state.message


def test_a_rejected_goal_over_http() -> None:
    options = SimOptions(fault="reject")
    with BackgroundSimulator(options, port=0, http_port=0) as sim, connect(sim.http_url) as client:
        state = client.send_goal(Pose2D(0.5, 0.0)).wait(10.0)
    assert state.status == GoalStatus.REJECTED


def test_a_refused_http_connection_fails() -> None:
    options = ClientOptions(connect_attempts=2, backoff_s=0.05, connect_timeout_s=1.0)
    with refused_port() as port, connect(f"http://127.0.0.1:{port}", options) as client:
        state = client.send_goal(Pose2D(0.5, 0.0)).wait(10.0)
    assert state.status == GoalStatus.FAILED and "connection refused" in state.message


def test_a_robot_that_vanishes_mid_goal_fails_the_goal() -> None:
    sim = BackgroundSimulator(SimOptions(time_scale=1), port=0, http_port=0).start()
    try:
        options = ClientOptions(connect_timeout_s=0.5)
        with connect(sim.http_url + "?poll=0.05", options) as client:
            handle = client.send_goal(Pose2D(5.0, 0.0))
            wait_until(lambda: handle.state().status == GoalStatus.ACTIVE, what="active")
            sim.stop()
            state = handle.wait(10.0)
        assert state.status == GoalStatus.FAILED and "lost the robot" in state.message
    finally:
        sim.stop()
