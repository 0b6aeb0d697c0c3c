"""What is checked before anything is sent (core/robot/safety.py): hosts, token, floor, deadline."""

from __future__ import annotations

import math
import pickle
from dataclasses import replace

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vantage.core.model.scene import CameraRules, Floor, Obstacle, Scene, Sensor, Walk, Wall
from vantage.core.robot import (
    TOKEN_ENV,
    ClientOptions,
    EndpointError,
    GoalOutsideFloor,
    Pose2D,
    Secret,
    check_goal_in_scene,
    goal_deadline_s,
    is_loopback,
    parse_endpoint,
    token_from_env,
)
from vantage.core.robot.safety import ALLOW_HOST_CLI, base_clearance_m, clearance_warning


@pytest.mark.parametrize(
    "host", ["127.0.0.1", "127.2.3.4", "localhost", "LOCALHOST", "::1", "[::1]", "a.localhost"]
)
def test_loopback_hosts(host: str) -> None:
    assert is_loopback(host)


@pytest.mark.parametrize("host", ["192.168.1.20", "robot.local", "10.0.0.1", "8.8.8.8", "::2"])
def test_other_hosts_are_not_loopback(host: str) -> None:
    assert not is_loopback(host)


def test_loopback_endpoints_parse_with_their_options() -> None:
    e = parse_endpoint("ws://127.0.0.1:9090?mode=topic&ros=1")
    assert (e.scheme, e.host, e.port, e.path) == ("ws", "127.0.0.1", 9090, "/")
    assert e.query == {"mode": "topic", "ros": "1"}
    assert e.display == "ws://127.0.0.1:9090/"
    assert parse_endpoint("http://[::1]:8081/api").display == "http://[::1]:8081/api"
    assert parse_endpoint("sim://?seed=3").query == {"seed": "3"}


def test_other_hosts_need_to_be_allowed() -> None:
    with pytest.raises(EndpointError, match="ClientOptions.allowed_hosts") as info:
        parse_endpoint("ws://192.168.1.20:9090")
    assert "--allow-host" not in str(info.value)  # the library is not the CLI
    with pytest.raises(EndpointError, match="pass --allow-host 192.168.1.20, or list it"):
        parse_endpoint("ws://192.168.1.20:9090", how_to_allow=ALLOW_HOST_CLI)
    assert parse_endpoint("ws://192.168.1.20:9090", ["192.168.1.20"]).host == "192.168.1.20"
    assert parse_endpoint("wss://Robot.Local", ["robot.local"]).host == "robot.local"
    assert parse_endpoint("ws://127.0.0.1:80").port == 80  # said in so many words: taken


@pytest.mark.parametrize(
    ("url", "problem"),
    [
        ("ftp://127.0.0.1", "unknown scheme"),
        ("127.0.0.1:9090", "unknown scheme"),
        ("ws://user:pw@127.0.0.1:9090", "must not carry credentials"),
        ("ws://:9090", "names no host"),
        ("ws://127.0.0.1:99999", "not a valid URL"),
        # A review: port 0 was tried three times, no port quietly meant 80.
        ("ws://127.0.0.1:0", "port 0 is no robot's port"),
        ("ws://127.0.0.1", r"names no port: rosbridge listens on 9090 \(ws://127.0.0.1:9090/?\)"),
        ("http://127.0.0.1/api", "names no port: give the JSON API's port"),
    ],
)
def test_bad_endpoints(url: str, problem: str) -> None:
    with pytest.raises(EndpointError, match=problem):
        parse_endpoint(url)


def test_the_token_is_never_shown() -> None:
    token = Secret("s3cret-value")
    options = ClientOptions(token=token)
    for text in (repr(token), str(token), f"{token}", repr(options)):
        assert "s3cret" not in text
    with pytest.raises(TypeError):
        pickle.dumps(token)
    assert token.reveal() == "s3cret-value"


def test_the_token_comes_from_the_environment() -> None:
    assert token_from_env(environ={}) is None
    assert token_from_env(environ={TOKEN_ENV: "  "}) is None
    token = token_from_env(environ={TOKEN_ENV: "abc"})
    assert token is not None and token.reveal() == "abc"
    assert token_from_env("OTHER", environ={"OTHER": "x"}).reveal() == "x"  # type: ignore[union-attr]


