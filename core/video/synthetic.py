"""Synthetic video with known truth: people walking known straight walks, seen by a known camera.

Why: real footage has no exact truth for walk endpoints; here every frame is rendered from a pinhole
camera over a textured floor (optionally with a chessboard or ArUco markers lying on it), people are
upright dark bodies (narrow feet, wider torso, a head) casting a soft floor shadow, and frames carry
sensor noise and a slow global lighting drift. Used by the tests and `bench/bench_video.py`.
"""

from __future__ import annotations

import functools
import math
import os
import warnings
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from vantage.core.model.scene import Walk

__all__ = [
    "BOX_FOOT_RADIUS_M",
    "SUITE_SEEDS",
    "Clothing",
    "RouteVideo",
    "RouteWalker",
    "SyntheticCamera",
    "SyntheticVideo",
    "Walker",
    "body_parts",
    "floor_like",
    "make_suite_clip",
    "make_synthetic_video",
    "render_floor",
    "shadow_on_floor",
    "write_video",
]

# The first generator's body stands on one narrow post, not two feet: detections of it are told so
# (`PersonDetector(foot_offset_m=BOX_FOOT_RADIUS_M)`); the detector's default is a real person's
# footprint (`detection.FOOT_RADIUS_M`), which the suite's walkers (`body_parts`) have.
BOX_FOOT_RADIUS_M = 0.05
# (height m, radius m) of the body's horizontal sections: a person 1.75 m tall with narrow feet.
_BODY = ((0.0, BOX_FOOT_RADIUS_M), (0.1, 0.07), (0.5, 0.1), (0.9, 0.17), (1.35, 0.21), (1.5, 0.13),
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

    @property
    def truth_pieces(self) -> list[tuple[tuple[float, float], tuple[float, float], int]]:
        """The true straight pieces as (start, end, walker index): here one per walker."""
        return [(w.start, w.end, k) for k, w in enumerate(self.walkers)]

    def truth_positions(self, k: int) -> list[tuple[int, float, float]]:
        """(walker index, x, y) of everyone on the floor in frame `k` (for MOTA)."""
        out = []
        for i, w in enumerate(self._movers()):
            p = w.position(k / self.fps)
            if p is not None:
                out.append((i, float(p[0]), float(p[1])))
        return out

    def _movers(self) -> Sequence[Walker | RouteWalker]:
        """The people whose `position(t)` is the truth (straight walkers here, routes below)."""
        return self.walkers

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


# --------------------------------------------------------------------------------------------
# The issue-18 suite: turning routes, clothes of any colour, swinging legs, hard point-light
# shadows, people side by side and crossing, lossy mp4. Made to look like real footage, not
# tuned to the pipeline.

BGR = tuple[int, int, int]
TruthPiece = tuple[tuple[float, float], tuple[float, float], int]

SUITE_SEEDS = range(12)
SUITE_IMAGE_SIZE = (768, 576)


@dataclass(frozen=True)
class Clothing:
    """Colours (BGR) of a person's parts: any colour, including floor-like greys."""

    top: BGR = (60, 60, 62)
    trousers: BGR = (125, 90, 60)
    skin: BGR = (90, 120, 170)
    hair: BGR = (35, 40, 45)
    shoes: BGR = (35, 35, 40)


@dataclass(frozen=True)
class RouteWalker:
    """A person walking a polyline route of straight legs, slowing into each turn.

    Truth convention: the person's position is the point on the floor under the body's axis
    (midway between the hips), not a foot; the true straight pieces are the legs between
    consecutive `vertices`. Turns up to `spot_turn_deg` are walked on a circular arc of
    `corner_radius_m` tangent to both legs (the path passes within r (1/cos(turn/2) - 1) of the
    vertex); sharper turns (reversals) are made on the spot: the walker stops at the vertex and
    turns in `pause_s`. Speed: `speed_mps` on every leg (or `leg_speeds`), capped near each turn by
    a constant deceleration `decel_mps2` down to the corner speed (cruise x cos(turn / 2), at
    least 0.35 x cruise; ~0.1 m/s for turns on the spot).
    """

    vertices: tuple[tuple[float, float], ...]
    speed_mps: float = 1.2
    t0_s: float = 0.0
    clothing: Clothing = Clothing()
    height_m: float = 1.75
    girth: float = 1.0
    leg_speeds: tuple[float, ...] | None = None
    corner_radius_m: float = 0.12
    spot_turn_deg: float = 120.0
    pause_s: float = 0.5
    decel_mps2: float = 0.8
    stride_m: float = 1.4
    role: str = "solo"

    @property
    def legs(self) -> list[tuple[tuple[float, float], tuple[float, float]]]:
        v = self.vertices
        return [(v[i], v[i + 1]) for i in range(len(v) - 1)]

    @property
    def turns_deg(self) -> list[float]:
        """Unsigned turn at each inner vertex (0 = straight on, 180 = back the same way)."""
        d = np.diff(np.asarray(self.vertices, dtype=float), axis=0)
        ang = np.arctan2(d[:, 1], d[:, 0])
        return [abs(math.degrees(_wrap(b - a))) for a, b in zip(ang[:-1], ang[1:], strict=True)]

    @functools.cached_property
    def timeline(self) -> dict[str, np.ndarray]:
        """Dense samples of the walk: t (from t0), x, y, heading (rad, unwrapped), s, speed."""
        return _route_timeline(self)

    @property
    def duration_s(self) -> float:
        return float(self.timeline["t"][-1])

    def state(self, t: float) -> tuple[np.ndarray, float, float, float] | None:
        """(position, heading rad, distance walked m, speed m/s) at time t, None when absent."""
        tl = self.timeline
        u = t - self.t0_s
        if u < 0 or u > tl["t"][-1]:
            return None
        f = lambda k: float(np.interp(u, tl["t"], tl[k]))  # noqa: E731
        return np.array([f("x"), f("y")]), f("heading"), f("s"), f("speed")

    def position(self, t: float) -> np.ndarray | None:
        st = self.state(t)
        return None if st is None else st[0]


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


def _route_timeline(w: RouteWalker) -> dict[str, np.ndarray]:
    V = np.asarray(w.vertices, dtype=float)
    d = np.diff(V, axis=0)
    L = np.linalg.norm(d, axis=1)
    u = d / L[:, None]
    n = len(L)
    speeds = np.asarray(w.leg_speeds if w.leg_speeds is not None else [w.speed_mps] * n, float)
    # Per inner vertex: signed turn, tangent length of the rounded corner (0 = on the spot).
    turn = [
        _wrap(math.atan2(u[i + 1, 1], u[i + 1, 0]) - math.atan2(u[i, 1], u[i, 0]))
        for i in range(n - 1)
    ]
    spot = [abs(math.degrees(a)) > w.spot_turn_deg for a in turn]
    T = [
        0.0 if sp else w.corner_radius_m * math.tan(abs(a) / 2)
        for a, sp in zip(turn, spot, strict=True)
    ]
    ds = 0.02
    xs: list[np.ndarray] = []
    hs: list[np.ndarray] = []
    vb: list[np.ndarray] = []
    corners: list[tuple[int, float, bool, float]] = []  # (sample index, corner speed, spot, turn)
    count = 0
    for i in range(n):
        a = V[i] + u[i] * (T[i - 1] if i > 0 else 0.0)
        b = V[i + 1] - u[i] * (T[i] if i < n - 1 else 0.0)
        m = max(2, int(math.ceil(np.linalg.norm(b - a) / ds)) + 1)
        f = np.linspace(0.0, 1.0, m)[:, None]
        seg = a + f * (b - a)
        if i > 0:
            seg = seg[1:]
        xs.append(seg)
        hs.append(np.full(len(seg), math.atan2(u[i, 1], u[i, 0])))
        vb.append(np.full(len(seg), speeds[i]))
        count += len(seg)
        if i == n - 1:
            break
        a_t, cruise = turn[i], min(speeds[i], speeds[i + 1])
        if spot[i]:
            corners.append((count - 1, 0.1, True, a_t))
            continue
        # Arc of radius r tangent to both legs, centred on the inner side.
        r = w.corner_radius_m
        left = np.array([-u[i, 1], u[i, 0]]) * (1.0 if a_t > 0 else -1.0)
        c = b + left * r
        h0 = math.atan2(u[i, 1], u[i, 0])
        k = max(2, int(math.ceil(abs(a_t) * r / ds)) + 1)
        phi = h0 + np.linspace(0.0, a_t, k)[1:]
        rad = phi - math.copysign(math.pi / 2, a_t)
        arc = c + r * np.column_stack([np.cos(rad), np.sin(rad)])
        xs.append(arc)
        hs.append(phi)
        vb.append(np.full(len(arc), cruise))
        corners.append((count + len(arc) // 2, cruise * max(0.35, math.cos(a_t / 2)), False, a_t))
        count += len(arc)
    P = np.vstack(xs)
    H = np.concatenate(hs)
    S = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(P, axis=0), axis=1))])
    v = np.concatenate(vb)
    for idx, vc, _, _ in corners:
        v = np.minimum(v, np.sqrt(vc**2 + 2 * w.decel_mps2 * np.abs(S - S[idx])))
    v = np.maximum(v, 0.05)
    dt = np.diff(S) / ((v[:-1] + v[1:]) / 2)
    t = np.concatenate([[0.0], np.cumsum(dt)])
    # Turns on the spot: the walker stands at the vertex while the heading swings round.
    for idx, _, is_spot, a_t in reversed(corners):
        if not is_spot:
            continue
        pause = w.pause_s * abs(a_t) / math.pi
        k = 6
        P = np.insert(P, idx + 1, np.repeat(P[idx : idx + 1], k, axis=0), axis=0)
        S = np.insert(S, idx + 1, np.full(k, S[idx]))
        v = np.insert(v, idx + 1, np.zeros(k))
        v[idx] = 0.0
        H = np.insert(H, idx + 1, H[idx] + a_t * np.arange(1, k + 1) / k)
        t = np.concatenate([t[: idx + 1], t[idx] + pause * np.arange(1, k + 1) / k,
                            t[idx + 1 :] + pause])  # fmt: skip
    H = np.unwrap(H)
    return {"t": t, "x": P[:, 0], "y": P[:, 1], "heading": H, "s": S, "speed": v}


