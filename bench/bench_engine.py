"""Engine benchmark (issue 2): objective surface, single- and multi-camera placement.

Prints, for each case, our median time, the baseline's time and the ratio, with objective values
side by side, as a markdown table (copied into docs/benchmarks.md). In-process timings are taken
after a warm-up call (numba compiled and cached). Scene: 200 (or 1000) random straight walks of
1-6 m on a 120 x 110 m domain, weights 1, the demo's 4 mm / 6 mm / 16:9 sensor.

Baselines:
- surface: `vantage.core.kernels.reference_sweep` — a numba kernel that sorts every in-view interval
  end point per
  cell (the "exact sweep"), i.e. the straightforward fast implementation;
- one camera: the paper's method as a typical user writes it — 25 x 25 positions x 36 yaws sampled
  in Python loops, then SLSQP from the best sample;
- four cameras: scipy's differential_evolution, default settings, same variables (x, y, yaw[,
  pitch] per camera), objective from the numpy reference model.

Usage: python bench/bench_engine.py [--quick] [--skip-slow]
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402
from scipy.optimize import differential_evolution, minimize  # noqa: E402

from vantage.core.kernels import reference_sweep as sweep  # noqa: E402
from vantage.core.kernels.problem import (  # noqa: E402
    build_problem,
)
from vantage.core.model.observability import pair_terms, walk_arrays  # noqa: E402
from vantage.core.model.scene import CameraRules, Floor, Scene, Sensor, Walk  # noqa: E402
from vantage.core.objective.surface import objective_surface, surface_grid  # noqa: E402
from vantage.core.optimize.placement import best_single_camera, optimize  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
DENSE_FLOORS = 8
SPARSE_FLOORS = 6


def random_scene(n: int, *, planar: bool, seed: int = 0) -> Scene:
    rng = np.random.default_rng(seed)
    walks = []
    for i in range(n):
        c = rng.uniform([5, 5], [115, 105])
        a = rng.uniform(0, math.pi)
        half = rng.uniform(1.0, 6.0) / 2
        d = np.array([math.cos(a), math.sin(a)]) * half
        walks.append(Walk(f"w{i}", tuple(c - d), tuple(c + d), 1.0))
    return Scene(
        sensor=Sensor(4.0, 6.0, 16 / 9, (1920, 1080)),
        walks=tuple(walks),
        name=f"random-{n}",
        floor=Floor(outline=((0, 0), (120, 0), (120, 110), (0, 110))),
        cameras=CameraRules(count=1, mount_height_m=1.0 if planar else 2.7),
        view_check="path" if planar else "body",
    )


def dense_scene(seed: int) -> Scene:
    """A busy mounted floor: 80 random walks of 1-6 m, weights 0.5-2, in a 40 x 40 m room."""
    rng = np.random.default_rng(seed)
    walks = []
    for i in range(80):
        length = rng.uniform(1.0, 6.0)
        a = rng.uniform(-math.pi, math.pi)
        c = rng.uniform(1.0 + length / 2, 39.0 - length / 2, size=2)
        d = np.array([math.cos(a), math.sin(a)]) * length / 2
        walks.append(Walk(f"w{i}", tuple(c - d), tuple(c + d), float(rng.uniform(0.5, 2.0))))
    return Scene(
        sensor=Sensor(4.0, 6.0, 16 / 9, (1920, 1080)),
        walks=tuple(walks),
        name=f"dense-{seed}",
        floor=Floor(outline=((0, 0), (40, 0), (40, 40), (0, 40))),
        cameras=CameraRules(count=1, mount_height_m=2.7),
        view_check="body",
    )


class _Rows(list):
    """Rows printed to stderr as they come (a long run shows progress), kept for the table."""

    def append(self, row) -> None:
        super().append(row)
        print(_row(*row), file=sys.stderr, flush=True)


# Issue 2's planar targets (s); the mounted model's are 3x these (docs/decisions.md).
PLANAR_TARGETS = {"surface128": 0.020, "surface256": 0.080, "one200": 0.050, "one1000": 0.250,
                  "four": 0.500}  # fmt: skip
MOUNTED_FACTOR = 3.0


def _versus_planar(key: str, ours: float, planar: dict[str, float]) -> str:
    """A mounted row's ratios: to our planar time, and to its target (3x the planar target)."""
    target = MOUNTED_FACTOR * PLANAR_TARGETS[key]
    verdict = "met" if ours <= target else "missed"
    return (
        f"; {ours / planar[key]:.1f}x our planar time; target {target:.3f} s "
        f"(3x the planar target): {verdict}"
    )


