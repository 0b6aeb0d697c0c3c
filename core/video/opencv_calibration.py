"""OpenCV camera calibrations (YAML or XML from `cv2.FileStorage`) -> a floor `Calibration`.

What `cv2.calibrateCamera` users save: the camera matrix K, the distortion coefficients and, for
the view that looks at the floor, the extrinsics `rvec` (Rodrigues) and `tvec`, world -> camera,
with the floor as the world's z = 0 plane (the calibration pattern lying on it). Names vary
between tools, so each value is looked up under the common spellings:

- camera matrix: `camera_matrix`, `cameraMatrix`, `K`, `intrinsic`, `Camera_Matrix`;
- distortion: `distortion_coefficients`, `dist_coeffs`, `distCoeffs`, `D`, `dist`,
  `Distortion_Coefficients` (absent: none);
- rotation: `rvec`, `rvecs` (first row), `rotation_vector`, or a 3x3 `R` / `rotation_matrix`;
- translation: `tvec`, `tvecs` (first row), `translation_vector`, `T`, `t`;
- image size: `image_width` and `image_height`, or `image_size` / `imageSize`.

Pixels then map to the floor in two steps: undistort (`OpenCVDistortion`, K kept as the
undistorted image's matrix), then the homography inv(K [r1 r2 t]), exact for the pinhole.
The world's units are the pattern's: metres unless the file says `world_units: mm` (or `cm`);
a file whose floor scale is implausible in metres but right in millimetres is read in
millimetres, and the result's `extra["world_units"]` says which.
"""

from __future__ import annotations

import numpy as np

from .calibration import Calibration, check_homography
from .errors import CalibrationError
from .lens_distortion import OpenCVDistortion

__all__ = ["calibration_from_text", "looks_like"]

_K = ("camera_matrix", "cameraMatrix", "K", "intrinsic", "Camera_Matrix", "camera_matrix_K")
_DIST = (
    "distortion_coefficients",
    "dist_coeffs",
    "distCoeffs",
    "D",
    "dist",
    "Distortion_Coefficients",
)
_RVEC = ("rvec", "rvecs", "rotation_vector", "Rvec")
_RMAT = ("R", "rotation_matrix", "rotationMatrix")
_TVEC = ("tvec", "tvecs", "translation_vector", "T", "t", "Tvec")
_UNITS = {"m": 1.0, "cm": 1e-2, "mm": 1e-3}


def looks_like(head: str) -> bool:
    """Whether a file's start is an OpenCV FileStorage document."""
    stripped = head.lstrip()
    return stripped.startswith("%YAML") or "<opencv_storage" in head


def _node(fs, names: tuple[str, ...]):
    for name in names:
        node = fs.getNode(name)
        if not node.empty():
            return name, node
    return None, None


def _matrix(node, name: str, file: str | None) -> np.ndarray:
    mat = node.mat()
    if mat is None and node.isSeq():
        mat = np.array([node.at(i).real() for i in range(node.size())])
    if mat is None:
        raise CalibrationError("must be a matrix", file=file, field=name)
    mat = np.asarray(mat, dtype=float)
    if not np.all(np.isfinite(mat)):
        raise CalibrationError("must hold finite numbers", file=file, field=name)
    return mat


def calibration_from_text(
    text: str, *, file: str | None = None, image_size: tuple[int, int] | None = None
) -> Calibration:
    """An OpenCV FileStorage document as a checked floor `Calibration`.

    Raises:
        CalibrationError: unreadable, a missing value (the accepted names are listed), or a
            camera that does not look down at the floor.
    """
    import cv2

    try:
        fs = cv2.FileStorage(text, cv2.FILE_STORAGE_READ | cv2.FILE_STORAGE_MEMORY)
    except cv2.error as e:
        message = str(e).strip().splitlines()[-1]
        raise CalibrationError(
            f"is not a readable OpenCV file ({message})", file=file, field="(file)"
        ) from None
    try:
        return _read(fs, file, image_size)
    finally:
        fs.release()


