"""Hard cast shadows, trousers the floor's colour, people standing still (issue 18).

The shadow ratio estimator on drawn histograms (a property test over the light's strength), the
detector on rendered box frames where the truth is the box, and a walking scene whose point
light stands behind the people, so every shadow reaches towards the camera inside the body's
column band: the case the geometric test alone could not tell from feet.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import linear_sum_assignment
from test_video_shadows import CAL, CAM, FLOOR, _box, _detector, _floor_patch
from video_grey_scenes import grey_video

from vantage.core.video import Calibration
from vantage.core.video.cast_shadow import ShadowRatio, ratios_to_background
from vantage.core.video.detection import PersonDetector
from vantage.core.video.synthetic import BOX_FOOT_RADIUS_M


def _frame_pixels(rng: np.random.Generator, g: float, n_shadow: int, n_cloth: int):
    """One frame's foreground: shadowed floor at ratio g (same hue) and clothing of any ratio."""
    ratio = np.concatenate([rng.normal(g, 0.012, n_shadow), rng.uniform(0.2, 0.95, n_cloth)])
    spread = np.concatenate([np.abs(rng.normal(0, 0.02, n_shadow)), rng.uniform(0, 0.3, n_cloth)])
    return ratio, spread


@settings(max_examples=40, deadline=None)
@given(g=st.floats(0.25, 0.85), seed=st.integers(0, 2**16))
def test_shadow_ratio_finds_the_light(g: float, seed: int) -> None:
    rng = np.random.default_rng(seed)
    est = ShadowRatio()
    for _ in range(15):
        est.update(*_frame_pixels(rng, g, 400, 400))
    assert est.ratio is not None
    assert est.ratio == pytest.approx(g, abs=0.02)
    # Pixels at the ratio are shadow, pixels well off it are not.
    ratio = np.array([g, g + 0.01, g + 0.15, g - 0.15])
    assert est.is_shadow(ratio, np.zeros(4)).tolist() == [True, True, False, False]
    assert not est.is_shadow(np.array([g]), np.array([0.3]))[0]  # another hue


def test_no_ratio_without_a_sharp_peak() -> None:
    rng = np.random.default_rng(3)
    broad = ShadowRatio()  # grey clothes over a mottled floor: a broad hump over 0.6-0.9
    for _ in range(20):
        broad.update(rng.uniform(0.58, 0.88, 2000), rng.uniform(0, 0.05, 2000))
    assert broad.ratio is None
    assert not broad.is_shadow(np.array([0.7]), np.array([0.0]))[0]
    few = ShadowRatio()  # a sharp peak, but a handful of pixels
    few.update(np.full(50, 0.5), np.zeros(50))
    assert few.ratio is None


def test_ratios_to_background() -> None:
    bg = np.array([[100, 120, 140], [5, 5, 5]], np.uint8)
    a, spread = ratios_to_background(np.array([[50, 60, 70], [2, 2, 2]], np.uint8), bg)
    assert a[0] == pytest.approx(0.5) and spread[0] == pytest.approx(0.0, abs=1e-6)
    assert a[1] == pytest.approx(0.2)  # a dark background is clamped to 10: no huge ratios


def _towards_camera_shadow(foot: np.ndarray) -> np.ndarray:
    """A 0.45 m wide strip on the floor from the feet 1.2 m towards the camera."""
    to_cam = CAM.position[:2] - foot
    to_cam /= np.linalg.norm(to_cam)
    side = np.array([-to_cam[1], to_cam[0]])
    near = foot + 1.2 * to_cam
    w = 0.22 * side
    return np.array([foot - w, foot + w, near + w, near - w])


def test_shadow_towards_the_camera_is_floor_at_the_scene_ratio() -> None:
    foot = np.array([3.0, 4.0])
    det0, bg = _detector()
    frame = bg.copy()
    _box(frame, det0, tuple(foot), (0, 0, 150), (0, 0, 200))
    ref = det0.detect(frame)
    assert len(ref) == 1 and np.linalg.norm(np.array(ref[0].floor) - foot) < 0.1

    def shadowed(**kw):
        det, bg = _detector(**kw)
        img = bg.copy()
        _floor_patch(img, _towards_camera_shadow(foot), 0.45)
        _box(img, det, tuple(foot), (0, 0, 150), (0, 0, 200))
        return det.detect(img)

    # The scene's ratio known (learnt over a video, below): the shadow is floor.
    dets = shadowed(shadow_ratio=0.45)
    assert len(dets) == 1
    assert np.linalg.norm(np.array(dets[0].floor) - ref[0].floor) < 0.03
    # Without the ratio test the strip is confident foreground inside the band: the feet move
    # towards the camera (to where the tallest person with this head would stand).
    moved = shadowed(hard_shadows=False)
    assert len(moved) == 1
    assert np.linalg.norm(np.array(moved[0].floor) - ref[0].floor) > 0.2


def _per_frame_errors(video, **kw) -> tuple[float, float, PersonDetector]:
    cal = Calibration(homography=video.camera.homography)
    frames = list(video.frames())
    size = (frames[0].shape[1], frames[0].shape[0])
    kw.setdefault("foot_offset_m", BOX_FOOT_RADIUS_M)  # the first generator's bodies
    det = PersonDetector(cal, size, background=video.background, **kw)
    errs: list[float] = []
    n = miss = 0
    for k, f in enumerate(frames):
        found = np.array([d.floor for d in det.detect(f)]).reshape(-1, 2)
        truth = [p for w in video.walkers if (p := w.position(k / video.fps)) is not None]
        n += len(truth)
        if not truth or not len(found):
            miss += len(truth)
            continue
        C = np.linalg.norm(np.array(truth)[:, None] - found[None], axis=2)
        r, c = linear_sum_assignment(C)
        ok = C[r, c] < 1.0
        errs += C[r, c][ok].tolist()
        miss += len(truth) - int(ok.sum())
    return float(np.median(errs)), miss / n, det


