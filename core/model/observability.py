"""The observability of (camera, walk) pairs — the reference implementation of DESIGN.md section 3.

Vectorised numpy over cameras x walks. It is the single source of truth for scores: the numba
kernels in `vantage.core.kernels.best_yaw` are checked against it in tests, and every reported
figure (evaluate, the UI's tables) is computed here. Angles are radians inside this module.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vantage.core.model.scene import Scene, Sensor

# EN 62676-4 horizontal pixel-density classes, px/m, strongest first.
DORI_CLASSES: tuple[tuple[str, float], ...] = (
    ("identify", 250.0),
    ("recognise", 125.0),
    ("observe", 62.5),
    ("detect", 25.0),
    ("monitor", 12.5),
)

# A corner exactly on the image border counts as inside: optima sit on field-of-view edges, and
# the optimizer places cameras there to within floating-point rounding.
IN_VIEW_TOLERANCE = 1e-9


@dataclass(frozen=True)
class WalkArrays:
    """Struct-of-arrays view of a scene's walks, the shape the kernels consume."""

    start: np.ndarray  # (N, 2)
    end: np.ndarray  # (N, 2)
    centre: np.ndarray  # (N, 2)
    normal: np.ndarray  # (N, 2) unit, horizontal
    length: np.ndarray  # (N,)
    weight: np.ndarray  # (N,)
    d0: np.ndarray  # (N,) the paper's eq. (3) for the scene's sensor

    @property
    def count(self) -> int:
        return int(self.length.shape[0])


def walk_arrays(scene: Scene, sensor: Sensor | None = None) -> WalkArrays:
    sensor = sensor or scene.sensor
    n = len(scene.walks)
    start = np.array([w.start for w in scene.walks], dtype=np.float64).reshape(n, 2)
    end = np.array([w.end for w in scene.walks], dtype=np.float64).reshape(n, 2)
    direction = end - start
    length = np.hypot(direction[:, 0], direction[:, 1])
    safe = np.where(length > 0, length, 1.0)
    normal = np.stack([-direction[:, 1] / safe, direction[:, 0] / safe], axis=1)
    weight = np.array([w.weight for w in scene.walks], dtype=np.float64)
    d0 = sensor.aspect_ratio * length * sensor.focal_length_mm / sensor.sensor_diagonal_mm
    return WalkArrays(start, end, (start + end) / 2.0, normal, length, weight, d0)


