"""A scene turned into the arrays and constants the numba kernels take.

Built once per optimisation; holds no state that changes while searching. The only thing callers
vary is the per-walk weight vector (the multi-camera search re-weights walks per camera); the
kernels get it as the pair factor's base, weight times gain (`vantage.core.kernels.camera_model`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from vantage.core.floorplan.line_of_sight import Sight, sight_of
from vantage.core.kernels.camera_model import ASCENT, FULL, MAP, CameraModel, SearchPlan
from vantage.core.kernels.orientation import points_kernel, surface_kernel
from vantage.core.kernels.planar import level_points_kernel, level_surface_kernel
from vantage.core.kernels.walk_layout import pack_walks
from vantage.core.model.margins import narrowed_tangents, scene_margins
from vantage.core.model.observability import walk_arrays
from vantage.core.model.scene import Scene

PITCH_LIMIT_RAD = math.radians(89.0)
ASCENT_ROUNDS = 3
PROBE_ROUNDS = 1  # a local probe next to a solved pose: one yaw-pitch-yaw round
SURFACE_PITCH_STEP_DEG = 2.0
SURFACE_EXPLORE = 1  # strongest walks each full-search surface cell also looks straight at
EXPLORE_STRONGEST = 2  # a final pose also looks straight at its strongest walks
SURFACE_ROUNDS = 1  # the map's cells: a coarser pitch search (see orientation.surface_kernel)
# The pitch grid the full search scans with exact yaw sweeps (one position, so cheap).
POLISH_PITCH_DEG = np.arange(-89.0, 45.1, 1.0)
# The coarser grid each surface cell scans (plus its neighbour's best pitch).
SURFACE_PITCH_DEG = np.arange(-85.0, 40.1, SURFACE_PITCH_STEP_DEG)


@dataclass(frozen=True)
class Problem:
    """The scene packed for the kernels (see `vantage.core.kernels.camera_model` for the
    convention): walks, their weights and position-independent gains, the blockers, the
    camera model and the pitch starts of the searches."""

    walks: np.ndarray  # packed rows, see vantage.core.kernels.walk_layout
    weight: np.ndarray
    gain: np.ndarray  # per-walk factor of the score in (0, 1], the same from every position
    sight: Sight  # what blocks the view (the position-dependent part of the pair factor)
    height: float
    aim_height: float
    subject_height: float
    tan_h: float
    tan_v: float
    body: bool
    fit_pitch: bool
    pitch_starts: np.ndarray  # radians: the typical pitch (surface cells add a neighbour's)
    polish_starts: np.ndarray  # radians: dense starts for one final position
    surface_starts: np.ndarray  # radians: the pitch grid each surface cell scans

    @property
    def count(self) -> int:
        return int(self.walks.shape[0])

    @property
    def total_weight(self) -> float:
        return float(self.weight.sum())

    @property
    def level(self) -> bool:
        """The paper's planar model (level camera, path check): `vantage.core.kernels.planar`."""
        return not self.fit_pitch and not self.body and float(self.pitch_starts[0]) == 0.0

    @property
    def camera(self) -> CameraModel:
        return CameraModel(self.height, self.aim_height, self.subject_height, self.tan_h,
                           self.tan_v, self.body)  # fmt: skip

    def base(self, weight: np.ndarray | None = None) -> np.ndarray:
        """The position-independent part of the pair factor: weight times gain."""
        w = self.weight if weight is None else np.ascontiguousarray(weight, dtype=np.float64)
        return np.ascontiguousarray(w * self.gain)

    def plan(self, mode: int, rounds: int, looks: int = 0) -> SearchPlan:
        return SearchPlan(self.fit_pitch, rounds, PITCH_LIMIT_RAD, mode, looks)

    def best_at(
        self,
        x: np.ndarray,
        y: np.ndarray,
        weight: np.ndarray | None = None,
        *,
        pitch_hint: float | None = None,
        hint_only: bool = False,
        polish: bool = True,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Best (value, yaw, pitch) of one camera at each of the positions (x[i], y[i]).

        Args:
            pitch_hint: an extra pitch start (radians), e.g. the pitch found at a nearby probe.
            hint_only: start from `pitch_hint` alone (a local probe next to a solved pose).
            polish: the full search (dense pitch starts and looks at the strongest walks);
                False uses the few typical pitch starts (a cheap local probe).
        """
        px = np.ascontiguousarray(x, dtype=np.float64).reshape(-1)
        py = np.ascontiguousarray(y, dtype=np.float64).reshape(-1)
        base = self.base(weight)
        if self.level:
            value, yaw = level_points_kernel(self.walks, base, self.sight, px, py, self.camera)
            return value, yaw, np.zeros_like(value)
        starts = self.polish_starts if polish else self.pitch_starts
        if pitch_hint is not None and self.fit_pitch:
            starts = np.array([pitch_hint]) if hint_only else np.concatenate([[pitch_hint], starts])
        plan = (
            self.plan(FULL, ASCENT_ROUNDS, EXPLORE_STRONGEST)
            if polish
            else self.plan(ASCENT, PROBE_ROUNDS)
        )
        return points_kernel(self.walks, base, self.sight, px, py, starts, self.camera, plan)

    def surface(
        self,
        xs: np.ndarray,
        ys: np.ndarray,
        mask: np.ndarray,
        weight: np.ndarray | None = None,
        *,
        full: bool = False,
        look: bool = True,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per-cell best (value, yaw, pitch).

        Mounted model: `full` runs the full search per cell (body check: certified within
        0.1 %, `vantage.core.kernels.pitch_search`; path check: a 2-degree pitch scan), tens of
        times the planar cost; the default (the fast map) warm-starts from the neighbour cell
        and the typical pitch and (`look`) looks once at the strongest walk: a map and a source
        of seeds, as the optimizer re-solves every pose it keeps with the full search.
        """
        base = self.base(weight)
        xs = np.ascontiguousarray(xs, dtype=np.float64)
        ys = np.ascontiguousarray(ys, dtype=np.float64)
        mask = np.ascontiguousarray(mask)
        if self.level:
            value, yaw = level_surface_kernel(
                self.walks, base, self.sight, xs, ys, mask, self.camera, 0.0
            )
            return value, yaw, np.zeros_like(value)
        full = full and self.fit_pitch
        if full:
            plan = self.plan(FULL, SURFACE_ROUNDS, SURFACE_EXPLORE)
        else:
            plan = self.plan(MAP if look else ASCENT, SURFACE_ROUNDS)
        starts = self.surface_starts if full else self.pitch_starts
        return surface_kernel(self.walks, base, self.sight, xs, ys, mask, starts, self.camera, plan)


def is_planar(scene: Scene) -> bool:
    """The paper's planar model: cameras at aim height with the aim-height endpoint test.

    There a level camera is optimal (any pitch only shrinks cos(phi) and the horizontal field of
    view), so pitch is held at 0 rather than searched.
    """
    return scene.view_check == "path" and scene.cameras.mount_height_m == scene.subject.aim_height_m


def build_problem(scene: Scene) -> Problem:
    """The scene's kernel arrays. An installation tolerance's margins (`vantage.core.model.margins`)
    enter as a narrower lens and a cut-off at d0 + margin: the packed d0 is moved out and the
    gain (d0 / (d0 + margin))^2 restores the score, so the kernels run unchanged."""
    walks = walk_arrays(scene)
    gain = np.ones(walks.count)
    tan_h = math.tan(scene.sensor.hfov_rad / 2.0)
    tan_v = math.tan(scene.sensor.vfov_rad / 2.0)
    margins = scene_margins(scene)
    if margins is not None:
        tan_h, tan_v = narrowed_tangents(scene.sensor, margins, scene.view_check == "body")
        moved = walks.d0 + margins.cutoff_m
        gain = (walks.d0 / moved) ** 2
        walks = replace(walks, d0=moved)
    height = scene.cameras.mount_height_m
    fit_pitch = not is_planar(scene)
    if fit_pitch:
        # Starts spread around the pitch that looks at a typical walk from a typical distance.
        typical = float(np.median(walks.d0)) * 1.5 if walks.count else 5.0
        centre = math.degrees(math.atan2(scene.subject.aim_height_m - height, typical))
        starts = np.radians(np.clip([centre, centre - 12.0], -85.0, 45.0))
        polish = np.radians(np.concatenate([starts, POLISH_PITCH_DEG]))
        grid = np.radians(np.concatenate([starts[:1], SURFACE_PITCH_DEG]))
    else:
        starts = np.zeros(1)
        polish = starts
        grid = starts
    return Problem(
        walks=pack_walks(walks),
        weight=np.ascontiguousarray(walks.weight, dtype=np.float64),
        gain=np.ascontiguousarray(gain, dtype=np.float64),
        sight=sight_of(scene),
        height=float(height),
        aim_height=float(scene.subject.aim_height_m),
        subject_height=float(scene.subject.height_m),
        tan_h=float(tan_h),
        tan_v=float(tan_v),
        body=scene.view_check == "body",
        fit_pitch=fit_pitch,
        pitch_starts=np.ascontiguousarray(starts, dtype=np.float64),
        polish_starts=np.ascontiguousarray(polish, dtype=np.float64),
        surface_starts=np.ascontiguousarray(grid, dtype=np.float64),
    )
