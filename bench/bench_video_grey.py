"""Grey clothing and hard cast shadows (issue 18): share of walks found, endpoint error.

The default synthetic scene (tests/video_grey_scenes.py) with every body one grey g, with the
generator's soft shadow, and with a hard point-light shadow as well. Found = matched by
`match_segments` (centre <= 1.5 m, angle <= 30 deg). Usage: python bench/bench_video_grey.py
"""

from __future__ import annotations

import statistics
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from video_grey_scenes import grey_video  # noqa: E402

from vantage.core.video.calibration import Calibration  # noqa: E402
from vantage.core.video.evaluation import match_segments  # noqa: E402
from vantage.core.video.pipeline import analyze_frames  # noqa: E402


def run(grey: int, hard: bool, seeds=(0, 1, 2)) -> tuple[int, int, float]:
    found = total = 0
    errs: list[float] = []
    for seed in seeds:
        v = grey_video(seed, grey, hard_shadow=hard)
        res = analyze_frames(v.frames(), Calibration(homography=v.camera.homography), fps=v.fps)
        m = match_segments(
            [(w.start, w.end) for w in v.walks], [(w.start, w.end) for w in res.walks]
        )
        found += len(m.pairs)
        total += len(v.walks)
        errs.extend(m.endpoint_err_m.tolist())
    return found, total, statistics.median(errs) if errs else float("nan")


def main() -> int:
    for hard in (False, True):
        for g in (70, 100, 120, 140):
            f, n, e = run(g, hard)
            print(
                f"grey {g:3d} {'hard' if hard else 'soft'} shadow: found {f}/{n}, "
                f"median endpoint error {100 * e:.1f} cm"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
