"""Our rosbridge client and `vantage robot-sim`'s rosbridge v2 server, over a real WebSocket.

The wire format checked here is rosbridge_suite's (ROSBRIDGE_PROTOCOL.md, ROS 2 branch 2.1.0,
and its send_action_goal capability): `send_action_goal` {op, id, action, action_type, args,
feedback} -> `action_feedback` {op, id, action, values} -> `action_result` {op, id, action,
values, status, result}; `cancel_action_goal` {op, id, action}; `call_service` ->
`service_response` {op, service, id, values, result}; `status` {op, level, msg, id}.
"""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Iterator

import pytest
from robot_helpers import refused_port, wait_until
from websockets.sync.client import connect as ws_connect
from websockets.sync.server import serve as ws_serve

from vantage.core.robot import ClientOptions, GoalStatus, Pose2D, Secret, SimOptions, connect
from vantage.core.robot.rosbridge_client import RosbridgeClient
from vantage.core.robot.safety import parse_endpoint
from vantage.core.robot.simulator import BackgroundSimulator


@pytest.fixture
def sim() -> Iterator[BackgroundSimulator]:
    with BackgroundSimulator(SimOptions(time_scale=50, seed=1), port=0) as running:
        yield running


def notes() -> tuple[list[str], ClientOptions]:
    seen: list[str] = []
    return seen, ClientOptions(log=seen.append, connect_attempts=2, backoff_s=0.05)


def test_navigate_to_pose_round_trip_with_feedback(sim: BackgroundSimulator) -> None:
    states = []
    with connect(sim.ws_url) as client:
        handle = client.send_goal(Pose2D(2.0, 1.0, 45.0))
        handle.add_listener(states.append)
        state = handle.wait(30.0)
    assert state.status == GoalStatus.SUCCEEDED, state
    assert "NavigateToPose succeeded" in state.message
    assert state.pose is not None and state.pose.distance_to(Pose2D(2.0, 1.0)) <= 0.02
    feedback = [s for s in states if s.status == GoalStatus.ACTIVE and s.distance_remaining_m]
    assert feedback, "no feedback arrived"
    assert max(s.distance_remaining_m or 0 for s in feedback) > 0.5
    assert sim.robot.goals[state.goal_id].source == "action"


def _recv_until(ws, op: str, timeout: float = 20.0) -> dict:
    deadline = time.monotonic() + timeout
    while True:
        message = json.loads(ws.recv(timeout=max(0.01, deadline - time.monotonic())))
        if message["op"] == op:
            return message


def test_the_wire_format_is_rosbridge_v2(sim: BackgroundSimulator) -> None:
    with ws_connect(sim.ws_url, proxy=None) as ws:
        ws.send(json.dumps({"op": "call_service", "id": "c1", "service": "/rosapi/action_servers",
                            "type": "rosapi_msgs/srv/GetActionServers", "args": {}}))  # fmt: skip
        reply = _recv_until(ws, "service_response")
        assert reply == {"op": "service_response", "service": "/rosapi/action_servers",
                         "id": "c1", "values": {"action_servers": ["/navigate_to_pose"]},
                         "result": True}  # fmt: skip

        ws.send(json.dumps({"op": "subscribe", "id": "s1", "topic": "/odom",
                            "type": "nav_msgs/msg/Odometry"}))  # fmt: skip
        odom = _recv_until(ws, "publish")
        assert odom["topic"] == "/odom"
        assert set(odom["msg"]) == {"header", "child_frame_id", "pose", "twist"}
        assert set(odom["msg"]["pose"]["pose"]["orientation"]) == {"x", "y", "z", "w"}
        assert set(odom["msg"]["header"]["stamp"]) == {"sec", "nanosec"}
        ws.send(json.dumps({"op": "unsubscribe", "id": "s1", "topic": "/odom"}))

        goal = {"pose": {"header": {"frame_id": "map"},
                         "pose": {"position": {"x": 1.0, "y": 0.0, "z": 0.0},
                                  "orientation": {"x": 0, "y": 0, "z": 0.0, "w": 1.0}}},
                "behavior_tree": ""}  # fmt: skip
        ws.send(json.dumps({"op": "send_action_goal", "id": "g1", "action": "/navigate_to_pose",
                            "action_type": "nav2_msgs/action/NavigateToPose", "args": goal,
                            "feedback": True}))  # fmt: skip
        feedback = _recv_until(ws, "action_feedback")
        assert set(feedback) == {"op", "id", "action", "values"}
        assert (feedback["id"], feedback["action"]) == ("g1", "/navigate_to_pose")
        assert set(feedback["values"]) == {"current_pose", "navigation_time",
                                           "estimated_time_remaining", "number_of_recoveries",
                                           "distance_remaining"}  # fmt: skip
        result = _recv_until(ws, "action_result")
        assert set(result) == {"op", "id", "action", "values", "status", "result"}
        assert (result["id"], result["status"], result["result"]) == ("g1", 4, True)
        assert set(result["values"]) == {"error_code", "error_msg"}

        goal["pose"]["pose"]["position"]["x"] = 6.0
        ws.send(
            json.dumps(
                {
                    "op": "send_action_goal",
                    "id": "g2",
                    "action": "/navigate_to_pose",
                    "action_type": "nav2_msgs/action/NavigateToPose",
                    "args": goal,
                }
            )
        )
        wait_until(lambda: sim.robot.active is not None, what="goal g2 running")
        ws.send(json.dumps({"op": "cancel_action_goal", "id": "g2", "action": "/navigate_to_pose"}))
        result = _recv_until(ws, "action_result")
        assert (result["id"], result["status"], result["result"]) == ("g2", 5, True)

        ws.send(json.dumps({"op": "fly", "id": "x"}))
        status = _recv_until(ws, "status")
        assert status == {"op": "status", "level": "error", "msg": "Unknown operation: fly",
                          "id": "x"}  # fmt: skip
        ws.send("{not json")
        assert "not JSON" in _recv_until(ws, "status")["msg"]


