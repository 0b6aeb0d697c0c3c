"""Calibration files users already have: Tsai camera XML/text (PETS) and OpenCV YAML/XML.

The PETS 2009 View_001 Tsai calibration was refused with "not JSON" (issue 14). Each format now
becomes a `Calibration` (lens distortion + floor homography), checked here against the model's
own ray casting, against a synthetic camera whose answer is known exactly, and against the PETS
ground truth (world x, y of the annotated people's feet) when ../shared/data is present.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import cv2
import numpy as np
import pytest

from vantage.core.io import validate_against_schema
from vantage.core.video import CalibrationError, calibration_from_bytes, load_calibration
from vantage.core.video.calibration import calibration_from_dict
from vantage.core.video.tsai import TsaiCamera, read_tsai

DATA = Path(
    os.environ.get("VANTAGE_SHARED_DATA", Path(__file__).resolve().parents[2] / "shared" / "data")
)
PETS = DATA / "pets09-s2l1"


def _pets(name: str) -> Path:
    path = PETS / name
    if not path.exists():
        pytest.skip(f"{path} is not here (the shared PETS data set is absent)")
    return path


def _synthetic_tsai(kappa1: float = 4e-3) -> TsaiCamera:
    """A camera 8 m up, 12 m back from the origin, looking down at it (world in millimetres)."""
    centre = np.array([0.0, -12000.0, 8000.0])
    forward = -centre / np.linalg.norm(centre)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    down = np.cross(forward, right)
    R = np.vstack([right, down, forward])  # world -> camera (x right, y down, z forward)
    T = -R @ centre
    # Willson's R = Rz(rz) Ry(ry) Rx(rx): ry = -asin(r7), rx = atan2(r8, r9), rz = atan2(r4, r1)
    ry = -math.asin(R[2, 0])
    rx = math.atan2(R[2, 1], R[2, 2])
    rz = math.atan2(R[1, 0], R[0, 0])
    return TsaiCamera(
        width=640, height=480, ncx=640, nfx=640, dx=0.01, dy=0.01, dpx=0.01, dpy=0.01,
        cx=320.0, cy=240.0, sx=1.0, focal=4.0, kappa1=kappa1,
        tx=T[0], ty=T[1], tz=T[2], rx=rx, ry=ry, rz=rz,
    )  # fmt: skip


def _tsai_xml(cam: TsaiCamera) -> str:
    def attrs(*names: str) -> str:
        return " ".join(f'{k}="{float(getattr(cam, k))!r}"' for k in names)

    g = attrs("width", "height", "ncx", "nfx", "dx", "dy", "dpx", "dpy")
    i = attrs("focal", "kappa1", "cx", "cy", "sx")
    e = attrs("tx", "ty", "tz", "rx", "ry", "rz")
    return (
        '<?xml version="1.0" encoding="UTF-8"?>\n<Camera name="synthetic">\n'
        f"  <Geometry {g}/>\n  <Intrinsic {i}/>\n  <Extrinsic {e}/>\n</Camera>\n"
    )


def test_a_synthetic_tsai_camera_maps_pixels_to_the_floor_points_it_images():
    cam = _synthetic_tsai()
    floor_mm = np.array([[x, y, 0.0] for x in (-3000, 0, 2500) for y in (-2000, 0, 4000)])
    pixels = cam.world_to_image(floor_mm)
    assert np.all((pixels > 0) & (pixels < [640, 480]))
    cal = calibration_from_bytes(_tsai_xml(cam).encode(), file="synthetic.xml")
    assert cal.method == "tsai" and cal.extra["world_units"] == "mm"
    assert np.allclose(cal.image_to_floor(pixels), floor_mm[:, :2] / 1000.0, atol=1e-9)
    assert np.allclose(cal.floor_to_image(floor_mm[:, :2] / 1000.0), pixels, atol=1e-6)
    # The distortion matters: the same camera without kappa1 misses by a centimetre or more.
    pinhole = calibration_from_bytes(_tsai_xml(_synthetic_tsai(0.0)).encode())
    assert np.abs(pinhole.image_to_floor(pixels) - floor_mm[:, :2] / 1000.0).max() > 0.01


def test_the_jacobian_knows_the_lens():
    cal = calibration_from_bytes(_tsai_xml(_synthetic_tsai()).encode())
    uv = np.array([[100.0, 400.0], [600.0, 450.0]])
    h = 1e-3
    numeric = np.stack(
        [(cal.image_to_floor(uv + d) - cal.image_to_floor(uv - d)) / (2 * h)
         for d in (np.array([h, 0.0]), np.array([0.0, h]))], axis=2)  # fmt: skip
    assert np.allclose(cal.jacobian(uv), numeric, rtol=1e-6, atol=1e-10)


def test_pets_view_001_reads_and_matches_its_ground_truth():
    xml = _pets("View_001.xml")
    cal = load_calibration(xml)
    assert cal.method == "tsai" and cal.image_size == (768, 576)
    # The text form holds the same numbers.
    txt = load_calibration(_pets("View_001.txt"))
    uv = np.array([[100.0, 500.0], [384.0, 288.0], [700.0, 560.0]])
    assert np.allclose(txt.image_to_floor(uv), cal.image_to_floor(uv))
    # Exactly Tsai's model: the ray through the undistorted sensor point, cast onto z = 0.
    camera = read_tsai(xml.read_text())
    assert np.allclose(cal.image_to_floor(uv), camera.image_to_floor(uv) / 1000.0, atol=1e-9)
    # Against the ground truth: the feet (bottom centre of each box) of 4650 annotations.
    gt = np.loadtxt(_pets("gt.txt"), delimiter=",")
    feet = np.column_stack([gt[:, 2] + gt[:, 4] / 2, gt[:, 3] + gt[:, 5]])
    err = np.linalg.norm(cal.image_to_floor(feet) - gt[:, 7:9], axis=1)
    assert np.median(err) < 0.15 and np.percentile(err, 90) < 0.25  # 0.123 / 0.203 m here
    # kappa1 helps: the same camera as a pinhole is farther off on average.
    flat = calibration_from_bytes(
        xml.read_bytes().replace(b'kappa1="5.1113043639e-03"', b'kappa1="0"')
    )
    assert np.mean(np.linalg.norm(flat.image_to_floor(feet) - gt[:, 7:9], axis=1)) > err.mean()


def test_a_tsai_calibration_survives_the_vantage_calibration_file():
    cal = calibration_from_bytes(_tsai_xml(_synthetic_tsai()).encode())
    data = json.loads(json.dumps(cal.to_dict()))
    validate_against_schema(data, "vantage-calibration")
    back = calibration_from_dict(data)
    uv = np.array([[10.0, 470.0], [320.0, 300.0], [630.0, 460.0]])
    assert np.allclose(back.image_to_floor(uv), cal.image_to_floor(uv), atol=1e-12)
    assert back.method == "tsai"


def _opencv_view() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """K, distortion, rvec, tvec of a camera looking down at a floor pattern (metres)."""
    K = np.array([[800.0, 0.0, 640.0], [0.0, 800.0, 360.0], [0.0, 0.0, 1.0]])
    dist = np.array([-0.25, 0.08, 0.001, -0.0005, 0.0])
    cam = _synthetic_tsai(0.0)
    R = cam.rotation
    rvec, _ = cv2.Rodrigues(R)
    tvec = cam.translation / 1000.0
    return K, dist, rvec.ravel(), tvec


@pytest.mark.parametrize("suffix", [".yaml", ".xml"])
def test_an_opencv_calibration_file_gives_the_floor_homography(tmp_path, suffix):
    K, dist, rvec, tvec = _opencv_view()
    path = tmp_path / f"camera{suffix}"
    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_WRITE)
    fs.write("image_width", 1280)
    fs.write("image_height", 720)
    fs.write("camera_matrix", K)
    fs.write("distortion_coefficients", dist.reshape(1, -1))
    fs.write("rvec", rvec.reshape(3, 1))
    fs.write("tvec", tvec.reshape(3, 1))
    fs.release()
    cal = load_calibration(path)
    assert cal.method == "opencv" and cal.image_size == (1280, 720)
    floor = np.array([[x, y, 0.0] for x in (-2.0, 0.0, 2.5) for y in (-1.5, 0.0, 3.0)])
    pixels, _ = cv2.projectPoints(floor, rvec, tvec, K, dist)
    pixels = pixels.reshape(-1, 2)
    assert np.allclose(cal.image_to_floor(pixels), floor[:, :2], atol=1e-6)
    validate_against_schema(json.loads(json.dumps(cal.to_dict())), "vantage-calibration")


def test_an_opencv_file_in_millimetres_is_read_in_millimetres(tmp_path):
    K, dist, rvec, tvec = _opencv_view()
    path = tmp_path / "camera.yaml"
    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_WRITE)
    fs.write("camera_matrix", K)
    fs.write("rvec", rvec.reshape(3, 1))
    fs.write("tvec", (tvec * 1000.0).reshape(3, 1))
    fs.write("world_units", "mm")
    fs.release()
    cal = load_calibration(path)
    floor = np.array([[1.0, 2.0, 0.0]])
    pixels, _ = cv2.projectPoints(floor * 1000.0, rvec, tvec * 1000.0, K, np.zeros(5))
    assert np.allclose(cal.image_to_floor(pixels.reshape(-1, 2)), floor[:, :2], atol=1e-6)
    assert cal.extra["world_units"] == "mm"


def test_an_opencv_file_without_extrinsics_says_what_is_missing(tmp_path):
    path = tmp_path / "intrinsics.yaml"
    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_WRITE)
    fs.write("camera_matrix", np.eye(3) * 800)
    fs.release()
    with pytest.raises(CalibrationError, match="rvec.*rotation is missing"):
        load_calibration(path)


@pytest.mark.parametrize(
    "content",
    [b"\x89PNG\r\n\x1a\n\x00\x00", b"frame,id,x,y\n1,2,3,4\n", b"<svg></svg>"],
)
def test_any_other_file_is_refused_naming_the_accepted_formats(content):
    with pytest.raises(CalibrationError) as info:
        calibration_from_bytes(content, file="mystery.dat")
    text = str(info.value)
    assert "mystery.dat" in text
    for name in ("vantage-calibration", "Tsai", "OpenCV"):
        assert name in text


def test_a_broken_tsai_file_names_the_parameter():
    xml = _tsai_xml(_synthetic_tsai()).replace('focal="4.0"', 'focal="four"')
    with pytest.raises(CalibrationError, match="Camera.Intrinsic.focal: must be a number"):
        calibration_from_bytes(xml.encode(), file="bad.xml")


def test_a_tsai_calibration_for_other_frames_is_refused():
    """Tsai's parameters are in the pixels of the frames it was made for (a review ran PETS's
    768 x 576 calibration on a 640 x 400 "video" without a word)."""
    xml = _tsai_xml(_synthetic_tsai()).encode()
    assert calibration_from_bytes(xml, file="cam.xml", image_size=(640, 480)).image_size == (
        640,
        480,
    )
    with pytest.raises(
        CalibrationError,
        match=r"cam.xml: Geometry: made for 640 x 480 frames; this video's are 320 x 240",
    ):
        calibration_from_bytes(xml, file="cam.xml", image_size=(320, 240))
