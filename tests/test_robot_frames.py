"""Frames of a robot goal (core/robot/frames.py): scene -> map -> base and back, quaternions."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from vantage.core.robot import (
    IDENTITY,
    Pose2D,
    RobotFrames,
    quaternion_from_yaw,
    wrap_deg,
    yaw_from_quaternion,
)

coord = st.floats(-1e3, 1e3, allow_nan=False)
yaw = st.floats(-720.0, 720.0, allow_nan=False)
poses = st.builds(Pose2D, coord, coord, yaw)
offsets = st.builds(Pose2D, st.floats(-2, 2), st.floats(-2, 2), yaw)


def close(a: Pose2D, b: Pose2D, tol: float = 1e-6) -> bool:
    return (
        math.hypot(a.x - b.x, a.y - b.y) <= tol * (1 + abs(a.x) + abs(a.y))
        and abs(wrap_deg(a.yaw_deg - b.yaw_deg)) <= 1e-6
    )


@given(yaw)
def test_wrap_is_the_same_direction_in_range(angle):
    w = wrap_deg(angle)
    assert -180.0 < w <= 180.0
    assert math.isclose(math.cos(math.radians(w)), math.cos(math.radians(angle)), abs_tol=1e-9)
    assert math.isclose(math.sin(math.radians(w)), math.sin(math.radians(angle)), abs_tol=1e-9)


@given(poses)
def test_a_pose_composed_with_its_inverse_is_the_identity(p):
    assert close(p.compose(p.inverse()), IDENTITY, 1e-9)
    assert close(p.inverse().compose(p), IDENTITY, 1e-9)


@given(poses, poses, poses)
def test_composition_is_associative(a, b, c):
    assert close(a.compose(b).compose(c), a.compose(b.compose(c)), 1e-7)


@given(poses, poses)
def test_scene_to_map_and_back(transform, p):
    frames = RobotFrames(map_from_scene=transform)
    assert close(frames.map_to_scene(frames.scene_to_map(p)), p, 1e-7)
    assert close(frames.scene_to_map(frames.map_to_scene(p)), p, 1e-7)


@given(poses, offsets, poses)
def test_the_base_goal_puts_the_camera_at_the_planned_pose(transform, offset, camera):
    frames = RobotFrames(map_from_scene=transform, camera_offset=offset)
    base = frames.base_for_camera(camera)
    assert close(frames.camera_for_base(base), camera, 1e-7)
    # The camera sits |offset| from the base, whatever the frames.
    cam_in_map = frames.scene_to_map(camera)
    assert math.isclose(
        base.distance_to(cam_in_map), math.hypot(offset.x, offset.y), rel_tol=1e-6, abs_tol=1e-6
    )


@given(yaw)
def test_quaternion_convention(angle):
    x, y, z, w = quaternion_from_yaw(angle)
    assert (x, y) == (0.0, 0.0)
    assert math.isclose(z, math.sin(math.radians(angle) / 2), abs_tol=1e-12)
    assert math.isclose(w, math.cos(math.radians(angle) / 2), abs_tol=1e-12)
    assert abs(wrap_deg(yaw_from_quaternion(x, y, z, w) - angle)) < 1e-9


def test_yaw_from_a_scaled_quaternion():
    q = [2 * v for v in quaternion_from_yaw(30.0)]
    assert yaw_from_quaternion(*q) == pytest.approx(30.0)


def test_a_non_identity_transform_by_hand_scene_to_map():
    # The scene's origin sits at (10, 5) in the map, its +x axis along the map's +y.
    frames = RobotFrames(map_from_scene=Pose2D(10.0, 5.0, 90.0))
    p = frames.scene_to_map(Pose2D(1.0, 0.0, 0.0))
    assert (p.x, p.y, p.yaw_deg) == pytest.approx((10.0, 6.0, 90.0))
    p = frames.scene_to_map(Pose2D(0.0, 2.0, 45.0))
    assert (p.x, p.y, p.yaw_deg) == pytest.approx((8.0, 5.0, 135.0))


def test_a_non_identity_transform_by_hand_map_to_scene():
    frames = RobotFrames(map_from_scene=Pose2D(10.0, 5.0, 90.0))
    p = frames.map_to_scene(Pose2D(10.0, 6.0, 90.0))
    assert (p.x, p.y, p.yaw_deg) == pytest.approx((1.0, 0.0, 0.0), abs=1e-12)
    p = frames.map_to_scene(Pose2D(8.0, 5.0, 135.0))
    assert (p.x, p.y, p.yaw_deg) == pytest.approx((0.0, 2.0, 45.0), abs=1e-12)


def test_camera_offset_by_hand_both_ways():
    # Camera 0.3 m ahead of and 0.1 m left of the base, turned 90 deg left of the heading.
    frames = RobotFrames(
        map_from_scene=Pose2D(10.0, 5.0, 90.0), camera_offset=Pose2D(0.3, 0.1, 90.0)
    )
    # Planned camera: scene (1, 0) looking along scene +x = map (10, 6) looking along map +y.
    base = frames.base_for_camera(Pose2D(1.0, 0.0, 0.0))
    # The base heads along map +x (camera yaw 90 = base yaw + 90), so the camera is at
    # base + (0.3, 0.1) and the base at (9.7, 5.9).
    assert (base.x, base.y, base.yaw_deg) == pytest.approx((9.7, 5.9, 0.0), abs=1e-12)
    camera = frames.camera_for_base(Pose2D(9.7, 5.9, 0.0))
    assert (camera.x, camera.y, camera.yaw_deg) == pytest.approx((1.0, 0.0, 0.0), abs=1e-12)


def test_from_lists_reads_the_file_form():
    frames = RobotFrames.from_lists([1, 2, 370], [0.2, 0, -90])
    assert frames.map_from_scene == Pose2D(1.0, 2.0, 10.0)
    assert frames.camera_offset == Pose2D(0.2, 0.0, -90.0)
