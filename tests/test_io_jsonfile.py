"""The atomic JSON writer on paths that are not plain files: symlinks, pipes, devices.

Renaming a temporary file over a device or a pipe replaces it with a regular file: as root,
`vantage optimize -o /dev/null` used to turn /dev/null into a file for the whole machine. A pipe
takes the same path through the writer as a device, without risking the machine's /dev/null
when the test fails.
"""

from __future__ import annotations

import json
import os
import stat
import threading

import pytest

from vantage.core.io._jsonfile import write_json_atomic

DOC = {"format": "vantage-placements", "version": 1, "value": 0.1 + 0.2}


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no named pipes on this platform")
def test_a_pipe_is_written_to_and_stays_a_pipe(tmp_path):
    fifo = tmp_path / "out.pipe"
    os.mkfifo(fifo)
    received: list[str] = []
    reader = threading.Thread(target=lambda: received.append(fifo.read_text()), daemon=True)
    reader.start()
    write_json_atomic(DOC, fifo)
    reader.join(30)
    assert stat.S_ISFIFO(os.stat(fifo).st_mode), "the pipe was replaced by a file"
    assert json.loads(received[0]) == DOC
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.pipe"]  # no stray temp file


def test_a_symlink_is_written_through(tmp_path):
    real = tmp_path / "real.json"
    real.write_text("{}")
    link = tmp_path / "link.json"
    link.symlink_to(real)
    write_json_atomic(DOC, link)
    assert link.is_symlink() and link.resolve() == real.resolve()
    assert json.loads(real.read_text()) == DOC


def test_a_plain_file_is_replaced_whole_and_keeps_its_mode(tmp_path):
    target = tmp_path / "p.json"
    target.write_text("old")
    os.chmod(target, 0o640)
    write_json_atomic(DOC, target)
    assert json.loads(target.read_text()) == DOC
    assert stat.S_IMODE(os.stat(target).st_mode) == 0o640


@pytest.mark.skipif(not os.path.exists("/dev/stdout"), reason="no /dev/stdout here")
def test_dev_stdout_reaches_the_pipe_it_names():
    """`-o /dev/stdout` leads through /proc/self/fd/1 to a pipe with no path of its own: the
    writer must open the name it was given, not a resolved path it cannot create files in."""
    import subprocess
    import sys

    code = (
        "from vantage.core.io._jsonfile import write_json_atomic; "
        f"write_json_atomic({DOC!r}, '/dev/stdout')"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout) == DOC
