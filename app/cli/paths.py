"""`vantage paths`: a video (with a calibration) or a trajectory file -> a vantage-paths file.

    vantage paths VIDEO --calibration CALIB [-o PATHS]
    vantage paths VIDEO --chessboard 9x6 --square-m 0.3 [--board-origin X,Y] [-o PATHS]
    vantage paths TRACKFILE --format eth|ucy|mot [--fps HZ] [-o PATHS]
    vantage paths ... --into SCENE [--keep-video-walks] [-o SCENE_OUT]

With `--into` the walks are merged into SCENE by the app's rule (`with_video_walks`: earlier
video walks replaced unless --keep-video-walks, colliding ids renamed) and the output is that
scene (a vantage-scene file), not a paths file. JSON goes to stdout without -o; logs and
progress go to stderr. Exit 0 on success, 2 on bad input with one line naming the file and
field.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from vantage.app.cli.args import bounded_float
from vantage.app.cli.interrupt import EXIT_INTERRUPTED
from vantage.app.cli.output import unknown_fields_warned
from vantage.core.video.errors import MAX_VIDEO_BYTES
from vantage.core.video.tracks import TRACK_FORMATS

__all__ = ["add_parser", "run"]


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register `paths` on an argparse subparsers object; its handler is `run`."""
    p = subparsers.add_parser(
        "paths",
        help="video or trajectory file -> walked paths",
        description="Turn a video (with a floor calibration) or a trajectory file into walks.",
    )
    p.add_argument("input", metavar="VIDEO|TRACKFILE")
    p.add_argument("--calibration", metavar="CALIB",
                   help="calibration for a video: vantage-calibration JSON, Tsai camera XML "
                   "(as PETS ships it) or OpenCV calibration YAML/XML")  # fmt: skip
    p.add_argument("--chessboard", metavar="COLSxROWS",
                   help="calibrate from a chessboard on the floor in the first frame, e.g. 9x6 "
                   "inner corners")  # fmt: skip
    p.add_argument("--square-m", type=bounded_float(1e-3, 10.0, "metres"),
                   help="chessboard square size in metres")  # fmt: skip
    p.add_argument("--board-origin", default="0,0", metavar="X,Y",
                   help="floor position of the board's origin corner (default 0,0)")  # fmt: skip
    p.add_argument("--board-yaw-deg", type=bounded_float(-360.0, 360.0, "degrees"), default=0.0,
                   help="board x axis direction")  # fmt: skip
    p.add_argument("--format", choices=TRACK_FORMATS, help="trajectory file format")
    p.add_argument("--fps", type=bounded_float(0.01, 1000.0, "Hz"),
                   help="frame rate (video: overrides the file's; trajectories: annotation "
                   "rate, default 2.5 Hz eth/ucy, 7 Hz mot)")  # fmt: skip
    p.add_argument("--min-length-m", type=bounded_float(0.0, 1000.0, "metres"), default=2.0,
                   help="shortest walk kept (2 m)")  # fmt: skip
    p.add_argument("--tolerance-m", type=bounded_float(0.01, 100.0, "metres"), default=0.3,
                   help="split a track where it strays this far from straight (0.3 m)")  # fmt: skip
    p.add_argument("--no-merge", action="store_true", help="keep every straight piece")
    p.add_argument("--merge-spread-m", type=bounded_float(0.0, 100.0, "metres"), default=0.3,
                   help="merge repeated walks whose pieces are all within this of each other "
                   "(0.3 m; larger gives fewer, coarser walks for crowds)")  # fmt: skip
    p.add_argument("--no-tracks", action="store_true", help="do not keep the raw tracks")
    p.add_argument("--max-video-mb", type=bounded_float(1.0, 1e6, "MB"),
                   default=MAX_VIDEO_BYTES / 1024 / 1024,
                   help="refuse larger videos (default 500)")  # fmt: skip
    p.add_argument("--into", metavar="SCENE",
                   help="merge the walks into this scene and write the scene (as the app's "
                   "Video panel does)")  # fmt: skip
    p.add_argument("--keep-video-walks", action="store_true",
                   help="with --into: add to the scene's earlier video walks instead of "
                   "replacing them")  # fmt: skip
    p.add_argument("-o", "--output", metavar="PATHS", help="output file (default stdout)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress on stderr")
    p.set_defaults(func=run)
    return p


