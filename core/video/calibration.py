"""Image-to-floor calibration: a homography from image pixels to floor metres.

Why a homography: people's feet are on the floor (z = 0), so one 3x3 matrix maps a foot pixel to a
floor point; nothing else about the camera is needed to turn a video into walks.

Three ways to get one, all returning a `Calibration`:
- `homography_from_correspondences`: >= 4 image <-> floor point pairs (robust fit, then refined).
- `calibrate_from_chessboard`: a flat chessboard of known square size lying on the floor.
- `calibrate_from_aruco`: ArUco markers of known size lying on the floor at known places.

A calibration may also know its lens (`lens_distortion.py`): then a pixel is undistorted first
and the homography maps the undistorted image. Camera calibrations users already have are read
by their own modules and become a `Calibration` too: Tsai's camera model as XML (PETS and many
surveillance data sets, `tsai.py`) and OpenCV's calibration YAML/XML (`opencv_calibration.py`);
`load_calibration` tells the formats apart by their content.

Every homography is checked (`check_homography`): finite, not singular, not mirrored, and of a
plausible scale where it is used. Frames: image u right, v down (pixels); floor x, y right-handed
seen from above (metres). A camera above the floor therefore maps the image to the floor with a
*negative* Jacobian determinant (v down becomes y up); a positive one means the floor frame is
mirrored (e.g. x and y swapped), which would put every camera in a mirror-image place.
"""

from __future__ import annotations

import itertools
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from .errors import CalibrationError, unreadable
from .lens_distortion import LensDistortion, distortion_from_dict

__all__ = [
    "CALIBRATION_FORMAT",
    "CALIBRATION_VERSION",
    "Calibration",
    "PinholeCamera",
    "calibrate_from_aruco",
    "calibrate_from_chessboard",
    "calibration_from_bytes",
    "calibration_from_dict",
    "camera_from_homography",
    "check_homography",
    "homography_from_correspondences",
    "load_calibration",
    "save_calibration",
]

CALIBRATION_FORMAT = "vantage-calibration"
CALIBRATION_VERSION = 1

# Metres per pixel outside this range is not a camera watching people walk (a typo, or units in mm).
_MIN_M_PER_PX = 1e-5
_MAX_M_PER_PX = 1.0


