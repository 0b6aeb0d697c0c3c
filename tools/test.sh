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
# solved scene) are built once. VANTAGE_TEST_WORKERS=0 runs in this process (for pdb), as does
# an environment set up before pytest-xdist was a test extra (with a note to re-run set-up).
workers="${VANTAGE_TEST_WORKERS:-2}"
parallel=()
if [[ "$workers" != "0" ]]; then
    if python3 -c "import xdist" 2>/dev/null; then
        parallel=(-n "$workers" --dist loadfile)
    else
        echo "note: pytest-xdist is not installed, the tests run in one process" \
            "(bash tools/setup.sh --test installs it)" >&2
    fi
fi
python3 -m pytest -q "${parallel[@]}" "$@"
