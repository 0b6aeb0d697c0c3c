"""The README's commands are the ones CI runs, and set-up copes with an externally managed Python.

Issue 14: the README's test command left out the ruff checks CI runs, and on Debian's system
Python the README's first command failed with externally-managed-environment (PEP 668).
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def _readme_commands() -> list[str]:
    text = (REPO / "README.md").read_text()
    blocks = re.findall(r"```bash\n(.*?)```", text, flags=re.S)
    return [line.strip() for block in blocks for line in block.splitlines() if line.strip()]


def test_the_readme_test_command_is_the_one_ci_runs():
    commands = _readme_commands()
    test_command = next(c for c in commands if "--test" in c)
    assert test_command == "bash tools/setup.sh --test && bash tools/test.sh"
    ci = (REPO / ".ci" / "run").read_text()
    assert "bash tools/setup.sh --test" in ci and "bash tools/test.sh" in ci
    assert "pytest" not in ci.split("bash tools/test.sh")[0].split("\n", 5)[-1]  # one place
    script = (REPO / "tools" / "test.sh").read_text()
    for step in ("ruff check .", "ruff format --check .", "tools/typecheck.sh", "pytest -q"):
        assert step in script, step


def test_the_readme_start_command_works_with_or_without_a_venv():
    commands = _readme_commands()
    assert "bash tools/setup.sh && tools/vantage serve" in commands
    out = subprocess.run(
        ["bash", str(REPO / "tools" / "vantage"), "--help"],
        capture_output=True,
        text=True,
        check=False,
        env={"PATH": f"{Path(sys.executable).parent}:/usr/bin:/bin", "PYTHON": sys.executable},
    )
    assert out.returncode == 0, out.stderr
    assert "usage: vantage" in out.stdout


def _externally_managed(python: str) -> bool:
    """The set-up script's own test, run on `python`."""
    function = re.search(
        r"^externally_managed\(\) \{.*?^\}", (REPO / "tools" / "setup.sh").read_text(), re.S | re.M
    )
    assert function is not None
    code = subprocess.run(
        ["bash", "-c", f"{function.group(0)}\nexternally_managed {python}"], check=False
    ).returncode
    return code == 0


def test_setup_detects_an_externally_managed_python():
    debian = Path("/usr/bin/python3")
    stdlib = subprocess.run(
        [str(debian), "-c", "import sysconfig; print(sysconfig.get_path('stdlib'))"],
        capture_output=True,
        text=True,
        check=False,
    ) if debian.exists() else None  # fmt: skip
    if stdlib is None or not (Path(stdlib.stdout.strip()) / "EXTERNALLY-MANAGED").exists():
        pytest.skip("no externally managed /usr/bin/python3 here (Debian's system Python)")
    assert _externally_managed(str(debian))
    # This test's own interpreter runs in a virtual environment (or a non-system Python):
    # there set-up installs in place and creates nothing.
    if sys.prefix != sys.base_prefix:
        assert not _externally_managed(sys.executable)


def test_setup_installs_into_a_venv_on_debians_python(tmp_path):
    """The script itself, run on Debian's /usr/bin/python3 (which refuses `pip install` with
    externally-managed-environment): it makes ./.venv, installs there, says so, and a second
    run reuses it. The project is a stand-in with no dependencies (a legacy setup.py, which
    the venv's own pip and setuptools install offline); the script is the real one."""
    debian = Path("/usr/bin/python3")
    if not debian.exists() or not _externally_managed(str(debian)):
        pytest.skip("no externally managed /usr/bin/python3 here (Debian's system Python)")
    if subprocess.run([str(debian), "-c", "import ensurepip, venv"], check=False).returncode:
        pytest.skip("Debian's python3-venv is not installed")
    (tmp_path / "tools").mkdir()
    (tmp_path / "tools" / "setup.sh").write_text((REPO / "tools" / "setup.sh").read_text())
    (tmp_path / "setup.py").write_text(
        'from setuptools import setup\nsetup(name="setup-probe", version="0", py_modules=[])\n'
    )
    env = {"PATH": "/usr/bin:/bin", "HOME": str(tmp_path), "PYTHON": str(debian)}
    env["PIP_NO_INDEX"] = "1"  # nothing may come from the network

    def setup() -> subprocess.CompletedProcess[str]:
        return subprocess.run(
            ["bash", str(tmp_path / "tools" / "setup.sh")],
            capture_output=True,
            text=True,
            check=False,
            env=env,
            cwd=tmp_path,
            timeout=120,
        )

    first = setup()
    assert first.returncode == 0, first.stderr
    assert "externally managed (PEP 668): installing into a virtual environment, .venv" in (
        first.stderr
    )
    assert "installed into .venv" in first.stderr
    assert "Traceback" not in first.stderr
    venv_python = tmp_path / ".venv" / "bin" / "python"
    listed = subprocess.run(
        [str(venv_python), "-m", "pip", "list"], capture_output=True, text=True, check=True
    ).stdout
    assert "setup-probe" in listed
    again = setup()
    assert again.returncode == 0, again.stderr
    assert "installing into a virtual environment" not in again.stderr  # .venv reused