@dataclass(frozen=True)
class Calibration:
    """A checked homography from image pixels (u right, v down) to floor metres (x, y).

    Attributes:
        homography: 3x3, image pixels -> floor metres, scaled so that H[2, 2] = 1 when possible.
        method: how it was obtained: "homography", "correspondences", "chessboard" or "aruco".
        reprojection_error_m: RMS floor distance between fitted and given floor points of the
            inliers, metres; None for a homography given as is.
        points: the number of correspondences the fit used (inliers), 0 for a given homography.
        image_size: (width, height) in pixels if known.
        distortion: the lens's distortion, undone before the homography (None: a pinhole, the
            homography maps the pixels as they are).
    """

    homography: np.ndarray
    method: str = "homography"
    reprojection_error_m: float | None = None
    points: int = 0
    image_size: tuple[int, int] | None = None
    extra: dict[str, Any] = field(default_factory=dict, compare=False)
    distortion: LensDistortion | None = None

    def undistorted(self, uv: np.ndarray) -> np.ndarray:
        """Pixels (N, 2) as a pinhole would have seen them (the homography's input)."""
        uv = np.atleast_2d(np.asarray(uv, dtype=float))
        return uv if self.distortion is None else self.distortion.undistort(uv)

    def image_to_floor(self, uv: np.ndarray) -> np.ndarray:
        """Pixels (N, 2) -> floor metres (N, 2)."""
        return _apply(self.homography, self.undistorted(uv))

    def floor_to_image(self, xy: np.ndarray) -> np.ndarray:
        """Floor metres (N, 2) -> pixels (N, 2)."""
        uv = _apply(np.linalg.inv(self.homography), xy)
        return uv if self.distortion is None else self.distortion.distort(uv)

    def metres_per_pixel(self, uv: np.ndarray) -> np.ndarray:
        """Local scale sqrt|det J| at pixels (N, 2): how many metres one pixel covers there."""
        return np.sqrt(np.abs(np.linalg.det(self.jacobian(uv))))

    def jacobian(self, uv: np.ndarray) -> np.ndarray:
        """d(floor)/d(pixel) at pixels (N, 2) -> (N, 2, 2); turns pixel noise into floor noise."""
        uv = np.atleast_2d(np.asarray(uv, dtype=float))
        H = self.homography
        p = np.column_stack([self.undistorted(uv), np.ones(len(uv))])
        q = p @ H.T
        w = q[:, 2:3]
        xy = q[:, :2] / w
        # d(q_i / w)/du_j = (H_ij - xy_i * H_2j) / w
        J = (H[None, :2, :2] - xy[:, :, None] * H[None, 2:3, :2]) / w[:, :, None]
        return J if self.distortion is None else J @ self.distortion.jacobian(uv)

    def check(self, image_size: tuple[int, int], *, file: str | None = None) -> None:
        """`check_homography` where the homography is used: along the image's bottom row as
        the lens maps it (undistorted, when the calibration knows its lens)."""
        w, h = image_size
        if self.image_size is not None and tuple(self.image_size) != (int(w), int(h)):
            # A homography holds for the pixels of one frame size (a review ran PETS's
            # 768 x 576 calibration on 640 x 400 frames without a word).
            cw, ch = self.image_size
            raise CalibrationError(
                f"made for {cw} x {ch} frames; this video's are {w} x {h}: give the "
                "calibration of this camera at this size",
                file=file,
                field="image_size",
            )
        bottom = np.column_stack([np.linspace(0, w - 1, 9), np.full(9, h - 1.0)])
        if self.distortion is None:
            check_homography(self.homography, image_size=image_size, file=file)
        else:
            check_homography(self.homography, image_points=self.undistorted(bottom), file=file)

    def to_dict(self) -> dict[str, Any]:
        """The `vantage-calibration` v1 file contents (homography form, fit figures kept)."""
        d: dict[str, Any] = {
            "format": CALIBRATION_FORMAT,
            "version": CALIBRATION_VERSION,
            "homography": [[float(v) for v in row] for row in self.homography],
            "method": self.method,
        }
        if self.distortion is not None:
            d["lens_distortion"] = self.distortion.to_dict()
        if self.reprojection_error_m is not None:
            d["reprojection_error_m"] = float(self.reprojection_error_m)
        if self.image_size is not None:
            d["image_size"] = [int(self.image_size[0]), int(self.image_size[1])]
        d.update({k: v for k, v in self.extra.items() if k not in d})
        return d


def _apply(H: np.ndarray, pts: np.ndarray) -> np.ndarray:
    pts = np.atleast_2d(np.asarray(pts, dtype=float))
    q = np.column_stack([pts, np.ones(len(pts))]) @ H.T
    return q[:, :2] / q[:, 2:3]


def _jacobian_det(H: np.ndarray, uv: np.ndarray) -> np.ndarray:
    # For a plane homography det J = det(H) / w^3: the sign tells orientation, |.| the area scale.
    w = np.column_stack([uv, np.ones(len(uv))]) @ H[2]
    return np.linalg.det(H) / w**3


def _normalised(H: np.ndarray) -> np.ndarray:
    H = np.asarray(H, dtype=float)
    if abs(H[2, 2]) > 1e-12 * np.abs(H).max():
        return H / H[2, 2]
    return H / np.abs(H).max()