def _ellipse(c: np.ndarray, f: np.ndarray, lat: np.ndarray, a: float, b: float, z: float,
             n: int = 12) -> np.ndarray:  # fmt: skip
    """3D ring of a horizontal ellipse at height z: half-width a across, b along `f`."""
    cs = _RINGS.get(n)
    if cs is None:
        ang = np.linspace(0.0, 2 * math.pi, n, endpoint=False)
        cs = _RINGS[n] = np.column_stack([np.cos(ang), np.sin(ang)])
    out = np.empty((n, 3))
    out[:, :2] = c + (a * cs[:, :1]) * lat + (b * cs[:, 1:]) * f
    out[:, 2] = z
    return out


_RINGS: dict[int, np.ndarray] = {}


def body_parts(
    w: RouteWalker, p: np.ndarray, heading: float, s: float, speed: float
) -> list[tuple[str, np.ndarray]]:
    """The body at floor point p as convex parts: (clothing key, 3D points), feet first.

    Two legs swing with the gait (phase = distance walked / stride), so the lowest point of the
    blob jumps as a real foot does; arms swing against the legs. The body's axis stays over p.
    """
    f = np.array([math.cos(heading), math.sin(heading)])
    lat = np.array([-f[1], f[0]])
    k = w.height_m / 1.75
    g = w.girth
    amp = min(1.0, speed / max(w.speed_mps, 1e-6))
    phase = 2 * math.pi * s / w.stride_m
    parts: list[tuple[str, np.ndarray]] = []
    for side, sgn in ((0, 1.0), (1, -1.0)):
        swing = math.sin(phase + side * math.pi)
        lift = 0.07 * amp * max(0.0, math.cos(phase + side * math.pi))
        foot = p + 0.32 * amp * swing * f + sgn * 0.1 * g * lat
        hip = p + sgn * 0.09 * g * lat
        leg = np.vstack([_ellipse(hip, f, lat, 0.075 * g, 0.08 * g, 0.86 * k),
                         _ellipse(foot, f, lat, 0.05, 0.055, 0.1 + lift, 8)])  # fmt: skip
        shoe = np.vstack([_ellipse(foot + 0.04 * f, f, lat, 0.05, 0.13, z, 8)
                          for z in (lift + 0.005, lift + 0.09)])  # fmt: skip
        hand = p + sgn * 0.23 * g * lat - 0.25 * amp * swing * f
        arm = np.vstack([_ellipse(p + sgn * 0.19 * g * lat, f, lat, 0.055, 0.055, 1.4 * k, 8),
                         _ellipse(hand, f, lat, 0.045, 0.045, 0.8 * k, 8)])  # fmt: skip
        parts += [("trousers", leg), ("shoes", shoe), ("top", arm)]
    pelvis = np.vstack([_ellipse(p, f, lat, 0.17 * g, 0.11 * g, z * k) for z in (0.78, 0.98)])
    torso = np.vstack([_ellipse(p, f, lat, a * g, b * g, z * k)
                       for z, a, b in ((0.95, 0.165, 0.11), (1.2, 0.17, 0.11),
                                       (1.42, 0.2, 0.12), (1.49, 0.15, 0.1))])  # fmt: skip
    head = np.vstack([_ellipse(p, f, lat, r, r, z * k)
                      for z, r in ((1.48, 0.05), (1.56, 0.085), (1.66, 0.095))])  # fmt: skip
    hair = np.vstack([_ellipse(p - 0.01 * f, f, lat, r, r, z * k)
                      for z, r in ((1.66, 0.098), (1.72, 0.085), (1.75, 0.05))])  # fmt: skip
    parts += [("trousers", pelvis), ("top", torso), ("skin", head), ("hair", hair)]
    return parts


