"""`vantage serve` start-up: which design opens, and a busy port is an error, not a move."""

from __future__ import annotations

import argparse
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
