"""What each detected person looks like: colour histograms of the blob, for telling people apart.

Why: where two people cross or walk side by side, their foot points come close and the Kalman
gate alone cannot say who is who. Their clothes usually can.

Per detection, two parts of the box's inner region (the inner 60 % of the width, so that floor and
neighbours stay out): the upper body (rows 15-50 % of the height) and the lower body (50-85 %). Per
part, a joint histogram of CIE a*, b* chromaticity (6 x 6 bins over +-32 around neutral, so hue
and saturation count but brightness does not) and a histogram of lightness L (8 bins, after the
frame's global gain is pinned to the first frame's, as the detector does). Pixels are binned
linearly (each shares its weight between the two nearest bins along each axis), so a colour on a
bin edge does not flip between bins from frame to frame. Each histogram is stored as its square
root, weighted so that the dot product of two features is the Bhattacharyya coefficient averaged
over the parts and channels: the Hellinger distance is then sqrt(1 - a . b), one matrix product
for all pairs.

A detection's appearance is unavailable (`valid` False) when its inner region has fewer than
`min_pixels` samples (a tiny, far person). Grey frames give the lightness part only (chromaticity
is then all neutral for everybody, so it adds nothing and takes nothing away). `isolated` says that
no other detection's box overlaps this one's: only such detections may update a track's appearance
(in a merged or split blob the box holds part of someone else).

Cost: pixels are sampled with a stride (about 40 rows per person) from the full-resolution frame,
only inside the boxes; all detections go through one colour conversion and one `bincount`.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

__all__ = ["AppearanceExtractor", "Appearances", "hellinger"]

_AB_BINS = 6
_AB_RANGE = 32.0  # +- around neutral (128) in OpenCV's 8-bit Lab
_L_BINS = 8
_PARTS = ((0.15, 0.5), (0.5, 0.85))  # upper and lower body, as fractions of the box height
_INNER = (0.2, 0.8)  # inner share of the box width
_AB_SHARE = 0.6  # weight of chromaticity vs lightness within a part
_PART_LEN = _AB_BINS * _AB_BINS + _L_BINS
DIM = len(_PARTS) * _PART_LEN
# Each part's (chromaticity, lightness) histograms sum to these, so that a . a = 1.
_WEIGHTS = np.array([[_AB_SHARE, 1 - _AB_SHARE]]) / len(_PARTS)


@dataclass(frozen=True)
class Appearances:
    """Appearance features of one frame's detections.

    Attributes:
        features: (N, DIM) square-rooted, weighted histograms (a . a = 1 for a valid row).
        valid: (N,) the feature means something (enough pixels).
        isolated: (N,) no other detection's box overlaps this one's.
    """

    features: np.ndarray
    valid: np.ndarray
    isolated: np.ndarray

    @classmethod
    def empty(cls, n: int = 0) -> Appearances:
        return cls(np.zeros((n, DIM)), np.zeros(n, bool), np.zeros(n, bool))


def hellinger(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hellinger distances (in [0, 1]) between rows of `a` (n, DIM) and rows of `b` (m, DIM)."""
    bc = np.atleast_2d(a) @ np.atleast_2d(b).T
    return np.sqrt(np.clip(1.0 - bc, 0.0, 1.0))


def normalise(feature: np.ndarray) -> np.ndarray:
    """Re-normalise a (mean of) squared feature so that each histogram again sums to its weight.

    A running mean of histograms is kept as a mean of squared features; this takes it back.
    """
    p = np.asarray(feature, float).reshape(len(_PARTS), _PART_LEN)
    nab = _AB_BINS**2
    sums = np.column_stack([p[:, :nab].sum(axis=1), p[:, nab:].sum(axis=1)])
    scale = _WEIGHTS / np.maximum(sums, 1e-12)
    return np.sqrt(
        np.concatenate([p[:, :nab] * scale[:, :1], p[:, nab:] * scale[:, 1:]], axis=1)
    ).reshape(-1)


def _boxes_isolated(boxes: np.ndarray, margin: float = 0.1) -> np.ndarray:
    """(N,) no other box overlaps this one (widened by `margin` of its width on each side)."""
    n = len(boxes)
    if n < 2:
        return np.ones(n, bool)
    l, t, w, h = boxes.T
    l0, r0 = l - margin * w, l + w + margin * w
    ox = (l0[:, None] < (l + w)[None]) & (l[None] < r0[:, None])
    oy = (t[:, None] < (t + h)[None]) & (t[None] < (t + h)[:, None])
    o = ox & oy
    np.fill_diagonal(o, False)
    return ~o.any(axis=1)