def check_homography(
    H: np.ndarray,
    *,
    image_points: np.ndarray | None = None,
    image_size: tuple[int, int] | None = None,
    file: str | None = None,
    field: str = "homography",
) -> np.ndarray:
    """Reject a homography that cannot be a camera looking down at the floor.

    Checked where the homography is used: at `image_points` (the correspondences) and, when the
    image size is known, along the image's bottom row (the camera looks down, so the bottom of the
    image sees floor). Returns the normalised homography.

    Raises:
        CalibrationError: not 3x3 finite, singular or ill-conditioned, points beyond the horizon,
            mirrored (positive orientation), or an implausible metres-per-pixel scale.
    """
    try:
        H = np.asarray(H, dtype=float)
    except (TypeError, ValueError):
        raise CalibrationError("must be a 3x3 array of numbers", file=file, field=field) from None
    if H.shape != (3, 3) or not np.all(np.isfinite(H)):
        raise CalibrationError("must be a 3x3 array of finite numbers", file=file, field=field)
    if not np.any(H):
        raise CalibrationError("is all zeros", file=file, field=field)
    H = _normalised(H)
    pts = []
    if image_points is not None and len(image_points):
        pts.append(np.asarray(image_points, dtype=float).reshape(-1, 2))
    if image_size is not None:
        w, h = image_size
        pts.append(np.column_stack([np.linspace(0, w - 1, 9), np.full(9, h - 1.0)]))
    if not pts:
        # Nothing known about where it is used: check around the origin's neighbourhood only via
        # conditioning; orientation is checked again once the video's size is known.
        pts.append(np.zeros((0, 2)))
    uv = np.vstack(pts)
    sv = np.linalg.svd(H, compute_uv=False)
    if sv[-1] <= 1e-12 * sv[0]:
        raise CalibrationError("is singular (rank < 3)", file=file, field=field)
    if len(uv):
        wsign = np.sign(np.column_stack([uv, np.ones(len(uv))]) @ H[2])
        if np.any(wsign == 0) or np.any(wsign != wsign[0]):
            raise CalibrationError(
                "maps part of the used image region beyond the horizon (degenerate)",
                file=file,
                field=field,
            )
        detj = _jacobian_det(H, uv)
        if np.any(detj >= 0):
            raise CalibrationError(
                "is mirrored (positive orientation: floor x/y swapped or image flipped?)",
                file=file,
                field=field,
            )
        scale = np.sqrt(np.abs(detj))
        if np.any(scale < _MIN_M_PER_PX) or np.any(scale > _MAX_M_PER_PX):
            raise CalibrationError(
                f"implausible scale {float(np.median(scale)):.3g} m/pixel "
                f"(expected {_MIN_M_PER_PX:g}..{_MAX_M_PER_PX:g}; units not metres?)",
                file=file,
                field=field,
            )
    return H


def _check_spread(pts: np.ndarray, what: str, file: str | None, field: str) -> None:
    c = pts - pts.mean(axis=0)
    s = np.linalg.svd(c, compute_uv=False)
    if s[0] <= 0 or s[-1] / s[0] < 1e-2:
        raise CalibrationError(f"{what} points are collinear or coincide", file=file, field=field)
    if len(pts) == 4:
        # With exactly four pairs any three on a line leave the homography undetermined.
        for i, j, k in itertools.combinations(range(4), 3):
            a, b, cc = pts[i], pts[j], pts[k]
            area = abs((b[0] - a[0]) * (cc[1] - a[1]) - (b[1] - a[1]) * (cc[0] - a[0])) / 2
            if area < 1e-3 * s[0] ** 2 / 4:
                raise CalibrationError(
                    f"{what} points {i}, {j}, {k} are collinear", file=file, field=field
                )


def homography_from_correspondences(
    image_points: np.ndarray,
    floor_points: np.ndarray,
    *,
    ransac_threshold_m: float = 0.25,
    max_error_m: float = 0.5,
    image_size: tuple[int, int] | None = None,
    method: str = "correspondences",
    file: str | None = None,
    field: str = "correspondences",
) -> Calibration:
    """Fit image -> floor robustly: RANSAC over all pairs, then least squares + LM on the inliers.

    Args:
        image_points: (N, 2) pixels, N >= 4.
        floor_points: (N, 2) metres.
        ransac_threshold_m: a pair farther than this from the model (on the floor) is an outlier.
        max_error_m: reject the result if the inliers' RMS floor error is larger.

    Returns:
        The calibration with `reprojection_error_m` = RMS floor error of the inliers.
    """
    img = np.asarray(image_points, dtype=float).reshape(-1, 2)
    flo = np.asarray(floor_points, dtype=float).reshape(-1, 2)
    if len(img) != len(flo):
        raise CalibrationError("image and floor point counts differ", file=file, field=field)
    if len(img) < 4:
        raise CalibrationError(f"needs >= 4 pairs, got {len(img)}", file=file, field=field)
    if not (np.all(np.isfinite(img)) and np.all(np.isfinite(flo))):
        raise CalibrationError("points must be finite numbers", file=file, field=field)
    _check_spread(img, "image", file, field)
    _check_spread(flo, "floor", file, field)
    inl = np.ones(len(img), dtype=bool)
    if len(img) > 4:
        H0, mask = cv2.findHomography(img, flo, cv2.RANSAC, ransac_threshold_m, maxIters=4000)
        if H0 is not None and mask is not None and int(mask.sum()) >= 4:
            inl = mask.ravel().astype(bool)
    try:
        # Method 0 on the inliers: linear fit refined by Levenberg-Marquardt on the floor error.
        H, _ = cv2.findHomography(img[inl], flo[inl], 0)
    except cv2.error:
        H = None
    if H is None:
        raise CalibrationError("no homography fits these points", file=file, field=field)
    H = check_homography(H, image_points=img[inl], image_size=image_size, file=file, field=field)
    res = np.linalg.norm(_apply(H, img[inl]) - flo[inl], axis=1)
    rms = float(np.sqrt(np.mean(res**2)))
    if rms > max_error_m:
        raise CalibrationError(
            f"points do not fit one plane: RMS error {rms:.2f} m > {max_error_m:g} m",
            file=file,
            field=field,
        )
    return Calibration(
        homography=H,
        method=method,
        reprojection_error_m=rms,
        points=int(inl.sum()),
        image_size=image_size,
    )