def _read(fs, file: str | None, image_size: tuple[int, int] | None) -> Calibration:
    import cv2

    name, node = _node(fs, _K)
    if node is None:
        raise CalibrationError(
            f"missing (looked for {', '.join(_K)})", file=file, field="camera_matrix"
        )
    K = _matrix(node, name, file)
    if K.shape != (3, 3) or not (K[0, 0] > 0 and K[1, 1] > 0):
        raise CalibrationError(
            "must be a 3x3 camera matrix with positive focal lengths", file=file, field=name
        )
    name, node = _node(fs, _DIST)
    coefficients = np.zeros(0) if node is None else _matrix(node, name, file).ravel()
    if len(coefficients) not in (0, 4, 5, 8, 12, 14):
        raise CalibrationError(
            f"has {len(coefficients)} numbers; OpenCV takes 4, 5, 8, 12 or 14",
            file=file,
            field=name,
        )
    name, node = _node(fs, _RVEC)
    if node is not None:
        rvec = _matrix(node, name, file).reshape(-1, 3)[0]
        R, _ = cv2.Rodrigues(rvec)
    else:
        name, node = _node(fs, _RMAT)
        if node is None:
            raise CalibrationError(
                f"the view's rotation is missing (looked for {', '.join(_RVEC + _RMAT)}); "
                "the floor homography needs the extrinsics of a view of the floor",
                file=file,
                field="rvec",
            )
        R = _matrix(node, name, file)
        if R.shape != (3, 3):
            raise CalibrationError("must be a 3x3 rotation matrix", file=file, field=name)
    name, node = _node(fs, _TVEC)
    if node is None:
        raise CalibrationError(
            f"the view's translation is missing (looked for {', '.join(_TVEC)})",
            file=file,
            field="tvec",
        )
    t = _matrix(node, name, file).reshape(-1, 3)[0]
    size = image_size or _image_size(fs, file)
    units_node = fs.getNode("world_units")
    stated = None if units_node.empty() else str(units_node.string()).strip().lower()
    if stated is not None and stated not in _UNITS:
        raise CalibrationError(
            f"must be one of {', '.join(_UNITS)}, got {stated!r}", file=file, field="world_units"
        )
    distortion = (
        OpenCVDistortion.from_arrays(K, coefficients)
        if len(coefficients) and np.any(coefficients)
        else None
    )
    floor_to_pixels = K @ np.column_stack([R[:, 0], R[:, 1], t])
    try:
        from_pixels = np.linalg.inv(floor_to_pixels)
    except np.linalg.LinAlgError:
        raise CalibrationError(
            "the camera looks along the floor plane (singular homography)", file=file, field="rvec"
        ) from None
    points = None
    if size is not None:
        w, h = size
        bottom = np.column_stack([np.linspace(0, w - 1, 9), np.full(9, h - 1.0)])
        points = bottom if distortion is None else distortion.undistort(bottom)
    tries = [stated] if stated is not None else ["m", "mm"]
    first_error: CalibrationError | None = None
    for units in tries:
        H = np.diag([_UNITS[units], _UNITS[units], 1.0]) @ from_pixels
        try:
            H = check_homography(H, image_points=points, file=file, field="camera_matrix")
        except CalibrationError as e:
            first_error = first_error or e
            continue
        return Calibration(
            homography=H,
            method="opencv",
            image_size=size,
            extra={"world_units": units},
            distortion=distortion,
        )
    assert first_error is not None
    raise first_error


def _image_size(fs, file: str | None) -> tuple[int, int] | None:
    width, height = fs.getNode("image_width"), fs.getNode("image_height")
    if not width.empty() and not height.empty():
        return int(width.real()), int(height.real())
    for name in ("image_size", "imageSize"):
        node = fs.getNode(name)
        if not node.empty():
            values = _matrix(node, name, file).ravel()
            if len(values) == 2:
                return int(values[0]), int(values[1])
    return None
