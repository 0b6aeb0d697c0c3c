"""Scene builders and small geometric helpers shared by the model/kernel/optimizer tests.

Imported as a plain module (`import scenes`): pytest's default import mode puts `tests/` on
`sys.path`. The brute-force searches here are independent of the kernels under test; their
winning poses are re-scored with the numpy reference model (`vantage.core.model.observability`).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from vantage.core.model.observability import scene_pair_terms, walk_arrays
from vantage.core.model.scene import CameraPose, CameraRules, Floor, Obstacle, Scene, Sensor, Walk

AIM = 1.0  # default aim height (DESIGN.md section 3)
SUBJECT = 1.8
MOUNT = 2.7


def sensor(f: float = 4.0, w: float = 6.0, ra: float = 16 / 9, res=(1920, 1080)) -> Sensor:
    return Sensor(focal_length_mm=f, sensor_diagonal_mm=w, aspect_ratio=ra, resolution_px=res)


def d0_of(s: Sensor, length: float) -> float:
    """The paper's eq. (3), written out: r_a l f / w."""
    return s.aspect_ratio * length * s.focal_length_mm / s.sensor_diagonal_mm


def walk(i, start, end, weight: float = 1.0) -> Walk:
    return Walk(
        id=f"p{i}",
        start=(float(start[0]), float(start[1])),
        end=(float(end[0]), float(end[1])),
        weight=float(weight),
    )


def box(x0: float, y0: float, x1: float, y1: float) -> tuple[tuple[float, float], ...]:
    return ((x0, y0), (x1, y0), (x1, y1), (x0, y1))


def planar_scene(walks, s: Sensor | None = None, outline=None, obstacles=(), count: int = 1):
    """The paper's planar model: cameras at aim height, endpoints-in-hfov view check."""
    return Scene(
        sensor=s or sensor(),
        walks=tuple(walks),
        floor=Floor(outline=outline, obstacles=tuple(obstacles)),
        cameras=CameraRules(count=count, mount_height_m=AIM),
        view_check="path",
    )


def mounted_scene(
    walks,
    s: Sensor | None = None,
    outline=None,
    obstacles=(),
    height: float = MOUNT,
    view_check: str = "body",
    count: int = 1,
    fixed=(),
):
    return Scene(
        sensor=s or sensor(),
        walks=tuple(walks),
        floor=Floor(outline=outline, obstacles=tuple(obstacles)),
        cameras=CameraRules(count=count, mount_height_m=height, fixed=tuple(fixed)),
        view_check=view_check,
    )


def obstacle(poly, height: float = 1.2) -> Obstacle:
    return Obstacle(polygon=tuple(tuple(map(float, p)) for p in poly), height_m=height)


def rotated_walk(i, centre, length: float, angle: float, weight: float = 1.0) -> Walk:
    """A walk of `length` through `centre` heading at `angle` (radians from +x)."""
    dx, dy = 0.5 * length * math.cos(angle), 0.5 * length * math.sin(angle)
    cx, cy = centre
    return walk(i, (cx - dx, cy - dy), (cx + dx, cy + dy), weight)


def unit_normal(w: Walk) -> tuple[float, float]:
    """Left normal of the walk's direction (either sign is fine: cos theta takes |.|)."""
    dx, dy = w.end[0] - w.start[0], w.end[1] - w.start[1]
    n = math.hypot(dx, dy)
    return (-dy / n, dx / n)


def planar_optimum(w: Walk, s: Sensor, side: int = 1) -> CameraPose:
    """The paper's single-walk optimum: on the perpendicular through the centre at d0, facing it."""
    nx, ny = unit_normal(w)
    d0 = d0_of(s, w.length)
    cx, cy = w.centre
    x, y = cx + side * d0 * nx, cy + side * d0 * ny
    yaw = math.degrees(math.atan2(cy - y, cx - x))
    return CameraPose(f"opt{side}", (x, y, AIM), yaw, 0.0)


def random_walks(rng: np.random.Generator, n: int, room: float = 12.0, lo=1.0, hi=3.0):
    """`n` walks of length lo..hi with both ends inside a [1, room-1]^2 square."""
    walks = []
    while len(walks) < n:
        length = rng.uniform(lo, hi)
        angle = rng.uniform(-math.pi, math.pi)
        c = rng.uniform(1.0 + length / 2, room - 1.0 - length / 2, size=2)
        walks.append(rotated_walk(len(walks) + 1, c, length, angle, rng.uniform(0.5, 2.0)))
    return walks


