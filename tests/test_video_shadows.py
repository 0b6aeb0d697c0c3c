"""The detector's geometric shadow test, body-model foot point and depth split (issue 18).

Geometry properties on a known pinhole camera; detector behaviour on rendered frames (flat floor,
box people) where the truth is the box; one grey walker end to end on the synthetic scene.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vantage.core.video import Calibration
from vantage.core.video.calibration import camera_from_homography
from vantage.core.video.detection import PERSON_HEIGHT_M, PERSON_WIDTH_M, PersonDetector
from vantage.core.video.foot_model import foot_row_below_head, foot_under_body, run_bottom
from vantage.core.video.synthetic import BOX_FOOT_RADIUS_M, SyntheticCamera

CAM = SyntheticCamera.looking_at(
    position=(-1.5, -3.0, 3.5), target=(3.5, 4.0, 0.0), image_size=(640, 480), hfov_deg=70.0
)
CAL = Calibration(homography=CAM.homography)


def _in_view(xy: np.ndarray) -> bool:
    uv = CAM.floor_to_image(xy)[0]
    return bool(20 < uv[0] < 620 and 60 < uv[1] < 470)


@settings(max_examples=60, deadline=None)
@given(
    x=st.floats(-1.0, 8.0), y=st.floats(0.0, 9.0), r=st.floats(0.02, 0.2),
)  # fmt: skip
def test_foot_under_body_recovers_the_cylinder_axis(x: float, y: float, r: float) -> None:
    F = np.array([[x, y]])
    if not _in_view(F):
        return
    ang = np.linspace(0, 2 * math.pi, 3600, endpoint=False)
    circle = F + r * np.column_stack([np.cos(ang), np.sin(ang)])
    v_low = float(CAM.floor_to_image(circle)[:, 1].max())
    # The body axis (image of the vertical line through F) at that row.
    a, b = CAM.project(np.array([[x, y, 0.0], [x, y, 1.7]]))
    u_axis = a[0] + (b[0] - a[0]) * (v_low - a[1]) / (b[1] - a[1])
    got = foot_under_body(CAL, np.array([[u_axis, v_low]]), r, nadir=CAM.position[:2])[0]
    assert np.linalg.norm(got - F[0]) < 0.05 * r + 2e-3, (got, F)
    # Stepping r straight away from the camera (the old offset) is off sideways near the edges;
    # the body model is at least as close everywhere.
    p = CAL.image_to_floor(np.array([[u_axis, v_low]]))[0]
    away = p - CAM.position[:2]
    old = p + r * away / np.linalg.norm(away)
    assert np.linalg.norm(got - F[0]) <= np.linalg.norm(old - F[0]) + 1e-4


@settings(max_examples=60, deadline=None)
@given(x=st.floats(-1.0, 8.0), y=st.floats(0.0, 9.0), h=st.floats(1.3, 2.1))
def test_foot_row_below_head_inverts_the_projection(x: float, y: float, h: float) -> None:
    cam = camera_from_homography(CAL, CAM.image_size)
    assert cam is not None
    head = cam.project(np.array([[x, y, h]]))
    feet = cam.project(np.array([[x, y, 0.0]]))
    assert foot_row_below_head(cam, head, h)[0] == pytest.approx(feet[0, 1], abs=1e-6)
    # A taller person with the same head pixel stands nearer the camera: lower in the image.
    assert foot_row_below_head(cam, head, h + 0.2)[0] > feet[0, 1]


def test_foot_row_below_head_is_inf_above_the_camera() -> None:
    cam = camera_from_homography(CAL, CAM.image_size)
    assert cam is not None
    assert foot_row_below_head(cam, np.array([[320.0, 200.0]]), 4.0)[0] == math.inf


def test_run_bottom_stops_at_a_gap() -> None:
    rows = np.zeros(20, bool)
    rows[[3, 4, 5, 7, 8, 14, 15]] = True  # a 1-row gap is bridged, a 5-row gap ends the body
    assert run_bottom(rows, 0) == 8
    assert run_bottom(rows, 10) == 15
    assert run_bottom(rows, 16) is None


# --- the detector on rendered box people -------------------------------------------------------

FLOOR = 128


def _detector(**kw) -> tuple[PersonDetector, np.ndarray]:
    """A detector settled on the empty floor; box people stand on a post, not two shoes."""
    kw.setdefault("foot_offset_m", BOX_FOOT_RADIUS_M)
    w, h = CAM.image_size
    bg = np.full((h, w, 3), FLOOR, np.uint8)
    det = PersonDetector(CAL, (w, h), background=bg, working_width=w, **kw)
    for _ in range(10):  # settle MOG2 on the empty scene
        assert det.detect(bg) == []
    return det, bg


def _box(frame: np.ndarray, det: PersonDetector, foot: tuple[float, float], colour_lo, colour_hi):
    """Paint an upright box person standing at floor `foot`: lower half `colour_lo`."""
    uv = CAL.floor_to_image(np.array([foot]))[0]
    full = float(det.expected_height_px(np.array([foot]))[0])
    hh, ww = round(full), round(full * PERSON_WIDTH_M / PERSON_HEIGHT_M / 1.3)
    u, v = round(uv[0]), round(uv[1])
    frame[v - hh + 1 : v - hh // 2, u - ww // 2 : u + ww // 2] = colour_hi
    frame[v - hh // 2 : v + 1, u - ww // 2 : u + ww // 2] = colour_lo
    return u, v, ww


def _floor_patch(frame: np.ndarray, corners: np.ndarray, factor: float) -> None:
    import cv2

    mask = np.zeros(frame.shape[:2], np.uint8)
    cv2.fillConvexPoly(mask, np.round(CAL.floor_to_image(corners)).astype(np.int32), 255)
    frame[mask > 0] = (frame[mask > 0] * factor).astype(np.uint8)


def test_grey_trousers_keep_the_feet() -> None:
    # Trousers 0.8 of the floor's grey, same hue: MOG2 labels them "shadow".
    foot = (3.0, 4.0)
    grey = (int(0.8 * FLOOR),) * 3
    for geometry, found in ((True, True), (False, False)):
        det, bg = _detector(shadow_geometry=geometry)
        frame = bg.copy()
        _, v, _ = _box(frame, det, foot, grey, (0, 0, 200))
        dets = det.detect(frame)
        if found:
            assert len(dets) == 1
            assert dets[0].foot_px[1] == pytest.approx(v, abs=1.5)
            assert np.linalg.norm(np.array(dets[0].floor) - foot) < 0.1
        else:  # the old test: the lowest row left is the hip, too short for a person there
            assert all(abs(d.foot_px[1] - v) > 10 for d in dets)


@pytest.mark.parametrize("factor", [0.75, 0.45])  # labelled shadow / confident foreground
def test_cast_shadow_beside_the_feet_moves_nothing(factor: float) -> None:
    foot = np.array([3.0, 4.0])
    det0, bg = _detector()
    frame = bg.copy()
    _box(frame, det0, tuple(foot), (0, 0, 150), (0, 0, 200))
    ref = det0.detect(frame)
    assert len(ref) == 1
    # A person's shadow on the floor: from the feet 1.5 m sideways in the image (along the
    # image row's floor direction), 0.4 m wide, on the far side of the feet. (A shadow reaching
    # nearer the camera than the feet, inside the body's column band, is indistinguishable from
    # feet there: it moves the foot point towards the camera; see docs/video.md.)
    side = CAL.image_to_floor(CAL.floor_to_image(foot[None]) + [[1.0, 0.0]])[0] - foot
    side /= np.linalg.norm(side)
    n = np.array([-side[1], side[0]])
    n *= np.sign(n @ (foot - CAM.position[:2]))  # away from the camera
    corners = np.array([foot + 0.1 * side, foot + 1.6 * side,
                        foot + 1.6 * side + 0.4 * n, foot + 0.1 * side + 0.4 * n])  # fmt: skip
    det, bg = _detector()
    shadowed = bg.copy()
    _floor_patch(shadowed, corners, factor)
    _box(shadowed, det, tuple(foot), (0, 0, 150), (0, 0, 200))
    dets = det.detect(shadowed)
    assert len(dets) == 1
    assert np.linalg.norm(np.array(dets[0].floor) - ref[0].floor) < 0.03


def test_one_behind_the_other_gives_two_people() -> None:
    # The far one 4 m straight behind: with this camera (3.5 m up) the pair's blob is 1.4 person
    # heights tall (at 2 m behind only 1.25: no split below `depth_split_ratio` 1.35).
    near = (3.0, 3.0)
    ray = np.array(near) - CAM.position[:2]
    far = tuple(np.array(near) + 4.0 * ray / np.linalg.norm(ray))
    det, bg = _detector()
    frame = bg.copy()
    uv_n, uv_f = CAL.floor_to_image(np.array([near, far]))
    far = tuple(CAL.image_to_floor(np.array([[uv_n[0], uv_f[1]]]))[0])  # same column exactly
    _box(frame, det, far, (30, 120, 30), (30, 160, 30))
    _box(frame, det, near, (150, 30, 30), (200, 30, 30))
    dets = det.detect(frame)
    assert len(dets) == 2
    got = sorted((d.floor for d in dets), key=lambda p: p[1])
    assert np.linalg.norm(np.array(got[0]) - near) < 0.1
    # The far person's feet are hidden: placed from the head (a 1.7 m person; the box is 1.7 m).
    assert np.linalg.norm(np.array(got[1]) - far) < 0.3
    # Without the split: one detection, at the near person.
    det1, bg = _detector(depth_split_ratio=99.0)
    assert len(det1.detect(frame)) == 1


def test_grey_walkers_are_found_end_to_end() -> None:
    """Bodies one grey a little darker than the floor (issue 18: 0 of 15 walks found before)."""
    from video_grey_scenes import grey_video

    from vantage.core.video import analyze_frames
    from vantage.core.video.evaluation import match_segments

    v = grey_video(1, 100)
    frames = list(v.frames())
    cal = Calibration(homography=v.camera.homography)
    truth = [(w.start, w.end) for w in v.walks]

    def run(**kw):
        kw.setdefault("foot_offset_m", BOX_FOOT_RADIUS_M)
        res = analyze_frames(frames, cal, fps=v.fps, detector_options=kw)
        return match_segments(truth, [(w.start, w.end) for w in res.walks])

    m = run()
    assert m.matched_share == 1.0
    # Not the 4 cm of dark bodies: grey legs standing in their own soft shadow reach ~0.15 m
    # nearer the camera (the shadow is shadow-labelled like the legs, inside the band).
    assert float(np.median(m.endpoint_err_m)) < 0.35, m.endpoint_err_m
    assert run(shadow_geometry=False).matched_share <= 0.4
