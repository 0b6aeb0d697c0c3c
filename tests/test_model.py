"""Worked examples of the observability model (DESIGN.md section 3), checked by hand geometry."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scenes

from vantage.core.model.observability import (
    DORI_CLASSES,
    camera_axes,
    dori_class,
    pair_terms,
    scene_objective,
    scene_pair_terms,
    walk_arrays,
)
from vantage.core.model.scene import CameraPose, Sensor
from vantage.core.objective.evaluate import evaluate


def one_pair(scene, x, y, z, yaw_deg, pitch_deg=0.0):
    """Pair terms of one camera against the scene's walks, as plain (N,) arrays."""
    t = scene_pair_terms(
        scene,
        np.array([[x, y, z]], dtype=float),
        np.radians([yaw_deg]),
        np.radians([pitch_deg]),
    )
    return {k: getattr(t, k)[0] for k in t.__dataclass_fields__ if getattr(t, k) is not None}


# --- sensor geometry ---------------------------------------------------------------------------


def test_sensor_3_4_5_geometry():
    # ra = 4/3 and a 10 mm diagonal is the 3-4-5 triangle: 8 mm x 6 mm exactly.
    s = scenes.sensor(f=4.0, w=10.0, ra=4 / 3)
    assert s.sensor_width_mm == pytest.approx(8.0, rel=1e-14)
    assert s.sensor_height_mm == pytest.approx(6.0, rel=1e-14)
    assert s.hfov_rad == pytest.approx(math.pi / 2, rel=1e-14)  # 2 atan(8 / 8)
    assert s.vfov_rad == pytest.approx(2 * math.atan(6 / 8), rel=1e-14)


@pytest.mark.parametrize("f", [4.0, 6.0])
def test_sensor_16_9_geometry(f):
    # diagonal 6 mm at 16:9: diag^2 = (16k)^2 + (9k)^2 = 337 k^2, so k = 6 / sqrt(337).
    s = scenes.sensor(f=f, w=6.0, ra=16 / 9)
    k = 6.0 / math.sqrt(337.0)
    assert s.sensor_width_mm == pytest.approx(16 * k, rel=1e-14)
    assert s.sensor_height_mm == pytest.approx(9 * k, rel=1e-14)
    assert math.hypot(s.sensor_width_mm, s.sensor_height_mm) == pytest.approx(6.0, rel=1e-14)
    assert s.hfov_rad == pytest.approx(2 * math.atan(8 * k / f), rel=1e-14)
    assert s.vfov_rad == pytest.approx(2 * math.atan(4.5 * k / f), rel=1e-14)
    # Longer lens, narrower field.
    assert scenes.sensor(f=f + 2).hfov_rad < s.hfov_rad


def test_d0_is_ra_l_f_over_w():
    s = scenes.sensor(f=4.0, w=10.0, ra=4 / 3)
    # 4/3 * 6 m * 4 mm / 10 mm = 3.2 m
    assert s.d0(6.0) == pytest.approx(3.2, rel=1e-14)
    scene = scenes.planar_scene([scenes.walk(1, (0, 0), (6, 0)), scenes.walk(2, (1, 1), (4, 5))], s)
    arrays = walk_arrays(scene)
    np.testing.assert_allclose(arrays.d0, [3.2, 4 / 3 * 5 * 4 / 10], rtol=1e-14)
    np.testing.assert_allclose(arrays.length, [6.0, 5.0], rtol=1e-14)
    np.testing.assert_allclose(arrays.centre, [[3, 0], [2.5, 3]], rtol=1e-14)


def test_camera_axes_follow_design_conventions():
    psi, tau = math.radians(30.0), math.radians(-20.0)
    a, r, u = (x[0] for x in camera_axes(np.array([psi]), np.array([tau])))
    np.testing.assert_allclose(
        a, [math.cos(tau) * math.cos(psi), math.cos(tau) * math.sin(psi), math.sin(tau)]
    )
    np.testing.assert_allclose(r, [math.sin(psi), -math.cos(psi), 0.0])
    np.testing.assert_allclose(u, np.cross(r, a), atol=1e-15)
    assert u[2] > 0  # image up points upward for a camera that is not upside down


# --- the single-walk optimum and its edges ----------------------------------------------------