def camera_axes(yaw: np.ndarray, pitch: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Optical axis a, image right r and image up u = r x a for yaw/pitch arrays (radians)."""
    cy, sy = np.cos(yaw), np.sin(yaw)
    cp, sp = np.cos(pitch), np.sin(pitch)
    axis = np.stack([cp * cy, cp * sy, sp], axis=-1)
    right = np.stack([sy, -cy, np.zeros_like(yaw)], axis=-1)
    up = np.stack([-sp * cy, -sp * sy, cp], axis=-1)
    return axis, right, up


@dataclass(frozen=True)
class PairTerms:
    """Every term of the pair score, shape (K cameras, N walks)."""

    q: np.ndarray
    distance: np.ndarray
    cos_theta: np.ndarray
    cos_phi: np.ndarray
    in_view: np.ndarray
    beyond_d0: np.ndarray
    pixels_per_m: np.ndarray
    # The walks' visible shares past walls (vantage.core.objective.scores); None: not computed,
    # the paper's score without occlusion.
    visible_share: np.ndarray | None = None


def pair_terms(
    positions: np.ndarray,
    yaw: np.ndarray,
    pitch: np.ndarray,
    walks: WalkArrays,
    sensor: Sensor,
    *,
    subject_height: float,
    aim_height: float,
    view_check: str = "body",
    hfov: np.ndarray | None = None,
    vfov: np.ndarray | None = None,
    d0: np.ndarray | None = None,
    resolution_w: np.ndarray | None = None,
    cutoff_m: float = 0.0,
) -> PairTerms:
    """Score K cameras against N walks.

    Args:
        positions: (K, 3) camera centres in metres.
        yaw, pitch: (K,) radians.
        hfov, vfov, d0, resolution_w: optional per-camera overrides ((K,), (K,), (K, N), (K,))
            for cameras whose lens differs from `sensor`.
        cutoff_m: a walk counts from d >= d0 + cutoff_m on (an installation tolerance's
            margin, `vantage.core.model.margins`); the score keeps the plain d0.
    """
    positions = np.asarray(positions, dtype=np.float64).reshape(-1, 3)
    k = positions.shape[0]
    yaw = np.asarray(yaw, dtype=np.float64).reshape(k)
    pitch = np.asarray(pitch, dtype=np.float64).reshape(k)
    hfov = np.full(k, sensor.hfov_rad) if hfov is None else np.asarray(hfov).reshape(k)
    vfov = np.full(k, sensor.vfov_rad) if vfov is None else np.asarray(vfov).reshape(k)
    d0 = np.broadcast_to(walks.d0, (k, walks.count)) if d0 is None else np.asarray(d0)
    res_w = (
        np.full(k, float(sensor.resolution_px[0]))
        if resolution_w is None
        else np.asarray(resolution_w, dtype=np.float64).reshape(k)
    )
    axis, right, up = camera_axes(yaw, pitch)

    aim = np.concatenate([walks.centre, np.full((walks.count, 1), aim_height)], axis=1)
    v = aim[None, :, :] - positions[:, None, :]  # (K, N, 3)
    distance = np.linalg.norm(v, axis=2)
    safe_d = np.where(distance > 0, distance, 1.0)
    cos_theta = np.abs(np.einsum("nj,knj->kn", walks.normal, v[:, :, :2])) / safe_d
    cos_phi = np.einsum("kj,knj->kn", axis, v) / safe_d

    corners = _view_corners(walks, subject_height, aim_height, view_check)  # (N, M, 3)
    u = corners[None, :, :, :] - positions[:, None, None, :]  # (K, N, M, 3)
    z = np.einsum("kj,knmj->knm", axis, u)
    x = np.einsum("kj,knmj->knm", right, u)
    tan_h = np.tan(hfov / 2.0)[:, None, None]
    tol = IN_VIEW_TOLERANCE * (1.0 + np.abs(z))
    inside = (z > 0) & (np.abs(x) <= tan_h * z + tol)
    if view_check == "body":
        y = np.einsum("kj,knmj->knm", up, u)
        tan_v = np.tan(vfov / 2.0)[:, None, None]
        inside &= np.abs(y) <= tan_v * z + tol
    in_view = inside.all(axis=2)

    beyond_d0 = distance >= (d0 + cutoff_m) * (1.0 - 1e-12)
    ratio = np.where(distance > 0, d0 / safe_d, 0.0)
    q = np.where(in_view & beyond_d0, np.minimum(ratio, 1.0) ** 2 * cos_theta * cos_phi, 0.0)
    pixels_per_m = res_w[:, None] / (2.0 * safe_d * np.tan(hfov / 2.0)[:, None])
    return PairTerms(q, distance, cos_theta, cos_phi, in_view, beyond_d0, pixels_per_m)


def _view_corners(
    walks: WalkArrays, subject_height: float, aim_height: float, view_check: str
) -> np.ndarray:
    """Points that must project inside the image: the walk's body corners or its aim-height ends."""
    heights: tuple[float, ...]
    if view_check == "path":
        heights = (aim_height,)
    elif view_check == "body":
        heights = (0.0, subject_height)
    else:
        raise ValueError(f"unknown view_check {view_check!r}")
    pts = []
    for end in (walks.start, walks.end):
        for h in heights:
            pts.append(np.concatenate([end, np.full((walks.count, 1), h)], axis=1))
    return np.stack(pts, axis=1)


def scene_pair_terms(scene: Scene, positions, yaw_rad, pitch_rad, sensors=None) -> PairTerms:
    """`pair_terms` with the scene's walks, subject and view check; `sensors` per camera or None.

    With an installation tolerance (`scene.cameras.tolerance`) every camera's image is narrowed
    and the cut-off moved out by its margins (`vantage.core.model.margins`)."""
    from vantage.core.model.margins import narrowed_tangents, scene_margins

    walks = walk_arrays(scene)
    k = np.asarray(positions).reshape(-1, 3).shape[0]
    kwargs: dict = {}
    margins = scene_margins(scene)
    own_lens = sensors is not None and any(s is not None and s != scene.sensor for s in sensors)
    if own_lens or margins is not None:
        lens = [s or scene.sensor for s in sensors] if sensors is not None else [scene.sensor] * k
        if margins is None:
            hfov = [s.hfov_rad for s in lens]
            vfov = [s.vfov_rad for s in lens]
        else:
            body = scene.view_check == "body"
            tangents = [narrowed_tangents(s, margins, body) for s in lens]
            hfov = [2.0 * math.atan(t[0]) for t in tangents]
            vfov = [2.0 * math.atan(t[1]) for t in tangents]
            kwargs["cutoff_m"] = margins.cutoff_m
        kwargs.update(
            hfov=np.array(hfov),
            vfov=np.array(vfov),
            d0=np.stack([walk_arrays(scene, s).d0 for s in lens]).reshape(k, walks.count),
            # Pixel density stays the real lens's (the margins narrow what counts, not the
            # image): pair_terms divides by the narrowed tan(hfov / 2), so scale the width too.
            resolution_w=np.array(
                [
                    float(s.resolution_px[0]) * math.tan(h / 2.0) / math.tan(s.hfov_rad / 2.0)
                    for s, h in zip(lens, hfov, strict=True)
                ]
            ),
        )
    return pair_terms(
        positions,
        yaw_rad,
        pitch_rad,
        walks,
        scene.sensor,
        subject_height=scene.subject.height_m,
        aim_height=scene.subject.aim_height_m,
        view_check=scene.view_check,
        **kwargs,
    )


def scene_objective(q: np.ndarray, weight: np.ndarray, kind: str) -> tuple[float, float]:
    """(value, normalized) of a (K, N) score matrix under the best-camera or the paper's sum."""
    total_weight = float(weight.sum())
    if q.shape[0] == 0 or q.shape[1] == 0:
        return 0.0, 0.0
    if kind == "best":
        value = float(weight @ q.max(axis=0))
        norm = value / total_weight if total_weight > 0 else 0.0
    elif kind == "sum":
        value = float((q @ weight).sum())
        norm = value / (q.shape[0] * total_weight) if total_weight > 0 else 0.0
    else:
        raise ValueError(f"unknown objective {kind!r}")
    return value, norm


def dori_class(pixels_per_m: float) -> str:
    for name, threshold in DORI_CLASSES:
        if pixels_per_m >= threshold:
            return name
    return "none"


def deg(x: float) -> float:
    return math.degrees(x)
