"""`vantage optimize` / `vantage evaluate` (DESIGN.md section 5): outputs, round trip, bad input."""

from __future__ import annotations

import copy
import json
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from vantage.app.cli import main
from vantage.core.io import validate_against_schema

SCENE = {
    "format": "vantage-scene",
    "version": 1,
    "name": "CLI test",
    "floor": {"outline": [[0, 0], [12, 0], [12, 10], [0, 10]]},
    "sensor": {
        "focal_length_mm": 4.0,
        "sensor_diagonal_mm": 6.0,
        "aspect_ratio": 1.7778,
        "resolution_px": [1920, 1080],
    },
    "cameras": {"count": 2, "mount_height_m": 2.7},
    "paths": [
        {"id": "hall", "start": [2, 3], "end": [6, 3], "weight": 2.0},
        {"id": "door", "start": [8, 8], "end": [9.5, 6.5], "weight": 1.0},
    ],
}

PLACEMENTS = {
    "format": "vantage-placements",
    "version": 1,
    "cameras": [{"id": "c1", "position": [4.0, 8.0, 2.7], "yaw_deg": -90.0, "pitch_deg": -15.0}],
}


def write(path: Path, doc) -> str:
    path.write_text(doc if isinstance(doc, str) else json.dumps(doc), encoding="utf-8")
    return str(path)


@pytest.fixture(scope="module")
def optimized(tmp_path_factory):
    d = tmp_path_factory.mktemp("cli")
    scene = write(d / "scene.json", SCENE)
    out = d / "out.json"
    assert main(["optimize", scene, "-o", str(out)]) == 0
    return scene, out, json.loads(out.read_text(encoding="utf-8"))


def test_optimize_writes_valid_placements(optimized):
    _, _, doc = optimized
    validate_against_schema(doc, "vantage-placements")  # raises on any violation
    assert doc["format"] == "vantage-placements" and doc["version"] == 1
    assert doc["scene"] == "CLI test"
    assert len(doc["cameras"]) == 2  # the scene's count
    assert [p["id"] for p in doc["paths"]] == ["hall", "door"]
    assert doc["objective"]["kind"] == "best"
    assert 0 < doc["objective"]["normalized"] <= 1
    assert doc["objective"]["normalized"] == pytest.approx(doc["objective"]["value"] / 3.0)
    for cam in doc["cameras"]:
        assert cam["position"][2] == 2.7


def test_evaluate_reproduces_optimize_exactly(optimized, tmp_path):
    scene, out, doc = optimized
    again = tmp_path / "again.json"
    assert main(["evaluate", scene, str(out), "-o", str(again)]) == 0
    redo = json.loads(again.read_text(encoding="utf-8"))
    validate_against_schema(redo, "vantage-placements")
    for key in ("objective", "cameras", "paths"):
        assert redo[key] == doc[key], key


def test_evaluate_to_stdout_logs_to_stderr(tmp_path, capsys):
    scene = write(tmp_path / "scene.json", SCENE)
    placements = write(tmp_path / "p.json", PLACEMENTS)
    assert main(["evaluate", scene, placements]) == 0
    captured = capsys.readouterr()
    doc = json.loads(captured.out)
    validate_against_schema(doc, "vantage-placements")
    assert [c["id"] for c in doc["cameras"]] == ["c1"]
    # Lens fields default to the scene's sensor.
    assert doc["cameras"][0]["focal_length_mm"] == 4.0
    assert doc["cameras"][0]["pitch_deg"] == -15.0
    assert captured.err.strip() and "objective" in captured.err


def test_fields_given_and_not_read_are_warned_and_the_run_goes_on(tmp_path, capsys):
    scene_doc = copy.deepcopy(SCENE)
    scene_doc["sensor"]["focal_lenght_mm"] = 8.0  # misspelt: the lens stays 4 mm
    scene = write(tmp_path / "typo.json", scene_doc)
    placements_doc = copy.deepcopy(PLACEMENTS)
    placements_doc["cameras"][0]["pitch_dg"] = -30.0  # misspelt: the pitch stays -15
    placements = write(tmp_path / "p.json", placements_doc)
    assert main(["evaluate", scene, placements, "-o", str(tmp_path / "out.json")]) == 0
    err = capsys.readouterr().err
    assert (
        f"warning: {scene}: sensor.focal_lenght_mm: not a field Vantage reads: did you mean "
        "'focal_length_mm'?"
    ) in err
    assert f"warning: {placements}: cameras[0].pitch_dg:" in err and "'pitch_deg'?" in err
    out = json.loads((tmp_path / "out.json").read_text())
    assert out["cameras"][0]["pitch_deg"] == -15.0 and out["cameras"][0]["focal_length_mm"] == 4.0
    assert main(["evaluate", write(tmp_path / "ok.json", SCENE), placements]) == 0
    assert "sensor." not in capsys.readouterr().err  # the clean scene says nothing


