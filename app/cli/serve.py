"""`vantage serve`: the browser app on one design, autosaved.

Which design opens: the save file if it exists (the session you left), else SCENE, else the
bundled demo. Every change is then saved atomically to the save file.

A save file that does not read (written by an older version that let a bad value through, or
edited by hand) does not stop the server: it is kept aside as `FILE.bad` (never overwritten:
`FILE.bad.1`, ... if that exists) and the session starts from SCENE or the demo, saying so.
Only a file that is, or was meant to be, a Vantage scene is moved: a folder, or a file of
another kind (a review gave `--save /tmp`, and the folder was renamed), is refused before
anything is read or moved, as is a save file in a folder that does not exist or cannot be
written (the session's autosaves would all fail).

The page is lit without viser's environment map unless `--env-map` asks for it: in a
software-rendered browser (headless, a remote desktop, no GPU) the map made every frame
several times slower (issue 14 measured the page at 150-195 % CPU with nothing changing), and
the server cannot tell what renders the page. `--no-env-map` is still accepted.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import sys
import threading
from pathlib import Path
from typing import Any

DEFAULT_SAVE = "vantage-project.json"
MEANT_AS_SCENE_BYTES = 4096  # read to tell text from a binary file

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
    parser.add_argument(
        "--port", type=int, default=8080, help="port (must be free; 0: any free port, printed)"
    )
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
        "--env-map",
        dest="env_map",
        action="store_true",
        default=False,
        help="light the scene with viser's environment map (nicer on a GPU; several times "
        "slower in software-rendered browsers, so off by default)",
    )
    parser.add_argument(
        "--no-env-map",
        dest="env_map",
        action="store_false",
        help="plain lighting (the default)",
    )
    parser.set_defaults(func=run)
    return parser


def choose_scene(scene_arg: str | None, save: Path, *, warn=None):
    """(scene, where it came from): the save file wins over SCENE, SCENE over the demo.

    An unreadable save file is moved aside (`set_aside`), `warn(text)` is told so, and SCENE or
    the demo opens instead. A bad SCENE is still an error (`VantageInputError`).
    """
    from vantage.core.io import VantageInputError, load_scene, unknown_field_notes
    from vantage.core.io.demo import demo_scene_path

    if save.exists():
        try:
            return load_scene(save), f"restored {save}"
        except VantageInputError as exc:
            if not meant_as_scene(save):
                raise VantageInputError(
                    None,
                    f"--save {save}",
                    f"is not a Vantage scene ({exc}), and autosaving would overwrite it",
                    "choose another file for --save, or move this one away",
                ) from None
            kept = set_aside(save)
            if warn is not None:
                warn(
                    f"the save file does not read ({exc}); kept it as {kept} and started "
                    f"from {scene_arg or 'the bundled demo'}"
                )
    if scene_arg:
        with unknown_field_notes() as notes:  # the save file's were said when it was opened
            scene = load_scene(scene_arg)
        for note in notes:
            if warn is not None:
                warn(note)
        return scene, scene_arg
    return load_scene(demo_scene_path()), "bundled demo"


def save_path_problem(save: Path) -> str | None:
    """Why `save` cannot be the autosave file (None: it can), checked before anything is
    read or moved: otherwise every autosave of the session would fail, in the log only."""
    from vantage.app.cli.output import check_output

    if save.is_dir():
        return f"--save {save}: is a folder; give a file in it, e.g. --save {save / DEFAULT_SAVE}"
    if save.exists() and not save.is_file():
        return f"--save {save}: is not a regular file; choose a .json file"
    try:  # the folder exists and takes a new file (the autosave writes one, then renames it)
        check_output(str(save))
    except OSError as exc:
        return f"--save {save}: {exc.strerror}; choose another file"
    if save.exists() and not os.access(save, os.W_OK):
        return f"--save {save}: the file is read-only; make it writable or choose another"
    return None


def meant_as_scene(path: Path) -> bool:
    """Whether an unreadable save file is one of ours to move aside: a JSON file that says it
    is a `vantage-scene`, or a `.json` text file that does not parse (a slip made by hand).
    Anything else is the user's other file, and is left where it is."""
    from vantage.core.io import MAX_FILE_BYTES
    from vantage.core.io.scene_file import SCENE_FORMAT

    try:
        if path.stat().st_size > MAX_FILE_BYTES:
            return False  # far larger than any scene: a video, an archive
        raw = path.read_bytes()
    except OSError:
        return False
    try:
        data = json.loads(raw.decode("utf-8-sig"))
    except UnicodeDecodeError:
        return False  # not text: a binary file of another kind
    except ValueError:
        return path.suffix.lower() == ".json" and b"\x00" not in raw[:MEANT_AS_SCENE_BYTES]
    return isinstance(data, dict) and data.get("format") == SCENE_FORMAT


def set_aside(path: Path) -> Path:
    """Rename `path` to `path.bad` (or `.bad.1`, `.bad.2`, ... so no earlier one is lost)."""
    target = path.with_name(path.name + ".bad")
    k = 0
    while target.exists():
        k += 1
        target = path.with_name(f"{path.name}.bad.{k}")
    path.rename(target)
    return target


def run(
    args: argparse.Namespace,
    *,
    ready: threading.Event | None = None,
    stop: threading.Event | None = None,
) -> int:
    """Serve until interrupted (or `stop` is set); 2 on bad input or a busy port."""
    from vantage.app.ports import port_is_free
    from vantage.app.server import PortInUseError, VantageApp
    from vantage.core.io import VantageInputError

    save = Path(args.save)
    max_mb = getattr(args, "max_video_mb", None)
    if max_mb is not None:
        if not max_mb > 0:
            print(f"vantage serve: --max-video-mb: must be > 0, got {max_mb}", file=sys.stderr)
            return 2
        os.environ["VANTAGE_MAX_VIDEO_MB"] = str(max_mb)  # read by the Video panel

    def warn(text: str) -> None:
        print(f"vantage serve: warning: {text}", file=sys.stderr)

    # Every argument is checked before the save file is read or moved aside.
    if not 0 <= args.port < 65536:
        print(
            f"vantage serve: --port: {args.port} is not a port number (1..65535, or 0 for any "
            "free port)",
            file=sys.stderr,
        )
        return 2
    if args.port and not port_is_free(args.host, args.port):
        print(
            f"vantage serve: port {args.port} on {args.host} is already in use (try another "
            "--port or stop the other server)",
            file=sys.stderr,
        )
        return 2
    problem = save_path_problem(save)
    if problem is not None:
        print(f"vantage serve: {problem}", file=sys.stderr)
        return 2
    try:
        scene, origin = choose_scene(args.scene, save, warn=warn)
    except VantageInputError as exc:
        print(f"vantage serve: {exc}", file=sys.stderr)
        return 2
    from vantage.core.exchange.floor_swap import off_floor_warnings

    for text in off_floor_warnings(scene):
        warn(f"{origin}: {text}")
    try:
        app = VantageApp(
            scene,
            host=args.host,
            port=args.port,
            save_path=save,
            env_map=bool(getattr(args, "env_map", False)),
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
            "Vantage: first run of this design's model after an install or an edit of core/: "
            "compiling the optimizer (1 to 2 minutes on two cores, once); the page is usable "
            "meanwhile",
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
