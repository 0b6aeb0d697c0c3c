"""The frustum's floor footprint, the renderer's camera frame and the floor picking helpers."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from vantage.core.floorplan.mounting import points_in_polygon
from vantage.core.model import (
    camera_footprint,
    camera_rotation,
    distances_to_segments,
    floor_point,
    footprint_area,
    prism_mesh,
    rotation_to_wxyz,
    wxyz_to_rotation,
    yaw_pitch_from_rotation,
    yaw_rotation,
)
from vantage.core.model.scene import CameraPose, Sensor

SENSOR = Sensor(focal_length_mm=4.0, sensor_diagonal_mm=6.0, aspect_ratio=16 / 9)

yaws = st.floats(-180.0, 180.0)
pitches = st.floats(-89.0, 89.0)


def _project(pose: CameraPose, points_xy: np.ndarray) -> np.ndarray:
    """Normalised image coordinates (x right, y down, divided by depth) of floor points."""
    rot = camera_rotation(pose.yaw_deg, pose.pitch_deg)
    world = np.concatenate([points_xy, np.zeros((len(points_xy), 1))], axis=1)
    cam = (world - np.array(pose.position)) @ rot  # rows: camera-frame coordinates
    return cam[:, :2] / cam[:, 2:3], cam[:, 2]


def test_rotation_is_opencv_frame_of_the_design_axes():
    # yaw 90 (looking +y), pitch -30: forward is the design's optical axis, +y is image down.
    rot = camera_rotation(90.0, -30.0)
    c, s = math.cos(math.radians(-30)), math.sin(math.radians(-30))
    np.testing.assert_allclose(rot[:, 2], [0.0, c, s], atol=1e-12)  # forward
    np.testing.assert_allclose(rot[:, 0], [1.0, 0.0, 0.0], atol=1e-12)  # right = (sin, -cos, 0)
    assert rot[2, 1] < 0  # image down points towards the floor
    np.testing.assert_allclose(rot @ rot.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(rot) == pytest.approx(1.0)


@given(yaws, pitches)
def test_rotation_round_trips_through_quaternion_and_angles(yaw, pitch):
    rot = camera_rotation(yaw, pitch)
    np.testing.assert_allclose(wxyz_to_rotation(rotation_to_wxyz(rot)), rot, atol=1e-9)
    y2, p2 = yaw_pitch_from_rotation(rot)
    assert p2 == pytest.approx(pitch, abs=1e-7)
    assert math.cos(math.radians(y2 - yaw)) == pytest.approx(1.0, abs=1e-9)
    np.testing.assert_allclose(yaw_rotation(yaw) @ camera_rotation(0.0, pitch), rot, atol=1e-12)


def test_straight_down_keeps_yaw_from_image_right():
    y, p = yaw_pitch_from_rotation(camera_rotation(30.0, -90.0))
    assert (y, p) == (pytest.approx(30.0), pytest.approx(-90.0))


def test_looking_straight_down_gives_the_image_rectangle():
    h = 3.0
    pose = CameraPose("c", (2.0, 5.0, h), yaw_deg=0.0, pitch_deg=-90.0)
    poly = camera_footprint(pose, SENSOR)
    # Yaw 0 looking down: image right is -y, image up is +x.
    half_y = h * math.tan(SENSOR.hfov_rad / 2)
    half_x = h * math.tan(SENSOR.vfov_rad / 2)
    assert poly[:, 0].min() == pytest.approx(2.0 - half_x)
    assert poly[:, 0].max() == pytest.approx(2.0 + half_x)
    assert poly[:, 1].min() == pytest.approx(5.0 - half_y)
    assert poly[:, 1].max() == pytest.approx(5.0 + half_y)
    assert footprint_area(poly) == pytest.approx(4 * half_x * half_y)


def test_tilted_camera_gives_the_expected_trapezoid():
    # Pitch -45 at 2 m, 90 x 60 degree lens: near edge at 2 tan(45-30), far edge at 2 tan(45+30).
    lens = Sensor(focal_length_mm=1.0, sensor_diagonal_mm=2.0, aspect_ratio=16 / 9)
    pose = CameraPose("c", (0.0, 0.0, 2.0), yaw_deg=0.0, pitch_deg=-45.0)
    poly = camera_footprint(pose, lens)
    half_v = math.degrees(lens.vfov_rad / 2)
    assert poly[:, 0].min() == pytest.approx(2 * math.tan(math.radians(45 - half_v)))
    assert poly[:, 0].max() == pytest.approx(2 * math.tan(math.radians(45 + half_v)))
    # Left-right symmetric about the yaw direction.
    assert poly[:, 1].max() == pytest.approx(-poly[:, 1].min())


def test_horizon_rays_stop_at_max_range():
    pose = CameraPose("c", (0.0, 0.0, 2.7), yaw_deg=45.0, pitch_deg=0.0)
    poly = camera_footprint(pose, SENSOR, max_range_m=25.0)
    r = np.hypot(poly[:, 0], poly[:, 1])
    assert r.max() == pytest.approx(25.0)
    assert footprint_area(poly) > 0
    # The fan opens in the yaw direction.
    centroid = poly.mean(axis=0)
    assert math.degrees(math.atan2(centroid[1], centroid[0])) == pytest.approx(45.0, abs=1.0)


def test_camera_below_floor_sees_no_floor():
    assert camera_footprint(CameraPose("c", (0, 0, 0.0), 0.0, -30.0), SENSOR).shape == (0, 2)


@settings(max_examples=60, deadline=None)
@given(
    yaws,
    st.floats(-89.0, -1.0),
    st.floats(0.5, 10.0),
    st.floats(2.0, 25.0),
    st.floats(5.0, 100.0),
)
def test_footprint_is_seen_and_within_range(yaw, pitch, height, focal, max_range):
    lens = Sensor(focal_length_mm=focal, sensor_diagonal_mm=6.0, aspect_ratio=4 / 3)
    pose = CameraPose("c", (1.0, -2.0, height), yaw, pitch)
    poly = camera_footprint(pose, lens, max_range_m=max_range)
    depression = math.radians(-pitch) + lens.vfov_rad / 2  # of the bottom edge's centre
    nearest = height / math.tan(depression) if depression < math.pi / 2 else 0.0
    if nearest > max_range:
        assert len(poly) == 0  # the camera sees the floor only beyond the range
        return
    assume(nearest < 0.99 * max_range)
    assert len(poly) >= 3
    reach = np.hypot(poly[:, 0] - 1.0, poly[:, 1] + 2.0)
    assert reach.max() <= max_range * (1 + 1e-9)
    # Every vertex is in front of the camera and inside the image: the polygon is floor it images.
    uv, depth = _project(pose, poly)
    assert (depth > 0).all()
    tx, ty = math.tan(lens.hfov_rad / 2), math.tan(lens.vfov_rad / 2)
    assert (np.abs(uv[:, 0]) <= tx * (1 + 1e-6) + 1e-9).all()
    assert (np.abs(uv[:, 1]) <= ty * (1 + 1e-6) + 1e-9).all()
    assert footprint_area(poly) > 0


@settings(max_examples=40, deadline=None)
@given(yaws, st.floats(-80.0, -20.0), st.floats(1.0, 6.0))
def test_floor_under_the_optical_axis_is_inside_the_footprint(yaw, pitch, height):
    pose = CameraPose("c", (0.0, 0.0, height), yaw, pitch)
    poly = camera_footprint(pose, SENSOR)
    hit = floor_point(pose.position, camera_rotation(yaw, pitch)[:, 2])
    assert hit is not None
    if math.hypot(*hit) < 59.0:
        assert points_in_polygon(np.array([hit]), poly)[0]


def test_floor_point_and_segment_distance():
    assert floor_point((1.0, 2.0, 4.0), (0.0, 1.0, -2.0)) == pytest.approx((1.0, 4.0))
    assert floor_point((0.0, 0.0, 4.0), (0.0, 0.0, 1.0)) is None
    assert floor_point((0.0, 0.0, 4.0), (1.0, 0.0, 0.0)) is None
    d = distances_to_segments((1.0, 1.0), np.array([[0, 0], [5, 5]]), np.array([[2, 0], [6, 5]]))
    np.testing.assert_allclose(d, [1.0, math.hypot(4, 4)])


def test_prism_of_concave_polygon_is_closed_with_the_right_volume():
    trimesh = pytest.importorskip("trimesh")
    l_shape = [(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)]
    vertices, faces = prism_mesh(l_shape, 1.5)
    mesh = trimesh.Trimesh(vertices, faces, process=True)
    assert mesh.is_watertight
    assert mesh.volume == pytest.approx(3.0 * 1.5)
    # Clockwise input winds the same way.
    cw = trimesh.Trimesh(*prism_mesh(l_shape[::-1], 1.5), process=True)
    assert cw.volume == pytest.approx(4.5)


def test_bounds_clip_the_footprint_to_a_box():
    pose = CameraPose("c", (5.0, 5.0, 3.0), yaw_deg=0.0, pitch_deg=-10.0)
    poly = camera_footprint(pose, SENSOR, bounds=(0.0, 0.0, 12.0, 10.0))
    assert poly[:, 0].max() == pytest.approx(12.0)
    assert poly[:, 1].min() >= -1e-9 and poly[:, 1].max() <= 10.0 + 1e-9
    full = camera_footprint(pose, SENSOR)
    assert footprint_area(poly) < footprint_area(full)
    assert camera_footprint(pose, SENSOR, bounds=(-9.0, 0.0, -8.0, 1.0)).shape == (0, 2)
