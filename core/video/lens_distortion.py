"""Lens distortion in front of the floor homography: pixels as the lens bent them -> as a pinhole.

Why: a homography maps a pinhole camera's image of the floor exactly, but a real lens bends
straight lines, most at the image's edges (the PETS View_001 lens moves its corners by about
3 %). A calibration that knows the lens (Tsai's kappa1, OpenCV's distortion coefficients)
therefore maps a pixel in two steps: undistort it, then apply the homography of the undistorted
image. `Calibration` (`calibration.py`) holds one of these beside its homography.

Two models, each with `undistort` (distorted -> undistorted pixels), its inverse `distort`,
their Jacobian and a file form:

- `TsaiRadial`: Tsai's model (R. Tsai, 1987; R. Willson's implementation): undistorted sensor
  coordinates are X_u = X_d (1 + kappa1 r_d^2), r_d the distorted radius in millimetres on the
  sensor. In pixels about the principal point (c_u, c_v), with s_u, s_v the millimetres per
  pixel along u and v, that is u_u - c_u = (u - c_u)(1 + k_u (u - c_u)^2 + k_v (v - c_v)^2)
  with k_u = kappa1 s_u^2, k_v = kappa1 s_v^2: closed form from distorted to undistorted, the
  direction a video needs; the other way is solved iteratively.
- `OpenCVDistortion`: OpenCV's radial-tangential model (k1, k2, p1, p2[, k3 ...]) with its camera
  matrix: `cv2.undistortPoints` (iterative, to 1e-10) and `cv2.projectPoints` for the inverse.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import CalibrationError

__all__ = ["LensDistortion", "OpenCVDistortion", "TsaiRadial", "distortion_from_dict"]


class LensDistortion:
    """The interface both models share (a pixel in, a pixel out, arrays of shape (N, 2))."""

    def undistort(self, uv: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def distort(self, uv: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def to_dict(self) -> dict[str, Any]:
        raise NotImplementedError

    def jacobian(self, uv: np.ndarray) -> np.ndarray:
        """d(undistorted)/d(distorted) at pixels (N, 2) -> (N, 2, 2), by central differences
        (half a pixel: the models are smooth at that scale)."""
        uv = np.atleast_2d(np.asarray(uv, dtype=float))
        h = 0.5
        J = np.empty((len(uv), 2, 2))
        for k in range(2):
            step = np.zeros(2)
            step[k] = h
            J[:, :, k] = (self.undistort(uv + step) - self.undistort(uv - step)) / (2 * h)
        return J


@dataclass(frozen=True)
class TsaiRadial(LensDistortion):
    """Tsai's radial distortion in pixels (see the module docstring).

    Attributes:
        centre_px: the principal point (c_u, c_v), pixels.
        k_px: (k_u, k_v) = kappa1 times the squared millimetres per pixel along u and v.
    """

    centre_px: tuple[float, float]
    k_px: tuple[float, float]

    def _factor(self, d: np.ndarray) -> np.ndarray:
        return 1.0 + self.k_px[0] * d[:, 0] ** 2 + self.k_px[1] * d[:, 1] ** 2

    def undistort(self, uv: np.ndarray) -> np.ndarray:
        uv = np.atleast_2d(np.asarray(uv, dtype=float))
        c = np.asarray(self.centre_px)
        d = uv - c
        return c + d * self._factor(d)[:, None]

    def distort(self, uv: np.ndarray) -> np.ndarray:
        """The inverse of `undistort` by Newton's method (a few steps to a micro-pixel)."""
        uv = np.atleast_2d(np.asarray(uv, dtype=float))
        c = np.asarray(self.centre_px)
        target = uv - c
        d = target.copy()
        for _ in range(20):
            residual = d * self._factor(d)[:, None] - target
            J = self.jacobian(d + c)
            step = np.linalg.solve(J, residual[:, :, None])[:, :, 0]
            d = d - step
            if np.all(np.abs(step) < 1e-9):
                break
        return c + d

    def jacobian(self, uv: np.ndarray) -> np.ndarray:
        """d(undistorted)/d(distorted), exact."""
        uv = np.atleast_2d(np.asarray(uv, dtype=float))
        d = uv - np.asarray(self.centre_px)
        f = self._factor(d)
        ku, kv = self.k_px
        J = np.empty((len(uv), 2, 2))
        J[:, 0, 0] = f + 2 * ku * d[:, 0] ** 2
        J[:, 0, 1] = 2 * kv * d[:, 0] * d[:, 1]
        J[:, 1, 0] = 2 * ku * d[:, 0] * d[:, 1]
        J[:, 1, 1] = f + 2 * kv * d[:, 1] ** 2
        return J

    def to_dict(self) -> dict[str, Any]:
        return {
            "model": "tsai-kappa1",
            "centre_px": [float(v) for v in self.centre_px],
            "k_px": [float(v) for v in self.k_px],
        }