def shadow_on_floor(points: np.ndarray, light: np.ndarray) -> np.ndarray:
    """Floor points (z = 0) of 3D points projected from a point light (all below the light)."""
    s = light[2] / (light[2] - points[:, 2])
    return light[:2] + (points[:, :2] - light[:2]) * s[:, None]


@dataclass
class RouteVideo(SyntheticVideo):
    """A suite clip: route walkers, hard point-light shadows; `walkers` (straight) is empty.

    `truth_pieces` are the routes' legs (see `RouteWalker`); `truth_positions(k)` the floor points
    under the bodies' axes in frame k.
    """

    routes: list[RouteWalker] = field(default_factory=list)
    light: tuple[float, float, float] = (0.0, 0.0, 5.0)
    shadow_gain: float = 0.5
    noise_bank: np.ndarray | None = None
    shadows: bool = True  # False: frames() without cast shadows (to measure what they cost)

    @property
    def walks(self) -> list[Walk]:
        return [
            Walk(id=f"t{i}_{j}", start=a, end=b, source="synthetic")
            for i, r in enumerate(self.routes)
            for j, (a, b) in enumerate(r.legs)
        ]

    @property
    def truth_pieces(self) -> list[TruthPiece]:
        """The legs between the route's vertices, the first and last cut to what the frames show.

        A walker appears at `t0_s` and leaves at the route's end, but the clip samples them only
        at its frames: the first leg starts where they are in the first frame they are in (up to
        one frame's walk, 0.1-0.2 m, after the route's first vertex) and the last ends at the
        last such frame. With true positions as detections, uncut ends were 6 cm short (median).
        """
        out: list[TruthPiece] = []
        for i, r in enumerate(self.routes):
            legs = [list(leg) for leg in r.legs]
            k0 = math.ceil(r.t0_s * self.fps - 1e-9)
            k1 = math.floor((r.t0_s + r.duration_s) * self.fps + 1e-9)
            first, last = (
                r.position(k0 / self.fps),
                r.position(min(k1, self.n_frames - 1) / self.fps),
            )
            if first is not None:
                legs[0][0] = (float(first[0]), float(first[1]))
            if last is not None:
                legs[-1][1] = (float(last[0]), float(last[1]))
            out += [(a, b, i) for a, b in legs]
        return out

    def _movers(self) -> Sequence[Walker | RouteWalker]:
        return self.routes

    def people(self, t: float) -> list[tuple[RouteWalker, list[tuple[str, np.ndarray]]]]:
        """The walkers present at time t with their body parts, farthest from the camera first."""
        cpos = self.camera.position
        out = []
        for r in self.routes:
            st = r.state(t)
            if st is not None:
                out.append((r, body_parts(r, *st), float(np.linalg.norm(st[0] - cpos[:2]))))
        out.sort(key=lambda e: -e[2])
        return [(r, parts) for r, parts, _ in out]

    def _hull(self, pts3: np.ndarray) -> np.ndarray | None:
        q = (pts3 @ self.camera.R.T + self.camera.t) @ self.camera.K.T
        if np.any(q[:, 2] <= 1e-6):
            return None
        px = q[:, :2] / q[:, 2:3]
        return cv2.convexHull(np.round(px * 16).astype(np.int32))

    def shadow_mask(
        self, t: float, people: list[tuple[RouteWalker, list[tuple[str, np.ndarray]]]] | None = None
    ) -> np.ndarray:
        """uint8 mask (255 = in shadow) of all cast shadows at time t, hard-edged."""
        w, h = self.camera.image_size
        mask = np.zeros((h, w), np.uint8)
        L = np.asarray(self.light, dtype=float)
        for _, parts in self.people(t) if people is None else people:
            for _, pts in parts:
                fl = shadow_on_floor(pts, L)
                hull = self._hull(np.column_stack([fl, np.zeros(len(fl))]))
                if hull is not None:
                    cv2.fillConvexPoly(mask, hull, 255, cv2.LINE_AA, shift=4)
        return mask

    def render(self, k: int, *, noise: bool = True, shadows: bool = True) -> np.ndarray:
        """Frame k (BGR uint8); noise and shadows can be switched off for tests."""
        t = k / self.fps
        img: np.ndarray = self.background.astype(np.float32)
        people = self.people(t)
        if shadows:
            mask = self.shadow_mask(t, people)
            x, y, bw, bh = cv2.boundingRect(mask)
            if bw and bh:
                m = mask[y : y + bh, x : x + bw].astype(np.float32) / 255.0
                img[y : y + bh, x : x + bw] *= (1.0 - (1.0 - self.shadow_gain) * m)[:, :, None]
        for r, parts in people:
            cloth = r.clothing
            for key, pts in parts:
                hull = self._hull(pts)
                if hull is not None:
                    cv2.fillConvexPoly(img, hull, getattr(cloth, key), cv2.LINE_AA, shift=4)
        img *= self.gain(t)
        if noise and self.noise_bank is not None:
            # A bank of noise frames, picked and shifted per frame: a fresh normal draw per frame
            # costs more than the rest of the rendering.
            h, w = img.shape[:2]
            rng = np.random.default_rng(self.seed * 100003 + k)
            b = int(rng.integers(len(self.noise_bank)))
            dy, dx = (int(v) for v in rng.integers(0, 16, size=2))
            img += self.noise_bank[b, dy : dy + h, dx : dx + w]
        return np.clip(img, 0, 255).astype(np.uint8)

    def frame(self, k: int, rng: np.random.Generator | None = None) -> np.ndarray:
        return self.render(k, shadows=self.shadows)


