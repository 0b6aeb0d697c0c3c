#!/usr/bin/env bash
# The one test command, for people and for CI alike: the lint and format checks, the type check
# (tools/typecheck.sh: mypy on core/ and app/), then the whole test suite on two workers. Arguments go to pytest (e.g. `bash tools/test.sh -m "not browser"`).
# Uses the project's virtual environment when tools/setup.sh made one (.venv), else python3.
set -euo pipefail
cd "$(dirname "$0")/.."
if [[ -x .venv/bin/python ]]; then
    export PATH="$PWD/.venv/bin:$PATH"
fi
python3 -m ruff check .
python3 -m ruff format --check .
bash tools/typecheck.sh
# Two workers (pytest-xdist), whole files to a worker so that module fixtures (a server, a
# solved scene) are built once. VANTAGE_TEST_WORKERS=0 runs in this process (for pdb).
python3 -m pytest -q -n "${VANTAGE_TEST_WORKERS:-2}" --dist loadfile "$@"
