#!/usr/bin/env bash
# clang-tidy (.clang-tidy) over the library, the program and the viewer, from the build's
# compile database (CMAKE_EXPORT_COMPILE_COMMANDS is on):
#   ./scripts/tidy.sh [BUILD_DIR] [FILE...]
# Slow over everything (each file is compiled again with the checks): name files to check a few.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
shift || true
[[ -f $build/compile_commands.json ]] || { echo "tidy.sh: no $build/compile_commands.json (build first)" >&2; exit 2; }
if (($#)); then files=("$@"); else mapfile -t files < <(git ls-files 'src/*.cpp' 'apps/*.cpp'); fi
status=0
for f in "${files[@]}"; do
  clang-tidy -p "$build" --quiet "$f" 2> /dev/null || status=1
done
exit $status