def _pair(v: Any, file: str | None, field: str) -> tuple[float, float]:
    if (
        not isinstance(v, list | tuple)
        or len(v) != 2
        or not all(isinstance(x, int | float) and not isinstance(x, bool) for x in v)
    ):
        raise CalibrationError("must be a pair of numbers [a, b]", file=file, field=field)
    return float(v[0]), float(v[1])


def calibration_from_dict(
    d: Mapping[str, Any],
    *,
    file: str | None = None,
    image_size: tuple[int, int] | None = None,
) -> Calibration:
    """Read a `vantage-calibration` v1 document (`homography` or `correspondences`)."""
    if not isinstance(d, Mapping):
        raise CalibrationError("must be a JSON object", file=file, field="(top level)")
    if d.get("format") != CALIBRATION_FORMAT:
        raise CalibrationError(
            f"must be {CALIBRATION_FORMAT!r}, got {d.get('format')!r}", file=file, field="format"
        )
    version = d.get("version")
    if not isinstance(version, int) or isinstance(version, bool) or version < 1:
        raise CalibrationError("must be a positive integer", file=file, field="version")
    if version > CALIBRATION_VERSION:
        raise CalibrationError(
            f"{version} is newer than this reader ({CALIBRATION_VERSION})",
            file=file,
            field="version",
        )
    if image_size is None and "image_size" in d:
        w, h = _pair(d["image_size"], file, "image_size")
        image_size = (int(w), int(h))
    read = ("format", "version", "homography", "correspondences", "image_size", "lens_distortion")
    extra = {k: v for k, v in d.items() if k not in read}
    if "homography" in d:
        if "lens_distortion" in d:
            distortion = distortion_from_dict(d["lens_distortion"], file=file)
            H = check_homography(d["homography"], file=file, field="homography")
            cal = Calibration(
                homography=H,
                method=str(d.get("method", "homography")),
                image_size=image_size,
                extra={k: v for k, v in extra.items() if k != "method"},
                distortion=distortion,
            )
            if image_size is not None:
                cal.check(image_size, file=file)
            return cal
        H = check_homography(d["homography"], image_size=image_size, file=file, field="homography")
        return Calibration(homography=H, method="homography", image_size=image_size, extra=extra)
    if "correspondences" in d:
        cs = d["correspondences"]
        if not isinstance(cs, list):
            raise CalibrationError("must be a list", file=file, field="correspondences")
        img: list[tuple[float, float]] = []
        flo: list[tuple[float, float]] = []
        for i, c in enumerate(cs):
            if not isinstance(c, Mapping):
                raise CalibrationError(
                    "must be an object {image, floor}", file=file, field=f"correspondences[{i}]"
                )
            for key, out in (("image", img), ("floor", flo)):
                if key not in c:
                    raise CalibrationError(
                        "is missing", file=file, field=f"correspondences[{i}].{key}"
                    )
                out.append(_pair(c[key], file, f"correspondences[{i}].{key}"))
        return homography_from_correspondences(
            np.array(img).reshape(-1, 2),
            np.array(flo).reshape(-1, 2),
            image_size=image_size,
            file=file,
        )
    raise CalibrationError("needs 'homography' or 'correspondences'", file=file, field="homography")


