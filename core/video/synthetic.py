"""Synthetic video with known truth: people walking known straight walks, seen by a known camera.

Why: real footage has no exact truth for walk endpoints; here every frame is rendered from a pinhole
camera over a textured floor (optionally with a chessboard or ArUco markers lying on it), people are
upright dark bodies (narrow feet, wider torso, a head) casting a soft floor shadow, and frames carry
sensor noise and a slow global lighting drift. Used by the tests and `bench/bench_video.py`.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import cv2
import numpy as np

from vantage.core.model.scene import Walk

__all__ = ["SyntheticCamera", "SyntheticVideo", "Walker", "make_synthetic_video", "render_floor"]

# (height m, radius m) of the body's horizontal sections: a person 1.75 m tall with narrow feet.
_BODY = ((0.0, 0.05), (0.1, 0.07), (0.5, 0.1), (0.9, 0.17), (1.35, 0.21), (1.5, 0.13),
         (1.58, 0.09), (1.75, 0.09))  # fmt: skip


@dataclass(frozen=True)
class SyntheticCamera:
    """A distortion-free pinhole camera x ~ K (R X + t) (OpenCV frame: x right, y down, z ahead)."""

    K: np.ndarray
    R: np.ndarray
    t: np.ndarray
    image_size: tuple[int, int]

    @classmethod
    def looking_at(
        cls,
        *,
        position: Sequence[float],
        target: Sequence[float],
        image_size: tuple[int, int] = (640, 480),
        hfov_deg: float = 70.0,
    ) -> SyntheticCamera:
        C = np.asarray(position, dtype=float)
        fwd = np.asarray(target, dtype=float) - C
        fwd /= np.linalg.norm(fwd)
        right = np.cross(fwd, [0.0, 0.0, 1.0])
        right /= np.linalg.norm(right)
        down = np.cross(fwd, right)
        R = np.vstack([right, down, fwd])
        w, h = image_size
        f = (w / 2) / math.tan(math.radians(hfov_deg) / 2)
        K = np.array([[f, 0, (w - 1) / 2], [0, f, (h - 1) / 2], [0, 0, 1.0]])
        return cls(K=K, R=R, t=-R @ C, image_size=(int(w), int(h)))

    @property
    def position(self) -> np.ndarray:
        return -self.R.T @ self.t

    @property
    def homography(self) -> np.ndarray:
        """Image pixels -> floor metres (the truth a calibration should recover)."""
        G = self.K @ np.column_stack([self.R[:, 0], self.R[:, 1], self.t])
        H = np.linalg.inv(G)
        return H / H[2, 2]

    def project(self, X: np.ndarray) -> np.ndarray:
        q = (np.atleast_2d(X) @ self.R.T + self.t) @ self.K.T
        return q[:, :2] / q[:, 2:3]

    def floor_to_image(self, xy: np.ndarray) -> np.ndarray:
        xy = np.atleast_2d(np.asarray(xy, dtype=float))
        return self.project(np.column_stack([xy, np.zeros(len(xy))]))


def _rot(yaw_deg: float) -> np.ndarray:
    a = math.radians(yaw_deg)
    return np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])


def _fill_floor_poly(img: np.ndarray, cam: SyntheticCamera, xy: np.ndarray, colour) -> None:
    px = cam.floor_to_image(xy)
    cv2.fillConvexPoly(img, np.round(px * 16).astype(np.int32), colour, cv2.LINE_AA, shift=4)


def render_floor(
    camera: SyntheticCamera,
    *,
    chessboard: Mapping[str, Any] | None = None,
    aruco: Mapping[str, Any] | None = None,
    floor_extent: tuple[float, float, float, float] = (-6.0, -4.0, 14.0, 16.0),
    rng: np.random.Generator | None = None,
) -> np.ndarray:
    """The empty scene (BGR uint8): a mottled floor, grey beyond it, optional patterns on it.

    Args:
        chessboard: {"inner_corners": (cols, rows), "square_m", "origin_m", "yaw_deg"} laid out by
            the convention of `calibrate_from_chessboard` (dark outer square at the origin corner),
            with a white margin of one square.
        aruco: {"markers": {id: (x, y[, yaw_deg])}, "size_m", "dictionary"} lying on the floor.
    """
    rng = rng or np.random.default_rng(0)
    w, h = camera.image_size
    x0, y0, x1, y1 = floor_extent
    ppm = 40.0  # texture pixels per metre; blotches are ~0.5 m so this is plenty
    tw, th = int((x1 - x0) * ppm), int((y1 - y0) * ppm)
    grey = rng.uniform(95, 165, size=(max(2, th // 20), max(2, tw // 20), 1))
    tint = rng.uniform(-8, 8, size=(max(2, th // 20), max(2, tw // 20), 3))
    coarse = (grey + tint + np.array([0.0, 4.0, 10.0])).astype(np.float32)
    tex = cv2.resize(coarse, (tw, th), interpolation=cv2.INTER_CUBIC)
    tex += rng.normal(0, 6, size=tex.shape).astype(np.float32)
    tex = cv2.GaussianBlur(tex, (0, 0), 1.0)
    # Image pixel -> floor metres -> texture pixel (row 0 at y0).
    T = np.array([[ppm, 0, -x0 * ppm], [0, ppm, -y0 * ppm], [0, 0, 1.0]])
    M = T @ camera.homography
    img = cv2.warpPerspective(
        np.clip(tex, 0, 255).astype(np.uint8),
        M,
        (w, h),
        flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
        borderMode=cv2.BORDER_CONSTANT,
        borderValue=(70, 75, 80),
    )
    # Beyond the horizon the warp is meaningless: paint it as the wall colour.
    uv = np.stack(np.meshgrid(np.arange(w), np.arange(h)), axis=-1).reshape(-1, 2).astype(float)
    wz = np.column_stack([uv, np.ones(len(uv))]) @ camera.homography[2]
    ref = np.array([(w - 1) / 2, h - 1.0, 1.0]) @ camera.homography[2]
    img[(np.sign(wz) != np.sign(ref)).reshape(h, w)] = (70, 75, 80)
    if chessboard is not None:
        cols, rows = chessboard["inner_corners"]
        s = float(chessboard["square_m"])
        R, o = _rot(chessboard.get("yaw_deg", 0.0)), np.asarray(chessboard.get("origin_m", (0, 0)))
        margin = np.array([[-2 * s, -2 * s], [(cols + 1) * s, -2 * s],
                           [(cols + 1) * s, (rows + 1) * s], [-2 * s, (rows + 1) * s]])  # fmt: skip
        _fill_floor_poly(img, camera, margin @ R.T + o, (235, 235, 235))
        for i in range(cols + 1):
            for j in range(rows + 1):
                if (i + j) % 2:
                    continue
                a = np.array([(i - 1) * s, (j - 1) * s])
                sq = a + np.array([[0, 0], [s, 0], [s, s], [0, s]])
                _fill_floor_poly(img, camera, sq @ R.T + o, (20, 20, 20))
    if aruco is not None:
        dic = cv2.aruco.getPredefinedDictionary(aruco.get("dictionary", cv2.aruco.DICT_4X4_50))
        size = float(aruco["size_m"])
        for mid, spec in aruco["markers"].items():
            bits = cv2.aruco.generateImageMarker(dic, int(mid), 120, borderBits=1)
            pad = 30  # white quiet zone around the marker, in marker pixels
            tile = cv2.copyMakeBorder(bits, pad, pad, pad, pad, cv2.BORDER_CONSTANT, value=255)
            n = tile.shape[0]
            R, o = _rot(spec[2] if len(spec) > 2 else 0.0), np.asarray(spec[:2], dtype=float)
            half = size / 2 * n / 120
            # tile pixel (0,0) is the marker's top-left: floor (-half, +half) in marker frame.
            corners_floor = np.array([[-half, half], [half, half], [half, -half], [-half, -half]])
            dst = camera.floor_to_image(corners_floor @ R.T + o).astype(np.float32)
            src = np.array([[0, 0], [n, 0], [n, n], [0, n]], dtype=np.float32) - 0.5
            Hm = cv2.getPerspectiveTransform(src, dst)
            warped = cv2.warpPerspective(tile, Hm, (w, h), flags=cv2.INTER_LINEAR)
            mask = cv2.warpPerspective(np.full_like(tile, 255), Hm, (w, h)) > 128
            img[mask] = warped[mask][:, None]
    return img


@dataclass(frozen=True)
class Walker:
    """A person walking from `start` to `end` at `speed_mps`, appearing at time `t0_s`."""

    start: tuple[float, float]
    end: tuple[float, float]
    speed_mps: float = 1.3
    t0_s: float = 0.0
    shade: tuple[int, int, int] = (45, 40, 50)

    @property
    def duration_s(self) -> float:
        return math.dist(self.start, self.end) / self.speed_mps

    def position(self, t: float) -> np.ndarray | None:
        u = (t - self.t0_s) / self.duration_s
        if u < 0 or u > 1:
            return None
        s, e = np.asarray(self.start), np.asarray(self.end)
        return s + u * (e - s)


@dataclass
class SyntheticVideo:
    """A rendered clip: `frames()` yields BGR frames; `walks` is the truth."""

    camera: SyntheticCamera
    walkers: list[Walker]
    fps: float
    n_frames: int
    background: np.ndarray
    noise_sigma: float = 3.0
    drift: float = 0.12
    shadow_dir: tuple[float, float] = (0.6, 0.35)
    seed: int = 0
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def walks(self) -> list[Walk]:
        return [
            Walk(id=f"t{k}", start=w.start, end=w.end, source="synthetic")
            for k, w in enumerate(self.walkers, start=1)
        ]

    def gain(self, t: float) -> float:
        """Global lighting drift (auto-exposure, clouds): a slow swing of +-`drift`."""
        return 1.0 + self.drift * math.sin(2 * math.pi * t / max(1.0, self.n_frames / self.fps))

    def frame(self, k: int, rng: np.random.Generator | None = None) -> np.ndarray:
        t = k / self.fps
        img: np.ndarray = self.background.astype(np.float32)
        cam = self.camera
        located = [(w, w.position(t)) for w in self.walkers]
        people = [(w, p) for w, p in located if p is not None]
        cpos = cam.position[:2]
        people.sort(key=lambda wp: -float(np.linalg.norm(wp[1] - cpos)))  # painter's order
        sd = np.asarray(self.shadow_dir)
        ang = np.linspace(0, 2 * math.pi, 24, endpoint=False)
        ring = np.column_stack([np.cos(ang), np.sin(ang)])
        for _, p in people:
            # Soft shadow: an ellipse on the floor, long along the light direction.
            u = sd / np.linalg.norm(sd)
            v = np.array([-u[1], u[0]])
            c = p + 0.45 * u
            ell = c + np.outer(ring[:, 0] * 0.6, u) + np.outer(ring[:, 1] * 0.22, v)
            mask = np.zeros(img.shape[:2], np.uint8)
            _fill_floor_poly(mask, cam, ell, 255)
            soft = cv2.GaussianBlur(mask, (0, 0), 2.0).astype(np.float32) / 255.0
            img *= (1.0 - 0.4 * soft)[:, :, None]
        for w, p in people:
            pts = np.vstack(
                [np.column_stack([p + r * ring, np.full(len(ring), z)]) for z, r in _BODY]
            )
            px = cam.project(pts)
            hull = cv2.convexHull(np.round(px * 16).astype(np.int32))
            cv2.fillConvexPoly(img, hull, w.shade, cv2.LINE_AA, shift=4)
        img *= self.gain(t)
        rng = rng or np.random.default_rng(self.seed * 100003 + k)
        img += rng.normal(0.0, self.noise_sigma, size=img.shape).astype(np.float32)
        return np.clip(img, 0, 255).astype(np.uint8)

    def frames(self) -> Iterator[np.ndarray]:
        rng = np.random.default_rng(self.seed)
        for k in range(self.n_frames):
            yield self.frame(k, rng)


def make_synthetic_video(
    *,
    image_size: tuple[int, int] = (640, 480),
    fps: float = 10.0,
    seed: int = 0,
    walkers: Sequence[Walker] | None = None,
    camera: SyntheticCamera | None = None,
    chessboard: Mapping[str, Any] | None = None,
    n_frames: int | None = None,
    noise_sigma: float = 3.0,
    drift: float = 0.12,
) -> SyntheticVideo:
    """A clip of people walking straight walks in front of an oblique camera.

    The default scene: camera 3.5 m up at (-1.5, -3) looking at (3.5, 4, 0); a 9x6 chessboard of
    0.3 m squares at (0.8, -0.3); five walkers on walks of 3.5-7 m in several directions (one
    along y, where y-on-x regression fails), two of them at the same time.
    """
    cam = camera or SyntheticCamera.looking_at(
        position=(-1.5, -3.0, 3.5), target=(3.5, 4.0, 0.0), image_size=image_size, hfov_deg=70.0
    )
    if walkers is None:
        walkers = [
            Walker((0.0, 3.0), (6.5, 3.5), 1.3, 0.5, (40, 40, 90)),
            Walker((5.5, 1.5), (5.2, 8.0), 1.2, 1.0, (60, 30, 30)),
            Walker((7.0, 7.5), (1.0, 5.0), 1.4, 6.0, (30, 60, 40)),
            Walker((1.0, 8.0), (2.0, 2.5), 1.1, 7.0, (50, 50, 50)),
            Walker((8.0, 2.5), (4.0, 6.5), 1.3, 12.5, (70, 40, 60)),
        ]
    board = chessboard
    if board is None:
        board = {"inner_corners": (9, 6), "square_m": 0.3, "origin_m": (0.8, -0.3), "yaw_deg": 0.0}
    rng = np.random.default_rng(seed + 7)
    bg = render_floor(cam, chessboard=board or None, rng=rng)
    bg = cv2.GaussianBlur(bg, (0, 0), 0.6)
    if n_frames is None:
        end = max(w.t0_s + w.duration_s for w in walkers)
        n_frames = int(math.ceil((end + 1.0) * fps))
    return SyntheticVideo(
        camera=cam,
        walkers=list(walkers),
        fps=fps,
        n_frames=n_frames,
        background=bg,
        noise_sigma=noise_sigma,
        drift=drift,
        seed=seed,
        extra={"chessboard": board},
    )
