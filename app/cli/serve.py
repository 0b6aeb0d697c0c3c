"""`vantage serve`: the browser app on one design, autosaved.

Which design opens: the save file if it exists (the session you left), else SCENE, else the
bundled demo. Every change is then saved atomically to the save file.
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
import threading
from pathlib import Path
from typing import Any

DEFAULT_SAVE = "vantage-project.json"

log = logging.getLogger(__name__)


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register `serve` on the main CLI's subparsers."""
    parser = subparsers.add_parser(
        "serve",
        help="design a camera layout in the browser",
        description=(
            "Start the browser app. Opens the save file if it exists (your last session), else "
            "SCENE, else the bundled demo; every change is autosaved to the save file."
        ),
    )
    parser.add_argument("scene", nargs="?", metavar="SCENE", help="scene file (default: demo)")
    parser.add_argument("--host", default="127.0.0.1", help="interface to listen on")
    parser.add_argument("--port", type=int, default=8080, help="port (must be free)")
    parser.add_argument(
        "--save",
        default=DEFAULT_SAVE,
        metavar="FILE",
        help=f"autosave file, restored on the next start (default: ./{DEFAULT_SAVE})",
    )
    parser.add_argument(
        "--max-video-mb",
        type=float,
        default=None,
        metavar="MB",
        help="largest video the Video panel accepts (default 500, or $VANTAGE_MAX_VIDEO_MB)",
    )
    parser.add_argument(
        "--no-env-map",
        action="store_true",
        help="plain lighting (much faster in software-rendered browsers)",
    )
    parser.set_defaults(func=run)
    return parser


def choose_scene(scene_arg: str | None, save: Path):
    """(scene, where it came from): the save file wins over SCENE, SCENE over the demo."""
    from vantage.core.io import load_scene
    from vantage.core.io.demo import demo_scene_path

    if save.exists():
        return load_scene(save), f"restored {save}"
    if scene_arg:
        return load_scene(scene_arg), scene_arg
    return load_scene(demo_scene_path()), "bundled demo"


def run(
    args: argparse.Namespace,
    *,
    ready: threading.Event | None = None,
    stop: threading.Event | None = None,
) -> int:
    """Serve until interrupted (or `stop` is set); 2 on bad input or a busy port."""
    from vantage.app.server import PortInUseError, VantageApp
    from vantage.core.io import VantageInputError

    save = Path(args.save)
    max_mb = getattr(args, "max_video_mb", None)
    if max_mb is not None:
        if not max_mb > 0:
            print(f"vantage serve: --max-video-mb: must be > 0, got {max_mb}", file=sys.stderr)
            return 2
        os.environ["VANTAGE_MAX_VIDEO_MB"] = str(max_mb)  # read by the Video panel
    try:
        scene, origin = choose_scene(args.scene, save)
    except VantageInputError as exc:
        print(f"vantage serve: {exc}", file=sys.stderr)
        return 2
    if not 0 < args.port < 65536:
        print(f"vantage serve: --port: {args.port} is not a port number", file=sys.stderr)
        return 2
    try:
        app = VantageApp(
            scene,
            host=args.host,
            port=args.port,
            save_path=save,
            env_map=not getattr(args, "no_env_map", False),
        )
    except PortInUseError as exc:
        print(f"vantage serve: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"vantage serve: cannot listen on {args.host}:{args.port}: {exc}", file=sys.stderr)
        return 2
    print(f"Vantage: {scene.name} ({origin}) at {app.url}; autosaving to {save}", file=sys.stderr)
    if app.ctx.cold_start:
        print(
            "Vantage: first run after an install or an edit of core/: compiling the optimizer "
            "(about 2 minutes on two cores, once); the page is usable meanwhile",
            file=sys.stderr,
        )
    if ready is not None:
        ready.set()
    try:
        (stop or threading.Event()).wait()
    except KeyboardInterrupt:
        pass
    finally:
        app.stop()
    return 0