MAX_CALIBRATION_BYTES = 1_000_000  # a calibration is a few hundred bytes; refuse anything huge

ACCEPTED_FORMATS = (
    "a vantage-calibration JSON file, a Tsai camera calibration (XML as PETS ships it, or "
    "Willson's 19-number text form) or an OpenCV calibration (YAML or XML from cv2.FileStorage "
    "with camera_matrix, distortion_coefficients, rvec and tvec)"
)


def load_calibration(path: str | Path, *, image_size: tuple[int, int] | None = None) -> Calibration:
    """Read and check a calibration file in any format `calibration_from_bytes` reads."""
    name = str(path)
    try:
        with open(path, "rb") as f:
            content = f.read(MAX_CALIBRATION_BYTES + 1)
    except OSError as e:
        raise CalibrationError(unreadable(e), file=name, field="(file)") from None
    return calibration_from_bytes(content, file=name, image_size=image_size)


def calibration_from_bytes(
    content: bytes, *, file: str | None = None, image_size: tuple[int, int] | None = None
) -> Calibration:
    """A calibration from a file's bytes, whichever of the accepted formats it is.

    The format is told by the content, not the name: JSON (`vantage-calibration`), a Tsai
    camera (XML with Geometry, Intrinsic and Extrinsic, or 19 numbers), or an OpenCV
    FileStorage document (`%YAML` or `<opencv_storage>`). Anything else is refused with a
    message that lists the accepted formats.
    """
    from . import opencv_calibration, tsai

    if len(content) > MAX_CALIBRATION_BYTES:
        raise CalibrationError(
            f"is too large for a calibration file (over {MAX_CALIBRATION_BYTES} bytes)",
            file=file,
            field="(file)",
        )
    try:
        text = content.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise CalibrationError(
            f"is not a text file; expected {ACCEPTED_FORMATS}", file=file, field="(file)"
        ) from None
    head = text.lstrip()[:2000]
    if head.startswith("{"):
        try:
            d = json.loads(text)
        except json.JSONDecodeError as e:
            raise CalibrationError(
                f"not JSON (line {e.lineno} column {e.colno})", file=file, field="(file)"
            ) from None
        return calibration_from_dict(d, file=file, image_size=image_size)
    if opencv_calibration.looks_like(head):
        return opencv_calibration.calibration_from_text(text, file=file, image_size=image_size)
    if tsai.looks_like(head):
        return tsai.calibration_from_text(text, file=file, image_size=image_size)
    raise CalibrationError(
        f"is not a calibration Vantage reads; expected {ACCEPTED_FORMATS}",
        file=file,
        field="(file)",
    )


def save_calibration(calibration: Calibration, path: str | Path) -> None:
    Path(path).write_text(json.dumps(calibration.to_dict(), indent=2) + "\n", encoding="utf-8")


# --- automatic calibration from a pattern on the floor ----------------------------------------


def _gray(image: np.ndarray) -> np.ndarray:
    if image.ndim == 3:
        return cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
    return image


def _patch_mean(gray: np.ndarray, p: np.ndarray, r: float) -> float:
    h, w = gray.shape
    r = max(1, int(round(r)))
    x, y = int(round(p[0])), int(round(p[1]))
    x0, x1 = max(0, x - r), min(w, x + r + 1)
    y0, y1 = max(0, y - r), min(h, y + r + 1)
    if x0 >= x1 or y0 >= y1:
        return float("nan")
    return float(gray[y0:y1, x0:x1].mean())


def _board_pose(origin_m: Sequence[float], yaw_deg: float) -> tuple[np.ndarray, np.ndarray]:
    a = math.radians(yaw_deg)
    R = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    return R, np.asarray(origin_m, dtype=float)