def test_a_goal_keeps_running_when_its_connection_drops_and_anyone_may_cancel_it(
    sim: BackgroundSimulator,
) -> None:
    goal = {"pose": {"pose": {"position": {"x": 5.0, "y": 0.0, "z": 0.0},
                              "orientation": {"x": 0, "y": 0, "z": 0, "w": 1}}}}  # fmt: skip
    with ws_connect(sim.ws_url, proxy=None) as ws:
        ws.send(
            json.dumps(
                {
                    "op": "send_action_goal",
                    "id": "shared",
                    "action": "/navigate_to_pose",
                    "action_type": "nav2_msgs/action/NavigateToPose",
                    "args": goal,
                }
            )
        )
        wait_until(lambda: sim.robot.active is not None, what="goal running")
    assert sim.call(lambda: sim.robot.active is not None)  # still driving after the close
    with ws_connect(sim.ws_url, proxy=None) as ws:  # as in rosbridge_suite: goals by id
        ws.send(json.dumps({"op": "cancel_action_goal", "id": "shared",
                            "action": "/navigate_to_pose"}))  # fmt: skip
        wait_until(lambda: sim.robot.active is None, what="cancelled from another connection")


def test_cancel_over_rosbridge(sim: BackgroundSimulator) -> None:
    with connect(sim.ws_url) as client:
        handle = client.send_goal(Pose2D(8.0, 0.0, 0.0))
        wait_until(lambda: handle.state().status == GoalStatus.ACTIVE, what="active")
        handle.cancel()
        state = handle.wait(10.0)
    assert state.status == GoalStatus.CANCELED
    assert sim.robot.active is None


def test_a_newer_goal_preempts_the_running_one(sim: BackgroundSimulator) -> None:
    with connect(sim.ws_url) as client:
        first = client.send_goal(Pose2D(8.0, 0.0, 0.0))
        wait_until(lambda: first.state().status == GoalStatus.ACTIVE, what="active")
        second = client.send_goal(Pose2D(0.5, 0.5, 0.0))
        assert first.wait(10.0).status == GoalStatus.CANCELED
        assert second.wait(30.0).status == GoalStatus.SUCCEEDED


def test_without_an_action_server_the_goal_goes_on_goal_pose() -> None:
    seen, options = notes()
    with BackgroundSimulator(SimOptions(time_scale=50, action_server=False), port=0) as sim:
        with connect(sim.ws_url, options) as client:
            state = client.send_goal(Pose2D(1.0, 1.0, 0.0)).wait(30.0)
        assert state.status == GoalStatus.SUCCEEDED, state
        assert "navigator status" in state.message
        assert [g.source for g in sim.robot.goals.values()] == ["topic"]
    assert any("publishing the goal on /goal_pose" in n for n in seen)