def write_video(
    video: SyntheticVideo, path: str | os.PathLike[str], codec: str = "mp4v"
) -> tuple[Path, str]:
    """Encode a clip with OpenCV's VideoWriter (lossy, as real footage is); returns (path, codec).

    If `codec` cannot be written or read back, falls back to MJPG in an .avi next to `path` (with a
    warning), so the caller learns which file and codec it got.
    """
    size = video.camera.image_size
    out = Path(path)
    for fourcc, dest in ((codec, out), ("MJPG", out.with_suffix(".avi"))):
        wr = cv2.VideoWriter(os.fspath(dest), cv2.VideoWriter.fourcc(*fourcc), video.fps, size)
        if not wr.isOpened():
            continue
        for f in video.frames():
            wr.write(f)
        wr.release()
        cap = cv2.VideoCapture(os.fspath(dest))
        ok, fr = cap.read()
        cap.release()
        if ok and fr is not None and (fr.shape[1], fr.shape[0]) == size:
            if fourcc != codec:
                warnings.warn(f"{codec} unavailable: wrote {fourcc} to {dest}", stacklevel=2)
            return dest, fourcc
    raise RuntimeError(f"cannot write a readable video with {codec} or MJPG")


# Clothing palette (BGR) of ordinary clothes; floor-like greys are drawn per clip on top of it.
_PALETTE: dict[str, BGR] = {
    "black": (30, 30, 32), "charcoal": (62, 62, 64), "mid grey": (112, 112, 114),
    "light grey": (165, 165, 160), "white": (215, 215, 210), "beige": (150, 180, 200),
    "khaki": (105, 140, 150), "navy": (70, 40, 30), "denim": (125, 90, 60),
    "olive": (50, 90, 85), "maroon": (40, 30, 110), "red": (40, 40, 170),
    "green": (60, 120, 50), "brown": (40, 60, 90), "mustard": (40, 150, 190),
    "pastel blue": (200, 170, 140),
}  # fmt: skip
_SKIN: tuple[BGR, ...] = ((90, 120, 170), (70, 100, 150), (50, 70, 110), (120, 150, 200))
_HAIR: tuple[BGR, ...] = ((25, 28, 32), (40, 55, 70), (60, 90, 120), (130, 130, 130))