def test_the_token_goes_only_over_tls_or_to_loopback() -> None:
    options = ClientOptions(token=Secret("t"), allowed_hosts=("robot.local",))
    assert options.token_for(parse_endpoint("ws://127.0.0.1:9090")) is not None
    assert options.token_for(parse_endpoint("http://localhost:8081")) is not None
    assert options.token_for(parse_endpoint("wss://robot.local", ["robot.local"])) is not None
    assert options.token_for(parse_endpoint("https://robot.local", ["robot.local"])) is not None
    assert options.token_for(parse_endpoint("ws://robot.local:9090", ["robot.local"])) is None
    assert options.token_for(parse_endpoint("http://robot.local:80", ["robot.local"])) is None


def test_the_deadline_grows_with_the_distance() -> None:
    options = ClientOptions(deadline_base_s=30.0, deadline_speed_m_s=0.1)
    assert goal_deadline_s(options, 0.0) == 30.0
    assert goal_deadline_s(options, 5.0) == pytest.approx(80.0)
    assert goal_deadline_s(options, 10.0) > goal_deadline_s(options, 5.0)
    assert goal_deadline_s(options, None) == pytest.approx(230.0)  # unknown: as 20 m
    assert goal_deadline_s(options.with_changes(goal_timeout_s=7.0), 100.0) == 7.0


SCENE = Scene(
    sensor=Sensor(),
    walks=(Walk("w", (2.0, 2.0), (6.0, 2.0)),),
    floor=Floor(
        outline=((0.0, 0.0), (10.0, 0.0), (10.0, 8.0), (0.0, 8.0)),
        obstacles=(Obstacle(((4.0, 4.0), (6.0, 4.0), (6.0, 6.0), (4.0, 6.0))),),
    ),
    # Camera mount rules (a zone, walls only) do not bind a robot on the floor.
    cameras=CameraRules(mount="walls", zones=(((0.0, 0.0), (1.0, 0.0), (1.0, 1.0)),)),
)


def test_goals_on_the_open_floor_pass() -> None:
    check_goal_in_scene(SCENE, Pose2D(3.0, 6.0, 0.0), Pose2D(3.2, 6.0, 0.0))


@pytest.mark.parametrize(
    ("base", "camera", "what"),
    [
        (Pose2D(11.0, 6.0), Pose2D(3.0, 6.0), "robot base"),
        (Pose2D(3.0, 6.0), Pose2D(3.0, -0.5), "camera"),
        (Pose2D(5.0, 5.0), Pose2D(3.0, 6.0), "robot base"),  # inside the obstacle
        (Pose2D(3.0, float("nan")), Pose2D(3.0, 6.0), "not a finite pose"),
    ],
)
def test_goals_off_the_floor_or_in_obstacles_fail(base: Pose2D, camera: Pose2D, what: str) -> None:
    with pytest.raises(GoalOutsideFloor, match=what):
        check_goal_in_scene(SCENE, base, camera)


def test_the_clearance_is_the_distance_to_the_nearest_wall_obstacle_or_edge() -> None:
    assert base_clearance_m(SCENE, Pose2D(3.0, 6.0)) == pytest.approx(1.0)  # the obstacle's side
    assert base_clearance_m(SCENE, Pose2D(0.05, 2.0)) == pytest.approx(0.05)  # the outline
    walled = SCENE.with_changes(floor=replace(SCENE.floor, walls=(Wall((2.0, 0.0), (2.0, 3.0)),)))
    assert base_clearance_m(walled, Pose2D(2.3, 1.0)) == pytest.approx(0.3)
    assert base_clearance_m(Scene(sensor=Sensor(), walks=()), Pose2D(0.0, 0.0)) == math.inf


@settings(max_examples=200, deadline=None)
@given(st.floats(0.0, 10.0), st.floats(0.0, 8.0))
def test_on_an_empty_room_the_clearance_is_the_distance_to_the_nearest_side(x, y) -> None:
    room = Scene(sensor=Sensor(), walks=(), floor=Floor(outline=SCENE.floor.outline))
    assert base_clearance_m(room, Pose2D(x, y)) == pytest.approx(min(x, y, 10 - x, 8 - y), abs=1e-9)


def test_a_goal_closer_to_a_wall_than_the_robot_is_wide_is_warned() -> None:
    on_wall = clearance_warning(SCENE, Pose2D(0.0, 2.0), 0.2)
    assert on_wall is not None
    assert "is 0.00 m from a wall or the floor's edge, closer than the robot's radius 0.20 m" in (
        on_wall
    )
    assert clearance_warning(SCENE, Pose2D(3.0, 6.0), 0.2) is None
    assert clearance_warning(SCENE, Pose2D(0.15, 2.0), 0.1) is None  # a smaller robot fits