def test_without_rosapi_an_unanswered_action_goal_falls_back_to_the_topic() -> None:
    seen, options = notes()
    sim_options = SimOptions(time_scale=50, action_server=False, rosapi=False)
    with BackgroundSimulator(sim_options, port=0) as sim:
        with connect(sim.ws_url + "?ack_timeout=0.3", options) as client:
            state = client.send_goal(Pose2D(1.0, 1.0, 0.0)).wait(30.0)
        assert state.status == GoalStatus.SUCCEEDED, state
    assert any("no /navigate_to_pose action server answered within 0.3 s" in n for n in seen)


def test_without_rosapi_an_answering_action_server_is_used() -> None:
    with BackgroundSimulator(SimOptions(time_scale=50, rosapi=False), port=0) as sim:
        # A generous wait for the answer: on a loaded machine 0.3 s could pass first.
        with connect(sim.ws_url + "?ack_timeout=5") as client:
            state = client.send_goal(Pose2D(1.0, 1.0, 0.0)).wait(30.0)
        assert state.status == GoalStatus.SUCCEEDED, state
        assert [g.source for g in sim.robot.goals.values()] == ["action"]


def test_a_forced_action_goal_with_no_server_times_out_clearly() -> None:
    options = SimOptions(time_scale=50, action_server=False)
    with BackgroundSimulator(options, port=0) as sim, connect(sim.ws_url + "?mode=action") as c:
        state = c.send_goal(Pose2D(1.0, 1.0), timeout_s=0.5).wait(10.0)
    assert state.status == GoalStatus.TIMED_OUT


def test_topic_mode_goal_and_cancel(sim: BackgroundSimulator) -> None:
    with connect(sim.ws_url + "?mode=topic") as client:
        state = client.send_goal(Pose2D(1.5, -1.0, 90.0)).wait(30.0)
        assert state.status == GoalStatus.SUCCEEDED, state
        handle = client.send_goal(Pose2D(8.0, 0.0, 0.0))
        wait_until(lambda: sim.robot.active is not None, what="topic goal running")
        handle.cancel()
        state = handle.wait(10.0)
    assert state.status == GoalStatus.CANCELED
    assert "cancel service" in state.message or "navigator status" in state.message


def test_ros1_type_names_and_topics(sim: BackgroundSimulator) -> None:
    with connect(sim.ws_url + "?ros=1") as client:
        state = client.send_goal(Pose2D(1.0, 2.0, 0.0)).wait(30.0)
    assert state.status == GoalStatus.SUCCEEDED, state
    assert [g.goal_id.split("-")[0] for g in sim.robot.goals.values()] == ["move_base_simple"]


@pytest.mark.parametrize(
    ("fault", "status", "words"),
    [
        ("drop", GoalStatus.FAILED, "connection lost mid-goal"),
        ("reject", GoalStatus.REJECTED, "Action goal was rejected"),
        ("stall", GoalStatus.TIMED_OUT, "deadline"),
        ("malformed", GoalStatus.FAILED, "malformed message"),
    ],
)
def test_faults_end_in_a_clear_status_within_the_deadline(
    fault: str, status: GoalStatus, words: str
) -> None:
    options = SimOptions(time_scale=20, fault=fault, fault_after_s=0.5)
    with BackgroundSimulator(options, port=0) as sim:
        t0 = time.monotonic()
        with connect(sim.ws_url) as client:
            state = client.send_goal(Pose2D(5.0, 0.0, 0.0), timeout_s=2.0).wait(10.0)
            assert time.monotonic() - t0 < 6.0  # the deadline is 2 s
            assert state.status == status, state
            assert words in state.message
            if fault != "reject":  # a cancel reaches the robot (for drop: on a new connection)
                wait_until(lambda: sim.robot.active is None, 5.0, "the robot stopped")


def test_a_refused_connection_fails_after_bounded_retries() -> None:
    options = ClientOptions(connect_attempts=3, backoff_s=0.05, connect_timeout_s=1.0)
    t0 = time.monotonic()
    with refused_port() as port, connect(f"ws://127.0.0.1:{port}", options) as client:
        state = client.send_goal(Pose2D(1.0, 0.0)).wait(10.0)
    assert state.status == GoalStatus.FAILED
    assert "after 3 attempt(s): connection refused" in state.message
    assert time.monotonic() - t0 < 3.0