def floor_like(rng: np.random.Generator) -> BGR:
    """A low-saturation colour near the floor's brightness (floor grey is ~95-165), a little
    darker than it: what a shadow test based on brightness ratio and hue calls shadow."""
    level = rng.uniform(95, 165) * rng.uniform(0.6, 1.0)
    tint = np.array([0.0, 4.0, 10.0]) + rng.uniform(-6, 6, size=3)
    c = np.clip(level + tint, 0, 255)
    return (int(c[0]), int(c[1]), int(c[2]))


def _clothing(rng: np.random.Generator, grey_trousers: bool) -> Clothing:
    names = list(_PALETTE)
    top = _PALETTE[names[int(rng.integers(len(names)))]]
    if rng.random() < 0.3:
        top = floor_like(rng)
    trousers = (
        floor_like(rng)
        if grey_trousers
        else _PALETTE[("black", "charcoal", "navy", "denim", "khaki", "beige", "brown",
                       "mid grey", "olive")[int(rng.integers(9))]]
    )  # fmt: skip
    return Clothing(
        top=top,
        trousers=trousers,
        skin=_SKIN[int(rng.integers(len(_SKIN)))],
        hair=_HAIR[int(rng.integers(len(_HAIR)))],
        shoes=_PALETTE[("black", "white", "brown", "charcoal")[int(rng.integers(4))]],
    )