CHEAP_S = 0.1  # a case faster than this is repeated at least CHEAP_REPEATS times
CHEAP_REPEATS = 15


def median_time(fn, repeats: int) -> tuple[float, object]:
    """Median wall time after a warm-up call. Cases under `CHEAP_S` get at least
    `CHEAP_REPEATS` runs: on this VM a 20 ms kernel varies by tens of per cent between runs,
    and a median of three says more about the noise than about the code."""
    t = time.perf_counter()
    fn()  # warm-up (compilation, caches)
    if time.perf_counter() - t < CHEAP_S:
        repeats = max(repeats, CHEAP_REPEATS)
    times = []
    out = None
    for _ in range(repeats):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times), out


def reference_surface(scene: Scene, resolution: int):
    """The sort-based sweep kernel on the same grid (the exact per-cell yaw optimum, planar)."""
    pb = build_problem(scene)
    xs, ys, _ = surface_grid(scene, resolution)
    return sweep.yaw_surface_kernel(pb.walks, pb.base(), pb.sight, xs, ys, 0.0, pb.camera)


def paper_baseline(scene: Scene) -> tuple[float, float]:
    """25 x 25 x 36 sampled poses in Python loops, then SLSQP; returns (value, seconds)."""
    t0 = time.perf_counter()
    walks = [(w.start, w.end, w.weight) for w in scene.walks]
    s = scene.sensor
    half = s.hfov_rad / 2
    k = s.aspect_ratio * s.focal_length_mm / s.sensor_diagonal_mm

    def objective(x, y, yaw):
        total = 0.0
        for (sx, sy), (ex, ey), w in walks:
            cx, cy = (sx + ex) / 2, (sy + ey) / 2
            length = math.hypot(ex - sx, ey - sy)
            d0 = k * length
            vx, vy = cx - x, cy - y
            d = math.hypot(vx, vy)
            if d < d0 or d == 0:
                continue
            inside = True
            for px, py in ((sx, sy), (ex, ey)):
                ang = math.atan2(py - y, px - x) - yaw
                ang = (ang + math.pi) % (2 * math.pi) - math.pi
                if abs(ang) > half:
                    inside = False
            if not inside:
                continue
            nx, ny = -(ey - sy) / length, (ex - sx) / length
            cos_t = abs(nx * vx + ny * vy) / d
            cos_p = (math.cos(yaw) * vx + math.sin(yaw) * vy) / d
            total += w * (d0 / d) ** 2 * cos_t * cos_p
        return total

    best = (-1.0, 0.0, 0.0, 0.0)
    for x in np.linspace(0, 120, 25):
        for y in np.linspace(0, 110, 25):
            for yaw in np.linspace(-math.pi, math.pi, 36, endpoint=False):
                v = objective(x, y, yaw)
                if v > best[0]:
                    best = (v, x, y, yaw)
    res = minimize(
        lambda p: -objective(*p),
        best[1:],
        method="SLSQP",
        bounds=[(0, 120), (0, 110), (-math.pi, math.pi)],
    )
    value = max(best[0], -float(res.fun))
    return value, time.perf_counter() - t0


def de_baseline(scene: Scene, cameras: int, seed: int = 0) -> tuple[float, float]:
    """scipy differential_evolution, default settings, on (x, y, yaw[, pitch]) per camera."""
    walks = walk_arrays(scene)
    planar = scene.view_check == "path" and scene.cameras.mount_height_m == 1.0
    per = 3 if planar else 4
    h = scene.cameras.mount_height_m
    bounds = []
    for _ in range(cameras):
        bounds += [(0, 120), (0, 110), (-math.pi, math.pi)]
        if not planar:
            bounds.append((-math.pi / 2, math.pi / 4))

    def negative(p):
        p = np.asarray(p).reshape(cameras, per)
        pos = np.column_stack([p[:, 0], p[:, 1], np.full(cameras, h)])
        pitch = p[:, 3] if not planar else np.zeros(cameras)
        t = pair_terms(
            pos,
            p[:, 2],
            pitch,
            walks,
            scene.sensor,
            subject_height=scene.subject.height_m,
            aim_height=scene.subject.aim_height_m,
            view_check=scene.view_check,
        )
        return -float(walks.weight @ t.q.max(axis=0))

    t0 = time.perf_counter()
    res = differential_evolution(negative, bounds, seed=seed)
    return -float(res.fun), time.perf_counter() - t0