class AppearanceExtractor:
    """Histograms of detections' boxes, frame by frame (keeps the first frame's brightness)."""

    def __init__(self, *, rows_per_person: int = 40, min_pixels: int = 24):
        self.rows_per_person = rows_per_person
        self.min_pixels = min_pixels
        self._ref_level: float | None = None
        self._last_gain = 1.0
        self._frame = -1

    def _gain(self, frame: np.ndarray) -> float:
        """Brightness gain to the first frame's level (median, refreshed every 8th frame)."""
        self._frame += 1
        if self._ref_level is not None and self._frame % 8:
            return self._last_gain
        level = float(np.median(frame[::16, ::16]))
        if self._ref_level is None:
            self._ref_level = max(level, 1.0)
        self._last_gain = self._ref_level / level if level > 0 else 1.0
        return self._last_gain

    def __call__(self, frame: np.ndarray, boxes: np.ndarray) -> Appearances:
        """Appearances of the boxes (N, 4: left, top, width, height in full-resolution pixels)."""
        boxes = np.asarray(boxes, float).reshape(-1, 4)
        n = len(boxes)
        if n == 0:
            self._gain(frame)
            return Appearances.empty()
        gain = self._gain(frame)
        H, W = frame.shape[:2]
        chunks: list[np.ndarray] = []
        owner: list[int] = []  # part index (detection * parts + part) of each chunk
        left, top, w, h = boxes.T
        steps = np.maximum(1, np.round(h / self.rows_per_person)).astype(int).tolist()
        cols = np.clip(np.round(left[:, None] + np.array(_INNER) * w[:, None]), 0, W)
        fr = np.array(_PARTS).reshape(1, -1)  # (1, parts * 2): start, end of each part
        rows = np.clip(np.round(top[:, None] + fr * h[:, None]), 0, H).astype(int).tolist()
        cols_l = cols.astype(int).tolist()
        nch = frame.shape[2] if frame.ndim == 3 else 1
        for i in range(n):
            s, (c0, c1), r = steps[i], cols_l[i], rows[i]
            for k in range(len(_PARTS)):
                patch = frame[r[2 * k] : r[2 * k + 1] : s, c0:c1:s]
                if patch.size == 0:
                    continue
                chunks.append(patch.reshape(-1, 1, nch))
                owner.append(i * len(_PARTS) + k)
        feats = np.zeros((n, DIM))
        counts = np.zeros(n * len(_PARTS))
        if chunks:
            allpx = np.concatenate(chunks)
            sizes = np.array([len(c) for c in chunks])
            own = np.repeat(np.array(owner, np.int64), sizes)
            counts = np.bincount(owner, sizes, minlength=n * len(_PARTS)).astype(float)
            feats = self._histograms(allpx, own, n, gain)
        per_det = counts.reshape(n, len(_PARTS)).min(axis=1)
        valid = per_det >= self.min_pixels
        feats[~valid] = 0.0
        return Appearances(feats, valid, _boxes_isolated(boxes))

    def _histograms(self, px: np.ndarray, own: np.ndarray, n: int, gain: float) -> np.ndarray:
        """Soft-binned, square-rooted, weighted histograms per detection (n, DIM)."""
        nparts = n * len(_PARTS)
        if px.shape[-1] == 3:
            lab = cv2.cvtColor(px, cv2.COLOR_BGR2LAB).reshape(-1, 3).astype(np.float32)
            L = lab[:, 0] * gain
            # Chromaticity does not change with gain (a*, b* scale with brightness only slightly).
            a = (lab[:, 1] - 128.0 + _AB_RANGE) / (2 * _AB_RANGE) * _AB_BINS - 0.5
            b = (lab[:, 2] - 128.0 + _AB_RANGE) / (2 * _AB_RANGE) * _AB_BINS - 0.5
        else:
            L = px.reshape(-1).astype(np.float32) * gain
            a = b = np.full(len(L), (_AB_BINS - 1) / 2, np.float32)
        lpos = L / 256.0 * _L_BINS - 0.5
        # One bincount over both histograms: a-b bins first, then the L bins after all of them.
        nab = nparts * _AB_BINS**2
        idx, wts = [], []
        for ia, wa in _soft(a, _AB_BINS):
            for ib, wb in _soft(b, _AB_BINS):
                idx.append(own * _AB_BINS**2 + ia * _AB_BINS + ib)
                wts.append(wa * wb)
        for il, wl in _soft(lpos, _L_BINS):
            idx.append(nab + own * _L_BINS + il)
            wts.append(wl)
        hist = np.bincount(
            np.concatenate(idx), np.concatenate(wts), minlength=nab + nparts * _L_BINS
        )
        ab, ll = hist[:nab], hist[nab:]
        ab2 = ab.reshape(nparts, -1)
        ll2 = ll.reshape(nparts, -1)
        w = 1.0 / len(_PARTS)
        ab2 = np.sqrt(w * _AB_SHARE * ab2 / np.maximum(ab2.sum(axis=1, keepdims=True), 1e-12))
        lw = w * (1 - _AB_SHARE)
        ll2 = np.sqrt(lw * ll2 / np.maximum(ll2.sum(axis=1, keepdims=True), 1e-12))
        return np.concatenate([ab2, ll2], axis=1).reshape(n, DIM)


def _soft(pos: np.ndarray, bins: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """Linear binning: (bin index, weight) for the lower and upper neighbour bins of `pos`."""
    pos = np.minimum(np.maximum(pos, 0.0), bins - 1.0)
    lo = np.minimum(pos.astype(np.int64), bins - 2)
    fr = pos - lo
    return [(lo, 1.0 - fr), (lo + 1, fr)]