def _suite_camera(rng: np.random.Generator) -> SyntheticCamera:
    height = rng.uniform(2.5, 7.0)
    # Low cameras look more level, or the heads of all but the nearest people leave the frame.
    tilt = rng.uniform(20.0, 20.0 + 25.0 * (height - 2.5) / 4.5)
    yaw = rng.uniform(0.0, 2 * math.pi)
    dist = height / math.tan(math.radians(tilt))
    target = (dist * math.cos(yaw), dist * math.sin(yaw), 0.0)
    return SyntheticCamera.looking_at(
        position=(0.0, 0.0, height),
        target=target,
        image_size=SUITE_IMAGE_SIZE,
        hfov_deg=rng.uniform(58.0, 72.0),
    )


def _in_view(cam: SyntheticCamera, xy: np.ndarray, *, min_px: float = 80.0) -> np.ndarray:
    """Whole person (1.9 m tall, +-0.3 m wide) in the image, at least `min_px` tall."""
    xy = np.atleast_2d(xy)
    w, h = cam.image_size
    ok = np.ones(len(xy), dtype=bool)
    fwd = cam.R[2]
    for z in (0.0, 1.9):
        X = np.column_stack([xy, np.full(len(xy), z)])
        ok &= (X - cam.position) @ fwd > 0.5
    foot = cam.project(np.column_stack([xy, np.zeros(len(xy))]))
    head = cam.project(np.column_stack([xy, np.full(len(xy), 1.9)]))
    side = np.abs(cam.floor_to_image(xy + [0.3, 0.0])[:, 0] - foot[:, 0])
    side = np.maximum(side, np.abs(cam.floor_to_image(xy + [0.0, 0.3])[:, 0] - foot[:, 0]))
    ok &= (foot[:, 0] > 8 + side) & (foot[:, 0] < w - 9 - side) & (foot[:, 1] < h - 8)
    ok &= (head[:, 0] > 8 + side) & (head[:, 0] < w - 9 - side) & (head[:, 1] > 8)
    ok &= foot[:, 1] - head[:, 1] >= min_px
    return ok


def _polyline(start: np.ndarray, heading: float, lengths: Sequence[float] | np.ndarray,
              turns_deg: Sequence[float] | np.ndarray) -> np.ndarray:  # fmt: skip
    pts = [np.asarray(start, dtype=float)]
    h = heading
    for i, L in enumerate(lengths):
        if i > 0:
            h += math.radians(turns_deg[i - 1])
        pts.append(pts[-1] + L * np.array([math.cos(h), math.sin(h)]))
    return np.array(pts)


def _offset(poly: np.ndarray, o: float) -> np.ndarray:
    """The polyline moved `o` to its left, corners mitred (turns well under 180 deg)."""
    d = np.diff(poly, axis=0)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    nrm = np.column_stack([-d[:, 1], d[:, 0]])
    out = [poly[0] + o * nrm[0]]
    for i in range(1, len(poly) - 1):
        m = nrm[i - 1] + nrm[i]
        m /= np.linalg.norm(m)
        out.append(poly[i] + m * o / float(m @ nrm[i]))
    out.append(poly[-1] + o * nrm[-1])
    return np.array(out)


def _route_ok(cam: SyntheticCamera, w: RouteWalker) -> bool:
    tl = w.timeline
    xy = np.column_stack([tl["x"], tl["y"]])[::10]
    lengths = [math.dist(a, b) for a, b in w.legs]
    return min(lengths) >= 2.5 and bool(np.all(_in_view(cam, xy)))


