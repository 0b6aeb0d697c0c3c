"""Tsai camera calibrations (PETS and many surveillance data sets) -> a floor `Calibration`.

Tsai's model (R. Y. Tsai, "A versatile camera calibration technique", 1987), as R. Willson's
reference implementation writes it and PETS ships it (`View_001.xml`):

    <Camera name="View_001">
      <Geometry width height ncx nfx dx dy dpx dpy/>
      <Intrinsic focal kappa1 cx cy sx/>
      <Extrinsic tx ty tz rx ry rz/>
    </Camera>

or the same 19 numbers one per line (Willson's text form, `View_001.txt`): width, height, ncx,
nfx, dx, dy, dpx, dpy, cx, cy, sx, focal, kappa1, tx, ty, tz, rx, ry, rz.

A world point P maps to the camera frame by p = R P + T with R = Rz(rz) Ry(ry) Rx(rx) (Willson:
r1 = cos ry cos rz, r2 = cos rz sin rx sin ry - cos rx sin rz, ...), then to the undistorted
sensor plane (millimetres) by X_u = f x / z, Y_u = f y / z. The lens bends it radially:
X_u = X_d (1 + kappa1 (X_d^2 + Y_d^2)), and the distorted sensor point is a pixel by
u = X_d sx / dpx + cx, v = Y_d / dpy + cy.

The floor is the world's z = 0 plane. So a pixel undistorts in closed form (`TsaiRadial`, with
k_u = kappa1 (dpx / sx)^2 and k_v = kappa1 dpy^2) and the undistorted pixel maps to the floor by
a homography: with K the pinhole of the undistorted image (fx = f sx / dpx, fy = f / dpy, centre
(cx, cy)), pixels ~ K [r1 r2 T] (x, y, 1), whose inverse, scaled to metres, is the floor
homography. Nothing is approximated: `image_to_floor` of the result is Tsai's model exactly.

Units: PETS and Willson's code give the world (T) in millimetres, the default here; a file
whose floor scale is implausible in millimetres but right in metres is read in metres (the
result's `extra["world_units"]` says which). The first Tsai camera of a file is read.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np

from .calibration import Calibration, check_homography
from .errors import CalibrationError
from .lens_distortion import TsaiRadial

__all__ = ["TsaiCamera", "calibration_from_text", "looks_like", "read_tsai"]

_GEOMETRY = ("width", "height", "ncx", "nfx", "dx", "dy", "dpx", "dpy")
_INTRINSIC = ("cx", "cy", "sx", "focal", "kappa1")
_EXTRINSIC = ("tx", "ty", "tz", "rx", "ry", "rz")
_TEXT_ORDER = (*_GEOMETRY, "cx", "cy", "sx", "focal", "kappa1", *_EXTRINSIC)


@dataclass(frozen=True)
class TsaiCamera:
    """The parameters of one Tsai camera (Willson's names; lengths in the file's units, angles
    in radians)."""

    width: float
    height: float
    ncx: float
    nfx: float
    dx: float
    dy: float
    dpx: float
    dpy: float
    cx: float
    cy: float
    sx: float
    focal: float
    kappa1: float
    tx: float
    ty: float
    tz: float
    rx: float
    ry: float
    rz: float

    @property
    def rotation(self) -> np.ndarray:
        """R = Rz(rz) Ry(ry) Rx(rx): world -> camera (Willson's r1..r9)."""
        sa, ca = math.sin(self.rx), math.cos(self.rx)
        sb, cb = math.sin(self.ry), math.cos(self.ry)
        sg, cg = math.sin(self.rz), math.cos(self.rz)
        return np.array(
            [
                [cb * cg, cg * sa * sb - ca * sg, sg * sa + ca * cg * sb],
                [cb * sg, sg * sa * sb + ca * cg, ca * sg * sb - cg * sa],
                [-sb, cb * sa, ca * cb],
            ]
        )

    @property
    def translation(self) -> np.ndarray:
        return np.array([self.tx, self.ty, self.tz])

    @property
    def distortion(self) -> TsaiRadial:
        """The lens as a pixel-to-pixel undistortion (see the module docstring)."""
        su, sv = self.dpx / self.sx, self.dpy
        return TsaiRadial((self.cx, self.cy), (self.kappa1 * su * su, self.kappa1 * sv * sv))

    def world_to_image(self, points: np.ndarray) -> np.ndarray:
        """World points (N, 3), file units -> distorted pixels (N, 2): the model forwards."""
        p = np.atleast_2d(np.asarray(points, dtype=float)) @ self.rotation.T + self.translation
        xu = self.focal * p[:, 0] / p[:, 2]
        yu = self.focal * p[:, 1] / p[:, 2]
        undistorted = np.column_stack([xu * self.sx / self.dpx + self.cx, yu / self.dpy + self.cy])
        return self.distortion.distort(undistorted)

    def image_to_floor(self, uv: np.ndarray) -> np.ndarray:
        """Pixels (N, 2) -> the z = 0 points they see (N, 2), file units: the ray cast through
        the undistorted sensor point. The reference `Calibration` is tested against."""
        uv = np.atleast_2d(np.asarray(uv, dtype=float))
        xd = self.dpx * (uv[:, 0] - self.cx) / self.sx
        yd = self.dpy * (uv[:, 1] - self.cy)
        factor = 1.0 + self.kappa1 * (xd * xd + yd * yd)
        rays = np.column_stack([xd * factor, yd * factor, np.full(len(uv), self.focal)])
        R = self.rotation
        centre = -R.T @ self.translation
        directions = rays @ R  # R^T applied to each ray
        t = -centre[2] / directions[:, 2]
        return (centre[None, :] + t[:, None] * directions)[:, :2]

    def floor_homography(self, world_unit_m: float) -> np.ndarray:
        """Undistorted pixels -> floor metres (3x3)."""
        K = np.array(
            [
                [self.focal * self.sx / self.dpx, 0.0, self.cx],
                [0.0, self.focal / self.dpy, self.cy],
                [0.0, 0.0, 1.0],
            ]
        )
        R = self.rotation
        floor_to_pixels = K @ np.column_stack([R[:, 0], R[:, 1], self.translation])
        to_metres = np.diag([world_unit_m, world_unit_m, 1.0])
        return to_metres @ np.linalg.inv(floor_to_pixels)


def looks_like(head: str) -> bool:
    """Whether a file's start is a Tsai camera (XML with <Camera> or 19 bare numbers)."""
    stripped = head.lstrip()
    if stripped.startswith("<"):
        return "<Camera" in head and ("<Geometry" in head or "<Intrinsic" in head)
    try:
        return len([float(v) for v in stripped.split()]) >= len(_TEXT_ORDER)
    except ValueError:
        return False


def _number(value: str | None, file: str | None, field: str) -> float:
    try:
        out = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise CalibrationError(
            f"must be a number, got {value!r}" if value is not None else "is missing",
            file=file,
            field=field,
        ) from None
    if not math.isfinite(out):
        raise CalibrationError(f"must be finite, got {value!r}", file=file, field=field)
    return out


def read_tsai(text: str, *, file: str | None = None) -> TsaiCamera:
    """The Tsai camera of an XML or 19-number text file.

    Raises:
        CalibrationError: not a Tsai file, a missing or non-numeric parameter (named), or
            impossible values (a non-positive focal length, pixel size or scale).
    """
    values: dict[str, float] = {}
    stripped = text.lstrip()
    if stripped.startswith("<"):
        try:
            root = ET.fromstring(stripped)
        except ET.ParseError as e:
            raise CalibrationError(
                f"is not well-formed XML ({e})", file=file, field="(file)"
            ) from None
        camera = root if root.tag == "Camera" else root.find(".//Camera")
        if camera is None:
            raise CalibrationError("has no <Camera> element", file=file, field="(file)")
        for tag, names in (
            ("Geometry", _GEOMETRY),
            ("Intrinsic", _INTRINSIC),
            ("Extrinsic", _EXTRINSIC),
        ):
            element = camera.find(tag)
            if element is None:
                raise CalibrationError(f"has no <{tag}> element", file=file, field="Camera")
            for name in names:
                values[name] = _number(element.get(name), file, f"Camera.{tag}.{name}")
    else:
        numbers = stripped.split()
        if len(numbers) < len(_TEXT_ORDER):
            raise CalibrationError(
                f"has {len(numbers)} numbers; a Tsai text file has {len(_TEXT_ORDER)}",
                file=file,
                field="(file)",
            )
        for k, name in enumerate(_TEXT_ORDER):
            values[name] = _number(numbers[k], file, f"line {k + 1} ({name})")
    for name in ("focal", "dpx", "dpy", "sx", "width", "height"):
        if not values[name] > 0:
            raise CalibrationError(
                f"must be greater than 0, got {values[name]!r}", file=file, field=name
            )
    return TsaiCamera(**values)


def calibration_from_text(
    text: str, *, file: str | None = None, image_size: tuple[int, int] | None = None
) -> Calibration:
    """A Tsai file as a checked floor `Calibration` (distortion and homography).

    Args:
        image_size: the video's (width, height) when known; else the file's.

    Raises:
        CalibrationError: unreadable, or a camera that does not look down at the floor.
    """
    camera = read_tsai(text, file=file)
    own = (int(round(camera.width)), int(round(camera.height)))
    if image_size is not None and tuple(image_size) != own:
        # Tsai's parameters are in the pixels of the frames it was made for: on frames of
        # another size every floor point is wrong (a review ran PETS's 768 x 576 calibration on
        # a 640 x 400 "video" without a word).
        raise CalibrationError(
            f"made for {own[0]} x {own[1]} frames; this video's are {image_size[0]} x "
            f"{image_size[1]}: give the calibration of this camera at this size",
            file=file,
            field="Geometry",
        )
    size = image_size or own
    distortion = camera.distortion
    w, h = size
    bottom = distortion.undistort(np.column_stack([np.linspace(0, w - 1, 9), np.full(9, h - 1.0)]))
    first_error: CalibrationError | None = None
    for units, unit_m in (("mm", 1e-3), ("m", 1.0)):
        try:
            H = check_homography(
                camera.floor_homography(unit_m), image_points=bottom, file=file, field="Camera"
            )
        except CalibrationError as e:
            first_error = first_error or e
            continue
        return Calibration(
            homography=H,
            method="tsai",
            image_size=size,
            extra={"world_units": units},
            distortion=distortion,
        )
    assert first_error is not None
    raise first_error
