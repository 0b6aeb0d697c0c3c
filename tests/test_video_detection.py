"""Detector plausibility checks on a synthetic camera: people at the image's bottom edge."""

from __future__ import annotations

import numpy as np
import pytest

from vantage.core.video import Calibration
from vantage.core.video.detection import PERSON_HEIGHT_M, PERSON_WIDTH_M, PersonDetector
from vantage.core.video.synthetic import SyntheticCamera


@pytest.fixture(scope="module")
def camera() -> SyntheticCamera:
    # Far enough back that a whole person on the bottom row fits in the image.
    return SyntheticCamera.looking_at(
        position=(0.0, -6.0, 4.0), target=(0.0, 4.0, 0.0), image_size=(640, 480), hfov_deg=60.0
    )


def _detect_person(camera: SyntheticCamera, height_frac: float, bottom: int, **kw) -> list:
    """One frame with a red box `height_frac` of a whole person tall, its lowest row `bottom`."""
    cal = Calibration(homography=camera.homography)
    w, h = camera.image_size
    bg = np.full((h, w, 3), 128, np.uint8)
    det = PersonDetector(cal, (w, h), background=bg, working_width=w, **kw)
    for _ in range(10):  # MOG2 learns fast over its first frames: settle it on the empty scene
        assert det.detect(bg) == []
    floor = cal.image_to_floor(np.array([[w / 2, bottom]]))
    full = float(det.expected_height_px(floor)[0])
    hh, ww = round(height_frac * full), round(full * PERSON_WIDTH_M / PERSON_HEIGHT_M)
    frame = bg.copy()
    frame[bottom - hh + 1 : bottom + 1, w // 2 - ww // 2 : w // 2 + ww // 2] = (0, 0, 200)
    return det.detect(frame)


def test_whole_person_on_the_bottom_row_is_kept(camera: SyntheticCamera) -> None:
    h = camera.image_size[1]
    dets = _detect_person(camera, 1.0, h - 1)
    assert len(dets) == 1
    assert dets[0].foot_px[1] == pytest.approx(h - 1, abs=1.5)


def test_person_cut_by_the_bottom_edge_is_dropped(camera: SyntheticCamera) -> None:
    # The same blob seen 60 % tall: the rest of the person (and the feet) are below the image.
    assert _detect_person(camera, 0.6, camera.image_size[1] - 1) == []


def test_short_blob_away_from_the_edge_uses_the_normal_ratio(camera: SyntheticCamera) -> None:
    # 0.8 of a person with the old rule (`cut_feet="keep"`): kept inside the image (ratio 0.7),
    # dropped on the edge (ratio 0.9).
    h = camera.image_size[1]
    assert len(_detect_person(camera, 0.8, h - 40, cut_feet="keep")) == 1
    assert _detect_person(camera, 0.8, h - 1, cut_feet="keep") == []


def test_blob_shorter_than_any_adult_is_dropped(camera: SyntheticCamera) -> None:
    # 0.8 of a 1.7 m person = 1.36 m from head to lowest row, under `min_person_height_m` 1.5:
    # the feet are hidden (the bottom is not the feet), so the foot point would be wrong.
    h = camera.image_size[1]
    assert _detect_person(camera, 0.8, h - 40) == []
    assert len(_detect_person(camera, 0.92, h - 40)) == 1