def _mounted_accuracy(scene: Scene, pb, surf, samples: int = 300) -> str:
    """Cells' values against the per-point full search (1-degree pitch scan + exact yaw)."""
    rng = np.random.default_rng(1)
    iy, ix = np.nonzero(surf.mask)  # cells a camera may stand on (the others hold 0)
    pick = rng.choice(len(iy), size=min(samples, len(iy)), replace=False)
    iy, ix = iy[pick], ix[pick]
    full, _, _ = pb.best_at(surf.xs[ix], surf.ys[iy])
    got = surf.value[iy, ix]
    seen = full > 0
    short = (full[seen] - got[seen]) / full[seen]
    p95, p99 = (100 * np.percentile(short, q) for q in (95, 99))
    return (
        f"{100 * np.mean(short <= 1e-3):.1f}% of {int(seen.sum())} sampled cells within "
        f"0.1% of the per-point full search (median {100 * np.median(short):.3f}%, 95th "
        f"percentile {p95:.2f}%, 99th {p99:.2f}%)"
    )


def process_time(repeats: int) -> float:
    """Whole `vantage optimize` on the demo scene, as a user runs it (caches warm)."""
    cmd = [
        sys.executable,
        "-m",
        "vantage.app.cli",
        "optimize",
        str(REPO / "assets/demo_scene.json"),
        "-o",
        os.devnull,
    ]
    subprocess.run(cmd, check=True, capture_output=True)
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True)
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer repeats")
    ap.add_argument("--skip-slow", action="store_true", help="skip the Python and DE baselines")
    args = ap.parse_args()
    reps = 3 if args.quick else 7
    rows = _Rows()
    planar_times: dict[str, float] = {}

    for planar in (True, False):
        model = "planar" if planar else "mounted"
        scene = random_scene(200, planar=planar)
        pb = build_problem(scene)
        for res in (128, 256):
            # The full mounted search costs tens of times more: one size, one repeat.
            modes = (False,) if planar else ((False, True) if res == 128 else (False,))
            for full in modes:
                ours, surf = median_time(
                    lambda res=res, full=full, scene=scene, pb=pb: objective_surface(
                        scene, resolution=res, problem=pb, full=full
                    ),
                    1 if full else reps,
                )
                if planar:
                    # The sort-based sweep is exact per cell in the planar model.
                    base, ref = median_time(
                        lambda res=res, scene=scene: reference_surface(scene, res), 1
                    )
                    inside = surf.mask  # the sweep ran on every cell; compare the floor's
                    gap = (ref - surf.value)[inside] / np.maximum(ref[inside], 1e-12)
                    worst = float(np.max(gap))
                    note = (
                        f"max {surf.value.max():.3f} vs {ref.max():.3f}; worst cell "
                        f"{100 * worst:+.5f}% vs the exact sweep"
                    )
                else:
                    base = math.nan
                    note = _mounted_accuracy(scene, pb, surf)
                    if not full:
                        note += _versus_planar(f"surface{res}", ours, planar_times)
                if planar:
                    planar_times[f"surface{res}"] = ours
                label = "" if planar else (", full pitch search" if full else ", fast map")
                rows.append((f"surface {res}x{res}, 200 walks, {model}{label}", ours, base, note))

        for n in (200, 1000):
            sc = random_scene(n, planar=planar)
            ours, placed = median_time(lambda sc=sc: optimize(sc, cameras=1), reps)
            note = f"objective {placed.objective_value:.3f}, {_proof(placed)}"
            base = math.nan
            if n == 200 and planar and not args.skip_slow:
                value, base = paper_baseline(sc)
                note += f" vs paper-method {value:.3f}"
            if planar:
                planar_times[f"one{n}"] = ours
            else:
                note += _versus_planar(f"one{n}", ours, planar_times)
            rows.append((f"one camera, {n} walks, {model}", ours, base, note))

        ours, placed = median_time(lambda scene=scene: optimize(scene, cameras=4), reps)
        note = f"objective {placed.objective_value:.3f}"
        base = math.nan
        if not args.skip_slow:
            value, base = de_baseline(scene, 4)
            note += f" vs DE {value:.3f} ({100 * (placed.objective_value / value - 1):+.1f}%)"
        if planar:
            planar_times["four"] = ours
        else:
            note += _versus_planar("four", ours, planar_times)
        rows.append((f"four cameras, 200 walks, {model}, best", ours, base, note))

    # Sparse planar floors: the certified single-camera search against the map-and-refine
    # search it replaced (whose 64-cell seed map misses narrow optima far apart).
    gains, new_t, old_t, proofs = [], [], [], []
    for seed in range(SPARSE_FLOORS):
        sc = random_scene(60, planar=True, seed=seed)
        pb = build_problem(sc)
        t_new, (cand, _) = median_time(
            lambda sc=sc, pb=pb: best_single_camera(sc, pb, pb.weight, certify=True), reps
        )
        t_old, (old, _) = median_time(
            lambda sc=sc, pb=pb: best_single_camera(sc, pb, pb.weight), reps
        )
        gains.append(100 * (cand.value / old.value - 1))
        new_t.append(t_new)
        old_t.append(t_old)
        proofs.append(cand.gap)
    note = (
        f"certified vs map-and-refine on {SPARSE_FLOORS} floors: objective "
        f"{' / '.join(f'{g:+.1f}' for g in gains)} %; proven within "
        f"{100 * max(proofs):.3f} % (worst floor)"
    )
    rows.append(
        (
            "one camera, 60 walks on 120 x 110 m, planar (6 sparse floors)",
            statistics.median(new_t),
            statistics.median(old_t),
            note,
        )
    )

    # Quality on busy mounted floors: the single-camera optimizer against a 0.25 m grid of
    # positions, each with the certified orientation (an exhaustive search over position).
    gaps, times, grid_times, proofs = [], [], [], []
    for seed in range(DENSE_FLOORS):
        sc = dense_scene(seed)
        ours, placed = median_time(lambda sc=sc: optimize(sc, cameras=1), 1)
        pb = build_problem(sc)
        g = np.arange(0.125, 40.0, 0.25)
        gx, gy = np.meshgrid(g, g)
        t0 = time.perf_counter()
        grid_best = float(pb.best_at(gx.ravel(), gy.ravel())[0].max())
        grid_times.append(time.perf_counter() - t0)
        gaps.append(100 * (placed.objective_value / grid_best - 1))
        times.append(ours)
        proofs.append(placed.extra.get("optimality", {}).get("single_camera_gap", math.inf))
    note = (
        f"vs a 0.25 m grid of certified positions on {DENSE_FLOORS} floors: min / median / max "
        f"{min(gaps):+.2f} / {statistics.median(gaps):+.2f} / {max(gaps):+.2f}%; proven within "
        f"{100 * max(proofs):.3f} % (worst floor)"
    )
    rows.append(
        (
            "one camera, 80 walks on 40 x 40 m, mounted",
            statistics.median(times),
            statistics.median(grid_times),
            note,
        )
    )

    rows.append(
        (
            "`vantage optimize` demo scene, whole process",
            process_time(reps),
            math.nan,
            "3 cameras, 36 walks, mounted",
        )
    )

    print(f"machine: {os.cpu_count()} cores, python {sys.version.split()[0]}")
    print("| case | ours (median s) | baseline (s) | ratio | objective / quality |")
    print("|---|---|---|---|---|")
    for name, ours, base, note in rows:
        print(_row(name, ours, base, note))


def _proof(placed) -> str:
    gap = placed.extra.get("optimality", {}).get("single_camera_gap")
    if gap is None:
        return "no proof"
    if gap > 0.01:  # the position search gave up (out of budget): a bound, not a proof
        return f"no useful proof (the position search gave up at a gap of {100 * gap:.0f} %)"
    return f"proven within {100 * gap:.3f} %"


def _row(name: str, ours: float, base: float, note: str) -> str:
    ratio = f"{base / ours:.1f}x" if not math.isnan(base) else "-"
    b = f"{base:.3f}" if not math.isnan(base) else "-"
    return f"| {name} | {ours:.4f} | {b} | {ratio} | {note} |"


if __name__ == "__main__":
    main()