def calibrate_from_chessboard(
    image: np.ndarray,
    *,
    inner_corners: tuple[int, int] = (9, 6),
    square_m: float,
    origin_m: Sequence[float] = (0.0, 0.0),
    yaw_deg: float = 0.0,
    max_error_m: float = 0.05,
) -> Calibration:
    """Calibrate from a chessboard lying flat on the floor.

    Convention (fixed so the result never depends on which corner OpenCV starts from): the board has
    `cols` x `rows` inner corners with cols != rows and cols + rows odd (e.g. 9 x 6, i.e. 10 x 7
    squares), so its 90 and 180 degree turns look different. The board's x axis runs along the
    side with `cols` inner corners, its y axis along the other, right-handed seen from above; the
    origin is the inner corner next to the *dark* corner square (of the two right-handed
    candidates exactly one has a dark outer square). Inner corner (row r, column c) lies at
    board (c, r) * square_m, placed on the floor at `origin_m` turned by `yaw_deg` (ccw).

    Args:
        image: BGR or grey frame that shows the whole board.
        inner_corners: (cols, rows) inner corners.
        square_m: side of one square in metres.
        max_error_m: reject if the corners do not fit a plane this well (RMS, metres).
    """
    cols, rows = inner_corners
    field = "chessboard"
    if cols == rows or (cols + rows) % 2 == 0:
        raise CalibrationError(
            f"inner corners {cols}x{rows}: need cols != rows and cols + rows odd (e.g. 9x6)",
            field=field,
        )
    if not square_m > 0:
        raise CalibrationError("square size must be > 0 m", field=field)
    gray = _gray(image)
    ok, corners = cv2.findChessboardCornersSB(
        gray, (cols, rows), flags=cv2.CALIB_CB_EXHAUSTIVE | cv2.CALIB_CB_ACCURACY
    )
    if not ok:
        ok, corners = cv2.findChessboardCorners(
            gray, (cols, rows), flags=cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE
        )
        if not ok:
            raise CalibrationError(f"no {cols}x{rows} chessboard found in the image", field=field)
        crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 50, 0.01)
        corners = cv2.cornerSubPix(gray, corners, (5, 5), (-1, -1), crit)
    grid = corners.reshape(rows, cols, 2).astype(float)
    # Right-handed on the floor = negative cross product in pixel coordinates (v points down).
    ex, ey = grid[0, 1] - grid[0, 0], grid[1, 0] - grid[0, 0]
    if ex[0] * ey[1] - ex[1] * ey[0] > 0:
        grid = grid[::-1]
    # The outer square diagonal to corner (0, 0) and to the opposite corner have opposite colours.
    r0 = 0.25 * float(np.linalg.norm(grid[1, 1] - grid[0, 0]))
    a = _patch_mean(gray, grid[0, 0] + 0.5 * (grid[0, 0] - grid[1, 1]), r0)
    b = _patch_mean(gray, grid[-1, -1] + 0.5 * (grid[-1, -1] - grid[-2, -2]), r0)
    if np.isfinite(a) and np.isfinite(b) and a > b:
        grid = grid[::-1, ::-1]
    cc, rr = np.meshgrid(np.arange(cols), np.arange(rows))
    board = np.column_stack([cc.ravel(), rr.ravel()]) * float(square_m)
    R, t = _board_pose(origin_m, yaw_deg)
    floor = board @ R.T + t
    h, w = gray.shape
    cal = homography_from_correspondences(
        grid.reshape(-1, 2),
        floor,
        ransac_threshold_m=max(0.01, square_m / 4),
        max_error_m=max_error_m,
        image_size=(w, h),
        method="chessboard",
        field=field,
    )
    return cal


def calibrate_from_aruco(
    image: np.ndarray,
    markers: Mapping[int, Sequence[float]],
    *,
    marker_size_m: float,
    dictionary: int = cv2.aruco.DICT_4X4_50,
    max_error_m: float = 0.1,
) -> Calibration:
    """Calibrate from ArUco markers lying flat on the floor at known places.

    Args:
        image: BGR or grey frame.
        markers: marker id -> (x, y) of its centre on the floor, or (x, y, yaw_deg). At yaw 0 the
            marker's top edge faces +y (its printed "up" points along +y), so its corners in
            ArUco order (top-left, top-right, bottom-right, bottom-left) lie at (-s/2, +s/2),
            (+s/2, +s/2), (+s/2, -s/2), (-s/2, -s/2) from the centre.
        marker_size_m: side of the black marker square in metres.
    """
    field = "aruco"
    gray = _gray(image)
    params = cv2.aruco.DetectorParameters()
    # Sub-pixel corners from the detector itself: cornerSubPix on the marker's outer L-corners
    # (not saddle points) drifts; the detector's refinement fits the edges.
    params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
    det = cv2.aruco.ArucoDetector(cv2.aruco.getPredefinedDictionary(dictionary), params)
    corners, ids, _ = det.detectMarkers(gray)
    if ids is None:
        raise CalibrationError("no ArUco markers found in the image", field=field)
    s = float(marker_size_m) / 2
    local = np.array([[-s, s], [s, s], [s, -s], [-s, -s]])
    img, flo = [], []
    for c, i in zip(corners, ids.ravel(), strict=True):
        if int(i) not in markers:
            continue
        spec = markers[int(i)]
        R, t = _board_pose(spec[:2], spec[2] if len(spec) > 2 else 0.0)
        img.append(c.reshape(4, 2).astype(float))
        flo.append(local @ R.T + t)
    if not img:
        raise CalibrationError(
            f"none of the markers {sorted(markers)} found (saw {sorted(map(int, ids.ravel()))})",
            field=field,
        )
    h, w = gray.shape
    return homography_from_correspondences(
        np.vstack(img),
        np.vstack(flo),
        ransac_threshold_m=max(0.02, marker_size_m / 5),
        max_error_m=max_error_m,
        image_size=(w, h),
        method="aruco",
        field=field,
    )


