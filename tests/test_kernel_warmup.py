"""The set-up's kernel warm-up (`vantage.app.kernel_warmup`): both parts run on the demo.

setup.sh only warns when a part fails (the kernels then compile on first use), so a change to
the optimizer's signatures that broke a part would go unnoticed there: it fails here instead.
"""

from __future__ import annotations

import subprocess
import sys

import pytest

from vantage.app import kernel_warmup


@pytest.mark.parametrize("part", kernel_warmup.PARTS)
def test_each_part_runs_on_the_demo(part):
    done = subprocess.run(
        [sys.executable, "-m", "vantage.app.kernel_warmup", part],
        capture_output=True,
        text=True,
        timeout=900,  # a cold cache compiles for minutes
        check=False,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    assert "Traceback" not in done.stderr


def test_an_unknown_part_is_refused_with_the_choices(capsys):
    assert kernel_warmup.main(["everything"]) == 2
    assert "search|proof" in capsys.readouterr().err
    with pytest.raises(ValueError, match="search, proof"):
        kernel_warmup.run("everything")


@pytest.mark.parametrize(
    ("part", "planar_step", "mounted_step"),
    [("search", "_planar_search", "optimize"), ("proof", "_position_proof", "_position_proof")],
)
def test_each_part_also_reaches_the_paper_planar_model(
    monkeypatch, part, planar_step, mounted_step
):
    """The planar model's level kernels are functions of their own: a warm-up that skipped them
    left a user's first planar design compiling for a minute and a half (and both CI workers
    compiling them at once). Its map goes with the search part, its proof with the proof part."""
    import vantage.core.optimize.placement as placement
    from vantage.core.io.demo import demo_scene
    from vantage.core.kernels.problem import build_problem

    levels: list[tuple[str, bool]] = []

    def record(name):
        return lambda scene, *a, **k: levels.append((name, build_problem(scene).level))

    monkeypatch.setattr(placement, "optimize", record("optimize"))
    monkeypatch.setattr(kernel_warmup, "_planar_search", record("_planar_search"))
    monkeypatch.setattr(kernel_warmup, "_position_proof", record("_position_proof"))
    kernel_warmup.run(part)
    assert (mounted_step, False) in levels and (planar_step, True) in levels, levels
    assert not build_problem(demo_scene()).level  # the demo itself is the mounted model


def test_the_planar_steps_run_on_the_demo():
    # For real (the kernels are warm in a test run): the steps above must not be stubs that pass.
    from vantage.core.io.demo import demo_scene

    planar = kernel_warmup.planar_model(demo_scene())
    kernel_warmup._planar_search(planar)
    kernel_warmup._position_proof(planar)