def random_positions(rng, scene, count):
    """Positions in a 12 m room, half uniform, half near a walk's d0 circle (where optima are)."""
    wa = walk_arrays(scene)
    pts = list(rng.uniform(0.2, 11.8, size=(count // 2, 2)))
    while len(pts) < count:
        j = int(rng.integers(wa.count))
        r = wa.d0[j] * rng.uniform(1.0, 1.6)
        a = rng.uniform(-math.pi, math.pi)
        p = wa.centre[j] + r * np.array([math.cos(a), math.sin(a)])
        if np.all((p > 0.0) & (p < 12.0)):
            pts.append(p)
    pts = np.array(pts)
    return pts[:, 0], pts[:, 1]


def in_polygon_strict(x: float, y: float, poly, tol: float = 1e-9) -> bool:
    """Strictly inside a convex counter-clockwise or clockwise polygon (boundary excluded)."""
    pts = list(poly)
    signs = []
    for (ax, ay), (bx, by) in zip(pts, pts[1:] + pts[:1], strict=True):
        cross = (bx - ax) * (y - ay) - (by - ay) * (x - ax)
        signs.append(cross / math.hypot(bx - ax, by - ay))
    return all(s > tol for s in signs) or all(s < -tol for s in signs)


def in_polygon_closed(x: float, y: float, poly, tol: float = 1e-9) -> bool:
    """Inside or on the boundary of a convex polygon."""
    pts = list(poly)
    signs = []
    for (ax, ay), (bx, by) in zip(pts, pts[1:] + pts[:1], strict=True):
        cross = (bx - ax) * (y - ay) - (by - ay) * (x - ax)
        signs.append(cross / math.hypot(bx - ax, by - ay))
    return all(s >= -tol for s in signs) or all(s <= tol for s in signs)


# --- brute force ---------------------------------------------------------------------------


def reference_value(scene, x, y, yaw, pitch, weight=None):
    """Single-camera objective sum_j w_j q_j of the reference model at each pose."""
    x, y, yaw, pitch = (np.atleast_1d(np.asarray(a, dtype=float)) for a in (x, y, yaw, pitch))
    pos = np.stack([x, y, np.full_like(x, scene.cameras.mount_height_m)], axis=1)
    q = scene_pair_terms(scene, pos, yaw, pitch).q
    w = walk_arrays(scene).weight if weight is None else weight
    return q @ w


class GridSearch:
    """Brute-force best orientation on a yaw x pitch grid for a scene (lean numpy, per position).

    Corners, axes and scores follow DESIGN.md section 3; the winning grid pose is then re-scored
    with the reference model, so the returned value is the reference's own number.
    """

    def __init__(self, scene, yaw_step_deg, pitch_deg):
        self.scene = scene
        self.s = scene.sensor
        wa = walk_arrays(scene)
        self.wa = wa
        yaw = np.radians(np.arange(-180.0, 180.0, yaw_step_deg))
        pitch = np.radians(np.asarray(pitch_deg, dtype=float))
        Y, P = np.meshgrid(yaw, pitch)
        self.yaw, self.pitch = Y.ravel(), P.ravel()
        cy, sy, cp, sp = np.cos(self.yaw), np.sin(self.yaw), np.cos(self.pitch), np.sin(self.pitch)
        self.axis = np.stack([cp * cy, cp * sy, sp], axis=1)
        self.right = np.stack([sy, -cy, np.zeros_like(sy)], axis=1)
        self.up = np.ascontiguousarray(np.cross(self.right, self.axis))
        self.axis = np.ascontiguousarray(self.axis)
        self.right = np.ascontiguousarray(self.right)
        self.h = scene.cameras.mount_height_m
        aim, subj = scene.subject.aim_height_m, scene.subject.height_m
        heights = (aim,) if scene.view_check == "path" else (0.0, subj)
        self.body = scene.view_check == "body"
        corners = [
            np.concatenate([end, np.full((wa.count, 1), z)], axis=1)
            for end in (wa.start, wa.end)
            for z in heights
        ]
        self.corners = np.stack(corners, axis=1)  # (N, M, 3)
        self.centre = np.concatenate([wa.centre, np.full((wa.count, 1), aim)], axis=1)
        self.tan_h = math.tan(self.s.hfov_rad / 2)
        self.tan_v = math.tan(self.s.vfov_rad / 2)

    def best(self, x, y, weight=None):
        w = self.wa.weight if weight is None else weight
        c = np.array([x, y, self.h])
        v = self.centre - c
        d = np.linalg.norm(v, axis=1)
        cos_t = np.abs((self.wa.normal * v[:, :2]).sum(axis=1)) / d
        amp = w * (self.wa.d0 / d) ** 2 * cos_t * (d >= self.wa.d0)
        if not np.any(amp > 0):
            return 0.0, 0.0, 0.0
        score = _grid_scores(
            self.axis,
            self.right,
            self.up,
            np.ascontiguousarray(self.corners - c),
            np.ascontiguousarray(v / d[:, None]),
            amp,
            self.tan_h,
            self.tan_v,
            self.body,
        )
        g = int(np.argmax(score))
        value = float(reference_value(self.scene, x, y, self.yaw[g], self.pitch[g], w)[0])
        return value, float(self.yaw[g]), float(self.pitch[g])


@nb.njit(cache=True, parallel=True)
def _grid_scores(axis, right, up, u, vhat, amp, tan_h, tan_v, body):
    """sum_j amp_j cos(phi_j) over the walks whose corners u[j] all project inside, per pose."""
    g_count = axis.shape[0]
    n, m = u.shape[0], u.shape[1]
    out = np.zeros(g_count)
    for g in nb.prange(g_count):
        total = 0.0
        for j in range(n):
            if amp[j] <= 0.0:
                continue
            ok = True
            for k in range(m):
                z = axis[g, 0] * u[j, k, 0] + axis[g, 1] * u[j, k, 1] + axis[g, 2] * u[j, k, 2]
                x = right[g, 0] * u[j, k, 0] + right[g, 1] * u[j, k, 1]
                tol = 1e-9 * (1.0 + abs(z))
                if z <= 0.0 or abs(x) > tan_h * z + tol:
                    ok = False
                    break
                if body:
                    y = up[g, 0] * u[j, k, 0] + up[g, 1] * u[j, k, 1] + up[g, 2] * u[j, k, 2]
                    if abs(y) > tan_v * z + tol:
                        ok = False
                        break
            if ok:
                total += amp[j] * (
                    axis[g, 0] * vhat[j, 0] + axis[g, 1] * vhat[j, 1] + axis[g, 2] * vhat[j, 2]
                )
        out[g] = total
    return out


def exhaustive_single(scene, step=0.25, yaw_step_deg=1.0, pitch_step_deg=2.0):
    """Best single camera over a position grid (`step` m over the outline's box) x yaw x pitch.

    Branch and bound over positions: sum_j w_j (d0/d)^2 cos(theta) bounds any orientation's
    score (cos phi <= 1), so positions are visited best bound first and the search stops when no
    bound beats the best score found. Positions follow the mount rule (inside the convex outline,
    not strictly inside an obstacle). Returns (value, x, y, yaw, pitch) with the reference value.
    """
    planar = (
        scene.view_check == "path" and scene.cameras.mount_height_m == scene.subject.aim_height_m
    )
    pitches = [0.0] if planar else np.arange(-88.0, 89.0, pitch_step_deg)
    grid = GridSearch(scene, yaw_step_deg, pitches)
    outline = scene.outline()
    xs = np.arange(min(p[0] for p in outline), max(p[0] for p in outline) + 1e-9, step)
    ys = np.arange(min(p[1] for p in outline), max(p[1] for p in outline) + 1e-9, step)
    pts = [
        (float(x), float(y))
        for x in xs
        for y in ys
        if in_polygon_closed(x, y, outline)
        and not any(in_polygon_strict(x, y, o.polygon) for o in scene.floor.obstacles)
    ]
    wa = grid.wa
    bounds = []
    for x, y in pts:
        v = grid.centre - np.array([x, y, grid.h])
        d = np.linalg.norm(v, axis=1)
        cos_t = np.abs((wa.normal * v[:, :2]).sum(axis=1)) / d
        bounds.append(float((wa.weight * (wa.d0 / d) ** 2 * cos_t * (d >= wa.d0)).sum()))
    order = np.argsort(-np.array(bounds), kind="stable")
    best = (0.0, 0.0, 0.0, 0.0, 0.0)
    for k in order:
        if bounds[k] <= best[0]:
            break
        x, y = pts[k]
        value, yaw, pitch = grid.best(x, y)
        if value > best[0]:
            best = (value, x, y, yaw, pitch)
    return best
