#!/usr/bin/env bash
# Quick start: installs the dependencies, builds, and renders the bundled example into ./out.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install-deps.sh >/dev/null
./scripts/build.sh >/dev/null
./build/tofsim render examples/default/scene.toml -o out
