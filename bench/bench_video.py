"""Video analysis: quality against ground truth and speed. Prints medians and ratios.

Real: PETS 2009 S2L1 View_001 (vtest.avi) against its world ground truth (gt.txt). The benchmark's
homography is fitted from the ground truth itself (bottom-centre of each gt box <-> its world x, y),
so it measures detection + tracking + walk fitting, not calibration. The gt positions are the
boxes' bottom-centres on the floor (H(box bottom) reproduces gt x, y within 3 cm), so our foot point
is taken the same way (`BOX_FOOT`: lowest row's lower edge, no step back under the body); the
default foot point (centre of the lowest row, under a 0.12 m two-shoe footprint) is reported too.
  - tracking: motmetrics MOTA, IDF1, ID switches, distance in world metres, 1 m threshold;
  - walks: gt tracks and ours are split by the same rule into straight pieces >= 2 m and matched
    one-to-one (centre <= 1.5 m, angle <= 30 deg): share matched, median centre and angle error.
Synthetic: rendered clips with known walks, true and chessboard calibration; speed at 640x480 and
1280x720 from synthetic videos written to a temporary file (decode included).

Usage: python bench/bench_video.py [--quick] [--data DIR]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

from vantage.core.video.calibration import (
    Calibration,
    calibrate_from_chessboard,
    homography_from_correspondences,
)
from vantage.core.video.evaluation import match_segments
from vantage.core.video.pipeline import analyze_frames, analyze_video
from vantage.core.video.synthetic import BOX_FOOT_RADIUS_M, make_synthetic_video
from vantage.core.video.tracking import TrackerSettings
from vantage.core.video.tracks import load_tracks
from vantage.core.video.walks import fit_piece, pieces_from_tracks


def shared_data(arg: str | None) -> Path:
    if arg:
        return Path(arg)
    env = os.environ.get("VANTAGE_SHARED_DATA")
    return Path(env) if env else Path(__file__).resolve().parents[1].parent / "shared" / "data"


# The PETS gt's own convention: a box's bottom-centre (see the module docstring).
BOX_FOOT = {"bottom_frac": 1.0, "foot_offset_m": 0.0}


def walk_scores(gt_pieces, pieces) -> dict[str, float]:
    m = match_segments([(p.start, p.end) for p in gt_pieces], [(p.start, p.end) for p in pieces])
    s = m.summary()
    return {
        "walk_matched_share": s["matched_share"],
        "walk_centre_err_m": s["median_centre_err_m"],
        "walk_angle_err_deg": s["median_angle_err_deg"],
    }


def turn_pieces(tracks, *, turn_deg: float = 30.0, window_s: float = 1.0, min_length_m=2.0):
    """The gt tracks cut at their own turns (the second matcher's truth), as straight pieces.

    A turn is where the walking direction over the second before and the second after a point
    differ by >= `turn_deg` (a local maximum of that angle; positions lightly smoothed, 0.3 s,
    against the annotation's jitter); each stretch between turns is fitted by total least squares.
    Unlike the shared split rule this does not cut a gently curving walk wherever its chord
    strays 0.3 m, so it measures our pieces against where people really turned.
    """
    from scipy.ndimage import gaussian_filter1d

    out = []
    for tr in tracks:
        pts = np.asarray(tr.points, dtype=float)
        t, xy = pts[:, 0], pts[:, 1:3]
        if len(t) < 3:
            continue
        step = float(np.median(np.diff(t)))
        sm = gaussian_filter1d(xy, 0.3 / step, axis=0, mode="nearest")
        k = max(1, round(window_s / step))
        n = len(sm)
        ang = np.zeros(n)
        for i in range(k, n - k):
            a, b = sm[i] - sm[i - k], sm[i + k] - sm[i]
            na, nb = np.linalg.norm(a), np.linalg.norm(b)
            if na > 0.2 * window_s and nb > 0.2 * window_s:  # walking, not standing
                ang[i] = np.degrees(np.arccos(np.clip(a @ b / (na * nb), -1, 1)))
        cuts = [0]
        for i in np.argsort(-ang):
            if ang[i] < turn_deg:
                break
            if all(abs(i - c) > k for c in cuts[1:]):
                cuts.append(int(i))
        cuts = sorted(set(cuts + [n - 1]))
        for i0, i1 in zip(cuts[:-1], cuts[1:], strict=True):
            if i1 - i0 >= 2:
                p = fit_piece(pts[i0 : i1 + 1], tr.id)
                if p.length >= min_length_m:
                    out.append(p)
    return out


def pets_calibration(gt: np.ndarray) -> Calibration:
    foot = np.column_stack([gt[:, 2] + gt[:, 4] / 2, gt[:, 3] + gt[:, 5]])
    return homography_from_correspondences(foot, gt[:, 7:9], image_size=(768, 576))


def annotated_area(gt: np.ndarray, margin_m: float = 1.0):
    """Is a floor point inside the area the gt annotates (its positions' convex hull + margin)?

    PETS S2L1's gt annotates the people in the tracking area only: people on the far path at the
    top of the image (world y ~ 16 m, beyond every gt position) and beside the van at the top
    right are real but never annotated, so every frame of them is a false positive to a
    whole-image MOTA. Scoring inside the annotated area treats them as "don't care", as MOT
    benchmarks do with regions they do not annotate; both figures are reported.
    """
    from scipy.spatial import ConvexHull

    hull = ConvexHull(gt[:, 7:9])
    A, b = hull.equations[:, :2], hull.equations[:, 2]  # A x + b <= 0 inside; |A| = 1

    def inside(xy: np.ndarray) -> np.ndarray:
        return np.all(np.atleast_2d(xy) @ A.T + b <= margin_m, axis=1)

    return inside


def mot_scores(gt: np.ndarray, tracks, frame_offset: int = 1, area=None) -> dict[str, float]:
    """motmetrics MOTA etc. in world metres (1 m); with `area`, our points outside it are
    ignored (see `annotated_area`)."""
    import motmetrics as mm

    acc = mm.MOTAccumulator(auto_id=False)
    ours: dict[int, list[tuple[str, float, float]]] = {}
    for t in tracks:
        keep = area(t.points[:, 1:3]) if area is not None else np.ones(len(t.points), bool)
        for f, (_, x, y), k in zip(t.frames, t.points, keep, strict=True):
            if k:
                ours.setdefault(int(f) + frame_offset, []).append((t.id, x, y))
    for f in np.unique(gt[:, 0]).astype(int):
        g = gt[gt[:, 0] == f]
        o = ours.get(f, [])
        gx = g[:, 7:9]
        ox = np.array([[x, y] for _, x, y in o]).reshape(-1, 2)
        d = np.linalg.norm(gx[:, None] - ox[None], axis=2) if len(o) else np.zeros((len(g), 0))
        d = np.where(d <= 1.0, d**2, np.nan)
        acc.update(g[:, 1].astype(int).tolist(), [i for i, _, _ in o], d, frameid=f)
    mh = mm.metrics.create()
    s = mh.compute(acc, metrics=["mota", "idf1", "num_switches", "precision", "recall"], name="a")
    return {k: float(s[k].iloc[0]) for k in s.columns}


def bench_pets(data: Path) -> dict[str, float] | None:
    video, gtp = data / "pets09-s2l1" / "vtest.avi", data / "pets09-s2l1" / "gt.txt"
    if not video.exists() or not gtp.exists():
        print(f"PETS data not found under {data}: skipped", file=sys.stderr)
        return None
    gt = np.loadtxt(gtp, delimiter=",")
    cal = pets_calibration(gt)
    times = []
    for _ in range(3):
        res = analyze_video(video, cal, fps=7.0, detector_options=BOX_FOOT)
        times.append(res.seconds)
    out = {"frames": res.frames, "seconds_median": statistics.median(times)}
    out["frames_per_s"] = res.frames / out["seconds_median"]
    out.update(mot_scores(gt, res.tracks))
    inside = annotated_area(gt)
    area = mot_scores(gt, res.tracks, area=inside)
    out.update({f"annotated_area_{k}": area[k] for k in ("mota", "idf1", "precision")})
    gt_tracks = load_tracks(gtp, "mot", fps=7.0)
    gp = pieces_from_tracks(gt_tracks)
    out.update({"gt_pieces": len(gp), "our_pieces": len(res.pieces), "walks": len(res.walks)})
    out.update(walk_scores(gp, res.pieces))
    # The second matcher: the gt cut at its own turns, not by the rule our pieces are cut by.
    tp = turn_pieces(gt_tracks)
    out["gt_turn_pieces"] = len(tp)
    out.update({f"turn_cut_{k}": v for k, v in walk_scores(tp, res.pieces).items()})
    # The default foot point (under the body, not the gt's box bottom), for comparison.
    dflt = analyze_video(video, cal, fps=7.0)
    out["default_foot_mota"] = mot_scores(gt, dflt.tracks)["mota"]
    out.update({f"default_foot_{k}": v for k, v in walk_scores(gp, dflt.pieces).items()})
    # The walk figures are jumpy (small track changes move breakpoints): report them at two more
    # tracker accelerations (the default is 1.5 m/s^2), same metric.
    for sa in (1.0, 2.0):
        r = analyze_video(
            video, cal, fps=7.0, detector_options=BOX_FOOT, tracker=TrackerSettings(accel_sigma=sa)
        )
        w = walk_scores(gp, r.pieces)
        out[f"sa{sa:g}_mota"] = mot_scores(gt, r.tracks)["mota"]
        out[f"sa{sa:g}_walk_matched_share"] = w["walk_matched_share"]
        out[f"sa{sa:g}_walk_centre_err_m"] = w["walk_centre_err_m"]
        out[f"sa{sa:g}_walk_angle_err_deg"] = w["walk_angle_err_deg"]
    return out


def bench_synthetic(seeds: range) -> dict[str, float]:
    rows: dict[str, list[float]] = {
        k: [] for k in ("true_end", "true_ang", "board_end", "board_ang")
    }
    share = []
    for seed in seeds:
        v = make_synthetic_video(seed=seed)
        frames = list(v.frames())
        board = v.extra["chessboard"]
        cals = {
            "true": Calibration(homography=v.camera.homography),
            "board": calibrate_from_chessboard(
                v.background,
                inner_corners=board["inner_corners"],
                square_m=board["square_m"],
                origin_m=board["origin_m"],
            ),
        }
        for name, cal in cals.items():
            # The first generator's bodies stand on a 5 cm post, not two shoes: say so.
            res = analyze_frames(
                frames,
                cal,
                fps=v.fps,
                total_frames=len(frames),
                detector_options={"foot_offset_m": BOX_FOOT_RADIUS_M},
            )
            m = match_segments(
                [(w.start, w.end) for w in v.walks], [(w.start, w.end) for w in res.walks]
            )
            rows[f"{name}_end"].extend(m.endpoint_err_m.tolist())
            rows[f"{name}_ang"].extend(m.angle_err_deg.tolist())
            share.append(m.matched_share)
    out = {k: statistics.median(v) for k, v in rows.items()}
    out["matched_share_min"] = min(share)
    return out


def bench_speed(size: tuple[int, int], seconds: float = 20.0) -> float:
    """Frames/s end to end on a synthetic clip of `size` written as MJPG (decode included)."""
    fps = 10.0
    v = make_synthetic_video(image_size=size, n_frames=int(seconds * fps), fps=fps)
    cal = Calibration(homography=v.camera.homography)
    with tempfile.TemporaryDirectory() as d:
        p = os.path.join(d, "clip.avi")
        wr = cv2.VideoWriter(p, cv2.VideoWriter_fourcc(*"MJPG"), fps, size)
        for f in v.frames():
            wr.write(f)
        wr.release()
        ts = []
        for _ in range(3):
            t0 = time.perf_counter()
            res = analyze_video(p, cal)
            ts.append(time.perf_counter() - t0)
    return res.frames / statistics.median(ts)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer synthetic seeds, no speed sweep")
    ap.add_argument("--data", help="shared data directory (default ../shared/data)")
    a = ap.parse_args()
    print(f"machine: {os.cpu_count()} cores, OpenCV {cv2.__version__}")
    pets = bench_pets(shared_data(a.data))
    if pets:
        print("PETS09 S2L1 (homography fitted from gt foot points):")
        for k, v in pets.items():
            print(f"  {k:22s} {v:10.3f}")
        print(
            "  ratios vs target: MOTA {:.2f} (>= 0.75), matched {:.2f} (>= 0.90), "
            "centre {:.2f} (<= 0.35 m), angle {:.2f} (<= 2.5 deg), speed {:.2f} (>= 40 fps)".format(
                pets["mota"] / 0.75,
                pets["walk_matched_share"] / 0.9,
                pets["walk_centre_err_m"] / 0.35,
                pets["walk_angle_err_deg"] / 2.5,
                pets["frames_per_s"] / 40,
            )
        )
    syn = bench_synthetic(range(2 if a.quick else 6))
    print("synthetic (median over walks of all seeds):")
    for k, v in syn.items():
        print(f"  {k:22s} {v:10.4f}")
    print(
        "  ratios vs target: true endpoint {:.2f} (<= 0.05 m), true angle {:.2f} (<= 0.5 deg), "
        "board endpoint {:.2f} (<= 0.12 m)".format(
            syn["true_end"] / 0.05, syn["true_ang"] / 0.5, syn["board_end"] / 0.12
        )
    )
    if not a.quick:
        for size in ((640, 480), (1280, 720)):
            print(f"speed {size[0]}x{size[1]}: {bench_speed(size):.1f} frames/s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
