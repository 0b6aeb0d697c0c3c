"""People in one frame -> foot points on the floor (background subtraction).

Per frame: the frame at a working resolution (speed: ~384 px wide is plenty to find a person),
a global gain that pins the frame's median brightness to the first frame's (lighting drift and
auto-exposure would otherwise turn the whole floor into foreground), OpenCV MOG2 with shadow
labelling, an opening and a vertical closing (legs and torso join), then connected components of
confident foreground OR shadow-labelled pixels.

Shadow test by geometry (issue 18): MOG2 calls "shadow" whatever is a little darker than the floor
with the same hue, which is also grey, beige or navy clothing; dropping those pixels left the hip
as the lowest row, the height check then rejected the blob and the person vanished. Now a
shadow-labelled pixel counts only where an upright person can be: in the column band around the
body axis (the image of a vertical line; +-`band_half_width` person widths, 1.0), connected from the
torso down (`foot_model.run_bottom`), and not below where the feet of the tallest person
(`max_person_height_m`) whose head is the blob's top would be (`foot_model.foot_row_below_head`).
A cast shadow lies on the floor beside the feet, outside the band, and is dropped. If the confident
pixels alone already reach a whole person's height (`core_whole_ratio`), their bottom is the feet.
The body's shape (axis, width, top) comes from the confident pixels unless they are few
(`core_shape_share`: a grey person). Limit: a shadow reaching nearer the camera than the feet
inside the band looks like feet and moves the foot point towards the camera (bounded by the
tallest-person rule). Frames with most pixels "shadow" (the model's first frames) use the
confident pixels only. `shadow_geometry=False` drops every shadow pixel as before.

Hard cast shadows (issue 18, `cast_shadow`): shadows darker than MOG2's shadow range are
confident foreground to MOG2. One dominant light darkens the floor by one ratio, so the scene's
ratio is learnt from the same-hue foreground pixels (a sharp histogram peak) and pixels at it, with
their blurred rim, are cleared as floor before the components are found (`hard_shadows`, or a
known `shadow_ratio`). A person whose trousers are the floor's colour falls apart into head and
torso above and shoes below: parts stacked in one column that together make a 1.5-2.0 m person
are joined (`join_stacked`). Two people side by side often make a blob narrower than the width
rule: two heads at its top (the top profile's two peaks, a dip between) split it (`two_heads`).
Started from a clean background, MOG2 learns at 1 / `history` from
the first frame (its own start, 1 / (2 x frames seen), made a person standing still for half a
second background in a short clip).

Foot point: on the blob's lowest row, in the column where the body's axis meets it: the centroid
of the blob's upper `upper_frac` (above a shadow at the feet) carried down along the image of a
vertical line (the recovered camera gives the lean), not the centroid itself (it projects far
behind the feet) nor the mean column of the lowest rows (feet swing apart while walking: on PETS
S2L1 the axis lowers the median column error from 3.7 to 2.9 px). `foot_column="feet"` keeps the
lowest rows' mean column. The lowest row is the image bottom of the feet; the point under the body
is the centre of an upright cylinder of radius `foot_offset_m` (`FOOT_RADIUS_M`, 0.12 m: two
shoes, not one post) whose image bottom is there (`foot_model.foot_under_body`: on the radial
line of the axis, r / cos of its angle to the image row's floor normal). `bottom_frac=1.0,
foot_offset_m=0` gives a box's bottom-centre instead, the convention of MOT-style ground truth.

Plausibility: how tall a 1.7 m person looks at the foot point comes from a pinhole camera recovered
from the homography (`camera_from_homography`: square pixels, centred principal point). Blobs
shorter than `min_height_ratio` of that are dropped, and so are blobs shorter than any adult
(`min_person_height_m` 1.5 m from the head row: `cut_feet="drop"`): their bottom is not the feet
(legs hidden by someone in front or the same colour as the floor) and the foot point would be far
off. Blobs much wider than one person (their upper part, above any shadow) are split into
side-by-side people; blobs much taller than one person at their foot point (`depth_split_ratio`
1.35) are two people one behind the other: a near one with its feet at the bottom and a far one
whose head is the top and whose feet, hidden, are where a 1.7 m person with that head stands. If
the camera cannot be recovered (e.g. looking straight down), shadows are dropped and a blob-area
rule is used instead.

Image edge: a person whose blob reaches the image's bottom row may have their feet just in view or
cut off below the frame. They are kept if they are at least `edge_height_ratio` (0.9) of a whole
person standing on that row: with the camera above head height a person's image height grows
more slowly than their feet move down the image, so a blob cut by the edge is visibly shorter than
a whole person standing on the last row, and 0.9 bounds the hidden part to about an eighth of the
person (camera 7 m up). Dropping every such blob lost people walking along the bottom of the image
(PETS S2L1: one person for 10 s, four of their straight pieces).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import cv2
import numpy as np

from .calibration import Calibration, PinholeCamera, camera_from_homography
from .cast_shadow import ShadowRatio, ratios_to_background
from .foot_model import foot_row_below_head, foot_under_body, run_bottom

__all__ = ["DEFAULT_WORKING_WIDTH", "FOOT_RADIUS_M", "Detection", "PersonDetector"]

DEFAULT_WORKING_WIDTH = 384
PERSON_HEIGHT_M = 1.7
PERSON_WIDTH_M = 0.55  # shoulders plus swinging arms, as a blob
# How far the near edge of a person's feet lies from the body's axis, seen from the camera: two
# shoes (0.10 m wide, 0.27 m long, the ankle ~0.1 m from the heel) about 0.1-0.2 m apart; from the
# side of a walker 0.10 m (half the step width + half a shoe), from behind or in front 0.11-0.17 m
# plus the stride. The lower end of that range, so the foot point is not pushed past the axis;
# the suite's walkers are still 3 cm nearer the camera with it (docs/video.md, third session).
FOOT_RADIUS_M = 0.12
_LUT_STEP = 4  # working pixels between entries of the expected-height table
_BG_EVERY = 20  # frames between refreshes of the background image the shadow ratio compares with
_HIST_STEP = 4  # the shadow-ratio histogram sees 1 in 4 pixels (every 2nd row and column)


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


@dataclass(frozen=True)
class _Person:
    """One person found in a blob, working pixels: foot (u, v), column extent, top/bottom rows."""

    u: float
    v: float
    left: int
    width: int
    top: int
    bottom: int
    cut: bool = False  # feet hidden: placed from the head (then only the top is measured)


def _median_u8(a: np.ndarray) -> float:
    """`np.median` of a uint8 array, from its histogram (exact; a sort was slower)."""
    c = np.cumsum(np.bincount(a.ravel(), minlength=256))
    n = a.size
    lo, hi = np.searchsorted(c, [(n - 1) // 2, n // 2], side="right")
    return (int(lo) + int(hi)) / 2


def _extent(mask: np.ndarray) -> tuple[int, int, int, int]:
    """(left, top, width, height) of a boolean mask's True pixels, zeros if none.

    One OpenCV call instead of two `any` reductions and `flatnonzero`s (called per person).
    """
    if mask.size == 0:
        return 0, 0, 0, 0
    x, y, w, h = cv2.boundingRect(mask.view(np.uint8))
    return (int(x), int(y), int(w), int(h)) if w else (0, 0, 0, 0)


def _head_valley(shape: np.ndarray, wp: float, exp_h: float) -> int | None:
    """The column between two heads at the top of a blob, or None (one head).

    Why (issue 18): two people walking side by side 0.5-0.8 m apart make a blob 1.9-2.5 person
    widths wide, often below the width rule. Their heads still show as two tops: the blob's top
    profile (first row per column) has two peaks at about the same height (within `0.12 x` a
    person's height: shoulders are ~0.18 below the head), at least 0.6 person widths apart, with
    a dip of at least 0.08 x height between them (the necks and shoulders).
    """
    h, w = shape.shape
    if w < 3:
        return None
    any_col = shape.any(axis=0)
    top = np.where(any_col, shape.argmax(axis=0), h).astype(float)
    k = max(1, round(0.15 * wp)) * 2 + 1  # smooth over ~a head's width / 3
    top = np.convolve(np.pad(top, k // 2, mode="edge"), np.ones(k) / k, mode="valid")
    c1 = int(np.argmin(top))
    sep = max(1, int(0.6 * wp))
    others = [c for c in range(w) if abs(c - c1) >= sep]
    if not others:
        return None
    c2 = min(others, key=lambda c: top[c])
    if top[c2] - top[c1] > 0.12 * exp_h:
        return None
    lo, hi = sorted((c1, c2))
    valley = lo + int(np.argmax(top[lo : hi + 1]))
    if top[valley] - max(top[c1], top[c2]) < 0.08 * exp_h:
        return None
    return valley


def _column_groups(spans: list[tuple[int, int]], overlap: float = 0.5) -> list[list[int]]:
    """Indices of (left, width) column spans grouped where they overlap (>= `overlap` of the
    narrower): the confident parts of one upright person (a head above trousers, the shirt
    between them labelled shadow) stack in one column; people side by side do not.
    """
    parent = list(range(len(spans)))

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for i, (a, wa) in enumerate(spans):
        for j in range(i):
            b, wb = spans[j]
            common = min(a + wa, b + wb) - max(a, b)
            if common >= overlap * min(wa, wb):
                parent[root(i)] = root(j)
    out: dict[int, list[int]] = {}
    for i in range(len(spans)):
        out.setdefault(root(i), []).append(i)
    return list(out.values())


def _lean_scalar(
    coeffs: tuple[list[list[float]], list[list[float]], list[float], float], x: float, y: float
) -> float:
    """du/dv of the image of a vertical line through full-res pixel (x, y)'s floor point.

    The plain-float form of `PersonDetector._lean`'s numpy path: floor point by the homography,
    then its foot and its `height` above projected by P = K [R | t].
    """
    H, KR, Kt, height = coeffs
    w = H[2][0] * x + H[2][1] * y + H[2][2]
    fx = (H[0][0] * x + H[0][1] * y + H[0][2]) / w
    fy = (H[1][0] * x + H[1][1] * y + H[1][2]) / w
    q = [KR[i][0] * fx + KR[i][1] * fy + Kt[i] for i in range(3)]
    dq = [KR[i][2] * height for i in range(3)]
    u0, v0 = q[0] / q[2], q[1] / q[2]
    z1 = q[2] + dq[2]
    u1, v1 = (q[0] + dq[0]) / z1, (q[1] + dq[1]) / z1
    dv = v0 - v1
    return (u0 - u1) / dv if abs(dv) > 1e-9 else 0.0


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
        foot_offset_m: float = FOOT_RADIUS_M,
        foot_column: str = "axis",
        bottom_frac: float = 0.5,
        shadow_geometry: bool = True,
        upper_frac: float = 0.7,
        band_half_width: float = 1.0,
        foot_min_width: float = 0.0,
        core_whole_ratio: float = 0.7,
        max_person_height_m: float = 2.0,
        depth_split_ratio: float = 1.35,
        max_shadow_share: float = 0.3,
        min_core_share: float = 0.0,
        cut_feet: str = "drop",
        min_person_height_m: float = 1.5,
        shadow_threshold: float = 0.6,
        cut_visible_ratio: float = 0.5,
        core_shape_share: float = 0.3,
        depth_far: bool = True,
        hard_shadows: bool = True,
        shadow_ratio: float | None = None,
        learning_rate: float | None = None,
        join_stacked: bool = True,
        two_heads: bool = True,
        min_pair_width: float = 1.5,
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
        self.shadow_geometry = shadow_geometry
        self.upper_frac = upper_frac
        self.band_half_width = band_half_width
        self.foot_min_width = foot_min_width
        self.core_whole_ratio = core_whole_ratio
        self.max_person_height_m = max_person_height_m
        self.depth_split_ratio = depth_split_ratio
        self.max_shadow_share = max_shadow_share
        self.min_core_share = min_core_share
        if cut_feet not in ("head", "drop", "keep"):
            raise ValueError(f"cut_feet must be 'head', 'drop' or 'keep', got {cut_feet!r}")
        self.cut_feet = cut_feet
        self.min_person_height_m = min_person_height_m
        self.cut_visible_ratio = cut_visible_ratio
        self.core_shape_share = core_shape_share
        self.depth_far = depth_far
        self.camera: PinholeCamera | None = camera_from_homography(calibration, self.image_size)
        self._lut = self._height_table()
        # 16-bit labels when they cannot overflow (8-connected: at most one component per 2 x 2
        # pixels): OpenCV labels the same, about 3x faster than with 32-bit labels.
        ww, wh = self.work_size
        self._ltype = cv2.CV_16U if ((ww + 1) // 2) * ((wh + 1) // 2) < 65535 else cv2.CV_32S
        # Plain floats for `_lean` (called per person: numpy's per-call overhead dominated).
        self._lean_coeffs: (
            tuple[list[list[float]], list[list[float]], list[float], float] | None
        ) = (
            None
            if self.camera is None or calibration.distortion is not None
            else (
                calibration.homography.tolist(),
                (self.camera.K @ self.camera.R).tolist(),
                (self.camera.K @ self.camera.t).tolist(),
                person_height_m,
            )
        )
        self._head_luts: dict[float, np.ndarray] = {}
        self._mog = cv2.createBackgroundSubtractorMOG2(
            history=history, varThreshold=var_threshold, detectShadows=True
        )
        self._mog.setShadowThreshold(shadow_threshold)
        self._open = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (max(1, open_px),) * 2)
        self._close = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (3, 7))
        self._rim = cv2.getStructuringElement(cv2.MORPH_RECT, (5, 5))
        self._ref_level: float | None = None
        self.join_stacked = join_stacked
        self.two_heads = two_heads
        self.min_pair_width = min_pair_width
        # Hard cast shadows (`cast_shadow`): the scene's shadow ratio, learnt (or given), and
        # MOG2's background image to compare with (refreshed every `_BG_EVERY` frames). Only
        # below MOG2's own shadow range: shadows lighter than that are MOG2's label, which the
        # geometric test handles, and uniform grey clothes on a plain floor (one ratio, like a
        # shadow) are mostly lighter than that too.
        self._hard: ShadowRatio | None = ShadowRatio(hi=shadow_threshold) if hard_shadows else None
        if self._hard is not None and shadow_ratio is not None:
            self._hard.ratio = float(shadow_ratio)
            self._hard.decay = 1.0
            self._hard.min_pixels = float("inf")  # fixed: never re-estimated
        self._bg_image: np.ndarray | None = None
        self._n_frames = 0
        # With a clean background given, learn at the rate MOG2 settles at (1 / history) from the
        # first frame: its own rate starts at 1 / (2 x frames seen), so in a short clip a person
        # standing still for half a second became background (issue 18).
        if learning_rate is None:
            learning_rate = 1.0 / history if background is not None else -1.0
        self._rate = float(learning_rate)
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
        level = _median_u8(g[::4, ::4]) if g.dtype == np.uint8 else float(np.median(g[::4, ::4]))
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
        """The cleaned foreground mask at working resolution (uint8 0/255).

        Confident foreground or shadow-labelled pixels when a camera is known (the shadow test
        is geometric, see `detect`), confident foreground only otherwise.
        """
        return self._masks(frame)[0]

    def _masks(self, frame: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(foreground or shadow, confident foreground), both closed, working resolution."""
        g = self._prepare(frame)
        fg = self._mog.apply(g, learningRate=self._rate)
        # MOG2's labels are 0, 127 (shadow) and 255: thresholds pick them (faster than np.where).
        if self.camera is None or not self.shadow_geometry:
            core = self._clean(cv2.threshold(fg, 254, 255, cv2.THRESH_BINARY)[1])
            return core, core
        few = fg[::4, ::4]
        if np.count_nonzero(few == 127) > self.max_shadow_share * few.size:
            # The model's first frames (everything "shadow") or a sudden lighting change: the
            # label says nothing about people here.
            core = self._clean(cv2.threshold(fg, 254, 255, cv2.THRESH_BINARY)[1])
            return core, core
        if self._hard is not None and g.ndim == 3:
            self._label_hard_shadows(g, fg)
        core = self._clean(cv2.threshold(fg, 254, 255, cv2.THRESH_BINARY)[1])
        union = self._clean(cv2.threshold(fg, 126, 255, cv2.THRESH_BINARY)[1])
        return cv2.bitwise_or(union, core), core

    def _label_hard_shadows(self, g: np.ndarray, fg: np.ndarray) -> None:
        """Clear (in place) the foreground pixels at the scene's hard-shadow ratio: floor."""
        assert self._hard is not None
        if self._bg_image is None or self._n_frames % _BG_EVERY == 0:
            self._bg_image = self._mog.getBackgroundImage()
        self._n_frames += 1
        bgi = self._bg_image
        if bgi is None or bgi.shape != g.shape:
            return
        if self._hard.min_pixels != float("inf") and self._n_frames % 2:
            # The histogram from every 2nd row and column of every 2nd frame (each pixel weighted
            # 4, the frame 2: the same counts): its statistics are all it needs, and in a scene
            # without hard shadows (no ratio learnt) this is all the work done.
            ys, xs = np.nonzero(fg[::2, ::2])
            if ys.size:
                ys, xs = 2 * ys, 2 * xs
                a, spread = ratios_to_background(g[ys, xs], bgi[ys, xs])
                self._hard.update(a, spread, weight=2 * _HIST_STEP, decay=self._hard.decay**2)
        if self._hard.ratio is None:
            return
        flat = fg.reshape(-1)
        idx = np.flatnonzero(flat)
        if idx.size == 0:
            return
        pixels, bg = g.reshape(-1, 3), bgi.reshape(-1, 3)
        a, spread = ratios_to_background(pixels[idx], bg[idx])
        hit = self._hard.is_shadow(a, spread)
        if not hit.any():
            return
        # The shadow's blurred rim (between g and the floor's own level) lies beside it: cleared
        # too, or it outlines the shadow and the closing joins it to the feet.
        seed = np.zeros(fg.shape, np.uint8)
        seed.reshape(-1)[idx[hit]] = 255
        near = cv2.dilate(seed, self._rim)
        rim = self._hard.is_rim(a, spread) & (near.reshape(-1)[idx] > 0)
        flat[idx[hit | rim]] = 0

    def _clean(self, mask: np.ndarray) -> np.ndarray:
        """An optional opening, then a vertical closing (legs and torso join)."""
        if self.open_px:
            mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, self._open)
        return cv2.morphologyEx(mask, cv2.MORPH_CLOSE, self._close)

    def detect(self, frame: np.ndarray) -> list[Detection]:
        """Foot points of the people in this frame (updates the background model)."""
        union, core = self._masks(frame)
        n, labels, stats, _ = cv2.connectedComponentsWithStats(
            union, connectivity=8, ltype=self._ltype
        )
        hw, hh = self.work_size
        # Specks first, in one go (most components are a few pixels of noise).
        st = stats[1:]
        keep = np.flatnonzero((st[:, cv2.CC_STAT_AREA] >= 12) & (st[:, cv2.CC_STAT_HEIGHT] >= 4))
        found: list[tuple[_Person, int, bool]] = []
        boxes = {i: tuple(b) for i, b in zip((keep + 1).tolist(), st[keep].tolist(), strict=True)}
        for group in self._stacked(boxes):
            if len(group) == 1:
                i = group[0]
                x, y, w, h, area = boxes[i]
                e = self._expected_work(x + w / 2, y + h)
                if e is not None and h < 0.5 * self.min_height_ratio * e:
                    continue  # far too short for anyone standing there (noise), checked cheaply
                sub = labels[y : y + h, x : x + w] == i
            else:
                sub, (x, y, w, h), area = self._joined(labels, boxes, group)
            sub_core = sub & (core[y : y + h, x : x + w] > 0)
            for p in self._blob_people(sub, sub_core, x, y):
                # On the last row the feet may be below the image: only a whole person's height
                # says they are (about) on that row (module docstring).
                found.append((p, area, p.bottom >= hh - 1))
        return self._check_all(found)

    def _stacked(self, boxes: dict[int, tuple[int, ...]]) -> list[list[int]]:
        """Components grouped where one is a person's upper body and another their feet.

        Why (issue 18): trousers the colour of the floor are not foreground at all, so a person
        falls apart into head and torso above and shoes (with their shadow) below. A component too
        short to be an adult on its own is joined with the nearest component below it that lies
        in its column (the image of a vertical line) and reaches the rows where the feet of a
        person with that head can be (`min_person_height_m` .. `max_person_height_m`).
        """
        if self.camera is None or not self.join_stacked or len(boxes) < 2:
            return [[i] for i in boxes]
        used: set[int] = set()
        groups: list[list[int]] = []
        for a, (x, y, w, h, _) in sorted(boxes.items(), key=lambda kv: kv[1][1]):
            if a in used:
                continue
            ua, bot = x + w / 2, y + h - 1
            v_min = self._head_foot(ua, y, self.min_person_height_m)
            if not np.isfinite(v_min) or bot + 1 >= self._head_foot(ua, y, self.person_height_m):
                continue  # a whole person of typical height alone (or no geometry)
            v_max = self._head_foot(ua, y, self.max_person_height_m)
            e = self._expected_work(ua, v_min)
            if e is None:
                continue
            half = 0.5 * e * PERSON_WIDTH_M / PERSON_HEIGHT_M
            lean = self._lean(ua, bot)
            best, best_gap = None, np.inf
            for b, (bx, by, bw, bh, _) in boxes.items():
                if b == a or b in used or by <= bot or by > v_max or by + bh < v_min:
                    continue
                u_at = ua + lean * (by - bot)
                if bx - half <= u_at <= bx + bw + half and by - bot < best_gap:
                    best, best_gap = b, by - bot
            if best is not None:
                groups.append([a, best])
                used.update((a, best))
        groups += [[i] for i in boxes if i not in used]
        return groups

    def _joined(
        self, labels: np.ndarray, boxes: dict[int, tuple[int, ...]], group: list[int]
    ) -> tuple[np.ndarray, tuple[int, int, int, int], int]:
        """(mask, box, area) of an upper body and feet joined: the gap between them is bridged in
        the upper part's lowest columns (the unseen trousers, as uncertain pixels)."""
        a, b = group
        ax, ay, aw, ah, aa = boxes[a]
        bx, by, bw, bh, ba = boxes[b]
        x, y = min(ax, bx), ay
        w, h = max(ax + aw, bx + bw) - x, by + bh - y
        lab = labels[y : y + h, x : x + w]
        sub = (lab == a) | (lab == b)
        a_bottom = ah - 1
        lo_rows = sub[max(0, a_bottom - 2) : a_bottom + 1] & (
            lab[max(0, a_bottom - 2) : a_bottom + 1] == a
        )
        c0, _, cw, _ = _extent(lo_rows)
        if cw:
            sub[a_bottom + 1 : by - y, c0 : c0 + cw] = True
        return sub, (x, y, w, h), aa + ba

    def _blob_people(self, sub: np.ndarray, core: np.ndarray, x0: int, y0: int) -> list[_Person]:
        """People in one blob; each confident part on its own if shadow pixels join several.

        Why: two people close together (one behind the other, crossing) are often joined only by
        shadow-labelled pixels (a shadow, the floor between their legs); the confident parts
        then still say who is who. Parts too small to be a person (`_check` drops them) are fine.
        """
        n_core = np.count_nonzero(core)
        if (
            self.camera is None
            or n_core == 0
            or n_core < self.core_shape_share * np.count_nonzero(sub)
        ):
            return self._people(sub, core, x0, y0)
        n, lab, stats, _ = cv2.connectedComponentsWithStats(
            core.view(np.uint8), connectivity=8, ltype=self._ltype
        )
        big = [j for j in range(1, n) if stats[j, cv2.CC_STAT_AREA] >= 12]
        groups = _column_groups(
            [(int(stats[j, cv2.CC_STAT_LEFT]), int(stats[j, cv2.CC_STAT_WIDTH])) for j in big]
        )
        if len(groups) <= 1:
            return self._people(sub, core, x0, y0)
        out: list[_Person] = []
        for grp in groups:
            part = lab == big[grp[0]]
            for g in grp[1:]:
                part |= lab == big[g]
            out.extend(self._people(sub, part, x0, y0, force_core=True))
        return out

    def _expected_work(self, u: float, v: float) -> float | None:
        """Expected person height in working pixels at working pixel (u, v) taken as the feet.

        From a table every `_LUT_STEP` working pixels (it changes by well under 1 % over that; the
        per-call projection was a fifth of the detector's time); exact off the table.
        """
        if self._lut is None:
            return None
        i, j = int(v / _LUT_STEP + 0.5), int(u / _LUT_STEP + 0.5)
        if 0 <= i < self._lut.shape[0] and 0 <= j < self._lut.shape[1]:
            e = float(self._lut[i, j])
            if np.isfinite(e):
                return e
        exp = self.expected_height_px(self._to_floor(np.array([[u, v]])))
        return float(exp[0]) * self.scale if exp is not None else None

    def _height_table(self) -> np.ndarray | None:
        """Expected person height (working px) on a grid of working pixels (NaN: no floor)."""
        if self.camera is None:
            return None
        w, h = self.work_size
        vs, us = np.arange(0, h + _LUT_STEP, _LUT_STEP), np.arange(0, w + _LUT_STEP, _LUT_STEP)
        uu, vv = np.meshgrid(us.astype(float), vs.astype(float))
        uv = np.column_stack([uu.ravel(), vv.ravel()])
        with np.errstate(all="ignore"):
            fl = self._to_floor(uv)
            e = self.expected_height_px(fl)
            assert e is not None
            e = e * self.scale
            # Beyond the horizon (floor point behind the camera) the value means nothing.
            q = (
                np.column_stack([uv / self.scale - 0.5, np.ones(len(uv))])
                @ (self.calibration.homography[2])
            )
            ref = np.array([(self.image_size[0] - 1) / 2, self.image_size[1] - 1.0, 1.0])
            bad = np.sign(q) != np.sign(ref @ self.calibration.homography[2])
        e[bad | ~np.isfinite(e)] = np.nan
        return e.reshape(uu.shape)

    def _people(
        self, sub: np.ndarray, core: np.ndarray, x0: int, y0: int, *, force_core: bool = False
    ) -> list[_Person]:
        """The person or people in one blob (working pixels).

        Side by side: the blob's upper part (head and torso: above any cast shadow, which lies on
        the floor) much wider than one person is cut into equal strips. One behind the other: see
        `_split_depth`.
        """
        h, w = sub.shape
        if self.camera is None:
            # No camera: no geometry, the blob's own extent (shadow pixels were already dropped).
            return self._strips(sub, core, x0, y0, None, 0, w, 1)
        # The body's shape (width, axis, top, scale) from the confident pixels unless they are few
        # (a grey person): shadow pixels join neighbours, pull the axis and reach beyond the feet.
        use_core = force_core or np.count_nonzero(core) >= self.core_shape_share * np.count_nonzero(
            sub
        )
        shape = core if use_core else sub
        c0, top, cw, rh = _extent(shape)  # the pixels' extent
        if cw == 0:
            return []
        exp_h = self._expected_work(x0 + (2 * c0 + cw) / 2, y0 + top + rh)
        if exp_h is None:
            return []
        wp = exp_h * PERSON_WIDTH_M / PERSON_HEIGHT_M
        upper = shape[top : top + max(2, round(self.upper_frac * min(exp_h, h)))]
        a, _, b, _ = _extent(upper)
        a, b = (a, a + b) if b else (0, w)
        k = 1
        if b - a > self.max_width_ratio * wp:
            k = max(1, round((b - a) / wp))
        elif self.two_heads and b - a > self.min_pair_width * wp:
            cut = _head_valley(shape[:, a:b], wp, exp_h)
            if cut is not None:
                return self._strips(sub, core, x0, y0, exp_h, a, b, 2, shape, cuts=[a + cut])
        return self._strips(sub, core, x0, y0, exp_h, a, b, k, shape)

    def _strips(
        self,
        sub: np.ndarray,
        core: np.ndarray,
        x0: int,
        y0: int,
        exp_h: float | None,
        a: int,
        b: int,
        k: int,
        shape: np.ndarray | None = None,
        cuts: list[int] | None = None,
    ) -> list[_Person]:
        out: list[_Person] = []
        edges = [a, *cuts, b] if cuts else [a + round(j * (b - a) / k) for j in range(k + 1)]
        for lo, hi in zip(edges[:-1], edges[1:], strict=True):
            p = self._one(sub, core, x0, y0, exp_h, lo, hi, clip=k > 1, shape=shape)
            if p is not None:
                out.extend(self._split_depth(sub, p, x0, y0, lo, hi, clip=k > 1))
        return out

    def _axis(
        self, sub: np.ndarray, x0: int, y0: int, rows: slice, lo: int, hi: int, v_ref: float
    ) -> tuple[float, float, float] | None:
        """(cu, cv, lean) of the body axis from the blob's pixels in `rows` x [lo, hi)."""
        m = cv2.moments(sub[rows, lo:hi].view(np.uint8), binaryImage=True)
        if m["m00"] == 0:
            return None
        # Integer sums, exact in double: the same as the pixels' mean column and row.
        cu, cv = m["m10"] / m["m00"] + lo, m["m01"] / m["m00"] + (rows.start or 0)
        return cu, cv, self._lean(x0 + cu + 0.5, y0 + v_ref + 0.5)

    def _band(
        self,
        shape: tuple[int, int],
        axis: tuple[float, float, float],
        half: float,
        lo: int,
        hi: int,
        clip: bool,
    ) -> np.ndarray:
        """The column band of an upright person around its axis (boolean, blob coordinates)."""
        h, w = shape
        cu, cv, lean = axis
        centre = cu + lean * (np.arange(h) - cv)
        band = np.abs(np.arange(w)[None, :] + 0.5 - (centre[:, None] + 0.5)) <= half
        if clip:
            band[:, :lo] = False
            band[:, hi:] = False
        return band

    def _one(
        self,
        sub: np.ndarray,
        core: np.ndarray,
        x0: int,
        y0: int,
        exp_h: float | None,
        lo: int,
        hi: int,
        *,
        clip: bool,
        shape: np.ndarray | None = None,
    ) -> _Person | None:
        """One upright person in the columns [lo, hi) of a blob, or None."""
        h, w = sub.shape
        shape = sub if shape is None else shape
        _, top, _, nrows = _extent(shape[:, lo:hi])
        if nrows == 0:
            return None
        if exp_h is None:
            part = np.zeros_like(core)
            part[:, lo:hi] = core[:, lo:hi]
            rows = np.flatnonzero(part.any(axis=1))
            if len(rows) == 0:
                return None
            bottom = int(rows[-1])
            ax = self._axis(part, x0, y0, slice(0, h), lo, hi, bottom)
            if ax is None:
                return None
            ax = (ax[0], ax[1], 0.0)
            return self._person(part, x0, y0, top, bottom, ax)
        wp = exp_h * PERSON_WIDTH_M / PERSON_HEIGHT_M
        # Head and torso give the axis: above the feet, so a shadow beside them does not pull it.
        n_up = max(2, round(self.upper_frac * exp_h))
        ax = self._axis(shape, x0, y0, slice(top, top + n_up), lo, hi, h - 1)
        if ax is None:
            return None
        band = self._band((h, w), ax, self.band_half_width * wp, lo, hi, clip)
        min_px = max(1.0, self.foot_min_width * wp)
        sub_band = sub & band
        in_core, in_all = np.count_nonzero(core & band, axis=1), np.count_nonzero(sub_band, axis=1)
        if in_core.sum() < self.min_core_share * in_all.sum():
            return None  # (almost) all "shadow": a shadow on its own, or floor noise
        b_core = run_bottom(in_core >= min_px, top)
        b_all = run_bottom(in_all >= min_px, top)
        if b_all is None:
            return None
        bottom = b_all
        if b_core is not None:
            e_core = self._expected_work(
                x0 + ax[0] + ax[2] * (b_core - ax[1]) + 0.5, y0 + b_core + 1
            )
            adult = self._head_foot(
                x0 + ax[0] + ax[2] * (top - ax[1]) + 0.5, y0 + top, self.min_person_height_m
            )
            if (
                e_core is not None
                and b_core - top + 1 >= self.core_whole_ratio * e_core
                and y0 + b_core + 1 >= adult
            ):
                # The confident pixels already reach the feet of an adult with this head: what is
                # below is shadow on the floor. (Not a dark top over grey trousers: the top alone
                # is 0.7 of a person standing at its lower edge, but no adult's feet are there.)
                bottom = b_core
            else:
                bottom = max(b_core, min(b_all, self._feet_cap(x0 + ax[0], y0 + top, y0)))
        else:
            bottom = min(b_all, self._feet_cap(x0 + ax[0], y0 + top, y0))
        if bottom < top:
            return None
        p = self._person(sub_band, x0, y0, top, bottom, ax)
        if self.cut_feet == "keep":
            return p
        head_u = x0 + ax[0] + ax[2] * (top - ax[1]) + 0.5
        if p.bottom + 1 >= self._head_foot(head_u, p.top, self.min_person_height_m):
            return p
        # Shorter than any adult: the feet are hidden (by someone in front, or trousers that look
        # like the floor). Where a `person_height_m` person with this head stands, if enough of
        # them is visible.
        if self.cut_feet == "drop":
            return None
        v = self._head_foot(head_u, p.top, self.person_height_m)
        e = self._expected_work(head_u, v)
        if not np.isfinite(v) or e is None or p.bottom - p.top + 1 < self.cut_visible_ratio * e:
            return None
        u = x0 + ax[0] + ax[2] * (v - 0.5 - ax[1]) + 0.5
        vb = int(np.floor(v))
        return replace(p, u=u, v=v + self.bottom_frac - 0.5, bottom=vb, cut=True)

    def _head_foot(self, u: float, top: float, height_m: float) -> float:
        """Working row (continuous) of the feet of a `height_m` person whose top row is `top`.

        Bilinear in a table per height (smooth; exact off the table or near the horizon).
        """
        assert self.camera is not None
        t = self._head_luts.get(height_m)
        if t is None:
            t = self._head_luts[height_m] = self._head_table(height_m)
        x, y = u / _LUT_STEP, top / _LUT_STEP
        j, i = int(x), int(y)
        if 0 <= i < t.shape[0] - 1 and 0 <= j < t.shape[1] - 1:
            fx, fy = x - j, y - i
            c = t[i : i + 2, j : j + 2]
            v = (c[0, 0] * (1 - fx) + c[0, 1] * fx) * (1 - fy) + (
                c[1, 0] * (1 - fx) + c[1, 1] * fx
            ) * fy
            if np.isfinite(v):
                return float(v)
        return self._head_foot_exact(np.array([[u, top]]), height_m)[0]

    def _head_foot_exact(self, uv_work: np.ndarray, height_m: float) -> np.ndarray:
        assert self.camera is not None
        s = self.scale
        v = foot_row_below_head(self.camera, uv_work / s - 0.5, height_m)
        return (v + 0.5) * s

    def _head_table(self, height_m: float) -> np.ndarray:
        w, h = self.work_size
        vs, us = np.arange(0, h + _LUT_STEP, _LUT_STEP), np.arange(0, w + _LUT_STEP, _LUT_STEP)
        uu, vv = np.meshgrid(us.astype(float), vs.astype(float))
        with np.errstate(all="ignore"):
            t = self._head_foot_exact(np.column_stack([uu.ravel(), vv.ravel()]), height_m)
        t[~np.isfinite(t)] = np.nan
        return t.reshape(uu.shape)

    def _feet_cap(self, u_head: float, v_head: float, y0: int) -> int:
        """Lowest blob row the feet of the tallest person with this head can reach."""
        v = self._head_foot(u_head, int(v_head), self.max_person_height_m)
        return int(np.floor(v)) - y0 if np.isfinite(v) else 1 << 30

    def _person(
        self,
        mask: np.ndarray,
        x0: int,
        y0: int,
        top: int,
        bottom: int,
        ax: tuple[float, float, float],
    ) -> _Person:
        """The foot point of a person whose pixels are `mask` (blob coordinates)."""
        cu, cv, lean = ax
        u = cu + lean * (bottom - cv)
        c0, _, cw, _ = _extent(mask[top : bottom + 1])
        left = c0 if cw else int(cu)
        width = cw if cw else 1
        if self.foot_column == "feet":
            nrows = max(2, int(round(self.foot_rows * (bottom - top + 1))))
            _, xs = np.nonzero(mask[max(top, bottom - nrows + 1) : bottom + 1])
            if len(xs):
                u = float(xs.mean())
        # v at the centre of the lowest row by default (`bottom_frac` 0.5): blur and
        # anti-aliasing make partly covered edge pixels foreground, so the blob reaches about
        # half a pixel beyond the body. 1.0 = the row's lower edge, a box's bottom.
        return _Person(
            u=x0 + u + 0.5,
            v=y0 + bottom + self.bottom_frac,
            left=x0 + left,
            width=width,
            top=y0 + top,
            bottom=y0 + bottom,
        )

    def _split_depth(
        self, sub: np.ndarray, p: _Person, x0: int, y0: int, lo: int, hi: int, *, clip: bool
    ) -> list[_Person]:
        """Two people one behind the other make one tall blob: split it along the depth axis.

        A blob much taller (`depth_split_ratio`) than one person at its foot point is a near person
        (feet at the blob's bottom) and a far one whose head is the blob's top: their feet are where
        a `person_height_m` person with that head stands, which must lie between the two.
        """
        exp_b = self._expected_work(p.u, p.bottom + 1)
        if (
            self.camera is None
            or exp_b is None
            or p.bottom - p.top + 1 <= self.depth_split_ratio * exp_b
        ):
            return [p]
        v_far = self._head_foot(p.u, p.top, self.person_height_m)
        if not np.isfinite(v_far):
            return [p]
        far_bottom = int(np.floor(v_far))
        near_top = int(round(p.bottom + 1 - exp_b))
        # Consistent: the far person's feet hidden behind the near one (between its head and feet).
        if not (near_top <= far_bottom <= p.bottom - 0.2 * exp_b):
            return [p]
        h = sub.shape[0]
        exp_far = self._expected_work(p.u, far_bottom + 1) or exp_b
        n_up = max(2, round(self.upper_frac * exp_far))
        ax_far = self._axis(
            sub, x0, y0, slice(p.top - y0, p.top - y0 + n_up), lo, hi, far_bottom - y0
        )
        r0 = max(0, near_top - y0)
        ax_near = self._axis(
            sub,
            x0,
            y0,
            slice(r0, r0 + max(2, round(self.upper_frac * exp_b))),
            lo,
            hi,
            p.bottom - y0,
        )
        if ax_far is None or ax_near is None:
            return [p]
        wp = exp_b * PERSON_WIDTH_M / PERSON_HEIGHT_M
        band_n = self._band(sub.shape, ax_near, self.band_half_width * wp, lo, hi, clip)
        band_f = self._band(sub.shape, ax_far, self.band_half_width * wp, lo, hi, clip)
        near = self._person(sub & band_n, x0, y0, min(r0, h - 1), p.bottom - y0, ax_near)
        far = self._person(sub & band_f, x0, y0, p.top - y0, far_bottom - y0, ax_far)
        return [near, far] if self.depth_far else [near]

    def _lean(self, u: float, v: float) -> float:
        """du/dv of a vertical line's image near working pixel (u, v) (0 without a camera)."""
        if self.camera is None:
            return 0.0
        if self._lean_coeffs is not None:
            return _lean_scalar(self._lean_coeffs, u / self.scale - 0.5, v / self.scale - 0.5)
        fl = self._to_floor(np.array([[u, v]]))[0]
        X = np.array([[fl[0], fl[1], 0.0], [fl[0], fl[1], self.person_height_m]])
        p = self.camera.project(X)
        dv = p[0, 1] - p[1, 1]
        return float((p[0, 0] - p[1, 0]) / dv) if abs(dv) > 1e-9 else 0.0

    def _to_floor(self, uv_work: np.ndarray) -> np.ndarray:
        full = (uv_work) / self.scale - 0.5
        return self.calibration.image_to_floor(full)

    def _check_all(self, found: list[tuple[_Person, int, bool]]) -> list[Detection]:
        """The frame's people (person, blob area, on the image edge) that pass the height check.

        All at once: the floor points and expected heights are one vectorised call per frame
        (per person they were a quarter of the detector's time).
        """
        if not found:
            return []
        s = self.scale
        foot_full = np.array([[p.u / s - 0.5, p.v / s - 0.5] for p, _, _ in found])
        # The lowest row is the near edge of the feet: the point under the body axis is the
        # centre of an upright cylinder of radius `foot_offset_m` whose image bottom is there.
        nadir = self.camera.centre[:2] if self.camera is not None else None
        floor = foot_under_body(self.calibration, foot_full, self.foot_offset_m, nadir)
        exp = self.expected_height_px(floor)
        exps = exp.tolist() if exp is not None else [None] * len(found)
        out: list[Detection] = []
        for (p, area, edge), (fu, fv), (fx, fy), exp_h in zip(
            found, foot_full.tolist(), floor.tolist(), exps, strict=True
        ):
            h_full = (p.bottom - p.top + 1) / s
            if exp_h is not None and not p.cut:
                ratio = self.edge_height_ratio if edge else self.min_height_ratio
                if h_full < ratio * exp_h:
                    continue
            elif edge or area / (s * s) < 150:
                continue  # without a camera, a blob on the image edge cannot be checked
            out.append(
                Detection(
                    foot_px=(fu, fv),
                    floor=(fx, fy),
                    bbox=(p.left / s, p.top / s, p.width / s, h_full),
                    expected_height_px=exp_h,
                )
            )
        return out
