"""Hard cast shadows: the scene's shadow ratio, learnt from the video, and the pixels at it.

Why (issue 18): MOG2 labels as shadow only pixels darker than the background by a ratio in
[`shadow_threshold`, 1] (0.6 by default). A hard shadow from a lamp or the sun is darker than that
(x 0.4-0.6 in the suite), so it was confident foreground, and where it reached towards the camera
inside the person's column band its end was taken as the feet (median foot error 23-29 cm
instead of 11-15 cm without shadows). Lowering MOG2's threshold instead calls every dark-clothed
person shadow. But one dominant light darkens the floor by one ratio everywhere: the shadowed
floor is the background times g in every channel. The foreground pixels whose three channel
ratios to the background agree (same chromaticity) therefore pile up at g in a histogram, while
clothing spreads out (its colour is fixed and the floor under it varies). So: learn g as that
histogram's sharp peak, and label as shadow only the pixels within `tolerance` of it. Those pixels
then go through the detector's geometric test (kept only in an upright person's column band),
like MOG2's own shadow label. No peak (no hard shadows, soft or many lights): nothing is labelled.
"""

from __future__ import annotations

import numpy as np

__all__ = ["ShadowRatio", "ratios_to_background"]

_BINS = np.linspace(0.0, 1.2, 121)  # 0.01 wide


def ratios_to_background(
    pixels: np.ndarray, background: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(brightness ratio, chromaticity spread) of (N, 3) pixels against their background.

    Brightness ratio a = the mean of the three channel ratios; spread = the largest channel's
    departure from a, relative to a (0 for a pure darkening). Dark background pixels (< 10) are
    clamped: their ratios would be noise.
    """
    x = pixels.astype(np.float32)
    b = np.maximum(background.astype(np.float32), 10.0)
    r = x / b
    a = r.mean(axis=1)
    spread = np.abs(r - a[:, None]).max(axis=1) / np.maximum(a, 1e-3)
    return a, spread


class ShadowRatio:
    """The scene's hard-shadow ratio g, learnt online from foreground pixels.

    Each frame's same-chromaticity foreground pixels (spread <= `max_spread`) with a ratio in
    [`lo`, `hi`] add to a histogram that forgets at `decay` per frame. g is its peak when the
    peak (+-`tolerance`) holds at least `min_share` of the histogram and `min_pixels` pixels, and
    `contrast` x what the windows beside it hold: a hard shadow is a large area at one ratio;
    clothing and noise are spread thin.
    """

    def __init__(
        self,
        *,
        lo: float = 0.2,
        hi: float = 0.9,
        max_spread: float = 0.08,
        tolerance: float = 0.05,
        min_share: float = 0.35,
        min_pixels: float = 2000.0,
        decay: float = 0.98,
        contrast: float = 3.0,
    ):
        self.lo, self.hi = lo, hi
        self.max_spread = max_spread
        self.tolerance = tolerance
        self.min_share = min_share
        self.min_pixels = min_pixels
        self.decay = decay
        self.contrast = contrast
        self._hist = np.zeros(len(_BINS) - 1)
        self.ratio: float | None = None

    def update(
        self,
        ratio: np.ndarray,
        spread: np.ndarray,
        weight: float = 1.0,
        decay: float | None = None,
    ) -> float | None:
        """Add one frame's foreground pixels (their ratio and spread; each counts `weight`, for a
        sample of every `weight`-th pixel; `decay` for the frames since the last update, default
        one frame's); returns the current g."""
        ok = (spread <= self.max_spread) & (ratio >= self.lo) & (ratio <= self.hi)
        self._hist *= self.decay if decay is None else decay
        self._hist += weight * np.histogram(ratio[ok], _BINS)[0]
        self.ratio = self._peak()
        return self.ratio

    def _peak(self) -> float | None:
        h = self._hist
        total = h.sum()
        if total < self.min_pixels:
            return None
        half = max(1, round(self.tolerance / (_BINS[1] - _BINS[0])))
        window = np.convolve(h, np.ones(2 * half + 1), mode="same")
        i = int(np.argmax(window))
        if window[i] < self.min_share * total or window[i] < self.min_pixels:
            return None
        # Sharp, not just the top of a broad hump (grey clothes over a mottled floor spread over
        # 0.6-0.9): the peak's window must hold `contrast` x the mean of its two neighbours.
        w = 2 * half + 1
        flanks = [window[j] for j in (i - w, i + w) if 0 <= j < len(window)]
        if flanks and window[i] < self.contrast * float(np.mean(flanks)):
            return None
        # The peak's centre of mass inside the window (finer than a bin).
        lo, hi = max(0, i - half), min(len(h), i + half + 1)
        centres = (_BINS[lo:hi] + _BINS[lo + 1 : hi + 1]) / 2
        return float(np.sum(centres * h[lo:hi]) / max(h[lo:hi].sum(), 1e-9))

    def is_shadow(self, ratio: np.ndarray, spread: np.ndarray) -> np.ndarray:
        """Which pixels are the floor darkened by g (all False while g is unknown)."""
        if self.ratio is None:
            return np.zeros(ratio.shape, dtype=bool)
        return (np.abs(ratio - self.ratio) <= self.tolerance) & (spread <= self.max_spread)

    def is_rim(self, ratio: np.ndarray, spread: np.ndarray) -> np.ndarray:
        """Which pixels could be a shadow's blurred edge: between g and the floor, same hue."""
        if self.ratio is None:
            return np.zeros(ratio.shape, dtype=bool)
        return (
            (ratio >= self.ratio - self.tolerance) & (ratio <= 1.05) & (spread <= self.max_spread)
        )
