"""The objective surface (the paper's Fig. 4/5/10 heatmap).

Each floor cell holds the best single-camera objective with the camera's orientation optimised
there. With cameras already placed (`fixed`), a walk they see well counts for less: its weight is
scaled by (1 - q_best), the share of it still to be gained, so the map shows where one more camera
helps most.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from vantage.core.floorplan.mounting import bounding_box, mount_region
from vantage.core.kernels.problem import Problem, build_problem
from vantage.core.model.scene import CameraPose, Scene
from vantage.core.objective.scores import pose_scores


@dataclass(frozen=True)
class Surface:
    xs: np.ndarray  # (nx,) cell centres, metres
    ys: np.ndarray  # (ny,)
    value: np.ndarray  # (ny, nx) objective of one camera there (sum of w q), 0 where masked
    normalized: np.ndarray  # (ny, nx) value / total walk weight, 0..1
    yaw_deg: np.ndarray  # (ny, nx) best yaw at the cell
    pitch_deg: np.ndarray  # (ny, nx) best pitch at the cell
    mask: np.ndarray  # (ny, nx) True where a camera may stand
    cell_m: float

    def best_cell(self) -> tuple[int, int]:
        """(iy, ix) of the highest unmasked cell."""
        flat = np.where(self.mask, self.value, -np.inf)
        iy, ix = np.unravel_index(int(np.argmax(flat)), flat.shape)
        return int(iy), int(ix)


def surface_grid(scene: Scene, resolution: int) -> tuple[np.ndarray, np.ndarray, float]:
    """Cell centres covering the floor's bounding box with `resolution` cells on its long side."""
    x0, y0, x1, y1 = bounding_box(scene)
    cell = max(x1 - x0, y1 - y0) / max(1, int(resolution))
    nx = max(1, int(np.ceil((x1 - x0) / cell - 1e-9)))
    ny = max(1, int(np.ceil((y1 - y0) / cell - 1e-9)))
    xs = x0 + (np.arange(nx) + 0.5) * cell
    ys = y0 + (np.arange(ny) + 0.5) * cell
    return xs, ys, cell


def residual_weight(scene: Scene, problem: Problem, fixed: Sequence[CameraPose]) -> np.ndarray:
    """Walk weights scaled by what the `fixed` cameras leave to gain: w_j (1 - max_i q_ij)."""
    if not fixed:
        return problem.weight
    q = pose_scores(scene, fixed, problem.sight)
    return problem.weight * (1.0 - q.max(axis=0))


def objective_surface(
    scene: Scene,
    *,
    resolution: int = 96,
    fixed: Sequence[CameraPose] = (),
    problem: Problem | None = None,
    weight: np.ndarray | None = None,
    full: bool = False,
    look: bool = True,
) -> Surface:
    """Best single-camera objective and orientation on a `resolution`-cell grid (long side).

    Planar model: every cell exact. Mounted model: `full=True` for the thorough pitch search
    (see `Problem.surface`), else the fast map; `look=False` drops the fast map's look at each
    cell's strongest walk (for seeds, where it changes nothing downstream).
    """
    problem = problem or build_problem(scene)
    xs, ys, cell = surface_grid(scene, resolution)
    gx, gy = np.meshgrid(xs, ys)
    region = mount_region(scene)
    cells = np.stack([gx.ravel(), gy.ravel()], axis=1)
    if region.lines is None:
        mask = region.contains(cells).reshape(gx.shape)
    else:
        # Wall mounting: the cells a wall or the outline passes through (values at cell centres).
        near = region.near_mount(cells, 0.75 * cell)
        mask = (near & region.contains(region.project(cells))).reshape(gx.shape)
    w = residual_weight(scene, problem, fixed) if weight is None else weight
    value, yaw, pitch = problem.surface(xs, ys, mask, w, full=full, look=look)
    total = problem.total_weight
    normalized = value / total if total > 0 else np.zeros_like(value)
    return Surface(
        xs=xs,
        ys=ys,
        value=value,
        normalized=normalized,
        yaw_deg=np.degrees(yaw),
        pitch_deg=np.degrees(pitch),
        mask=mask,
        cell_m=cell,
    )
