"""The real PETS 2009 S2L1 clip end to end against its world ground truth (skips without data)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from vantage.core.video import analyze_video, homography_from_correspondences


def _data() -> Path:
    env = os.environ.get("VANTAGE_SHARED_DATA")
    root = Path(env) if env else Path(__file__).resolve().parents[1].parent / "shared" / "data"
    d = root / "pets09-s2l1"
    if not (d / "vtest.avi").exists() or not (d / "gt.txt").exists():
        pytest.skip(f"PETS data not present under {root} (set VANTAGE_SHARED_DATA)")
    return d


def test_pets_tracking_accuracy() -> None:
    mm = pytest.importorskip("motmetrics")
    d = _data()
    gt = np.loadtxt(d / "gt.txt", delimiter=",")
    # Benchmark homography from the ground truth's own foot points (box bottom-centre <-> world).
    foot = np.column_stack([gt[:, 2] + gt[:, 4] / 2, gt[:, 3] + gt[:, 5]])
    cal = homography_from_correspondences(foot, gt[:, 7:9], image_size=(768, 576))
    res = analyze_video(d / "vtest.avi", cal, fps=7.0)
    assert res.frames == 795
    acc = mm.MOTAccumulator(auto_id=False)
    ours: dict[int, list] = {}
    for t in res.tracks:
        for f, (_, x, y) in zip(t.frames, t.points, strict=True):
            ours.setdefault(int(f) + 1, []).append((t.id, x, y))
    for f in np.unique(gt[:, 0]).astype(int):
        g = gt[gt[:, 0] == f]
        o = ours.get(f, [])
        ox = np.array([[x, y] for _, x, y in o]).reshape(-1, 2)
        dist = np.linalg.norm(g[:, None, 7:9] - ox[None], axis=2)
        acc.update(g[:, 1].astype(int).tolist(), [i for i, _, _ in o],
                   np.where(dist <= 1.0, dist**2, np.nan), frameid=f)  # fmt: skip
    s = mm.metrics.create().compute(acc, metrics=["mota", "idf1"], name="a")
    # Measured 0.79 / 0.69 with the default foot point (docs/video.md); the floor leaves room
    # for OpenCV version noise.
    assert float(s["mota"].iloc[0]) >= 0.72
    assert float(s["idf1"].iloc[0]) >= 0.6
    assert len(res.walks) > 20