def _time_at(w: RouteWalker, c: np.ndarray) -> float:
    tl = w.timeline
    k = int(np.argmin(np.hypot(tl["x"] - c[0], tl["y"] - c[1])))
    return w.t0_s + float(tl["t"][k])


def _draw_walker(rng: np.random.Generator, **kw: Any) -> dict[str, Any]:
    return {
        "speed_mps": float(rng.uniform(1.0, 1.4)),
        "height_m": float(rng.uniform(1.6, 1.9)),
        "girth": float(rng.uniform(0.9, 1.15)),
        "pause_s": float(rng.uniform(0.4, 0.8)),
        "stride_m": float(rng.uniform(1.2, 1.5)),
        **kw,
    }


def _solo(rng: np.random.Generator, cam: SyntheticCamera, pts: np.ndarray, reversal: bool,
          t0: float, grey: bool) -> RouteWalker | None:  # fmt: skip
    for _ in range(300):
        n = int(rng.integers(2, 5))
        turns = rng.uniform(30.0, 180.0, size=n - 1) * rng.choice([-1.0, 1.0], size=n - 1)
        if reversal:
            turns[int(rng.integers(n - 1))] = rng.uniform(150.0, 180.0) * rng.choice([-1, 1])
        lengths = rng.uniform(2.6, 4.5, size=n)
        poly = _polyline(pts[int(rng.integers(len(pts)))], rng.uniform(0, 2 * math.pi),
                         lengths, turns)  # fmt: skip
        w = RouteWalker(
            vertices=tuple((float(x), float(y)) for x, y in poly),
            **_draw_walker(rng, t0_s=t0, clothing=_clothing(rng, grey), role="solo"),
        )
        if _route_ok(cam, w):
            return w
    return None


def _pair(rng: np.random.Generator, cam: SyntheticCamera, pts: np.ndarray, t0: float,
          grey: bool) -> list[RouteWalker] | None:  # fmt: skip
    """Two people side by side (0.5-0.8 m apart) on one route, offset sideways, abreast."""
    for _ in range(300):
        turn = rng.uniform(30.0, 100.0) * rng.choice([-1.0, 1.0])
        mid = _polyline(pts[int(rng.integers(len(pts)))], rng.uniform(0, 2 * math.pi),
                        rng.uniform(3.5, 5.0, size=2), [turn])  # fmt: skip
        gap = rng.uniform(0.5, 0.8)
        v = float(rng.uniform(1.05, 1.3))
        mid_len = np.linalg.norm(np.diff(mid, axis=0), axis=1)
        walkers = []
        for k, o in enumerate((gap / 2, -gap / 2)):
            poly = _offset(mid, o)
            lens = np.linalg.norm(np.diff(poly, axis=0), axis=1)
            # Both take each leg in the same time as the route's middle line at speed v.
            speeds = tuple(float(np.clip(x, 0.9, 1.5)) for x in v * lens / mid_len)
            walkers.append(
                RouteWalker(
                    vertices=tuple((float(x), float(y)) for x, y in poly),
                    **_draw_walker(
                        rng,
                        t0_s=t0,
                        clothing=_clothing(rng, grey and k == 0),
                        role="side by side",
                        speed_mps=v,
                        leg_speeds=speeds,
                    ),
                )  # fmt: skip
            )
        if all(_route_ok(cam, w) for w in walkers):
            return walkers
    return None


def _crossing(rng: np.random.Generator, cam: SyntheticCamera, pts: np.ndarray, t0: float,
              grey: bool) -> list[RouteWalker] | None:  # fmt: skip
    """Two people whose routes cross in an X, passing the crossing 0.3-0.7 s apart."""
    for _ in range(300):
        c = pts[int(rng.integers(len(pts)))]
        h = rng.uniform(0, 2 * math.pi)
        walkers = []
        for k, heading in enumerate(
            (h, h + math.radians(rng.uniform(40, 140)) * rng.choice([-1, 1]))
        ):
            L = rng.uniform(3.0, 4.5)
            frac = rng.uniform(0.35, 0.65)
            other = rng.uniform(2.6, 4.0)
            turn = rng.uniform(30.0, 150.0) * rng.choice([-1.0, 1.0])
            dvec = np.array([math.cos(heading), math.sin(heading)])
            a, b = c - frac * L * dvec, c + (1 - frac) * L * dvec
            if rng.random() < 0.5:  # the extra leg after the crossing leg
                poly = np.vstack([a, b, _polyline(b, heading + math.radians(turn), [other], [])[1]])
            else:  # before it: walk it backwards from a
                back = _polyline(a, heading + math.pi - math.radians(turn), [other], [])[1]
                poly = np.vstack([back, a, b])
            walkers.append(
                RouteWalker(
                    vertices=tuple((float(x), float(y)) for x, y in poly),
                    **_draw_walker(
                        rng, t0_s=0.0, clothing=_clothing(rng, grey and k == 1), role="crossing"
                    ),
                )  # fmt: skip
            )
        if not all(_route_ok(cam, w) for w in walkers):
            continue
        ta, tb = _time_at(walkers[0], c), _time_at(walkers[1], c)
        lag = rng.uniform(0.3, 0.7) * rng.choice([-1.0, 1.0])
        t0a, t0b = t0, t0 + ta - tb + lag
        shift = max(0.0, -t0b)
        return [replace(walkers[0], t0_s=t0a + shift), replace(walkers[1], t0_s=t0b + shift)]
    return None