@pytest.mark.parametrize("angle_deg", [0.0, 37.0, 90.0, 143.5, -61.0])
@pytest.mark.parametrize("view_check", ["path", "body"])
def test_q_is_one_at_the_planar_optimum(angle_deg, view_check):
    s = scenes.sensor()
    w = scenes.rotated_walk(1, (3.0, -2.0), 4.0, math.radians(angle_deg))
    scene = scenes.planar_scene([w], s).with_changes(view_check=view_check)
    for side in (1, -1):
        pose = scenes.planar_optimum(w, s, side)
        t = one_pair(scene, *pose.position, pose.yaw_deg)
        assert t["in_view"][0]
        assert t["distance"][0] == pytest.approx(scenes.d0_of(s, 4.0), rel=1e-12)
        assert t["cos_theta"][0] == pytest.approx(1.0, abs=1e-12)
        assert t["cos_phi"][0] == pytest.approx(1.0, abs=1e-12)
        assert t["q"][0] == pytest.approx(1.0, abs=1e-12)


def test_q_drops_to_zero_just_inside_d0():
    s = scenes.sensor()
    w = scenes.walk(1, (-2.0, 0.0), (2.0, 0.0))
    scene = scenes.planar_scene([w], s)
    d0 = scenes.d0_of(s, 4.0)
    inside = one_pair(scene, 0.0, -d0 * (1 - 1e-6), scenes.AIM, 90.0)
    outside = one_pair(scene, 0.0, -d0 * (1 + 1e-6), scenes.AIM, 90.0)
    assert inside["in_view"][0] and not inside["beyond_d0"][0]
    assert inside["q"][0] == 0.0
    assert outside["beyond_d0"][0]
    assert outside["q"][0] == pytest.approx((1 / (1 + 1e-6)) ** 2, rel=1e-12)


@pytest.mark.parametrize("view_check", ["path", "body"])
def test_q_drops_to_zero_when_an_endpoint_leaves_the_hfov(view_check):
    # Camera on the -y side looking +y at a walk along x. Turning left by delta moves the
    # right-hand endpoint (l/2, 0) to an angle atan(l / 2D) + delta right of the axis.
    s = scenes.sensor()
    length, D = 4.0, 6.5
    w = scenes.walk(1, (-length / 2, 0.0), (length / 2, 0.0))
    scene = scenes.planar_scene([w], s).with_changes(view_check=view_check)
    edge = s.hfov_rad / 2 - math.atan(length / 2 / D)
    for eps, seen in ((-1e-6, True), (1e-6, False)):
        delta = edge + eps
        t = one_pair(scene, 0.0, -D, scenes.AIM, 90.0 + math.degrees(delta))
        assert bool(t["in_view"][0]) is seen
        if seen:
            expected = (scenes.d0_of(s, length) / D) ** 2 * 1.0 * math.cos(delta)
            assert t["q"][0] == pytest.approx(expected, rel=1e-12)
        else:
            assert t["q"][0] == 0.0
    # Same on the other side (turning right pushes the left endpoint out).
    t = one_pair(scene, 0.0, -D, scenes.AIM, 90.0 - math.degrees(edge + 1e-6))
    assert t["q"][0] == 0.0


def test_q_is_zero_when_the_body_leaves_the_vfov():
    # A level camera at aim height, close enough that the feet (1 m below the axis) fall
    # outside the vertical half-angle at the endpoints' distance.
    s = scenes.sensor(f=4.0, w=6.0, ra=16 / 9)
    length = 0.5
    w = scenes.walk(1, (-length / 2, 0.0), (length / 2, 0.0))
    tan_v = math.tan(s.vfov_rad / 2)
    # Endpoint depth along the axis is D; feet at -1.0 m: in view iff 1.0 <= tan_v * D.
    d_edge = 1.0 / tan_v
    assert d_edge > scenes.d0_of(s, length)  # the vfov, not d0, is what bites here
    body = scenes.planar_scene([w], s).with_changes(view_check="body")
    path = scenes.planar_scene([w], s)
    near = one_pair(body, 0.0, -d_edge * (1 - 1e-6), scenes.AIM, 90.0)
    far = one_pair(body, 0.0, -d_edge * (1 + 1e-6), scenes.AIM, 90.0)
    assert not near["in_view"][0] and near["q"][0] == 0.0
    assert far["in_view"][0] and far["q"][0] > 0.0
    # The planar (path) check ignores the body and keeps the walk in view.
    assert one_pair(path, 0.0, -d_edge * (1 - 1e-6), scenes.AIM, 90.0)["q"][0] > 0.0


