#!/usr/bin/env bash
# Type-check core/ and app/ as the packages they install as (vantage.core, vantage.app): mypy
# cannot follow setuptools' editable-install finder, so a temporary tree of symlinks gives it the
# installed layout. Settings in pyproject.toml's [tool.mypy].
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
tree="$(mktemp -d)"
trap 'rm -rf "$tree"' EXIT
mkdir -p "$tree/vantage"
for part in core app assets; do ln -s "$repo/$part" "$tree/vantage/$part"; done
cd "$tree"
python3 -m mypy --config-file "$repo/pyproject.toml" --cache-dir "$repo/.mypy_cache" \
    -p vantage.core -p vantage.app