def make_suite_clip(seed: int) -> RouteVideo:
    """One seeded clip of the issue-18 suite (768x576, 7-12 fps, <= ~17 s).

    Camera 2.5-7 m up looking down 20-45 deg, any direction; a mottled floor; a point light 3.5-6.5
    m up over the scene casting hard shadows (floor x 0.4-0.6); a walker whose route has a turn
    of 150-180 deg (even seeds) or 30-180 deg; two people side by side and/or two crossing (every
    clip has at least one of these pairs, most both); at least one walker in floor-like grey
    trousers; sensor noise, lighting drift. Truth: `truth_pieces`, `truth_positions(k)`.
    """
    rng = np.random.default_rng([18, int(seed)])
    for _ in range(50):
        cam = _suite_camera(rng)
        grid = np.stack(np.meshgrid(np.arange(-25, 25.01, 0.5), np.arange(-25, 25.01, 0.5)), -1)
        grid = grid.reshape(-1, 2)
        vis = grid[_in_view(cam, grid)]
        if len(vis) < 60:
            continue
        has_pair, has_cross = seed % 3 != 2, seed % 3 != 1
        grey_who = int(rng.integers(3))
        routes: list[RouteWalker] = []
        solo = _solo(rng, cam, vis, seed % 2 == 0, float(rng.uniform(0.0, 1.5)), grey_who == 0)
        if solo is None:
            continue
        routes.append(solo)
        if has_pair:
            pair = _pair(rng, cam, vis, float(rng.uniform(0.3, 2.5)), grey_who == 1)
            if pair is None:
                continue
            routes += pair
        if has_cross:
            cross = _crossing(rng, cam, vis, float(rng.uniform(1.0, 4.0)), grey_who == 2)
            if cross is None:
                continue
            routes += cross
        if not has_pair or not has_cross:
            more = _solo(rng, cam, vis, seed % 2 == 1, float(rng.uniform(1.0, 3.5)), False)
            if more is None:
                continue
            routes.append(more)
        end = max(r.t0_s + r.duration_s for r in routes)
        if end > 16.0:
            continue
        break
    else:
        raise RuntimeError(f"no suite clip fits seed {seed}")
    fps = float(rng.integers(7, 13))
    seen = grid[_in_view(cam, grid, min_px=10.0)]  # the floor as far as it shows
    lo, hi = seen.min(axis=0) - 3.0, seen.max(axis=0) + 3.0
    extent = (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))
    bg = render_floor(cam, floor_extent=extent, rng=np.random.default_rng([18, int(seed), 1]))
    bg = cv2.GaussianBlur(bg, (0, 0), 0.6)
    centre = vis.mean(axis=0)
    a = rng.uniform(0, 2 * math.pi)
    light_xy = centre + rng.uniform(0.0, 4.0) * np.array([math.cos(a), math.sin(a)])
    light = (float(light_xy[0]), float(light_xy[1]), float(rng.uniform(3.5, 6.5)))
    sigma = float(rng.uniform(2.0, 4.0))
    w, h = cam.image_size
    bank = rng.standard_normal((4, h + 16, w + 16, 3), dtype=np.float32) * sigma
    return RouteVideo(
        camera=cam,
        walkers=[],
        fps=fps,
        n_frames=int(math.ceil((end + 0.8) * fps)),
        background=bg,
        noise_sigma=sigma,
        drift=float(rng.uniform(0.05, 0.15)),
        seed=int(seed),
        extra={"light": light, "has_pair": has_pair, "has_cross": has_cross},
        routes=routes,
        light=light,
        shadow_gain=float(rng.uniform(0.4, 0.6)),
        noise_bank=bank,
    )
