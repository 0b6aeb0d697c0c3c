"""Compile the optimizer's numba kernels ahead of use, in two processes at once.

On an empty cache the kernels take minutes to compile (8 min on a slow two-core machine), and
numba compiles on one core. The set-up script therefore runs two parts side by side, each in its
own process, that reach disjoint kernels first:

- `search`: the bundled demo's whole optimisation, as a user's first run does it (objective
  surface, orientation ascent, compass search, then the team's proof);
- `proof`: the position branch and bound on the same scene (node bounds and values, the children
  of a box) and a compass polish of its answer.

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


def _proof(scene) -> None:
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
