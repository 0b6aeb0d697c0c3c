"""`vantage serve` start-up: which design opens, and a busy port is an error, not a move."""

from __future__ import annotations

import argparse
import os
import re
import socket
from dataclasses import replace

from vantage.app.cli.serve import add_parser, choose_scene, run
from vantage.core.io import save_scene
from vantage.core.io.demo import demo_scene


def _args(*argv: str) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    add_parser(parser.add_subparsers(dest="command"))
    return parser.parse_args(["serve", *argv])


def test_defaults():
    args = _args()
    assert (args.scene, args.host, args.port, args.save) == (
        None,
        "127.0.0.1",
        8080,
        "vantage-project.json",
    )
    assert args.func is run


def test_save_file_wins_over_scene_and_demo(tmp_path):
    demo = demo_scene()
    scene_file = tmp_path / "scene.json"
    save_scene(replace(demo, name="From file"), scene_file)
    save = tmp_path / "project.json"
    assert choose_scene(None, save)[0].name == demo.name
    assert choose_scene(str(scene_file), save)[0].name == "From file"
    save_scene(replace(demo, name="Saved session"), save)
    scene, origin = choose_scene(str(scene_file), save)
    assert scene.name == "Saved session" and "restored" in origin


def test_busy_port_exits_2_with_a_message(tmp_path, capsys):
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        code = run(_args("--port", str(port), "--save", str(tmp_path / "p.json"), "--no-env-map"))
    assert code == 2
    assert f"port {port}" in capsys.readouterr().err


def test_bad_scene_file_exits_2(tmp_path, capsys):
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "vantage-scene", "version": 1}')
    assert run(_args(str(bad), "--save", str(tmp_path / "p.json"))) == 2
    assert "bad.json" in capsys.readouterr().err


def test_busy_port_prints_only_our_message(tmp_path, capfd):
    """viser, left to itself, takes the next port and prints its banner for it before our
    "already in use" (issue 14): the port is checked before viser starts."""
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        code = run(_args("--port", str(port), "--save", str(tmp_path / "p.json")))
    out, err = capfd.readouterr()
    assert code == 2
    assert "viser" not in out + err and "http://" not in out + err
    assert err.strip().splitlines() == [
        f"vantage serve: port {port} on 127.0.0.1 is already in use (try another --port or stop "
        "the other server)"
    ]


def test_an_unreadable_save_file_is_kept_aside_and_the_session_starts(tmp_path, capsys):
    """A save file the reader refuses (an older app wrote focal_length_mm: 0) no longer stops
    `serve`: it is kept as FILE.bad and the scene (or the demo) opens, with a warning."""
    save = tmp_path / "project.json"
    save.write_text(
        '{"format": "vantage-scene", "version": 1, "sensor": {"focal_length_mm": 0.0}, "paths": []}'
    )
    warned: list[str] = []
    scene, origin = choose_scene(None, save, warn=warned.append)
    assert scene.name == demo_scene().name and origin == "bundled demo"
    assert not save.exists()
    kept = tmp_path / "project.json.bad"
    assert "focal_length_mm" in kept.read_text()
    assert len(warned) == 1 and "project.json.bad" in warned[0]
    assert "sensor.focal_length_mm" in warned[0]
    # A second bad file does not overwrite the first one kept.
    save.write_text("{not json")
    choose_scene(None, save, warn=warned.append)
    assert (tmp_path / "project.json.bad.1").read_text() == "{not json"
    assert "focal_length_mm" in kept.read_text()


def test_serve_starts_on_a_bad_save_file_on_any_free_port(tmp_path, capsys):
    import threading

    save = tmp_path / "project.json"
    save.write_text('{"format": "vantage-scene", "version": 1, "sensor": {}, "paths": 3}')
    ready, stop = threading.Event(), threading.Event()
    result: list[int] = []

    def serve() -> None:
        result.append(run(_args("--port", "0", "--save", str(save)), ready=ready, stop=stop))
        ready.set()  # returned early: do not wait for a start that will not come

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    try:
        assert ready.wait(600), "the server did not start"
        assert not result, f"serve exited with {result}"
        err = capsys.readouterr().err
        # --port 0: the system picks a free port, and the banner names the one it picked.
        url = re.search(r"at http://127\.0\.0\.1:(\d+);", err)
        assert url is not None and int(url.group(1)) > 0, err
        socket.create_connection(("127.0.0.1", int(url.group(1))), timeout=5).close()
    finally:
        stop.set()
        thread.join(60)
    assert result == [0]
    assert "warning: the save file does not read" in err and "project.json.bad" in err


# --- what --save may touch (a review gave `--save /tmp`, and the folder was renamed) ---------


def test_a_folder_as_save_file_is_refused_and_left_alone(tmp_path, capsys):
    folder = tmp_path / "work"
    folder.mkdir()
    (folder / "notes.txt").write_text("mine")
    assert run(_args("--port", "0", "--save", str(folder))) == 2
    err = capsys.readouterr().err
    assert "is a folder" in err and "vantage-project.json" in err
    assert (folder / "notes.txt").read_text() == "mine"
    assert not (tmp_path / "work.bad").exists()


def test_a_file_of_another_kind_is_refused_and_left_alone(tmp_path, capsys):
    for name, content in (
        ("plan.pdf", b"%PDF-1.7\n\x00\x01\xff binary"),
        ("notes.txt", b"not a scene at all"),
        ("other.json", b'{"format": "vantage-placements", "version": 1, "cameras": []}'),
    ):
        path = tmp_path / name
        path.write_bytes(content)
        assert run(_args("--port", "0", "--save", str(path))) == 2, name
        err = capsys.readouterr().err
        assert "is not a Vantage scene" in err and "autosaving would overwrite it" in err, err
        assert path.read_bytes() == content, name
        assert not list(tmp_path.glob(name + ".bad*")), name


def test_nothing_is_moved_aside_before_the_other_arguments_are_checked(tmp_path, capsys):
    save = tmp_path / "broken.json"
    save.write_text("{not json")
    assert run(_args("--port", "99999", "--save", str(save))) == 2
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        assert run(_args("--port", str(taken.getsockname()[1]), "--save", str(save))) == 2
    assert save.read_text() == "{not json" and not list(tmp_path.glob("*.bad*"))
    capsys.readouterr()


def test_a_save_file_that_cannot_be_written_is_refused_up_front(tmp_path, capsys):
    missing = tmp_path / "no" / "such" / "p.json"
    assert run(_args("--port", "0", "--save", str(missing))) == 2
    assert "no such folder" in capsys.readouterr().err
    afile = tmp_path / "pl.json"
    afile.write_text("{}")
    assert run(_args("--port", "0", "--save", str(afile / "x.json"))) == 2
    assert "is a file, not a folder" in capsys.readouterr().err
    if os.path.isdir("/proc"):  # a folder that takes no new file, even for root
        assert run(_args("--port", "0", "--save", "/proc/p.json")) == 2
        assert "cannot write in /proc" in capsys.readouterr().err
