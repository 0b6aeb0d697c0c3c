"""Foot points per frame -> tracks on the floor (metres).

One constant-velocity Kalman filter per person (filterpy), state (x, y, vx, vy). Each frame:
predict, gate detections by Mahalanobis distance, assign by the Hungarian method
(scipy's linear_sum_assignment) on the negative log-likelihood, update. A new track is tentative
until `confirm_hits` hits and is dropped at its first `tentative_misses` misses; a confirmed track
ends after `max_misses_s` of misses. Finished tracks are smoothed offline (Rauch-Tung-Striebel),
which removes most of the per-frame foot jitter and the filter's lag.

Before smoothing, broken tracks are joined offline (`merge_gap_s`): a track that ends and one that
starts at most `merge_gap_s` later, near the first one's constant-velocity prediction (within
`merge_gate_m` + `merge_gate_m_per_s` x gap), are one person lost for a moment (occlusion, a
missed or merged blob). Joins are chosen by the Hungarian method on the prediction error over the
gate; tracks whose hits overlap in time are never joined. The joined track is filtered on through
the gap (predictions only) and on over the second track's measurements, then smoothed as one.

Measurement noise is per detection: pixel noise through the homography's Jacobian (a pixel far
away covers much more floor than one nearby) plus a small floor term.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from filterpy.kalman import KalmanFilter
from scipy.optimize import linear_sum_assignment

from .appearance import Appearances, hellinger, normalise
from .tracks import Track

__all__ = ["FloorTracker", "TrackerSettings"]


@dataclass(frozen=True)
class TrackerSettings:
    """Tracker knobs; the defaults suit people walking, seen at 5-30 frames/s."""

    accel_sigma: float = 1.5  # m/s^2: how quickly a walker changes velocity
    meas_sigma_px: float = 2.5  # foot point noise in pixels
    meas_sigma_m: float = 0.06  # plus this on the floor (feet are not a point)
    init_speed_sigma: float = 1.5  # m/s: prior on a new track's speed
    gate_chi2: float = 16.0  # Mahalanobis^2 gate (2 dof; 16 ~ 99.97 %)
    confirm_hits: int = 3
    tentative_misses: int = 2
    max_misses_s: float = 1.2
    min_track_s: float = 0.0
    merge_gap_s: float = 2.0  # join a track ending and one starting at most this later; 0 = off
    merge_gate_m: float = 1.0  # ... if the second starts this close to the first's prediction
    merge_gate_m_per_s: float = 0.5  # ... plus this per second of gap
    # Appearance (colour histograms, `appearance.py`): cost += weight x (Hellinger - typical),
    # only where both the track and the detection have one (otherwise 0: neither bonus nor
    # penalty, so a missing appearance keeps the cost on the kinematic scale). 0 = off.
    appearance_weight: float = 10.0
    appearance_typical: float = 0.2  # a same-person Hellinger distance, frame to frame
    appearance_memory: int = 20  # the running mean weighs about this many recent detections
    merge_appearance_max: float = 0.5  # never join across a gap looks further apart than this
    merge_appearance_weight: float = 1.0  # join cost = distance / gate + this x Hellinger
    merge_look_alike: float = 0.3  # looks this close (Hellinger) may join ... 0 = off
    merge_alike_gap_s: float = 3.0  # ... across gaps up to this long
    merge_alike_gate_factor: float = 2.0  # ... with the gate widened this much


@dataclass
class _LiveTrack:
    id: int
    kf: KalmanFilter
    first_frame: int
    hits: int = 1
    misses: int = 0
    confirmed: bool = False
    xs: list[np.ndarray] = field(default_factory=list)
    ps: list[np.ndarray] = field(default_factory=list)
    frames: list[int] = field(default_factory=list)
    hit: list[bool] = field(default_factory=list)
    meas: list[tuple[np.ndarray, np.ndarray] | None] = field(default_factory=list)
    # Appearance: running means of squared features of isolated detections (None: none yet);
    # `look` follows the track (recent detections weigh most), `first_look` is its first ones.
    look: np.ndarray | None = None
    look_n: int = 0
    first_look: np.ndarray | None = None
    first_n: int = 0

    feat: np.ndarray | None = None  # normalise(look), kept with it

    def observe(self, feature: np.ndarray, memory: int, first_count: int = 10) -> None:
        """Fold in an isolated detection's feature (running mean, then exponential)."""
        p = feature**2
        self.look_n += 1
        a = 1.0 / min(self.look_n, memory)
        self.look = p.copy() if self.look is None else (1 - a) * self.look + a * p
        self.feat = normalise(self.look)
        if self.first_n < first_count:
            self.first_n += 1
            b = 1.0 / self.first_n
            f = self.first_look
            self.first_look = p.copy() if f is None else (1 - b) * f + b * p

    @property
    def last_hit(self) -> int:
        """Index (into xs/frames) of the last hit."""
        return max(k for k, h in enumerate(self.hit) if h)


