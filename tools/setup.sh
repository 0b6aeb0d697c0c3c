#!/usr/bin/env bash
# Set up Vantage on a fresh machine: the Python packages; with --test also the test extras and
# Debian's chromium for the real-browser tests. Safe to run again (it skips what is there).
set -euo pipefail
cd "$(dirname "$0")/.."

# Compile the optimizer's numba kernels now, once, with a word about it: on an empty cache the
# first optimisation takes about 2 minutes on two cores, which would otherwise look like a hang.
warm_kernels() {
    if python3 -c "import sys, vantage.core.jit_cache as j; sys.exit(0 if j.is_warm() else 1)"; then
        return
    fi
    echo "compiling the optimizer's kernels (once per install, about 2 minutes on two cores)..." >&2
    local out
    out=$(mktemp)
    python3 -m vantage.app.cli optimize assets/demo_scene.json -o "$out" >/dev/null 2>&1 \
        || echo "warning: the warm-up run failed; kernels will compile on first use" >&2
    rm -f "$out"
}

if [[ "${1:-}" != "--test" ]]; then
    python3 -m pip install --quiet --disable-pip-version-check -e .
    warm_kernels
    exit 0
fi

python3 -m pip install --quiet --disable-pip-version-check -e ".[test]"
warm_kernels
if ! command -v chromium >/dev/null 2>&1; then
    echo "installing Debian's chromium for the browser tests..." >&2
    if [[ $(id -u) -eq 0 ]]; then SUDO=""; else SUDO="sudo"; fi
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq chromium >/dev/null
fi
