"""The issue-18 suite: walks from synthetic clips with turns, grey clothes, hard shadows, people
side by side and crossing, lossy mp4. Prints per clip and overall, with ratios vs the targets.

Each clip (`synthetic.make_suite_clip(seed)`, 768x576, 7-12 fps) is rendered, written as mp4
(`synthetic.write_video`, OpenCV mp4v; MJPG if mp4v is missing) to a temporary directory and
analysed by `analyze_video` with the camera's true homography, so this measures detection,
tracking and walk fitting, not calibration. Scores (`evaluation.score_clip`): truth pieces (the
routes' legs) matched one-to-one by the found unmerged pieces (`match_segments`: centre <= 1.5 m,
angle <= 30 deg), median endpoint and angle error of the matches, the worst spread of a merged
walk (largest Hausdorff distance between two of its member pieces, from analysis.walk_pieces) and
how many merged walks spread over 0.3 m; MOTA (motmetrics, 1 m, if installed) from the truth
positions; per frame (`evaluation.foot_point_errors`): the foot points the tracks measured against
the true positions, median error, median error towards the camera and share of true positions
missed (overall: the median of the clips' figures); frames/s of the pipeline alone (decode
included, rendering and encoding not).
Targets (issue 18): found >= 95 %, median endpoint <= 10 cm, angle <= 1 deg, spread <= 0.3 m.

Usage: python bench/bench_video_suite.py [--quick] [--seeds 0-11 | 0,3,5] [--no-shadows]
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import sys
import tempfile
import time
from dataclasses import replace

import cv2
import numpy as np

from vantage.core.video.calibration import Calibration
from vantage.core.video.evaluation import (
    SUITE_TARGETS,
    ClipScore,
    foot_point_errors,
    score_clip,
    suite_ratios,
    summarize_suite,
)
from vantage.core.video.pipeline import VideoAnalysis, analyze_video
from vantage.core.video.synthetic import SUITE_SEEDS, RouteVideo, make_suite_clip, write_video


def parse_seeds(text: str) -> list[int]:
    out: list[int] = []
    for part in text.split(","):
        a, _, b = part.partition("-")
        out += list(range(int(a), int(b) + 1)) if b else [int(a)]
    return out


def mota(video: RouteVideo, analysis: VideoAnalysis) -> float:
    """MOTA over the clip's frames, floor metres, 1 m threshold (nan without motmetrics)."""
    try:
        import motmetrics as mm
    except ImportError:
        return math.nan
    ours: dict[int, list[tuple[str, float, float]]] = {}
    for t in analysis.tracks:
        for f, (_, x, y) in zip(t.frames, t.points, strict=True):
            ours.setdefault(int(f), []).append((t.id, x, y))
    acc = mm.MOTAccumulator(auto_id=False)
    for k in range(video.n_frames):
        g = video.truth_positions(k)
        o = ours.get(k, [])
        gx = np.array([[x, y] for _, x, y in g]).reshape(-1, 2)
        ox = np.array([[x, y] for _, x, y in o]).reshape(-1, 2)
        d = np.linalg.norm(gx[:, None] - ox[None], axis=2)
        d = np.where(d <= 1.0, d**2, np.nan)
        acc.update([i for i, _, _ in g], [i for i, _, _ in o], d, frameid=k)
    s = mm.metrics.create().compute(acc, metrics=["mota"], name="a")
    return float(s["mota"].iloc[0])


def run_clip(
    seed: int, tmp: str, *, shadows: bool = True
) -> tuple[RouteVideo, VideoAnalysis, ClipScore, str]:
    video = replace(make_suite_clip(seed), shadows=shadows)
    path, codec = write_video(video, os.path.join(tmp, f"suite_{seed}.mp4"))
    res = analyze_video(path, Calibration(homography=video.camera.homography), fps=video.fps)
    return video, res, score_clip(video.truth_pieces, res), codec