# --- an assumed camera behind the homography --------------------------------------------------


@dataclass(frozen=True)
class PinholeCamera:
    """A pinhole camera x ~ K (R X + t) recovered from a floor homography (square pixels,
    principal point at the image centre, no distortion: assumptions, good enough to predict how
    tall a person looks)."""

    K: np.ndarray
    R: np.ndarray
    t: np.ndarray

    @property
    def centre(self) -> np.ndarray:
        return -self.R.T @ self.t

    def project(self, X: np.ndarray) -> np.ndarray:
        """World points (N, 3) -> pixels (N, 2)."""
        q = (np.atleast_2d(X) @ self.R.T + self.t) @ self.K.T
        return q[:, :2] / q[:, 2:3]


def camera_from_homography(
    calibration: Calibration, image_size: tuple[int, int]
) -> PinholeCamera | None:
    """Recover a pinhole camera from the floor homography, or None if it is not determined.

    Why: the homography alone cannot say how tall a 1.7 m person looks at a floor point; with the
    usual assumptions (square pixels, centred principal point) the two constraints r1 . r2 = 0 and
    |r1| = |r2| fix the focal length, then the rotation and position follow (Zhang 2000). A
    camera looking straight down or a mirrored floor frame gives None.
    """
    w, h = image_size
    cx, cy = (w - 1) / 2.0, (h - 1) / 2.0
    G = np.array([[1, 0, -cx], [0, 1, -cy], [0, 0, 1.0]]) @ np.linalg.inv(calibration.homography)
    g = G
    # Each constraint reads a * (1 / f^2) + b = 0.
    a1 = g[0, 0] * g[0, 1] + g[1, 0] * g[1, 1]
    b1 = g[2, 0] * g[2, 1]
    a2 = g[0, 0] ** 2 + g[1, 0] ** 2 - g[0, 1] ** 2 - g[1, 1] ** 2
    b2 = g[2, 0] ** 2 - g[2, 1] ** 2
    den = a1 * a1 + a2 * a2
    if den <= 0:
        return None
    inv_f2 = -(a1 * b1 + a2 * b2) / den
    if not inv_f2 > 0:
        return None
    f = 1.0 / math.sqrt(inv_f2)
    if not (0.1 * max(w, h) < f < 50 * max(w, h)):
        return None
    K = np.array([[f, 0, cx], [0, f, cy], [0, 0, 1.0]])
    M = np.linalg.inv(K) @ np.linalg.inv(calibration.homography)
    lam = 2.0 / (np.linalg.norm(M[:, 0]) + np.linalg.norm(M[:, 1]))
    # Depth of the image bottom's floor point must be positive: pick the sign of the scale.
    bottom = calibration.image_to_floor(np.array([[cx, h - 1.0]]))[0]
    if (lam * (M @ np.array([bottom[0], bottom[1], 1.0])))[2] < 0:
        lam = -lam
    r1, r2 = lam * M[:, 0], lam * M[:, 1]
    r3 = np.cross(r1, r2)
    U, _, Vt = np.linalg.svd(np.column_stack([r1, r2, r3]))
    R = U @ Vt
    cam = PinholeCamera(K=K, R=R, t=lam * M[:, 2])
    if cam.centre[2] <= 0:
        return None
    return cam
