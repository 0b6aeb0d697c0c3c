"""Synthetic clips for the detector's shadow test: grey bodies and hard cast shadows.

Why: MOG2 calls a pixel "shadow" when it is a little darker than the background with the same
hue, which is also what grey clothing on a grey floor looks like (issue 18). These scenes reuse
`make_synthetic_video` (same camera, floor and walkers) with bodies of one grey and, optionally,
a hard shadow cast by a point light: each body's outline projected from the light onto the floor.
Used by tests/test_video_shadows.py and bench/bench_video_grey.py.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from vantage.core.video.synthetic import _BODY, SyntheticVideo, Walker, make_synthetic_video

DEFAULT_WALKS = (
    ((0.0, 3.0), (6.5, 3.5), 1.3, 0.5),
    ((5.5, 1.5), (5.2, 8.0), 1.2, 1.0),
    ((7.0, 7.5), (1.0, 5.0), 1.4, 6.0),
    ((1.0, 8.0), (2.0, 2.5), 1.1, 7.0),
    ((8.0, 2.5), (4.0, 6.5), 1.3, 12.5),
)


class HardShadowVideo(SyntheticVideo):
    """`SyntheticVideo` plus a hard shadow per person from a point light at `light` (x, y, z)."""

    light: tuple[float, float, float] = (14.0, -5.0, 5.0)
    darkening: float = 0.45

    def frame(self, k: int, rng: np.random.Generator | None = None) -> np.ndarray:
        t = k / self.fps
        people = [(w, w.position(t)) for w in self.walkers]
        people = [(w, p) for w, p in people if p is not None]
        cpos = self.camera.position[:2]
        people.sort(key=lambda wp: -float(np.linalg.norm(wp[1] - cpos)))
        img = self.background.astype(np.float32)
        ang = np.linspace(0, 2 * math.pi, 24, endpoint=False)
        ring = np.column_stack([np.cos(ang), np.sin(ang)])
        L = np.asarray(self.light, dtype=float)
        bodies = []
        for _, p in people:
            pts = np.vstack(
                [np.column_stack([p + r * ring, np.full(len(ring), z)]) for z, r in _BODY]
            )
            bodies.append(pts)
            # Each body point seen from the light, continued down to the floor (z = 0).
            s = L[2] / (L[2] - pts[:, 2])
            floor = L[:2] + s[:, None] * (pts[:, :2] - L[:2])
            px = self.camera.floor_to_image(floor)
            mask = np.zeros(img.shape[:2], np.uint8)
            hull = cv2.convexHull(np.round(px * 16).astype(np.int32))
            cv2.fillConvexPoly(mask, hull, 255, cv2.LINE_AA, shift=4)
            img *= (1.0 - self.darkening * mask.astype(np.float32) / 255.0)[:, :, None]
        for (w, _), pts in zip(people, bodies, strict=True):
            hull = cv2.convexHull(np.round(self.camera.project(pts) * 16).astype(np.int32))
            cv2.fillConvexPoly(img, hull, w.shade, cv2.LINE_AA, shift=4)
        img *= self.gain(t)
        rng = rng or np.random.default_rng(self.seed * 100003 + k)
        img += rng.normal(0.0, self.noise_sigma, size=img.shape).astype(np.float32)
        return np.clip(img, 0, 255).astype(np.uint8)


def grey_video(
    seed: int, grey: int, *, hard_shadow: bool = False, darkening: float = 0.45
) -> SyntheticVideo:
    """The default synthetic scene with every body `grey` (BGR g, g, g)."""
    walkers = [Walker(s, e, v, t0, (grey, grey, grey)) for s, e, v, t0 in DEFAULT_WALKS]
    v = make_synthetic_video(seed=seed, walkers=walkers)
    if not hard_shadow:
        return v
    hv = HardShadowVideo(**{f: getattr(v, f) for f in v.__dataclass_fields__})
    hv.darkening = darkening
    return hv