def test_placements_of_another_scene_or_off_the_floor_are_warned(tmp_path, capsys):
    scene = write(tmp_path / "scene.json", SCENE)  # "CLI test", floor 12 x 10 m
    doc = copy.deepcopy(PLACEMENTS)
    doc["scene"] = "Station concourse (demo)"
    doc["cameras"].append({"id": "far", "position": [500.0, 5.0, 3.0], "yaw_deg": 0.0})
    placements = write(tmp_path / "p.json", doc)
    assert main(["evaluate", scene, placements, "-o", str(tmp_path / "out.json")]) == 0
    err = capsys.readouterr().err
    assert (
        f"warning: {placements}: scene: these placements were made for 'Station concourse "
        "(demo)', the scene given is 'CLI test'"
    ) in err
    assert f"warning: {placements}: camera(s) outside the scene's floor: far (" in err
    # The same placements made for this scene, cameras on the floor (c1 at y = 8 of 10): quiet.
    doc["scene"] = "CLI test"
    doc["cameras"].pop()
    assert main(["evaluate", scene, write(tmp_path / "ok.json", doc)]) == 0
    assert "warning" not in capsys.readouterr().err


def test_optimize_options_cameras_and_sum(tmp_path, capsys):
    scene = write(tmp_path / "scene.json", SCENE)
    assert main(["optimize", scene, "--cameras", "2", "--objective", "sum"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["objective"]["kind"] == "sum"
    assert len(doc["cameras"]) == 2
    assert doc["cameras"][0]["position"] == doc["cameras"][1]["position"]  # the sum piles up


def test_optimize_prints_and_records_the_single_camera_proof(tmp_path, capsys):
    scene = write(tmp_path / "scene.json", SCENE)
    assert main(["optimize", scene, "--cameras", "1"]) == 0
    captured = capsys.readouterr()
    doc = json.loads(captured.out)
    gap = doc["optimality"]["single_camera_gap"]
    assert 0.0 <= gap <= 1e-3
    assert "proven: no single camera pose scores more than" in captured.err


def _mutated(fn):
    doc = copy.deepcopy(SCENE)
    fn(doc)
    return doc


BAD_SCENES = [
    ("missing field", _mutated(lambda d: d.pop("paths")), "paths"),
    (
        "wrong type",
        _mutated(lambda d: d["sensor"].__setitem__("focal_length_mm", "4")),
        "sensor.focal_length_mm",
    ),
    (
        "NaN",
        json.dumps(SCENE).replace('"start": [2, 3]', '"start": [NaN, 3]'),
        "paths[0].start[0]",
    ),
    (
        "negative length",
        _mutated(lambda d: d["sensor"].__setitem__("sensor_diagonal_mm", -6.0)),
        "sensor.sensor_diagonal_mm",
    ),
    (
        "negative height",
        _mutated(lambda d: d.__setitem__("subject", {"height_m": -1.8})),
        "subject.height_m",
    ),
    (
        "zero-length path",
        _mutated(lambda d: d["paths"][1].__setitem__("end", [8, 8])),
        "paths[1].end",
    ),
    ("unknown format", _mutated(lambda d: d.__setitem__("format", "vantage-scenery")), "format"),
    ("newer version", _mutated(lambda d: d.__setitem__("version", 2)), "version"),
    ("invalid JSON", json.dumps(SCENE)[:-20], "line 1"),
    ("not an object", "[1, 2, 3]", ""),
]


def _check_one_line_error(captured, file: str, field: str):
    assert captured.out == ""
    err = captured.err
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert file in lines[0]
    assert field in lines[0], (field, lines[0])


@pytest.mark.parametrize(("label", "doc", "field"), BAD_SCENES, ids=[b[0] for b in BAD_SCENES])
@pytest.mark.parametrize("command", ["optimize", "evaluate"])
def test_bad_scene_exits_2_with_one_line(tmp_path, capsys, label, doc, field, command):
    scene = write(tmp_path / "scene.json", doc)
    placements = write(tmp_path / "p.json", PLACEMENTS)
    argv = ["optimize", scene] if command == "optimize" else ["evaluate", scene, placements]
    assert main(argv) == 2
    _check_one_line_error(capsys.readouterr(), scene, field)


def _bad_camera(fn):
    doc = copy.deepcopy(PLACEMENTS)
    fn(doc["cameras"][0])
    return doc


BAD_PLACEMENTS = [
    ("missing yaw", _bad_camera(lambda c: c.pop("yaw_deg")), "cameras[0].yaw_deg"),
    ("wrong type", _bad_camera(lambda c: c.__setitem__("position", "here")), "cameras[0].position"),
    (
        "NaN",
        json.dumps(PLACEMENTS).replace('"yaw_deg": -90.0', '"yaw_deg": NaN'),
        "cameras[0].yaw_deg",
    ),
    (
        "negative focal length",
        _bad_camera(lambda c: c.__setitem__("focal_length_mm", -4.0)),
        "cameras[0].focal_length_mm",
    ),
    ("unknown format", {**PLACEMENTS, "format": "vantage-scene"}, "format"),
    ("newer version", {**PLACEMENTS, "version": 99}, "version"),
    ("invalid JSON", '{"format": "vantage-placements", "version": 1, "cameras": [', "line 1"),
]


@pytest.mark.parametrize(
    ("label", "doc", "field"), BAD_PLACEMENTS, ids=[b[0] for b in BAD_PLACEMENTS]
)
def test_bad_placements_exit_2_with_one_line(tmp_path, capsys, label, doc, field):
    scene = write(tmp_path / "scene.json", SCENE)
    placements = write(tmp_path / "p.json", doc)
    assert main(["evaluate", scene, placements]) == 2
    _check_one_line_error(capsys.readouterr(), placements, field)


def test_missing_file_exits_2(tmp_path, capsys):
    missing = str(tmp_path / "nope.json")
    assert main(["optimize", missing]) == 2
    _check_one_line_error(capsys.readouterr(), missing, "")


def test_real_entry_point_bad_file_no_traceback(tmp_path):
    scene = write(tmp_path / "scene.json", _mutated(lambda d: d.__setitem__("version", 2)))
    r = subprocess.run(
        [sys.executable, "-m", "vantage.app.cli", "optimize", scene],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 2
    assert r.stdout == ""
    assert "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    assert scene in r.stderr and "version" in r.stderr


@pytest.mark.parametrize(
    ("argv", "mentions"),
    [
        (["--help"], ["optimize", "evaluate"]),
        (["optimize", "--help"], ["SCENE", "--cameras", "--objective", "best", "sum", "-o"]),
        (["evaluate", "--help"], ["SCENE", "PLACEMENTS", "-o"]),
    ],
)
def test_help_exits_0_and_mentions_options(capsys, argv, mentions):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 0
    out = capsys.readouterr().out
    for word in mentions:
        assert word in out, word


def test_console_script_help():
    r = subprocess.run(
        [sys.executable, "-m", "vantage.app.cli", "--help"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0 and "optimize" in r.stdout and "evaluate" in r.stdout


def test_real_entry_point_flushes_all_output_before_its_fast_exit(tmp_path):
    # `run` skips the interpreter's teardown (os._exit): whatever was written to a pipe must
    # still arrive whole, and a file written with -o must be complete.
    demo = str(Path(__file__).resolve().parents[1] / "assets" / "demo_scene.json")
    cmd = [sys.executable, "-m", "vantage.app.cli", "optimize", demo, "--cameras", "1"]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert doc["format"] == "vantage-placements" and len(doc["cameras"]) == 1
    assert "proven" in r.stderr
    out = tmp_path / "p.json"
    r = subprocess.run([*cmd, "-o", str(out)], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0 and json.loads(out.read_text()) == doc


def _big_demo(tmp_path: Path) -> str:
    """The demo with its walks repeated, shifted, eight times: an optimisation of seconds."""
    demo = json.loads(
        (Path(__file__).resolve().parents[1] / "assets" / "demo_scene.json").read_text()
    )
    walks = []
    for k in range(8):
        for w in demo["paths"]:
            (ax, ay), (bx, by), dx, dy = w["start"], w["end"], 0.1 * k, -0.07 * k
            walks.append({**w, "id": f"{w['id']}~{k}", "start": [ax + dx, ay + dy],
                          "end": [bx + dx, by + dy]})  # fmt: skip
    demo["paths"] = walks
    return write(tmp_path / "big.json", demo)


def test_ctrl_c_during_optimize_stops_cleanly_with_130_and_no_output(tmp_path):
    # Python's KeyboardInterrupt inside numba's parallel kernels crashed the process
    # (segmentation fault, or a SystemError traceback): Ctrl-C is now a request the optimizer
    # takes between refinements (`vantage.app.cli.interrupt`).
    out = tmp_path / "p.json"
    cmd = [sys.executable, "-m", "vantage.app.cli", "optimize", _big_demo(tmp_path), "--cameras",
           "4", "-o", str(out)]  # fmt: skip
    proc = subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True)
    assert proc.stderr is not None
    seen = []
    for line in proc.stderr:  # the first phase line: it is inside the optimisation now
        seen.append(line)
        if line.startswith("... "):
            break
    assert seen and seen[-1].startswith("... "), "".join(seen)
    proc.send_signal(signal.SIGINT)
    rest = proc.stderr.read()
    assert proc.wait(60) == 130, "".join(seen) + rest
    assert rest.strip().splitlines()[-1] == "interrupted", rest
    assert "Traceback" not in rest and not out.exists()
    assert [p.name for p in tmp_path.iterdir()] == ["big.json"]  # no temporary file either


def test_optimize_reports_its_phases_on_long_runs_only(tmp_path, capsys, monkeypatch):
    # The rule under test is "phases once the run has taken PROGRESS_AFTER_S": an injected
    # clock decides how long the run took, so the machine's speed cannot flip the outcome.
    import itertools

    import vantage.app.cli.optimize as cli

    scene = write(tmp_path / "scene.json", SCENE)
    monkeypatch.setattr(cli, "clock", lambda: 100.0)  # no time passes: a quick run
    assert main(["optimize", scene, "-o", str(tmp_path / "quiet.json")]) == 0
    assert "..." not in capsys.readouterr().err  # a quick run says only its result
    ticks = itertools.count(100.0, cli.PROGRESS_AFTER_S)  # each look at the clock: one more step
    monkeypatch.setattr(cli, "clock", lambda: next(ticks))
    assert main(["optimize", scene, "-o", str(tmp_path / "loud.json")]) == 0
    phases = [line for line in capsys.readouterr().err.splitlines() if line.startswith("... ")]
    assert phases[0].startswith("... placing camera 1 of 2")
    assert any("restart 1 of 3 (best so far" in line for line in phases)
    assert any(line.startswith("... checking the team against the best") for line in phases)
    assert phases[-1].startswith("... re-placing the weakest cameras")
    # Reporting changes nothing about the result.
    assert (tmp_path / "quiet.json").read_text() == (tmp_path / "loud.json").read_text()


def test_optimize_says_when_it_compiles_first(tmp_path, capsys, monkeypatch):
    """A first planar design after set-up (which warms the mounted kernels only) compiles for
    a minute or two: the CLI says so before it goes quiet."""
    import vantage.app.cli.optimize as cli

    scene = write(tmp_path / "scene.json", SCENE)
    monkeypatch.setattr(cli, "kernels_to_compile", lambda scene: True)
    assert main(["optimize", scene, "--cameras", "1", "-o", str(tmp_path / "a.json")]) == 0
    assert "compiles its kernels first" in capsys.readouterr().err
    monkeypatch.setattr(cli, "kernels_to_compile", lambda scene: False)
    assert main(["optimize", scene, "--cameras", "1", "-o", str(tmp_path / "b.json")]) == 0
    assert "compiles" not in capsys.readouterr().err


def test_the_planar_model_needs_its_own_kernels(tmp_path, monkeypatch):
    import numba
    import scenes

    from vantage.app.cli.optimize import kernels_to_compile
    from vantage.core import jit_cache

    monkeypatch.setattr(numba.config, "CACHE_DIR", str(tmp_path / "cache"))
    ours = tmp_path / "cache" / jit_cache.numba_subdirectory(jit_cache._ROOT / "kernels")
    ours.mkdir(parents=True)
    walks = [scenes.Walk("w", (1.0, 1.0), (5.0, 1.0))]
    planar, mounted = scenes.planar_scene(walks), scenes.mounted_scene(walks)
    assert kernels_to_compile(planar) and kernels_to_compile(mounted)  # nothing cached
    (ours / "best_yaw.best_yaw-410.py311.nbi").write_bytes(b"")  # set-up's mounted kernels
    assert kernels_to_compile(planar) and not kernels_to_compile(mounted)
    (ours / "planar.level_best_yaw-149.py311.nbi").write_bytes(b"")
    assert not kernels_to_compile(planar)


def test_an_output_that_cannot_be_written_is_refused_before_the_work(tmp_path, capsys, monkeypatch):
    """A review waited out an optimisation to learn that -o could not be written (and that
    /proc/version "does not exist"): the output is tried first, each case named."""

    def no_work(*args, **kwargs):
        raise AssertionError("the optimisation ran before the output was checked")

    monkeypatch.setattr("vantage.core.optimize.optimize", no_work)
    scene = write(tmp_path / "scene.json", SCENE)
    afile = write(tmp_path / "pl.json", SCENE)
    locked = tmp_path / "locked"
    locked.mkdir()
    cases = [
        (f"{afile}/x.json", f"{afile} is a file, not a folder"),
        (str(tmp_path / "no" / "such" / "x.json"), "no such folder"),
        (str(tmp_path), "is a folder, not a file"),
    ]
    if Path("/proc/version").exists():  # a folder that takes no new file, even for root
        cases.append(("/proc/version", "cannot write in /proc"))
    for out, words in cases:
        assert main(["optimize", scene, "-o", out]) == 2, out
        err = capsys.readouterr().err
        assert words in err and out in err, err
