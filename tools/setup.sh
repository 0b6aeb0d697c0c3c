#!/usr/bin/env bash
# Set up Vantage on a fresh machine: the Python packages; with --test also the test extras and
# Debian's chromium for the real-browser tests. Safe to run again (it skips what is there).
set -euo pipefail
cd "$(dirname "$0")/.."

if [[ "${1:-}" != "--test" ]]; then
    python3 -m pip install --quiet --disable-pip-version-check -e .
    exit 0
fi

python3 -m pip install --quiet --disable-pip-version-check -e ".[test]"
if ! command -v chromium >/dev/null 2>&1; then
    echo "installing Debian's chromium for the browser tests..." >&2
    if [[ $(id -u) -eq 0 ]]; then SUDO=""; else SUDO="sudo"; fi
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq chromium >/dev/null
fi