def _log(args: argparse.Namespace, msg: str) -> None:
    if not args.quiet:
        print(msg, file=sys.stderr, flush=True)


def _bad(msg: str) -> int:
    print(f"error: {' '.join(str(msg).split())}", file=sys.stderr)
    return 2


def _write(doc: dict[str, Any], output: str | None) -> None:
    text = json.dumps(doc, indent=1) + "\n"
    if output:
        from vantage.core.io import write_json_atomic

        write_json_atomic(doc, output)
    else:
        sys.stdout.write(text)


def _document(walks, source: dict[str, Any], tracks) -> dict[str, Any]:
    from vantage.core.io.paths_file import paths_to_dict
    from vantage.core.video import tracks_to_dicts

    tdicts = None if tracks is None else tracks_to_dicts(tracks)
    return paths_to_dict(walks, source=source, tracks=tdicts)


def _merged_scene(args: argparse.Namespace, scene, walks) -> dict[str, Any]:
    """The `--into` scene with the walks merged by the app's rule, as a scene document; it is
    checked as the reader would check it, so the file written always opens again."""
    from vantage.core.io import check_scene, scene_to_dict
    from vantage.core.model.walk_merge import off_floor_warning, walks_off_floor, with_video_walks

    merged = with_video_walks(scene, walks, replace_earlier=not args.keep_video_walks)
    check_scene(merged)
    kept = sum(1 for w in scene.walks if w in merged.walks)
    _log(args, f"{args.into}: {kept} walks kept, {len(walks)} added, {len(merged.walks)} in all")
    added = merged.walks[len(merged.walks) - len(walks) :]
    outside = walks_off_floor(merged, added)
    if outside:
        # Said even with -q: the scene is written, but these walks are where no camera looks.
        print(
            f"vantage paths: warning: {args.into}: {off_floor_warning(outside, len(walks))}; "
            "is the calibration in the plan's floor frame?",
            file=sys.stderr,
        )
    return scene_to_dict(merged)


def _pair(text: str, name: str) -> tuple[float, float]:
    from vantage.core.video import CalibrationError

    try:
        a, b = (float(v) for v in text.split(","))
    except ValueError:
        raise CalibrationError(f"must be X,Y, got {text!r}", field=name) from None
    return a, b


def _video_calibration(args: argparse.Namespace):
    # OpenCV and the video modules load when the command runs, not at CLI start-up.
    import cv2

    from vantage.core.video import (
        CalibrationError,
        VideoError,
        calibrate_from_chessboard,
        load_calibration,
    )

    if args.calibration:
        return load_calibration(args.calibration)
    cols_rows = args.chessboard.lower().split("x")
    if len(cols_rows) != 2 or not all(c.isdigit() for c in cols_rows):
        raise CalibrationError(f"must be COLSxROWS, got {args.chessboard!r}", field="--chessboard")
    if not args.square_m:
        raise CalibrationError("is required with --chessboard", field="--square-m")
    cap = cv2.VideoCapture(args.input)
    ok, frame = cap.read()
    cap.release()
    if not ok:
        raise VideoError("has no decodable frames", file=args.input, field="(file)")
    try:
        return calibrate_from_chessboard(
            frame,
            inner_corners=(int(cols_rows[0]), int(cols_rows[1])),
            square_m=args.square_m,
            origin_m=_pair(args.board_origin, "--board-origin"),
            yaw_deg=args.board_yaw_deg,
        )
    except CalibrationError as e:
        raise e.located(f"{args.input} (first frame)") from None


