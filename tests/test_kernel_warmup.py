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
