"""`vantage paths`: stdout JSON, -o file, exit 2 with one line on bad input."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest

from vantage.app.cli import main
from vantage.core.video.synthetic import Walker, make_synthetic_video


def _ucy(tmp_path):
    p = tmp_path / "u.txt"
    rows = [(10 * k, 1, 0.5 * k, 1.0) for k in range(12)] + [
        (10 * k, 2, 2.0, 0.4 * k) for k in range(12)
    ]
    p.write_text("\n".join("\t".join(str(v) for v in r) for r in rows))
    return p


def test_trajectory_file_to_stdout(tmp_path, capsys) -> None:
    assert main(["paths", str(_ucy(tmp_path)), "--format", "ucy", "-q"]) == 0
    out = capsys.readouterr()
    doc = json.loads(out.out)
    assert doc["format"] == "vantage-paths" and doc["version"] == 1
    assert len(doc["paths"]) == 2 and {p["source"] for p in doc["paths"]} == {"video"}
    assert {t["id"] for t in doc["tracks"]} == {"1", "2"}
    assert doc["source"]["format"] == "ucy"


def test_output_file_and_options(tmp_path, capsys) -> None:
    out = tmp_path / "paths.json"
    rc = main(["paths", str(_ucy(tmp_path)), "--format", "ucy", "--min-length-m", "5",
               "--no-tracks", "-o", str(out)])  # fmt: skip
    assert rc == 0
    assert capsys.readouterr().out == ""
    doc = json.loads(out.read_text())
    assert len(doc["paths"]) == 1  # only the 5.5 m walk is >= 5 m
    assert "tracks" not in doc


def test_merge_spread_sets_which_repeats_merge(tmp_path, capsys) -> None:
    # Three people along y = 1.0, 1.1 and 1.6: the first two are one route, the third is 0.6 m
    # off. Default 0.3 m: two walks (weights 2 and 1); --merge-spread-m 1: one of weight 3.
    p = tmp_path / "u.txt"
    rows = [(10 * k, i, 0.5 * k, y) for i, y in ((1, 1.0), (2, 1.1), (3, 1.6)) for k in range(12)]
    p.write_text("\n".join("\t".join(str(v) for v in r) for r in rows))
    weights = {}
    for spread in ("0.3", "1"):
        assert main(["paths", str(p), "--format", "ucy", "-q", "--merge-spread-m", spread]) == 0
        doc = json.loads(capsys.readouterr().out)
        weights[spread] = sorted(w["weight"] for w in doc["paths"])
    assert weights == {"0.3": [1.0, 2.0], "1": [3.0]}


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["missing.txt", "--format", "eth"], "missing.txt"),
        (["clip.avi"], "--calibration"),
        (["clip.avi", "--calibration", "nocal.json"], "nocal.json"),
        (["garbage.avi", "--calibration", "cal.json"], "garbage.avi"),
        (["clip.avi", "--calibration", "mirror.json"], "mirror.json: homography"),
        (["clip.avi", "--chessboard", "7x7", "--square-m", "0.3"], "cols"),
        # OpenCV opens a still image as a one-frame video: it is refused for what it is.
        (
            ["still.png", "--calibration", "cal.json"],
            "still.png: (file): is a PNG image, not a video",
        ),
        (["still.jpg", "--calibration", "cal.json"], "is a JPEG image, not a video"),
        # A text file is not a video that lacks a calibration. OpenCV's FFmpeg "decodes" text
        # as rendered characters: ETH's obsmat.txt ran 12 minutes into 3948 made-up walks.
        (["notes.txt"], "notes.txt: (file): is a text file, not a video: give a video file"),
        (["obsmat.txt", "--calibration", "cal.json"], "looks like an ETH obsmat.txt (8 columns"),
        (["obsmat.txt"], "is a text file, not a video: it looks like an ETH obsmat.txt"),
        (
            ["zara.txt"],
            "looks like a UCY trajectory file (4 columns: frame id x y); read it with --format ucy",
        ),  # fmt: skip
        (
            ["gt.txt"],
            "looks like a MOT gt.txt (10 columns, a 1 in the 7th); read it with --format mot",
        ),  # fmt: skip
        # A calibration made for other frames: every floor point would be wrong.
        (
            ["clip.avi", "--calibration", "sized.json"],
            "made for 768 x 576 frames; this video's are 640 x 480",
        ),  # fmt: skip
        # ... and read with the wrong format, the columns say which one it is.
        (["zara.txt", "--format", "eth"], "need >= 8; this looks like a UCY trajectory file"),
    ],
)
def test_bad_input_exits_2_with_one_line(tmp_path, monkeypatch, capsys, args, needle) -> None:
    monkeypatch.chdir(tmp_path)
    v = make_synthetic_video(seed=1, walkers=[Walker((1, 2), (4, 4), 1.4, 0.0)], n_frames=5)
    wr = cv2.VideoWriter("clip.avi", cv2.VideoWriter_fourcc(*"MJPG"), 10.0, (640, 480))
    for f in v.frames():
        wr.write(f)
    wr.release()
    (tmp_path / "garbage.avi").write_bytes(b"\x00garbage" * 50)
    frame = next(iter(v.frames()))
    cv2.imwrite("still.png", frame)
    cv2.imwrite("still.jpg", frame)
    (tmp_path / "notes.txt").write_text("not a video\n")
    eth_row = (
        "   {k}.0000000e+00   {i}.0000000e+00   1.39e+00   0.0e+00  -5.74e+00  -3.27e-01"
        "   0.0e+00  -1.68e+00\r\n"
    )
    (tmp_path / "obsmat.txt").write_text(
        "".join(eth_row.format(k=k, i=i) for k in range(1, 400) for i in (1, 2)), newline=""
    )  # longer than the 4 kB sniffed: its last sampled row is cut
    (tmp_path / "zara.txt").write_text(
        "".join(f"{10 * k}.0\t1.0\t{k / 4}\t5.3\n" for k in range(9))
    )
    (tmp_path / "gt.txt").write_text(
        "".join(f"{k},1,10,20,30,90,1,{k / 4},2.5,0\n" for k in range(1, 9))
    )
    H = v.camera.homography
    doc = {"format": "vantage-calibration", "version": 1, "homography": H.tolist()}
    (tmp_path / "cal.json").write_text(json.dumps(doc))
    (tmp_path / "sized.json").write_text(json.dumps({**doc, "image_size": [768, 576]}))
    doc["homography"] = (np.array([[0, 1, 0], [1, 0, 0], [0, 0, 1.0]]) @ H).tolist()
    (tmp_path / "mirror.json").write_text(json.dumps(doc))
    rc = main(["paths", *args, "-q"])
    captured = capsys.readouterr()
    err = captured.err.strip()
    assert rc == 2
    assert "\n" not in err and "Traceback" not in err
    assert needle in err, err
    assert captured.out == ""  # no paths document for a refused input


def test_video_with_chessboard_calibration(tmp_path, capsys) -> None:
    v = make_synthetic_video(seed=2, walkers=[Walker((1.0, 2.5), (5.5, 4.0), 1.4, 0.5)])
    p = tmp_path / "clip.avi"
    wr = cv2.VideoWriter(str(p), cv2.VideoWriter_fourcc(*"MJPG"), v.fps, (640, 480))
    for f in v.frames():
        wr.write(f)
    wr.release()
    o = v.extra["chessboard"]["origin_m"]
    rc = main(["paths", str(p), "--chessboard", "9x6", "--square-m", "0.3",
               "--board-origin", f"{o[0]},{o[1]}", "-q"])  # fmt: skip
    assert rc == 0
    doc = json.loads(capsys.readouterr().out)
    assert len(doc["paths"]) == 1
    w = doc["paths"][0]
    ends = sorted([tuple(w["start"]), tuple(w["end"])])
    assert np.allclose(ends, [(1.0, 2.5), (5.5, 4.0)], atol=0.2)
    assert doc["source"]["calibration_method"] == "chessboard"


def _scene_with_walks(tmp_path):
    """A small scene with a walk drawn by hand ("1", colliding with a track's walk id) and an
    earlier video walk."""
    from dataclasses import replace

    from vantage.core.io import save_scene
    from vantage.core.io.demo import demo_scene
    from vantage.core.model.scene import Walk

    base = demo_scene()
    walks = (
        Walk("1", (1.0, 1.0), (6.0, 1.0), 1.0, "user"),
        Walk("old-video", (2.0, 5.0), (8.0, 5.0), 3.0, "video"),
    )
    path = tmp_path / "scene.json"
    save_scene(replace(base, walks=walks), path)
    return path


def test_paths_into_a_scene_merges_by_the_apps_rule(tmp_path, capsys) -> None:
    """`vantage paths ... --into SCENE` writes the scene with the walks merged as the app's
    Video panel merges them (earlier video walks replaced, colliding ids renamed)."""
    from vantage.core.io import load_scene
    from vantage.core.model.walk_merge import with_video_walks

    scene_path = _scene_with_walks(tmp_path)
    out = tmp_path / "merged.json"
    rc = main(["paths", str(_ucy(tmp_path)), "--format", "ucy", "--into", str(scene_path),
               "-o", str(out), "-q"])  # fmt: skip
    assert rc == 0, capsys.readouterr().err
    merged = load_scene(out)  # a scene file that opens again
    ids = [w.id for w in merged.walks]
    assert "old-video" not in ids and "1" in ids  # replaced; the hand-drawn walk stays
    assert len(ids) == len(set(ids)) == 3
    video = [w for w in merged.walks if w.source == "video"]
    assert len(video) == 2 and "1" not in {w.id for w in video}  # the colliding id renamed
    # The same walks as the app's merge of the paths file.
    assert main(["paths", str(_ucy(tmp_path)), "--format", "ucy", "-o",
                 str(tmp_path / "p.json"), "-q"]) == 0  # fmt: skip
    from vantage.core.io import load_paths

    app_merge = with_video_walks(load_scene(scene_path), load_paths(tmp_path / "p.json")[0])
    assert merged.walks == app_merge.walks
    # --keep-video-walks adds to the earlier video walks.
    rc = main(["paths", str(_ucy(tmp_path)), "--format", "ucy", "--into", str(scene_path),
               "--keep-video-walks", "-o", str(out), "-q"])  # fmt: skip
    assert rc == 0
    assert "old-video" in {w.id for w in load_scene(out).walks}


def test_paths_into_a_bad_scene_exits_2_before_reading_tracks(tmp_path, capsys) -> None:
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "vantage-scene", "version": 1}')
    rc = main(["paths", "missing.txt", "--format", "eth", "--into", str(bad), "-q"])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and "bad.json" in err and "\n" not in err
    rc = main(["paths", str(_ucy(tmp_path)), "--format", "ucy", "--keep-video-walks", "-q"])
    assert rc == 2 and "--into" in capsys.readouterr().err


def test_paths_into_warns_about_walks_off_the_floor(tmp_path, capsys) -> None:
    # The demo's floor is 36 x 22 m from (0, 0); a track at y = -5 lies beside it.
    from pathlib import Path

    p = tmp_path / "u.txt"
    rows = [(10 * k, 1, 2.0 + 0.5 * k, -5.0) for k in range(12)]
    rows += [(10 * k, 2, 2.0 + 0.5 * k, 5.0) for k in range(12)]
    p.write_text("\n".join("\t".join(str(v) for v in r) for r in rows))
    demo = Path(__file__).resolve().parents[1] / "assets" / "demo_scene.json"
    out = tmp_path / "scene.json"
    args = ["paths", str(p), "--format", "ucy", "--into", str(demo), "-o", str(out), "-q"]
    assert main(args) == 0  # still written: the user decides
    err = capsys.readouterr().err
    assert "1 walk(s) of 2 fall outside the floor" in err and "calibration" in err
    assert json.loads(out.read_text())["format"] == "vantage-scene"