def test_diagonal_walk_cos_theta_uses_the_path_normal():
    # Walk (0,0) -> (4,4): normal (-1, 1)/sqrt2, centre (2,2). Camera at (5,0).
    s = scenes.sensor(f=2.0, w=6.0, ra=16 / 9)
    w = scenes.walk(1, (0.0, 0.0), (4.0, 4.0))
    scene = scenes.planar_scene([w], s)
    yaw = 142.0
    t = one_pair(scene, 5.0, 0.0, scenes.AIM, yaw)
    vx, vy = 2.0 - 5.0, 2.0 - 0.0
    d = math.hypot(vx, vy)  # sqrt(13)
    cos_theta = abs(-vx + vy) / math.sqrt(2) / d  # |(-1,1)/sqrt2 . (-3,2)| / sqrt13 = 5/sqrt26
    assert cos_theta == pytest.approx(5 / math.sqrt(26))
    cos_phi = (math.cos(math.radians(yaw)) * vx + math.sin(math.radians(yaw)) * vy) / d
    assert t["distance"][0] == pytest.approx(d, rel=1e-14)
    assert t["cos_theta"][0] == pytest.approx(cos_theta, rel=1e-14)
    assert t["cos_phi"][0] == pytest.approx(cos_phi, rel=1e-14)
    # A typeset numerator without the normal's sign structure, |n_x v_x - n_y v_y|, would give
    # 1/sqrt26 here; the two differ on a diagonal walk (they agree on axis-aligned ones).
    assert abs(t["cos_theta"][0] - 1 / math.sqrt(26)) > 0.5
    d0 = scenes.d0_of(s, 4 * math.sqrt(2))
    assert d > d0 and t["in_view"][0]
    assert t["q"][0] == pytest.approx((d0 / d) ** 2 * cos_theta * cos_phi, rel=1e-13)


def test_mounted_camera_cos_theta_and_phi_are_3d():
    # Same diagonal walk, camera 2.7 m high pitched down at the aim point: |v| is 3D.
    s = scenes.sensor(f=2.0)
    w = scenes.walk(1, (0.0, 0.0), (4.0, 4.0))
    scene = scenes.mounted_scene([w], s)
    v = np.array([2.0 - 5.0, 2.0 - 0.0, scenes.AIM - scenes.MOUNT])
    d = float(np.linalg.norm(v))
    yaw = math.atan2(v[1], v[0])
    pitch = math.atan2(v[2], math.hypot(v[0], v[1]))
    t = one_pair(scene, 5.0, 0.0, scenes.MOUNT, math.degrees(yaw), math.degrees(pitch))
    assert t["distance"][0] == pytest.approx(d)
    assert t["cos_theta"][0] == pytest.approx((5 / math.sqrt(2)) / d, rel=1e-13)
    assert t["cos_phi"][0] == pytest.approx(1.0, abs=1e-13)  # looking straight at P_j


# --- pixel density and DORI --------------------------------------------------------------------


@pytest.mark.parametrize(("name", "threshold"), DORI_CLASSES)
def test_pixels_per_metre_and_dori_thresholds(name, threshold):
    # 3-4-5 sensor at f = 4: tan(hfov/2) = 1, so px/m = W / (2 d) and d = W / (2 px/m).
    s = scenes.sensor(f=4.0, w=10.0, ra=4 / 3, res=(2000, 1500))
    w = scenes.walk(1, (-0.05, 0.0), (0.05, 0.0))
    scene = scenes.planar_scene([w], s)
    d = 2000 / (2 * threshold)
    t = one_pair(scene, 0.0, -d, scenes.AIM, 90.0)
    assert t["pixels_per_m"][0] == pytest.approx(threshold, rel=1e-13)
    assert dori_class(threshold) == name
    assert dori_class(threshold * (1 + 1e-9)) == name
    names = [n for n, _ in DORI_CLASSES] + ["none"]
    assert dori_class(threshold * (1 - 1e-9)) == names[names.index(name) + 1]


def test_dori_threshold_values_and_extremes():
    assert [t for _, t in DORI_CLASSES] == [250.0, 125.0, 62.5, 25.0, 12.5]
    assert dori_class(1e6) == "identify"
    assert dori_class(12.4) == "none"
    assert dori_class(0.0) == "none"


