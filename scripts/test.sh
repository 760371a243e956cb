#!/usr/bin/env bash
# Installs the dependencies, builds, and runs the whole test suite (GoogleTest and the
# command-line tests) through CTest.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install-deps.sh
./scripts/build.sh
ctest --test-dir build --output-on-failure --timeout 600 -j "$(nproc)"