def test_learnt_ratio_keeps_the_feet_with_the_light_behind_the_people() -> None:
    video = grey_video(1, 40, hard_shadow=True, darkening=0.45)
    video.light = (4.0, 14.0, 4.0)  # beyond the walkers: their shadows come towards the camera
    err, miss, det = _per_frame_errors(video)
    assert det._hard is not None and det._hard.ratio == pytest.approx(0.55, abs=0.03)
    assert err < 0.08 and miss < 0.25, (err, miss)  # measured 0.057 m, 16 %
    err_off, miss_off, _ = _per_frame_errors(video, hard_shadows=False)
    assert err_off > 0.3 and miss_off > miss, (err_off, miss_off)  # measured 0.53 m, 40 %


def test_trousers_the_colour_of_the_floor_join_head_and_shoes() -> None:
    foot = (3.0, 4.0)

    def person(**kw):
        det, bg = _detector(**kw)
        frame = bg.copy()
        u, v, ww = _box(frame, det, foot, (FLOOR,) * 3, (0, 0, 200))  # legs invisible
        shoe = round(0.06 * float(det.expected_height_px(np.array([foot]))[0]))
        frame[v - shoe : v + 1, u - ww // 2 : u + ww // 2] = (20, 20, 20)
        return det.detect(frame)

    dets = person()
    assert len(dets) == 1
    assert np.linalg.norm(np.array(dets[0].floor) - foot) < 0.1
    # Apart, neither part is a person: the torso is too short, the shoes are no one.
    assert all(np.linalg.norm(np.array(d.floor) - foot) > 0.3 for d in person(join_stacked=False))


def test_a_person_standing_still_stays_foreground() -> None:
    """Started from a clean background, the model learns at 1 / history from the first frame."""
    foot = (3.0, 4.0)

    def frames_seen(**kw) -> int:
        det, bg = _detector(**kw)
        frame = bg.copy()
        _box(frame, det, foot, (0, 0, 150), (0, 0, 200))
        seen = 0
        for _ in range(25):
            dets = det.detect(frame)
            seen += any(np.linalg.norm(np.array(d.floor) - foot) < 0.1 for d in dets)
        return seen

    assert frames_seen() == 25
    assert frames_seen(learning_rate=-1.0) < 20  # MOG2's own start: 1 / (2 x frames seen)


def test_a_dark_top_over_grey_trousers_keeps_the_feet() -> None:
    """A close, tall person: the dark top alone is 0.7 of a person standing at its lower edge
    (strong perspective), but no adult with that head has feet there; the grey trousers below
    (labelled shadow) carry the feet down to the box's bottom."""
    foot = (0.3, 0.3)  # 3.4 m from the camera, 3.5 m up
    det, bg = _detector()
    frame = bg.copy()
    uv = CAL.floor_to_image(np.array([foot]))[0]
    full = float(det.expected_height_px(np.array([foot]))[0])
    hh, ww = round(full), round(full * 0.55 / 1.7 / 1.3)
    u, v = round(uv[0]), round(uv[1])
    split = v - round(0.37 * hh)  # top 63 % dark, trousers 37 % grey
    frame[v - hh + 1 : split, u - ww // 2 : u + ww // 2] = (0, 0, 200)
    frame[split : v + 1, u - ww // 2 : u + ww // 2] = (int(0.8 * FLOOR),) * 3
    dets = det.detect(frame)
    assert len(dets) == 1
    assert dets[0].foot_px[1] == pytest.approx(v, abs=2.0)


def _person_with_head(frame: np.ndarray, det: PersonDetector, foot, colour) -> None:
    """A box body with a narrower head on top (a person's top profile: head, neck, shoulders)."""
    uv = CAL.floor_to_image(np.array([foot]))[0]
    full = float(det.expected_height_px(np.array([foot]))[0])
    u, v, hh = round(uv[0]), round(uv[1]), round(full)
    ww, head, hw = round(full * 0.3), round(0.13 * full), max(2, round(0.1 * full))
    frame[v - hh + head : v + 1, u - ww // 2 : u + ww // 2] = colour
    frame[v - hh + 1 : v - hh + head, u - hw // 2 : u + hw // 2] = colour


def test_two_heads_side_by_side_are_two_people() -> None:
    """Two people 0.5 m apart touch in the image: one blob about 1.8 person widths wide, under
    the width rule (2.2); their two heads split it."""
    feet = [np.array([3.0, 4.0]), None]
    side = CAL.image_to_floor(CAL.floor_to_image(feet[0][None]) + [[1.0, 0.0]])[0] - feet[0]
    feet[1] = feet[0] + 0.5 * side / np.linalg.norm(side)

    def found(**kw) -> list:
        det, bg = _detector(**kw)
        frame = bg.copy()
        for f, c in zip(feet, ((0, 0, 200), (200, 0, 0)), strict=True):
            _person_with_head(frame, det, tuple(f), c)
        return det.detect(frame)

    two = found()
    assert len(two) == 2
    got = sorted((np.array(d.floor) for d in two), key=lambda p: float(p @ side))
    assert all(np.linalg.norm(g - f) < 0.15 for g, f in zip(got, feet, strict=True)), got
    assert len(found(two_heads=False)) == 1
