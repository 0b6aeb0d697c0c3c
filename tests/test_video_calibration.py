"""Calibration: fitting, checks that reject bad homographies, chessboard and ArUco conventions."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest

from vantage.core.video.calibration import (
    Calibration,
    calibrate_from_aruco,
    calibrate_from_chessboard,
    calibration_from_dict,
    camera_from_homography,
    check_homography,
    homography_from_correspondences,
    load_calibration,
)
from vantage.core.video.errors import CalibrationError
from vantage.core.video.synthetic import SyntheticCamera, render_floor


@pytest.fixture(scope="module")
def camera() -> SyntheticCamera:
    return SyntheticCamera.looking_at(
        position=(-1.5, -3.0, 3.5), target=(3.5, 4.0, 0.0), image_size=(640, 480), hfov_deg=70.0
    )


def test_correspondences_recover_true_homography(camera: SyntheticCamera) -> None:
    rng = np.random.default_rng(1)
    floor = rng.uniform([-1, 0], [7, 7], size=(30, 2))
    img = camera.floor_to_image(floor) + rng.normal(0, 0.3, size=(30, 2))
    img[:3] += 80.0  # three gross outliers: RANSAC must drop them
    cal = homography_from_correspondences(img, floor, image_size=camera.image_size)
    assert cal.points == 27
    assert cal.reprojection_error_m < 0.03
    test = rng.uniform([0, 1], [6, 6], size=(50, 2))
    err = np.linalg.norm(cal.image_to_floor(camera.floor_to_image(test)) - test, axis=1)
    assert np.max(err) < 0.05


def test_true_homography_passes_checks(camera: SyntheticCamera) -> None:
    H = check_homography(camera.homography, image_size=camera.image_size)
    assert np.allclose(H / H[2, 2], camera.homography / camera.homography[2, 2])


def test_mirrored_floor_is_rejected(camera: SyntheticCamera) -> None:
    swap = np.array([[0, 1, 0], [1, 0, 0], [0, 0, 1.0]])  # x <-> y: a left-handed floor frame
    with pytest.raises(CalibrationError, match="mirrored"):
        check_homography(swap @ camera.homography, image_size=camera.image_size)
    floor = np.array([[0, 0], [4, 0], [4, 3], [0, 3], [2, 1.5]], dtype=float)
    img = camera.floor_to_image(floor)
    with pytest.raises(CalibrationError, match="mirrored"):
        homography_from_correspondences(img, floor[:, ::-1])


def test_collinear_and_degenerate_points_are_rejected() -> None:
    img = np.array([[0, 0], [10, 10], [20, 20], [30, 30]], dtype=float)
    floor = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=float)
    with pytest.raises(CalibrationError, match="collinear"):
        homography_from_correspondences(img, floor)
    img4 = np.array([[0, 0], [100, 0], [200, 0], [100, 100]], dtype=float)
    with pytest.raises(CalibrationError, match="collinear"):
        homography_from_correspondences(img4, floor)
    with pytest.raises(CalibrationError, match=">= 4"):
        homography_from_correspondences(img[:3], floor[:3])


def test_bad_files_name_file_and_field(tmp_path) -> None:
    p = tmp_path / "cal.json"
    cal = "vantage-calibration"
    cases = [
        ({"format": "other", "version": 1}, "format"),
        (
            {"format": cal, "version": 9, "homography": np.eye(3).tolist()},
            "version",
        ),
        (
            {"format": cal, "version": 1, "homography": [[1, 0], [0, 1]]},
            "homography",
        ),
        (
            {
                "format": "vantage-calibration",
                "version": 1,
                "homography": np.zeros((3, 3)).tolist(),
            },
            "homography",
        ),
        (
            {
                "format": "vantage-calibration",
                "version": 1,
                "correspondences": [{"image": [0, 0], "floor": [0, 0]}] * 3 + [{"image": [1, 2]}],
            },
            "correspondences[3].floor",
        ),
        ({"format": cal, "version": 1}, "homography"),
    ]
    for doc, fld in cases:
        p.write_text(json.dumps(doc))
        with pytest.raises(CalibrationError) as ei:
            load_calibration(p)
        msg = str(ei.value)
        assert "\n" not in msg and str(p) in msg and fld in msg, msg
        assert isinstance(ei.value, ValueError)
    p.write_text("{not json")
    with pytest.raises(CalibrationError, match="not JSON"):
        load_calibration(p)


def test_implausible_scale_is_rejected(camera: SyntheticCamera) -> None:
    mm = np.diag([1000.0, 1000.0, 1.0]) @ camera.homography  # floor in millimetres
    with pytest.raises(CalibrationError, match="scale"):
        check_homography(mm, image_size=camera.image_size)


def test_file_round_trip_and_correspondence_form(tmp_path, camera: SyntheticCamera) -> None:
    floor = np.array([[0, 0], [5, 0], [5, 4], [0, 4], [2, 2], [4, 1]], dtype=float)
    img = camera.floor_to_image(floor)
    doc = {
        "format": "vantage-calibration",
        "version": 1,
        "correspondences": [
            {"image": i.tolist(), "floor": f.tolist()} for i, f in zip(img, floor, strict=True)
        ],
    }
    cal = calibration_from_dict(doc)
    assert cal.reprojection_error_m < 1e-6
    p = tmp_path / "c.json"
    p.write_text(json.dumps(cal.to_dict()))
    again = load_calibration(p)
    assert again.method == "homography"
    assert np.allclose(again.image_to_floor(img), floor, atol=1e-6)


def test_assumed_camera_predicts_person_height(camera: SyntheticCamera) -> None:
    cal = Calibration(homography=camera.homography)
    cam = camera_from_homography(cal, camera.image_size)
    assert cam is not None
    assert np.allclose(cam.centre, camera.position, atol=1e-3)
    X = np.array([[3.0, 2.0, 0.0], [3.0, 2.0, 1.7]])
    assert np.allclose(cam.project(X), camera.project(X), atol=0.05)


def _origin_for_centre(yaw_deg: float, centre=(2.0, 1.5), square_m: float = 0.3) -> tuple:
    """Origin that puts the board's centre at `centre` (keeps every turned board in view)."""
    a = np.radians(yaw_deg)
    R = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    return tuple(np.asarray(centre) - R @ (np.array([8, 5]) * square_m / 2))


