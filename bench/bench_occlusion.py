"""Occlusion benchmark (issue 16): the engine on a 40 x 30 m floor of rooms along corridors.

The floor (`bench/walled_floor.py`): about 500 wall segments, 10 columns, 200 walks. Every case
runs twice, on the walled floor and on the same floor with its walls and columns removed
("blocker-free"), and prints both medians side by side with the issue's target for the walled
one. In-process timings after a warm-up run (numba compiled and cached).

Cases: planar surfaces 128 and 256 cells; one camera (planar: with its proof; mounted); four
cameras; the app's quick result after an edit (a quick optimisation from the current cameras
and the 24-cell map the app draws first, the focal length changed).

Usage: python bench/bench_occlusion.py [--quick]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from dataclasses import replace
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
sys.path.insert(0, str(Path(__file__).resolve().parent))

from walled_floor import walled_floor  # noqa: E402

from vantage.core.floorplan.line_of_sight import sight_of  # noqa: E402
from vantage.core.kernels.problem import build_problem  # noqa: E402
from vantage.core.model.scene import Floor, Scene  # noqa: E402
from vantage.core.objective import objective_surface  # noqa: E402
from vantage.core.optimize import optimize  # noqa: E402

TARGETS = {"surface128": 0.150, "surface256": 0.600, "one": 1.0, "four": 2.0, "quick": 0.150}


def blocker_free(scene: Scene) -> Scene:
    return replace(scene, floor=Floor(outline=scene.floor.outline))


def median_time(fn, repeats: int):
    fn()  # warm-up (compiles on a fresh cache)
    times, out = [], None
    for _ in range(repeats):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times), out


def _proof(result) -> str:
    proof = result.extra.get("optimality")
    if not proof:
        return "no proof claimed"
    gap = proof["single_camera_gap"]
    if gap > 0.01:
        return f"no useful proof (gave up at {100 * gap:.0f} %)"
    return f"proven within {100 * gap:.3f} %"


def _quick(scene: Scene):
    """The app's first answer to an edit: the focal length changed, cameras refined from where
    they stood, and the coarse map."""
    before = optimize(scene, cameras=3)
    edited = replace(scene, sensor=replace(scene.sensor, focal_length_mm=3.2))
    initial = [c.pose for c in before.cameras]

    def run():
        result = optimize(edited, cameras=3, initial=initial, quick=True)
        objective_surface(edited, resolution=24, problem=build_problem(edited))
        return result

    return run


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer repeats")
    args = ap.parse_args()
    reps = 3 if args.quick else 7
    planar = walled_floor(planar=True)
    mounted = walled_floor(planar=False)
    sight = sight_of(planar)
    print(f"machine: {os.cpu_count()} cores; floor: {len(planar.floor.walls)} wall segments "
          f"({sight.walls.shape[0]} opaque blockers after joining collinear pieces and adding "
          f"the columns' edges), {len(planar.walks)} walks", file=sys.stderr)  # fmt: skip
    rows = []

    def case(name, key, make, scenes, repeats, note):
        cells = []
        notes = []
        for sc in scenes:
            t, out = median_time(make(sc), repeats)
            cells.append(t)
            notes.append(note(out))
        target = TARGETS.get(key)
        verdict = "" if target is None else (" ✓" if cells[0] <= target else " **missed**")
        row = (f"| {name} | {cells[0]:.3f} | {cells[1]:.3f} | {cells[0] / cells[1]:.1f}x | "
               f"{target if target is not None else '-'}{verdict} | walled: {notes[0]}; "
               f"free: {notes[1]} |")  # fmt: skip
        print(row, file=sys.stderr, flush=True)
        rows.append(row)

    def surface_run(sc: Scene, res: int):
        pb = build_problem(sc)
        return lambda: objective_surface(sc, resolution=res, problem=pb)

    for res in (128, 256):
        case(f"planar surface {res}²", f"surface{res}",
             lambda sc, res=res: surface_run(sc, res), (planar, blocker_free(planar)), reps,
             lambda s: f"max {s.value.max():.3f}")  # fmt: skip
    for label, sc0 in (("planar", planar), ("mounted", mounted)):
        case(f"one camera, {label}", "one", lambda sc: (lambda: optimize(sc, cameras=1)),
             (sc0, blocker_free(sc0)), max(1, reps // 2),
             lambda r: f"{r.objective_value:.3f}, {_proof(r)}")  # fmt: skip
        case(f"four cameras, {label}", "four", lambda sc: (lambda: optimize(sc, cameras=4)),
             (sc0, blocker_free(sc0)), max(1, reps // 3),
             lambda r: f"{r.objective_value:.3f}")  # fmt: skip
        case(f"app's quick result after an edit, {label}", "quick", _quick,
             (sc0, blocker_free(sc0)), reps, lambda r: f"{r.objective_value:.3f}")  # fmt: skip
    print("| case | walled (median s) | blocker-free (s) | ratio | target (s) | result |")
    print("|---|---|---|---|---|---|")
    for row in rows:
        print(row)


if __name__ == "__main__":
    main()