def test_pixels_per_metre_uses_the_cameras_own_lens():
    s = scenes.sensor(f=4.0, w=6.0)
    w = scenes.walk(1, (-1.0, 0.0), (1.0, 0.0))
    scene = scenes.planar_scene([w], s)
    d = 7.0
    t = one_pair(scene, 0.0, -d, scenes.AIM, 90.0)
    assert t["pixels_per_m"][0] == pytest.approx(1920 / (2 * d * math.tan(s.hfov_rad / 2)))
    tele = Sensor(focal_length_mm=12.0, sensor_diagonal_mm=6.0, aspect_ratio=16 / 9)
    p = evaluate(scene, [CameraPose("c", (0.0, -d, scenes.AIM), 90.0, 0.0, sensor=tele)])
    assert p.walks[0].pixels_per_m == pytest.approx(1920 / (2 * d * math.tan(tele.hfov_rad / 2)))


# --- scene objectives --------------------------------------------------------------------------


def test_scene_objective_best_and_sum_by_hand():
    q = np.array([[0.2, 0.9, 0.0], [0.6, 0.1, 0.0]])
    w = np.array([1.0, 2.0, 0.5])
    best, best_n = scene_objective(q, w, "best")
    total, total_n = scene_objective(q, w, "sum")
    assert best == pytest.approx(1.0 * 0.6 + 2.0 * 0.9 + 0.5 * 0.0)
    assert best_n == pytest.approx(best / 3.5)
    assert total == pytest.approx(1.0 * 0.8 + 2.0 * 1.0 + 0.0)
    assert total_n == pytest.approx(total / (2 * 3.5))
    with pytest.raises(ValueError):
        scene_objective(q, w, "mean")


def test_evaluate_two_cameras_each_on_its_walks_optimum():
    s = scenes.sensor()
    w1 = scenes.walk(1, (0.0, 0.0), (4.0, 0.0), weight=1.0)
    w2 = scenes.rotated_walk(2, (20.0, 10.0), 3.0, math.radians(60.0), weight=3.0)
    scene = scenes.planar_scene([w1, w2], s)
    p1 = scenes.planar_optimum(w1, s, 1)
    p2 = scenes.planar_optimum(w2, s, -1)
    poses = [
        CameraPose("a", p1.position, p1.yaw_deg),
        CameraPose("b", p2.position, p2.yaw_deg),
    ]
    terms = scene_pair_terms(
        scene,
        np.array([p.position for p in poses]),
        np.radians([p.yaw_deg for p in poses]),
        np.zeros(2),
    )
    q = terms.q
    assert q[0, 0] == pytest.approx(1.0) and q[1, 1] == pytest.approx(1.0)
    best = evaluate(scene, poses, objective="best")
    assert best.objective_value == pytest.approx(1.0 + 3.0)
    assert best.normalized == pytest.approx(1.0)
    assert [c.walk_ids for c in best.cameras] == [("p1",), ("p2",)]
    summed = evaluate(scene, poses, objective="sum")
    expected = 1.0 * (q[0, 0] + q[1, 0]) + 3.0 * (q[0, 1] + q[1, 1])
    assert summed.objective_value == pytest.approx(expected)
    assert summed.normalized == pytest.approx(expected / (2 * 4.0))
    # One camera alone: both objectives agree and normalise by the same sum of weights.
    alone = evaluate(scene, poses[:1], objective="sum")
    assert alone.objective_value == pytest.approx(evaluate(scene, poses[:1]).objective_value)
    assert alone.normalized == pytest.approx(q[0] @ np.array([1.0, 3.0]) / 4.0)


def test_pair_terms_lens_overrides_per_camera():
    s = scenes.sensor(f=4.0)
    w = scenes.walk(1, (-2.0, 0.0), (2.0, 0.0))
    scene = scenes.planar_scene([w], s)
    arrays = walk_arrays(scene)
    tele = scenes.sensor(f=8.0)
    d = 1.5 * scenes.d0_of(tele, 4.0)  # beyond both lenses' d0
    t = pair_terms(
        np.array([[0.0, -d, scenes.AIM]] * 2),
        np.radians([90.0, 90.0]),
        np.zeros(2),
        arrays,
        s,
        subject_height=scenes.SUBJECT,
        aim_height=scenes.AIM,
        view_check="path",
        hfov=np.array([s.hfov_rad, tele.hfov_rad]),
        vfov=np.array([s.vfov_rad, tele.vfov_rad]),
        d0=np.array([[scenes.d0_of(s, 4.0)], [scenes.d0_of(tele, 4.0)]]),
        resolution_w=np.array([1920.0, 1920.0]),
    )
    np.testing.assert_allclose(
        t.q[:, 0], [(scenes.d0_of(s, 4.0) / d) ** 2, (scenes.d0_of(tele, 4.0) / d) ** 2]
    )
