"""The README's commands are the ones CI runs, and set-up copes with an externally managed Python.

Issue 14: the README's test command left out the ruff checks CI runs, and on Debian's system
Python the README's first command failed with externally-managed-environment (PEP 668).
"""

from __future__ import annotations

import os
import re
import shutil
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


def _setup_functions(*names: str) -> str:
    text = (REPO / "tools" / "setup.sh").read_text()
    out = ["chromium_pid=''", "chromium_log=''"]
    for name in names:
        function = re.search(rf"^{name}\(\) \{{.*?^\}}", text, re.S | re.M)
        assert function is not None, name
        out.append(function.group(0))
    return "\n".join(out)


@pytest.mark.parametrize("apt_works", [True, False])
def test_chromium_installs_in_the_background_and_a_failure_fails_setup(tmp_path, apt_works):
    """setup.sh's background apt-get: its result is waited for, and a failure stops set-up with
    apt's own words. apt-get is a stand-in here (no network, no root changes)."""
    if os.getuid() != 0:
        pytest.skip("the stand-in apt-get is run without sudo only as root")
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    fake = bin_dir / "apt-get"
    if apt_works:
        fake.write_text(
            f'#!/bin/sh\n[ "$1" = install ] && printf "#!/bin/sh\\n" > {bin_dir}/chromium'
            f" && chmod +x {bin_dir}/chromium\nexit 0\n"
        )
    else:
        fake.write_text("#!/bin/sh\necho 'E: Unable to locate package chromium' >&2\nexit 100\n")
    fake.chmod(0o755)
    # Only the tools the functions use are on PATH: a real chromium must not be found.
    for tool in ("sh", "mktemp", "tail", "rm", "chmod", "id", "cat", "env"):
        found = shutil.which(tool)
        assert found is not None, tool
        (bin_dir / tool).symlink_to(found)
    script = (
        "set -euo pipefail\n"
        + _setup_functions("start_chromium_install", "finish_chromium_install")
        + "\nstart_chromium_install\necho 'pip and the compiler run meanwhile'\n"
        + "finish_chromium_install\necho done\n"
    )
    out = subprocess.run(
        [shutil.which("bash") or "bash", "-c", script],
        capture_output=True,
        text=True,
        check=False,
        env={"PATH": str(bin_dir), "HOME": str(tmp_path)},
        timeout=60,
    )
    assert "in the background" in out.stderr
    if apt_works:
        assert out.returncode == 0, out.stderr
        assert out.stdout.splitlines() == ["pip and the compiler run meanwhile", "done"]
        assert (bin_dir / "chromium").exists()
    else:
        assert out.returncode == 1
        assert "installing chromium with apt-get failed" in out.stderr
        assert "Unable to locate package chromium" in out.stderr
        assert "done" not in out.stdout


@pytest.mark.parametrize("failing_part", [None, "proof"])
def test_the_warm_up_runs_both_parts_and_reports_a_failed_one(tmp_path, failing_part):
    """setup.sh's warm_kernels with a stand-in interpreter: both parts are started, both are
    waited for, and a failed part is named by its own last lines and a warning, not a crash."""
    fake = tmp_path / "python"
    fake.write_text(
        "#!/bin/sh\n"
        f'echo "$@" >> {tmp_path}/calls\n'
        'if [ "$1" = -c ]; then exit 1; fi\n'  # is_warm: no
        f'if [ "$3" = "{failing_part}" ]; then echo "boom in $3" >&2; exit 3; fi\n'
        "exit 0\n"
    )
    fake.chmod(0o755)
    script = (
        "set -euo pipefail\n"
        + _setup_functions("warm_kernels")
        + f"\nPY={fake}\nwarm_kernels\necho after\n"
    )
    out = subprocess.run(
        [shutil.which("bash") or "bash", "-c", script],
        capture_output=True,
        text=True,
        check=False,
        timeout=60,
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "after"
    calls = (tmp_path / "calls").read_text().splitlines()
    assert "-m vantage.app.kernel_warmup search" in calls
    assert "-m vantage.app.kernel_warmup proof" in calls
    assert "compiling the optimizer's kernels" in out.stderr
    if failing_part is None:
        assert "kernels compiled in" in out.stderr and "warning" not in out.stderr
    else:
        assert "boom in proof" in out.stderr
        assert "warning: a warm-up part failed; kernels will compile on first use" in out.stderr
