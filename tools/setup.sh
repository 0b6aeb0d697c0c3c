#!/usr/bin/env bash
# Set up Vantage on a fresh machine: the Python packages; with --test also the test extras and
# Debian's chromium for the real-browser tests. Safe to run again (it skips what is there).
#
# Which Python: $PYTHON if set, else python3. If that interpreter is "externally managed"
# (PEP 668: Debian's and Ubuntu's system Python refuse `pip install` with
# externally-managed-environment), or a .venv from an earlier run is here, everything goes into
# the virtual environment ./.venv instead (created if missing). Either way `tools/vantage`
# runs the installed command, and `source .venv/bin/activate` puts `vantage` on PATH when a
# .venv is used. Inside an active virtual environment nothing new is created.
set -euo pipefail
cd "$(dirname "$0")/.."

PY="${PYTHON:-python3}"
if ! command -v "$PY" >/dev/null 2>&1; then
    echo "error: $PY not found; install Python 3.11 or newer (or set PYTHON=...)" >&2
    exit 1
fi

# True when $1 is a system interpreter that refuses pip installs (PEP 668): an
# EXTERNALLY-MANAGED file in its standard library directory, and not already inside a venv.
externally_managed() {
    "$1" - <<'PYCODE'
import os, sys, sysconfig
marker = os.path.join(sysconfig.get_path("stdlib"), "EXTERNALLY-MANAGED")
in_venv = sys.prefix != sys.base_prefix
sys.exit(0 if os.path.exists(marker) and not in_venv else 1)
PYCODE
}

if [[ -x .venv/bin/python ]] || externally_managed "$PY"; then
    if [[ ! -x .venv/bin/python ]]; then
        echo "$PY is externally managed (PEP 668): installing into a virtual environment, .venv" >&2
        if ! "$PY" -m venv .venv; then
            echo "error: could not create .venv; on Debian/Ubuntu: sudo apt-get install python3-venv" >&2
            exit 1
        fi
    fi
    PY="$PWD/.venv/bin/python"
    export PATH="$PWD/.venv/bin:$PATH"
    export VIRTUAL_ENV="$PWD/.venv"
fi

# Compile the optimizer's numba kernels now, once, with a word about it: on an empty cache the
# first optimisation takes minutes (about 2 on a fast two-core machine, 8 on a slow one), which
# would otherwise look like a hang. numba compiles on one core, so two processes compile side by
# side (vantage.app.kernel_warmup: the demo's optimisation, and the position proof).
warm_kernels() {
    if "$PY" -c "import sys, vantage.core.jit_cache as j; sys.exit(0 if j.is_warm() else 1)" 2>/dev/null; then
        return
    fi
    echo "compiling the optimizer's kernels (once per install, 2-8 minutes on two cores)..." >&2
    local started=$SECONDS search proof log_search log_proof failed=0
    log_search=$(mktemp)
    log_proof=$(mktemp)
    "$PY" -m vantage.app.kernel_warmup search >"$log_search" 2>&1 &
    search=$!
    "$PY" -m vantage.app.kernel_warmup proof >"$log_proof" 2>&1 &
    proof=$!
    warmup_pids="$search $proof"  # stopped by on_exit if set-up ends early (Ctrl-C)
    local next=30
    while kill -0 "$search" 2>/dev/null || kill -0 "$proof" 2>/dev/null; do
        sleep 1
        if ((SECONDS - started >= next)); then
            echo "  ... still compiling ($((SECONDS - started)) s)" >&2
            next=$((next + 30))
        fi
    done
    if ! wait "$search"; then failed=1; tail -5 "$log_search" >&2; fi
    if ! wait "$proof"; then failed=1; tail -5 "$log_proof" >&2; fi
    warmup_pids=""
    rm -f "$log_search" "$log_proof"
    if [[ $failed -ne 0 ]]; then
        echo "warning: a warm-up part failed; kernels will compile on first use" >&2
    else
        echo "kernels compiled in $(( SECONDS - started )) s" >&2
    fi
}

# Debian's chromium for the browser tests, installed in the background while pip and the
# compiler work (it needs the network and the disk, they need the CPU).
chromium_pid=""
chromium_log=""
start_chromium_install() {
    if command -v chromium >/dev/null 2>&1; then
        return
    fi
    echo "installing Debian's chromium for the browser tests (in the background)..." >&2
    local sudo_cmd=""
    if [[ $(id -u) -ne 0 ]]; then
        # A password, if sudo wants one, is asked now in the foreground; the background job
        # never prompts (-n: it fails into its log instead).
        sudo -n true 2>/dev/null || sudo -v
        sudo_cmd="sudo -n"
    fi
    chromium_log=$(mktemp)
    (
        $sudo_cmd apt-get update -qq \
            && $sudo_cmd env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium
    ) >"$chromium_log" 2>&1 </dev/null &
    chromium_pid=$!
}

finish_chromium_install() {
    if [[ -z "$chromium_pid" ]]; then
        return
    fi
    local pid=$chromium_pid
    chromium_pid=""
    if ! wait "$pid"; then
        echo "error: installing chromium with apt-get failed:" >&2
        tail -20 "$chromium_log" >&2
        rm -f "$chromium_log"
        exit 1
    fi
    rm -f "$chromium_log"
    if ! command -v chromium >/dev/null 2>&1; then
        echo "error: apt-get installed chromium but no 'chromium' command is on PATH" >&2
        exit 1
    fi
}

# If set-up ends early (a failed pip install, Ctrl-C), stop the compiler processes (background
# jobs ignore Ctrl-C) and say where apt-get, which must not be interrupted, writes.
warmup_pids=""
on_exit() {
    if [[ -n "$warmup_pids" ]]; then
        kill $warmup_pids 2>/dev/null || true
    fi
    if [[ -n "$chromium_pid" ]] && kill -0 "$chromium_pid" 2>/dev/null; then
        echo "note: apt-get is still installing chromium in the background (log: $chromium_log)" >&2
    fi
}
trap on_exit EXIT
trap 'exit 130' INT TERM

where() {
    if [[ "$PY" == "$PWD/.venv/bin/python" ]]; then
        echo "installed into .venv: run tools/vantage (or 'source .venv/bin/activate', then vantage)" >&2
    fi
}

if [[ "${1:-}" != "--test" ]]; then
    "$PY" -m pip install --quiet --disable-pip-version-check -e .
    warm_kernels
    where
    exit 0
fi

start_chromium_install
"$PY" -m pip install --quiet --disable-pip-version-check -e ".[test]"
warm_kernels
finish_chromium_install
where
