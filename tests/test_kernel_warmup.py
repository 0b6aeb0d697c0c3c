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


def test_the_proof_part_also_runs_the_paper_planar_model(monkeypatch):
    """The planar model's level kernels are functions of their own: a warm-up that skipped them
    left a user's first planar design compiling for a minute and a half (and both CI workers
    compiling them at once)."""
    from types import SimpleNamespace

    import vantage.core.optimize.certify as certify
    import vantage.core.optimize.placement as placement
    from vantage.core.io.demo import demo_scene
    from vantage.core.kernels.problem import build_problem

    searched = []
    monkeypatch.setattr(kernel_warmup, "_search", searched.append)
    monkeypatch.setattr(certify, "certify_single_camera", lambda *a, **k: SimpleNamespace(x=0, y=0))
    monkeypatch.setattr(placement, "refine", lambda *a, **k: None)
    kernel_warmup.run("proof")
    assert [build_problem(s).level for s in searched] == [True]
    planar = searched[0]
    assert planar.walks == demo_scene().walks and planar.view_check == "path"
    assert not build_problem(demo_scene()).level  # the search part's demo is the mounted model