def test_the_bearer_token_is_checked_on_the_handshake() -> None:
    token = Secret("t0ken")
    with BackgroundSimulator(SimOptions(time_scale=50), port=0, token=token) as sim:
        with connect(sim.ws_url, ClientOptions(token=token)) as client:
            assert client.send_goal(Pose2D(0.5, 0.0)).wait(30.0).status == GoalStatus.SUCCEEDED
        with connect(sim.ws_url, ClientOptions(token=Secret("wrong"))) as client:
            state = client.send_goal(Pose2D(0.5, 0.0)).wait(10.0)
        assert state.status == GoalStatus.FAILED and "401" in state.message
        assert "t0ken" not in state.message and "wrong" not in state.message


def test_no_token_in_the_clear_to_another_host() -> None:
    seen: list[str] = []
    options = ClientOptions(token=Secret("t"), allowed_hosts=("robot.local",), log=seen.append)
    for url, sent in (("ws://robot.local:9090", False), ("wss://robot.local:9090", True)):
        client = RosbridgeClient(parse_endpoint(url, ["robot.local"]), options)
        try:
            assert ("Authorization" in client._headers()) is sent  # noqa: SLF001
        finally:
            client.close()
    assert any("not sending the token" in n for n in seen)
    assert all(n != "t" for n in seen)


def test_unknown_rosbridge_options_are_refused() -> None:
    from vantage.core.robot import EndpointError

    with pytest.raises(EndpointError, match="unknown rosbridge option"):
        connect("ws://127.0.0.1:9090?colour=red")
    with pytest.raises(EndpointError, match="mode must be"):
        connect("ws://127.0.0.1:9090?mode=fast")


class FakeBridge:
    """A rosbridge that answers a goal with a feedback whose position is not a number."""

    def __init__(self) -> None:
        self.received: list[dict] = []
        self.server = ws_serve(self.handle, "127.0.0.1", 0, compression=None)
        self.port = self.server.socket.getsockname()[1]
        self.thread = threading.Thread(target=self.server.serve_forever, daemon=True)

    def handle(self, ws) -> None:
        for raw in ws:
            message = json.loads(raw)
            self.received.append(message)
            if message["op"] == "call_service":
                servers = {"action_servers": ["/navigate_to_pose"]}
                ws.send(json.dumps({"op": "service_response", "id": message["id"],
                                    "service": message["service"], "result": True,
                                    "values": servers}))  # fmt: skip
            if message["op"] == "send_action_goal":
                bad = {"current_pose": {"pose": {"position": {"x": "north", "y": 0},
                                                 "orientation": {"x": 0, "y": 0, "z": 0,
                                                                 "w": 1}}},
                       "distance_remaining": 1.0}  # fmt: skip
                ws.send(json.dumps({"op": "action_feedback", "id": message["id"],
                                    "action": message["action"], "values": bad}))  # fmt: skip

    def __enter__(self) -> FakeBridge:
        self.thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.server.shutdown()
        self.thread.join(5.0)


def test_a_malformed_feedback_fails_the_goal_and_sends_a_cancel() -> None:
    with FakeBridge() as bridge, connect(f"ws://127.0.0.1:{bridge.port}") as client:
        state = client.send_goal(Pose2D(1.0, 0.0)).wait(10.0)
        assert state.status == GoalStatus.FAILED
        assert "position.x: expected a number" in state.message
        wait_until(
            lambda: any(m["op"] == "cancel_action_goal" for m in bridge.received), 5.0,
            "a cancel",
        )  # fmt: skip


def test_a_robot_gone_mid_goal_fails_saying_no_cancel_could_be_sent() -> None:
    """The result must not promise a cancel the client could not deliver (a review found the
    goal saying "a cancel is being sent" beside a note that it could not reconnect)."""
    notes: list[str] = []
    options = ClientOptions(connect_timeout_s=1.0, connect_attempts=1, log=notes.append)
    sim = BackgroundSimulator(SimOptions(time_scale=1), port=0).start()
    try:
        with connect(sim.ws_url, options) as client:
            handle = client.send_goal(Pose2D(5.0, 0.0, 0.0), timeout_s=60.0)
            wait_until(lambda: handle.state().status == GoalStatus.ACTIVE, 30, "the goal active")
            sim.stop()  # the robot's server goes away mid-goal
            state = handle.wait(30.0)
    finally:
        sim.stop()
    assert state.status == GoalStatus.FAILED, state
    assert "connection lost mid-goal" in state.message
    assert "could not reconnect to send a cancel: the robot may still be moving" in state.message
    assert "being sent" not in state.message