def _board_scene(camera: SyntheticCamera, yaw_deg: float, origin: tuple[float, float]):
    return render_floor(
        camera,
        chessboard={
            "inner_corners": (9, 6),
            "square_m": 0.3,
            "origin_m": origin,
            "yaw_deg": yaw_deg,
        },
        rng=np.random.default_rng(3),
    )


@pytest.mark.parametrize("yaw_deg", [0.0, 90.0, 180.0, 235.0, 300.0])
def test_chessboard_origin_convention_is_fixed(camera: SyntheticCamera, yaw_deg: float) -> None:
    """Whatever corner OpenCV starts from, the board's origin and axes land where they were put."""
    origin = _origin_for_centre(yaw_deg)
    img = _board_scene(camera, yaw_deg, origin)
    cal = calibrate_from_chessboard(
        img, inner_corners=(9, 6), square_m=0.3, origin_m=origin, yaw_deg=yaw_deg
    )
    test = np.array([[0.0, 0.0], [3.0, 1.0], [5.0, 4.0], [1.0, 5.0]])
    err = np.linalg.norm(cal.image_to_floor(camera.floor_to_image(test)) - test, axis=1)
    assert np.max(err) < 0.08, err
    assert cal.reprojection_error_m < 0.01


def test_chessboard_symmetric_pattern_refused(camera: SyntheticCamera) -> None:
    img = _board_scene(camera, 0.0, _origin_for_centre(0.0))
    with pytest.raises(CalibrationError, match="cols"):
        calibrate_from_chessboard(img, inner_corners=(7, 7), square_m=0.3)
    with pytest.raises(CalibrationError, match="no 8x5"):
        calibrate_from_chessboard(
            np.full((480, 640), 128, np.uint8), inner_corners=(8, 5), square_m=1
        )


def test_aruco_markers(camera: SyntheticCamera) -> None:
    markers = {3: (1.0, 1.0), 7: (3.5, 1.5, 30.0), 11: (2.0, 3.0)}
    img = render_floor(
        camera, aruco={"markers": markers, "size_m": 0.6}, rng=np.random.default_rng(4)
    )
    cal = calibrate_from_aruco(img, markers, marker_size_m=0.6, dictionary=cv2.aruco.DICT_4X4_50)
    assert cal.points == 12
    # Inside the markers' spread; small markers extrapolate poorly far away (documented).
    test = np.array([[1.5, 1.5], [2.5, 2.0], [3.0, 2.8], [1.0, 3.0]])
    err = np.linalg.norm(cal.image_to_floor(camera.floor_to_image(test)) - test, axis=1)
    assert np.max(err) < 0.05, err