class FloorTracker:
    """Multi-person tracker in floor metres. Feed `step` every frame, then call `finish`."""

    def __init__(self, fps: float, settings: TrackerSettings | None = None):
        self.fps = float(fps)
        self.settings = settings or TrackerSettings()
        dt = 1.0 / self.fps
        self.F = np.array([[1, 0, dt, 0], [0, 1, 0, dt], [0, 0, 1, 0], [0, 0, 0, 1.0]])
        q = self.settings.accel_sigma**2
        I2 = np.eye(2)
        self.Q = q * np.block([[dt**4 / 4 * I2, dt**3 / 2 * I2], [dt**3 / 2 * I2, dt**2 * I2]])
        self.H = np.array([[1, 0, 0, 0], [0, 1, 0, 0.0]])
        self.max_misses = max(1, math.ceil(self.settings.max_misses_s * self.fps))
        self._live: list[_LiveTrack] = []
        self._done: list[_LiveTrack] = []
        self._next_id = 1

    def _new(
        self, frame: int, z: np.ndarray, R: np.ndarray, look: np.ndarray | None = None
    ) -> None:
        kf = KalmanFilter(dim_x=4, dim_z=2)
        kf.F, kf.H, kf.Q = self.F, self.H, self.Q
        kf.x = np.array([z[0], z[1], 0.0, 0.0])
        s2 = self.settings.init_speed_sigma**2
        kf.P = np.block([[R, np.zeros((2, 2))], [np.zeros((2, 2)), s2 * np.eye(2)]])
        t = _LiveTrack(id=self._next_id, kf=kf, first_frame=frame)
        self._next_id += 1
        t.xs.append(kf.x.copy())
        t.ps.append(kf.P.copy())
        t.frames.append(frame)
        t.hit.append(True)
        t.meas.append((np.asarray(z, float).copy(), np.asarray(R, float).copy()))
        if look is not None:
            t.observe(look, self.settings.appearance_memory)
        self._live.append(t)

    def _appearance_cost(self, looks: Appearances | None) -> np.ndarray | None:
        """(tracks, detections) weight x (Hellinger - typical) where both have a look, else 0."""
        st = self.settings
        if looks is None or st.appearance_weight <= 0 or not looks.valid.any():
            return None
        have = np.array([i for i, t in enumerate(self._live) if t.feat is not None], np.int64)
        if not len(have):
            return None
        feats = np.stack([self._live[i].feat for i in have])
        out = np.zeros((len(self._live), len(looks.valid)))
        d = hellinger(feats, looks.features[looks.valid])
        out[np.ix_(have, np.flatnonzero(looks.valid))] = st.appearance_weight * (
            d - st.appearance_typical
        )
        return out

    def step(
        self, frame: int, z: np.ndarray, R: np.ndarray, looks: Appearances | None = None
    ) -> None:
        """One frame: `z` (N, 2) floor points, `R` (N, 2, 2) their covariances.

        `looks` (optional): the detections' appearances. They add to the assignment cost (the
        gate stays kinematic), and isolated detections update their track's appearance.
        """
        z = np.asarray(z, dtype=float).reshape(-1, 2)
        R = np.asarray(R, dtype=float).reshape(-1, 2, 2)
        if looks is not None and len(looks.valid) != len(z):
            raise ValueError(f"{len(looks.valid)} appearances for {len(z)} detections")
        live = self._live
        for t in live:
            t.kf.predict()
        n, m = len(live), len(z)
        assigned: dict[int, int] = {}
        if n and m:
            cost = np.full((n, m), 1e9)
            app = self._appearance_cost(looks)
            for i, t in enumerate(live):
                P = t.kf.P[:2, :2]
                d = z - t.kf.x[:2]
                S = P[None] + R
                Sinv = np.linalg.inv(S)
                d2 = np.einsum("ni,nij,nj->n", d, Sinv, d)
                nll = d2 + np.log(np.linalg.det(S))
                if app is not None:
                    nll = nll + app[i]
                ok = d2 <= self.settings.gate_chi2
                # Confirmed tracks first: a tentative track only gets what they leave.
                cost[i, ok] = nll[ok] + (0.0 if t.confirmed else 50.0)
            rows, cols = linear_sum_assignment(cost)
            for r, c in zip(rows, cols, strict=True):
                if cost[r, c] < 1e8:
                    assigned[r] = c
        used = set(assigned.values())
        keep: list[_LiveTrack] = []
        for i, t in enumerate(live):
            if i in assigned:
                j = assigned[i]
                t.kf.update(z[j], R=R[j])
                t.hits += 1
                t.misses = 0
                if t.hits >= self.settings.confirm_hits:
                    t.confirmed = True
                t.hit.append(True)
                t.meas.append((z[j].copy(), R[j].copy()))
                look = self._confident_look(looks, j)
                if look is not None:
                    t.observe(look, self.settings.appearance_memory)
            else:
                t.misses += 1
                t.hit.append(False)
                t.meas.append(None)
            t.xs.append(t.kf.x.copy())
            t.ps.append(t.kf.P.copy())
            t.frames.append(frame)
            limit = self.max_misses if t.confirmed else self.settings.tentative_misses
            if t.misses >= limit:
                if t.confirmed:
                    self._done.append(t)
            else:
                keep.append(t)
        self._live = keep
        for j in range(m):
            if j not in used:
                self._new(frame, z[j], R[j], self._confident_look(looks, j))

    @staticmethod
    def _confident_look(looks: Appearances | None, j: int) -> np.ndarray | None:
        """Detection j's feature if it may update a track's appearance (valid and isolated)."""
        if looks is None or not (looks.valid[j] and looks.isolated[j]):
            return None
        return looks.features[j]

    def finish(self) -> list[Track]:
        """End all tracks; return the confirmed ones, RTS-smoothed, from first to last hit."""
        for t in self._live:
            if t.confirmed:
                self._done.append(t)
        self._live = []
        done = self._merge_gaps(self._done)
        out: list[Track] = []
        for t in sorted(done, key=lambda t: t.first_frame):
            last = t.last_hit
            xs = np.array(t.xs[: last + 1])
            ps = np.array(t.ps[: last + 1])
            if len(xs) >= 2:
                xs, _, _, _ = t.kf.rts_smoother(
                    xs, ps, Fs=[self.F] * len(xs), Qs=[self.Q] * len(xs)
                )
            frames = np.array(t.frames[: last + 1])
            tt = frames / self.fps
            if tt[-1] - tt[0] < self.settings.min_track_s:
                continue
            # The measurements themselves, for the walks' cut and fit (Track.measured).
            pairs = zip(t.frames[: last + 1], t.meas[: last + 1], strict=True)
            hits = [(f / self.fps, m[0][0], m[0][1]) for f, m in pairs if m is not None]
            measured = np.array(hits, dtype=float).reshape(-1, 3)
            out.append(
                Track(
                    id=str(t.id),
                    points=np.column_stack([tt, xs[:, :2]]),
                    frames=frames,
                    measured=measured,
                )
            )
        self._done = []
        return out

    def _merge_gaps(self, done: list[_LiveTrack]) -> list[_LiveTrack]:
        """Join tracks across short gaps (see the module docstring); returns the joined tracks."""
        st = self.settings
        # A join whose looks agree closely (<= merge_look_alike) may span a longer gap, farther.
        alike = st.appearance_weight > 0 and st.merge_look_alike > 0
        long_gap = max(st.merge_gap_s, st.merge_alike_gap_s if alike else 0.0) * self.fps
        if long_gap < 1 or len(done) < 2:
            return list(done)
        ends = [t.frames[t.last_hit] for t in done]
        starts = [t.frames[0] for t in done]
        n = len(done)
        cost = np.full((n, n), 1e9)
        for i, a in enumerate(done):
            x = a.xs[a.last_hit]
            for j, b in enumerate(done):
                gap = starts[j] - ends[i]
                if i == j or gap < 1 or gap > long_gap:  # overlapping hits: never joined
                    continue
                dt = gap / self.fps
                gate = st.merge_gate_m + st.merge_gate_m_per_s * dt
                look, known = self._gap_look(a, b)
                if look > st.merge_appearance_max:
                    continue
                if alike and known and look <= st.merge_look_alike:
                    gate *= st.merge_alike_gate_factor
                elif gap > st.merge_gap_s * self.fps:
                    continue
                first = b.meas[0]
                assert first is not None  # a track starts with a measurement
                d = float(np.hypot(*(x[:2] + dt * x[2:] - first[0])))
                if d <= gate:
                    cost[i, j] = d / gate + st.merge_appearance_weight * look
        rows, cols = linear_sum_assignment(cost)
        nxt = {int(r): int(c) for r, c in zip(rows, cols, strict=True) if cost[r, c] < 1e8}
        heads = set(range(n)) - set(nxt.values())
        out = []
        for h in sorted(heads):
            t = done[h]
            while h in nxt:  # a chain of joins; no cycles, every join goes forward in time
                h = nxt[h]
                t = self._join(t, done[h])
            out.append(t)
        return out

    def _gap_look(self, a: _LiveTrack, b: _LiveTrack) -> tuple[float, bool]:
        """(Hellinger distance between how `a` looked at its end and `b` at its start, known).

        Without both (no isolated detection, or appearance off) the typical same-person distance,
        not known: the join is then decided on position alone (normal gate), on the same scale.
        """
        st = self.settings
        fb = None if b.first_look is None else normalise(b.first_look)
        if a.feat is None or fb is None or st.appearance_weight <= 0:
            return st.appearance_typical, False
        return float(hellinger(a.feat, fb)[0, 0]), True

    def _join(self, a: _LiveTrack, b: _LiveTrack) -> _LiveTrack:
        """`a` filtered on through the gap and over `b`'s measurements (b starts after a ends)."""
        last = a.last_hit
        kf = a.kf
        kf.x, kf.P = a.xs[last].copy(), a.ps[last].copy()
        t = _LiveTrack(
            id=a.id,
            kf=kf,
            first_frame=a.first_frame,
            hits=a.hits + b.hits,
            confirmed=True,
            xs=a.xs[: last + 1],
            ps=a.ps[: last + 1],
            frames=a.frames[: last + 1],
            hit=a.hit[: last + 1],
            meas=a.meas[: last + 1],
            # How the joined track looks now is how `b` looks; its first looks are `a`'s.
            look=b.look if b.look is not None else a.look,
            look_n=a.look_n + b.look_n,
            feat=b.feat if b.feat is not None else a.feat,
            first_look=a.first_look if a.first_look is not None else b.first_look,
            first_n=a.first_n if a.first_look is not None else b.first_n,
        )
        f = t.frames[-1]
        bm = dict(zip(b.frames, b.meas, strict=True))
        while f < b.frames[b.last_hit]:
            f += 1
            kf.predict()
            m = bm.get(f)
            if m is not None:
                kf.update(m[0], R=m[1])
            t.xs.append(kf.x.copy())
            t.ps.append(kf.P.copy())
            t.frames.append(f)
            t.hit.append(m is not None)
            t.meas.append(m)
        return t
