"""The kernels' worker threads wait passively unless the user says otherwise
(`vantage.core.jit_cache.configure_threads`): spinning workers made the optimizer 20x slower
beside a busy browser."""

from __future__ import annotations

import os
import subprocess
import sys

PROBE = "import os, vantage.core; print(os.environ.get('OMP_WAIT_POLICY'))"


def _policy(env: dict[str, str]) -> str:
    out = subprocess.run([sys.executable, "-c", PROBE], env=env, capture_output=True, text=True,
                         check=True)  # fmt: skip
    return out.stdout.strip()


def test_importing_the_core_asks_for_passive_waiting():
    env = {k: v for k, v in os.environ.items() if k != "OMP_WAIT_POLICY"}
    assert _policy(env) == "PASSIVE"


def test_a_users_own_policy_is_kept():
    assert _policy({**os.environ, "OMP_WAIT_POLICY": "ACTIVE"}) == "ACTIVE"
