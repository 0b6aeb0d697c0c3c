"""Compile the optimizer's numba kernels ahead of use, in two processes at once.

On an empty cache the kernels take minutes to compile (8 min on a slow two-core machine), and
numba compiles on one core. The set-up script therefore runs two parts side by side, each in its
own process, that reach disjoint kernels first:

- `search`: the bundled demo's whole optimisation, as a user's first run does it (objective
  surface, orientation ascent, compass search, then the team's proof), then the map and a
  compass refinement of the same scene in the paper's planar model;
- `proof`: the position branch and bound on the same scene (node bounds and values, the children
  of a box) and a compass polish of its answer, then the same in the planar model.

The planar model (cameras at aim height, the path check) has level kernels of its own: without
them a user's first planar design compiled for a minute and a half after set-up had said the
kernels were ready, and in CI both test workers compiled them at once (2026-12-25). Its map and
its proof are split between the two parts, which keeps them about as long as each other.

Both write to the same cache (`jit_cache`); a kernel the other process has finished is loaded,
one it is still compiling is compiled twice, so the parts start at opposite ends. Whatever the
order, the result is the same cache as one run of `search` alone would leave, plus the proof's
branch-and-bound paths that a short demo run may not take.

Usage: python -m vantage.app.kernel_warmup search|proof
"""

from __future__ import annotations

import sys
from pathlib import Path

__all__ = ["PARTS", "run"]

PARTS = ("search", "proof")
_PROOF_NODES = 4000  # enough to bound, split and score boxes; the proof need not finish


def _search(scene) -> None:
    from vantage.core.optimize.placement import optimize

    optimize(scene)
    _planar_search(planar_model(scene))


def _planar_search(scene) -> None:
    """The map and a compass refinement on `scene` (the planar model: its level kernels)."""
    from vantage.core.kernels.problem import build_problem
    from vantage.core.objective import objective_surface
    from vantage.core.optimize.placement import refine

    problem = build_problem(scene)
    surface = objective_surface(scene, resolution=16, problem=problem)
    x, y = (float(v) for v in scene.outline()[0])
    refine(scene, problem, (x + surface.cell_m, y + surface.cell_m), problem.weight, step=0.5)


def _proof(scene) -> None:
    _position_proof(scene)
    _position_proof(planar_model(scene))


def _position_proof(scene) -> None:
    from vantage.core.floorplan.mounting import mount_region
    from vantage.core.kernels.orientation import CERTIFY_TOL
    from vantage.core.kernels.problem import PITCH_LIMIT_RAD, build_problem
    from vantage.core.optimize.certify import certify_single_camera
    from vantage.core.optimize.placement import refine

    problem = build_problem(scene)
    region = mount_region(scene)
    cert = certify_single_camera(
        problem, region, problem.weight, (0.0, 0.0, 0.0, 0.0, 0.0),
        tol=CERTIFY_TOL, pitch_lim=PITCH_LIMIT_RAD, max_nodes=_PROOF_NODES,
    )  # fmt: skip
    refine(scene, problem, (cert.x, cert.y), problem.weight, step=0.05, region=region)


def planar_model(scene):
    """`scene` in the paper's planar model: level cameras at the aim height, the path check."""
    from dataclasses import replace

    height = scene.subject.aim_height_m
    return replace(scene, view_check="path", cameras=replace(scene.cameras, mount_height_m=height))


def run(part: str, scene_path: Path | None = None) -> None:
    """Run one part on `scene_path` (the bundled demo by default)."""
    from vantage.core.io.demo import demo_scene_path
    from vantage.core.io.scene_file import load_scene

    if part not in PARTS:
        raise ValueError(f"unknown warm-up part {part!r}: choose one of {', '.join(PARTS)}")
    scene = load_scene(scene_path or demo_scene_path())
    (_search if part == "search" else _proof)(scene)


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 1 or args[0] not in PARTS:
        print(f"usage: python -m vantage.app.kernel_warmup {'|'.join(PARTS)}", file=sys.stderr)
        return 2
    run(args[0])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
