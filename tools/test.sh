#!/usr/bin/env bash
# The one test command, for people and for CI alike: the lint and format checks, the type check
# (tools/typecheck.sh: mypy on core/ and app/), then the whole test suite. Arguments go to pytest (e.g. `bash tools/test.sh -m "not browser"`).
# Uses the project's virtual environment when tools/setup.sh made one (.venv), else python3.
set -euo pipefail
cd "$(dirname "$0")/.."
if [[ -x .venv/bin/python ]]; then
    export PATH="$PWD/.venv/bin:$PATH"
fi
python3 -m ruff check .
python3 -m ruff format --check .
bash tools/typecheck.sh
python3 -m pytest -q "$@"