@dataclass(frozen=True)
class OpenCVDistortion(LensDistortion):
    """OpenCV's distortion model with its camera matrix; undistorted pixels use the same matrix.

    Attributes:
        camera_matrix: 3x3 K.
        coefficients: (k1, k2, p1, p2[, k3[, k4, k5, k6]]).
    """

    camera_matrix: tuple[tuple[float, float, float], ...]
    coefficients: tuple[float, ...]

    @classmethod
    def from_arrays(cls, camera_matrix: np.ndarray, coefficients: np.ndarray) -> OpenCVDistortion:
        """From a 3x3 K and the coefficients as arrays (or nested lists) of numbers."""
        K = np.asarray(camera_matrix, dtype=float).reshape(3, 3)
        rows = tuple((float(r[0]), float(r[1]), float(r[2])) for r in K)
        return cls(rows, tuple(float(v) for v in np.asarray(coefficients, dtype=float).ravel()))

    def _k(self) -> np.ndarray:
        return np.asarray(self.camera_matrix, dtype=float)

    def undistort(self, uv: np.ndarray) -> np.ndarray:
        import cv2

        uv = np.atleast_2d(np.asarray(uv, dtype=float))
        K = self._k()
        pts = cv2.undistortPoints(
            uv.reshape(-1, 1, 2),
            K,
            np.asarray(self.coefficients, dtype=float),
            R=None,
            P=K,
            criteria=(cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 50, 1e-10),
        )
        return pts.reshape(-1, 2)

    def distort(self, uv: np.ndarray) -> np.ndarray:
        import cv2

        uv = np.atleast_2d(np.asarray(uv, dtype=float))
        K = self._k()
        rays = np.column_stack([uv, np.ones(len(uv))]) @ np.linalg.inv(K).T
        out, _ = cv2.projectPoints(
            rays.reshape(-1, 1, 3),
            np.zeros(3),
            np.zeros(3),
            K,
            np.asarray(self.coefficients, dtype=float),
        )
        return out.reshape(-1, 2)

    def to_dict(self) -> dict[str, Any]:
        return {
            "model": "opencv",
            "camera_matrix": [[float(v) for v in row] for row in self.camera_matrix],
            "coefficients": [float(v) for v in self.coefficients],
        }


def _numbers(value: Any, shape: tuple[int, ...], file: str | None, field: str) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        arr = None
    if arr is None or arr.shape != shape or not np.all(np.isfinite(arr)):
        raise CalibrationError(
            f"must be {'x'.join(map(str, shape))} finite numbers", file=file, field=field
        )
    return arr


def distortion_from_dict(
    d: Any, *, file: str | None = None, field: str = "lens_distortion"
) -> LensDistortion:
    """Read a `lens_distortion` object of a `vantage-calibration` file (as `to_dict` writes)."""
    if not isinstance(d, Mapping):
        raise CalibrationError("must be an object", file=file, field=field)
    model = d.get("model")
    if model == "tsai-kappa1":
        centre = _numbers(d.get("centre_px"), (2,), file, f"{field}.centre_px")
        k = _numbers(d.get("k_px"), (2,), file, f"{field}.k_px")
        return TsaiRadial((float(centre[0]), float(centre[1])), (float(k[0]), float(k[1])))
    if model == "opencv":
        K = _numbers(d.get("camera_matrix"), (3, 3), file, f"{field}.camera_matrix")
        coefficients = np.asarray(d.get("coefficients", ()), dtype=float).ravel()
        if len(coefficients) not in (4, 5, 8, 12, 14) or not np.all(np.isfinite(coefficients)):
            raise CalibrationError(
                "must be 4, 5, 8, 12 or 14 finite numbers (k1, k2, p1, p2[, k3, ...])",
                file=file,
                field=f"{field}.coefficients",
            )
        return OpenCVDistortion.from_arrays(K, coefficients)
    raise CalibrationError(
        f"unknown model {model!r} (expected 'tsai-kappa1' or 'opencv')",
        file=file,
        field=f"{field}.model",
    )