def run(args: argparse.Namespace) -> int:
    """The `paths` command; returns the exit code."""
    # OpenCV and the video modules load when the command runs, not at CLI start-up.
    import cv2

    from vantage.core.io import VantageInputError, load_scene
    from vantage.core.video import (
        AnalysisCancelled,
        CalibrationError,
        TrackFileError,
        VideoError,
        analyze_video,
        load_tracks,
        probe_video,
        walks_from_tracks,
    )

    if args.keep_video_walks and not args.into:
        return _bad("--keep-video-walks: only with --into SCENE")
    try:
        # The scene is read first: a bad --into must fail before minutes of video analysis.
        with unknown_fields_warned():
            scene = load_scene(args.into) if args.into else None
    except VantageInputError as e:
        return _bad(str(e))
    try:
        if args.format:
            tracks = load_tracks(args.input, args.format, fps=args.fps)
            _log(args, f"{args.input}: {len(tracks)} tracks")
            source: dict[str, Any] = {"kind": "trajectories", "file": args.input,
                                      "format": args.format}  # fmt: skip
            if args.fps:
                source["fps"] = args.fps
        else:
            # The file is looked at first: a text or an image is not a video lacking a
            # calibration (`paths README.md` said "--calibration: required").
            w, h, _, n = probe_video(args.input)
            if not args.calibration and not args.chessboard:
                return _bad(
                    f"{args.input}: --calibration: required for a video "
                    "(or --chessboard, or --format for a trajectory file)"
                )
            cal = _video_calibration(args)
            _log(args, f"{args.input}: {w}x{h}, {n} frames; calibration {cal.method}")
            step = max(1, n // 20) if n else 100

            def progress(done: int, total: int) -> None:
                if not args.quiet and (done % step < 10 or done == total):
                    print(f"  frame {done}/{total or '?'}", file=sys.stderr, flush=True)

            res = analyze_video(
                args.input,
                cal,
                fps=args.fps,
                max_bytes=int(args.max_video_mb * 1024 * 1024),
                min_length_m=args.min_length_m,
                tolerance_m=args.tolerance_m,
                progress=progress,
                should_cancel=getattr(args, "should_cancel", None),
            )
            tracks = res.tracks
            _log(args, f"{res.frames} frames in {res.seconds:.1f} s "
                       f"({res.frames_per_second:.0f}/s), {len(tracks)} tracks")  # fmt: skip
            source = {"kind": "video", "file": args.input, "frames": res.frames,
                      "fps": res.fps, "image_size": list(res.image_size),
                      "calibration": args.calibration or f"chessboard {args.chessboard}",
                      "calibration_method": cal.method}  # fmt: skip
            if cal.reprojection_error_m is not None:
                source["calibration_error_m"] = round(cal.reprojection_error_m, 4)
        walks = walks_from_tracks(
            tracks,
            min_length_m=args.min_length_m,
            tolerance_m=args.tolerance_m,
            merge=not args.no_merge,
            max_spread_m=args.merge_spread_m,
        )
        _log(args, f"{len(walks)} walks")
        if args.into:
            doc = _merged_scene(args, scene, walks)
        else:
            doc = _document(walks, source, None if args.no_tracks else tracks)
        _write(doc, args.output)
        return 0
    except VantageInputError as e:
        return _bad(str(e))
    except CalibrationError as e:
        return _bad(str(e.located(args.calibration)))
    except (TrackFileError, VideoError) as e:
        return _bad(str(e))
    except AnalysisCancelled:
        if getattr(args, "should_cancel", lambda: False)():  # Ctrl-C
            print("vantage paths: interrupted", file=sys.stderr)
            return EXIT_INTERRUPTED
        return _bad(f"{args.input}: cancelled")
    except cv2.error as e:
        return _bad(f"{args.input}: (file): OpenCV failed: {str(e).strip().splitlines()[-1]}")
    except OSError as e:
        return _bad(f"{e.filename or args.output}: (file): {e.strerror}")