def fmt(v: float, scale: float = 1.0, digits: int = 3) -> str:
    return "n/a" if math.isnan(v) else f"{v * scale:.{digits}f}"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="the first 4 clips only")
    ap.add_argument("--seeds", help="e.g. 0-11 or 0,3,5 (default: synthetic.SUITE_SEEDS)")
    ap.add_argument("--no-shadows", action="store_true", help="clips without cast shadows")
    a = ap.parse_args()
    seeds = parse_seeds(a.seeds) if a.seeds else list(SUITE_SEEDS)
    if a.quick:
        seeds = seeds[:4]
    print(f"machine: {os.cpu_count()} cores, OpenCV {cv2.__version__}, load {os.getloadavg()}")
    scores: list[ClipScore] = []
    motas = []
    per_frame: list[tuple[float, float, float]] = []
    print(
        "seed  fps  cam_h  walkers found/truth  endpoint_cm  angle_deg  worst_spread_m  >0.3"
        "  MOTA  foot_cm  towards_cam_cm  missed_%  frames/s"
    )
    with tempfile.TemporaryDirectory() as tmp:
        for seed in seeds:
            t0 = time.perf_counter()
            video, res, sc, codec = run_clip(seed, tmp, shadows=not a.no_shadows)
            s = sc.summary()
            mo = mota(video, res)
            motas.append(mo)
            scores.append(sc)
            feet = foot_point_errors(
                video.truth_positions, res.tracks, video.n_frames, video.fps,
                video.camera.position[:2],
            )  # fmt: skip
            per_frame.append((feet.median_error_m, feet.median_towards_camera_m, feet.missed_share))
            print(
                f"{seed:4d} {video.fps:4.0f} {video.camera.position[2]:6.2f} {len(video.routes):8d}"
                f" {sc.found:6d}/{sc.truth:<5d} {fmt(s['median_endpoint_err_m'], 100, 1):>12s}"
                f" {fmt(s['median_angle_err_deg'], 1, 2):>10s} {fmt(s['worst_spread_m']):>15s}"
                f" {fmt(s['merged_over_spread'], 1, 0):>5s} {fmt(mo, 100, 1):>5s}"
                f" {fmt(per_frame[-1][0], 100, 1):>8s} {fmt(per_frame[-1][1], 100, 1):>15s}"
                f" {fmt(per_frame[-1][2], 100, 1):>9s}"
                f" {res.frames_per_second:9.1f}  ({codec}, {time.perf_counter() - t0:.1f} s)",
                flush=True,
            )
    tot = summarize_suite(scores)
    tot["median_clip_mota"] = statistics.median(motas) if motas else math.nan
    for k, name in enumerate(("foot_err_m", "foot_towards_camera_m", "foot_missed_share")):
        tot[f"median_clip_{name}"] = statistics.median(f[k] for f in per_frame)
    print(f"overall ({len(seeds)} clips):")
    for k, v in tot.items():
        print(f"  {k:24s} {fmt(v, 1, 4):>10s}")
    r = suite_ratios(tot)
    print(
        "  ratios vs target: found {} (>= 1, target {:.0%}), endpoint {} (<= 1, {:.2f} m), "
        "angle {} (<= 1, {:.1f} deg), worst spread {} (<= 1, {:.1f} m)".format(
            fmt(r["found_share"], 1, 2),
            SUITE_TARGETS["found_share"],
            fmt(r["median_endpoint_err_m"], 1, 2),
            SUITE_TARGETS["median_endpoint_err_m"],
            fmt(r["median_angle_err_deg"], 1, 2),
            SUITE_TARGETS["median_angle_err_deg"],
            fmt(r["worst_spread_m"], 1, 2),
            SUITE_TARGETS["worst_spread_m"],
        )
    )
    if math.isnan(tot["worst_spread_m"]):
        print(
            "  (spread n/a: the walks do not list their pieces in extra['pieces'])", file=sys.stderr
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
