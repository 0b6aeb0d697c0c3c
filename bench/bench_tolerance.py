"""Installation tolerance: what nominal and tolerant plans score once installed, and the cost.

For each scene and tolerance, two plans: the nominal optimum and the optimum with the tolerance's
margins (`vantage optimize --tolerance-m S --tolerance-deg A`). Both are installed `TRIALS` times
with random errors within the tolerance (`vantage.core.objective.simulated_installs`) and scored
with the nominal model. Printed: optimize time (median, in-process, warm), the planned objective,
and the installed mean / 5th percentile / worst (normalized), plus the tolerant plan's installed
mean over the nominal plan's.

    python bench/bench_tolerance.py [--quick]
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_engine import random_scene  # noqa: E402

from vantage.core.io import load_scene  # noqa: E402
from vantage.core.io.demo import demo_scene_path  # noqa: E402
from vantage.core.model.scene import InstallTolerance, Scene  # noqa: E402
from vantage.core.objective.simulated_installs import installation_check  # noqa: E402
from vantage.core.optimize.placement import optimize  # noqa: E402

TRIALS = 1000


def _with(scene: Scene, tol: InstallTolerance) -> Scene:
    return dataclasses.replace(scene, cameras=dataclasses.replace(scene.cameras, tolerance=tol))


def _timed(fn, repeats: int):
    fn()  # warm-up: compile, caches
    times, out = [], None
    for _ in range(repeats):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times), out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer repeats")
    args = ap.parse_args()
    reps = 1 if args.quick else 3
    cases = [
        ("demo (3 cameras, 36 walks, mounted)", load_scene(demo_scene_path()), None),
        ("200 walks, 120 x 110 m, mounted, 4 cameras", random_scene(200, planar=False), 4),
    ]
    tolerances = [
        InstallTolerance(0.05, 1.0),
        InstallTolerance(0.1, 2.0),
        InstallTolerance(0.2, 3.0),
    ]
    print(f"installed: {TRIALS} trials, position uniform in the ball, yaw and pitch uniform")
    print("| scene | tolerance | plan | optimize (s) | planned | installed mean | p05 | worst |")
    print("|---|---|---|---|---|---|---|---|")
    for name, scene, cameras in cases:
        t_nom, nominal = _timed(lambda s=scene, c=cameras: optimize(s, cameras=c, seed=0), reps)
        for tol in tolerances:
            t_tol, tolerant = _timed(
                lambda s=scene, c=cameras, t=tol: optimize(_with(s, t), cameras=c, seed=0), reps
            )
            t_check = time.perf_counter()
            checks = {
                "nominal": installation_check(scene, nominal.poses, tol, trials=TRIALS),
                "tolerant": installation_check(scene, tolerant.poses, tol, trials=TRIALS),
            }
            t_check = (time.perf_counter() - t_check) / 2
            label = f"{tol.position_m:g} m / {tol.angle_deg:g} deg"
            for plan, secs in (("nominal", t_nom), ("tolerant", t_tol)):
                c = checks[plan]
                print(
                    f"| {name} | {label} | {plan} | {secs:.3f} | {c.planned:.4f} | "
                    f"{c.mean:.4f} | {c.p05:.4f} | {c.worst:.4f} |"
                )
            gain = checks["tolerant"].mean / max(checks["nominal"].mean, 1e-12) - 1
            print(
                f"|  |  | tolerant vs nominal, installed mean | | | **{100 * gain:+.1f} %** | | "
                f"(check: {t_check:.3f} s per {TRIALS} trials) |"
            )


if __name__ == "__main__":
    main()
