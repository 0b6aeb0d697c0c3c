"""People in one frame -> foot points on the floor (background subtraction).

Per frame: the frame at a working resolution (speed: ~384 px wide is plenty to find a person),
a global gain that pins the frame's median brightness to the first frame's (lighting drift and
auto-exposure would otherwise turn the whole floor into foreground), OpenCV MOG2 with shadow
detection (shadow pixels are dropped), an opening and a vertical closing (legs and torso join),
then connected components.

Foot point: on the blob's lowest row, in the column where the body's axis meets it: the blob's
centroid carried down along the image of a vertical line (the recovered camera gives the lean), not
the centroid itself (it projects far behind the feet) nor the mean column of the lowest rows (feet
swing apart while walking: on PETS S2L1 the axis lowers the median column error from
3.7 to 2.9 px). `foot_column="feet"` keeps the lowest rows' mean column. By default the point is
the centre of the lowest row, moved `foot_offset_m` away from the camera (under the body);
`bottom_frac=1.0, foot_offset_m=0` gives a box's bottom-centre instead, the convention of MOT-style
ground truth.

Plausibility: how tall a 1.7 m person looks at the foot point comes from a pinhole camera recovered
from the homography (`camera_from_homography`: square pixels, centred principal point). Blobs
shorter than `min_height_ratio` of that are noise or a half-hidden person (their bottom is not the
feet) and are dropped; blobs much wider than one person are split into side-by-side people. If the
camera cannot be recovered (e.g. looking straight down), a blob-area rule is used instead.

Image edge: a person whose blob reaches the image's bottom row may have their feet just in view or
cut off below the frame. They are kept if they are at least `edge_height_ratio` (0.9) of a whole
person standing on that row: with the camera above head height a person's image height grows
more slowly than their feet move down the image, so a blob cut by the edge is visibly shorter than
a whole person standing on the last row, and 0.9 bounds the hidden part to about an eighth of the
person (camera 7 m up). Dropping every such blob lost people walking along the bottom of the image
(PETS S2L1: one person for 10 s, four of their straight pieces).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from .calibration import Calibration, PinholeCamera, camera_from_homography

__all__ = ["DEFAULT_WORKING_WIDTH", "Detection", "PersonDetector"]

DEFAULT_WORKING_WIDTH = 384
PERSON_HEIGHT_M = 1.7
PERSON_WIDTH_M = 0.55  # shoulders plus swinging arms, as a blob


@dataclass(frozen=True)
class Detection:
    """One person in one frame.

    Attributes:
        foot_px: foot point in full-resolution pixels (u, v).
        floor: the foot point on the floor, metres.
        bbox: (left, top, width, height) in full-resolution pixels.
        expected_height_px: how tall a 1.7 m person looks there (None: camera unknown).
    """

    foot_px: tuple[float, float]
    floor: tuple[float, float]
    bbox: tuple[float, float, float, float]
    expected_height_px: float | None


class PersonDetector:
    """Background subtraction that keeps its model across frames; call `detect` frame by frame."""

    def __init__(
        self,
        calibration: Calibration,
        image_size: tuple[int, int],
        *,
        working_width: int = DEFAULT_WORKING_WIDTH,
        background: np.ndarray | None = None,
        history: int = 300,
        var_threshold: float = 60.0,
        min_height_ratio: float = 0.7,
        edge_height_ratio: float = 0.9,
        max_width_ratio: float = 2.2,
        person_height_m: float = PERSON_HEIGHT_M,
        foot_rows: float = 0.08,
        open_px: int = 0,
        foot_offset_m: float = 0.05,
        foot_column: str = "axis",
        bottom_frac: float = 0.5,
    ):
        self.calibration = calibration
        self.image_size = (int(image_size[0]), int(image_size[1]))
        W, H = self.image_size
        self.scale = min(1.0, working_width / W)
        self.work_size = (max(1, round(W * self.scale)), max(1, round(H * self.scale)))
        self.min_height_ratio = min_height_ratio
        self.edge_height_ratio = edge_height_ratio
        self.max_width_ratio = max_width_ratio
        self.person_height_m = person_height_m
        self.foot_rows = foot_rows
        self.open_px = open_px
        self.foot_offset_m = foot_offset_m
        if foot_column not in ("axis", "feet"):
            raise ValueError(f"foot_column must be 'axis' or 'feet', got {foot_column!r}")
        self.foot_column = foot_column
        self.bottom_frac = bottom_frac
        self.camera: PinholeCamera | None = camera_from_homography(calibration, self.image_size)
        self._mog = cv2.createBackgroundSubtractorMOG2(
            history=history, varThreshold=var_threshold, detectShadows=True
        )
        self._mog.setShadowThreshold(0.6)
        self._open = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (max(1, open_px),) * 2)
        self._close = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (3, 7))
        self._ref_level: float | None = None
        if background is not None:
            # Start from a clean background (e.g. the median of sampled frames) rather than from a
            # first frame full of people, which would leave ghosts until they are learnt away.
            g = self._prepare(background)
            self._mog.apply(g, learningRate=1.0)

    def _prepare(self, frame: np.ndarray) -> np.ndarray:
        # Colour is kept: MOG2's shadow test then also compares chromaticity, so a dark-clothed
        # person standing in a shadow learnt a moment earlier is not mistaken for more shadow.
        g = frame
        if self.scale < 1.0:
            g = cv2.resize(g, self.work_size, interpolation=cv2.INTER_AREA)
        level = float(np.median(g[::4, ::4]))
        if self._ref_level is None:
            self._ref_level = max(level, 1.0)
        elif level > 0:
            g = cv2.convertScaleAbs(g, alpha=self._ref_level / level)
        return g

    def expected_height_px(self, floor_xy: np.ndarray) -> np.ndarray | None:
        """Image height (full-res pixels) of a `person_height_m` person standing at floor points."""
        if self.camera is None:
            return None
        xy = np.atleast_2d(floor_xy)
        n = len(xy)
        feet = self.camera.project(np.column_stack([xy, np.zeros(n)]))
        heads = self.camera.project(np.column_stack([xy, np.full(n, self.person_height_m)]))
        return np.linalg.norm(feet - heads, axis=1)

    def foreground(self, frame: np.ndarray) -> np.ndarray:
        """The cleaned foreground mask at working resolution (uint8 0/255)."""
        g = self._prepare(frame)
        fg = self._mog.apply(g)
        _, fg = cv2.threshold(fg, 200, 255, cv2.THRESH_BINARY)  # 127 = shadow
        if self.open_px:
            fg = cv2.morphologyEx(fg, cv2.MORPH_OPEN, self._open)
        fg = cv2.morphologyEx(fg, cv2.MORPH_CLOSE, self._close)
        return fg

    def detect(self, frame: np.ndarray) -> list[Detection]:
        """Foot points of the people in this frame (updates the background model)."""
        fg = self.foreground(frame)
        n, labels, stats, _ = cv2.connectedComponentsWithStats(fg, connectivity=8)
        hw, hh = self.work_size
        out: list[Detection] = []
        for i in range(1, n):
            x, y, w, h, area = (int(v) for v in stats[i])
            if area < 12 or h < 4:
                continue
            sub = labels[y : y + h, x : x + w] == i
            for u, v, left, width, bottom in self._feet(sub, x, y):
                # On the last row the feet may be below the image: only a whole person's height
                # says they are (about) on that row (module docstring).
                edge = bottom >= hh - 1
                out.extend(self._check(u, v, left, width, y, h, area, edge=edge))
        return out

    def _feet(self, sub: np.ndarray, x0: int, y0: int) -> list[tuple[float, float, int, int, int]]:
        """(u, v, left, width, lowest row) in working pixels for the person(s) in one blob."""
        h, w = sub.shape
        u0, v0 = x0 + w / 2, y0 + h
        exp_h = None
        if self.camera is not None:
            fl = self._to_floor(np.array([[u0, v0]]))
            e = self.expected_height_px(fl)
            exp_h = float(e[0]) * self.scale if e is not None else None
        k = 1
        if (
            exp_h is not None
            and w > self.max_width_ratio * exp_h * PERSON_WIDTH_M / PERSON_HEIGHT_M
        ):
            k = max(1, round(w / (exp_h * PERSON_WIDTH_M / PERSON_HEIGHT_M)))
        res = []
        for j in range(k):
            a, b = round(j * w / k), round((j + 1) * w / k)
            strip = sub[:, a:b]
            rows = np.flatnonzero(strip.any(axis=1))
            if len(rows) == 0:
                continue
            bottom = int(rows[-1])
            nrows = max(2, int(round(self.foot_rows * (bottom - rows[0] + 1))))
            ys, xs = np.nonzero(strip[max(0, bottom - nrows + 1) : bottom + 1])
            u = float(xs.mean())
            if self.foot_column == "axis":
                # The body's axis, not the feet: feet swing apart while walking, the torso does
                # not. The blob's centroid, carried down to the lowest row along the image of a
                # vertical line (perspective lean from the recovered camera).
                yy, xx = np.nonzero(strip)
                cu, cv = float(xx.mean()), float(yy.mean())
                u = cu + self._lean(x0 + a + cu + 0.5, y0 + bottom + 0.5) * (bottom - cv)
            # v at the centre of the lowest row by default (`bottom_frac` 0.5): blur and
            # anti-aliasing make partly covered edge pixels foreground, so the blob reaches about
            # half a pixel beyond the body. 1.0 = the row's lower edge, a box's bottom.
            res.append(
                (x0 + a + u + 0.5, y0 + bottom + self.bottom_frac, x0 + a, b - a, y0 + bottom)
            )
        return res

    def _lean(self, u: float, v: float) -> float:
        """du/dv of a vertical line's image near working pixel (u, v) (0 without a camera)."""
        if self.camera is None:
            return 0.0
        fl = self._to_floor(np.array([[u, v]]))[0]
        X = np.array([[fl[0], fl[1], 0.0], [fl[0], fl[1], self.person_height_m]])
        p = self.camera.project(X)
        dv = p[0, 1] - p[1, 1]
        return float((p[0, 0] - p[1, 0]) / dv) if abs(dv) > 1e-9 else 0.0

    def _to_floor(self, uv_work: np.ndarray) -> np.ndarray:
        full = (uv_work) / self.scale - 0.5
        return self.calibration.image_to_floor(full)

    def _check(
        self,
        u: float,
        v: float,
        left: int,
        width: int,
        top: int,
        height: int,
        area: int,
        *,
        edge: bool = False,
    ) -> list[Detection]:
        s = self.scale
        foot_full = np.array([[u / s - 0.5, v / s - 0.5]])
        floor = self.calibration.image_to_floor(foot_full)[0]
        if self.camera is not None and self.foot_offset_m:
            # The lowest blob row is the near edge of the feet: step back to under the body.
            away = floor - self.camera.centre[:2]
            n = float(np.hypot(*away))
            if n > 1e-6:
                floor = floor + self.foot_offset_m * away / n
        exp = self.expected_height_px(floor[None, :])
        exp_h = float(exp[0]) if exp is not None else None
        h_full = height / s
        if exp_h is not None:
            ratio = self.edge_height_ratio if edge else self.min_height_ratio
            if h_full < ratio * exp_h:
                return []
        elif edge or area / (s * s) < 150:
            return []  # without a camera, a blob on the image edge cannot be checked
        return [
            Detection(
                foot_px=(float(foot_full[0, 0]), float(foot_full[0, 1])),
                floor=(float(floor[0]), float(floor[1])),
                bbox=(left / s, top / s, width / s, h_full),
                expected_height_px=exp_h,
            )
        ]
