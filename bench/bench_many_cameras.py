"""Many cameras on the demo: the team's objective, the cameras credited with nothing, and the
time, with and without the focused weightings offered to idle and weak cameras (`IDLE_FOCUS`,
`WEAK_SHARE`).

A review set the demo to 16 cameras and found 4 credited with nothing (3 stacked on one spot),
the team at 0.573, below what 12 hand-placed cameras reached. "before" runs the same code with
`IDLE_FOCUS = ()` and `WEAK_SHARE = 0` (the residual weighting only, as before); "after" the
defaults.

Usage: python bench/bench_many_cameras.py [--counts 4 8 12 16] [--repeats 1]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # DESIGN.md section 8

from vantage.core.io.demo import demo_scene  # noqa: E402
from vantage.core.optimize import optimize, placement  # noqa: E402


def run(count: int, focus: tuple[float, ...], weak: float, repeats: int):
    """(normalized objective, cameras credited with nothing, median seconds)."""
    saved = placement.IDLE_FOCUS, placement.WEAK_SHARE
    placement.IDLE_FOCUS, placement.WEAK_SHARE = focus, weak
    try:
        times, result = [], None
        for _ in range(repeats):
            t0 = time.perf_counter()
            result = optimize(demo_scene(), cameras=count)
            times.append(time.perf_counter() - t0)
    finally:
        placement.IDLE_FOCUS, placement.WEAK_SHARE = saved
    assert result is not None
    idle = sum(1 for c in result.cameras if c.observability <= 0)
    return result.normalized, idle, statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--counts", type=int, nargs="+", default=[4, 6, 8, 10, 12, 14, 16])
    parser.add_argument("--repeats", type=int, default=1)
    args = parser.parse_args()
    optimize(demo_scene(), cameras=2)  # load the compiled kernels first
    print("cameras | before: normalized / idle / s | after: normalized / idle / s | gain")
    for count in args.counts:
        b = run(count, (), 0.0, args.repeats)
        a = run(count, placement.IDLE_FOCUS, placement.WEAK_SHARE, args.repeats)
        print(
            f"{count:7d} | {b[0]:.4f} / {b[1]} / {b[2]:.1f} | {a[0]:.4f} / {a[1]} / {a[2]:.1f} "
            f"| {100 * (a[0] / b[0] - 1):+.1f} %"
        )


if __name__ == "__main__":
    main()
