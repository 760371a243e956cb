#!/usr/bin/env bash
# The project's C++ files through clang-format (.clang-format):
#   ./scripts/format.sh          formats them in place
#   ./scripts/format.sh --check  lists the files that are not formatted and fails (CI runs it)
set -euo pipefail
cd "$(dirname "$0")/.."
mapfile -t files < <(git ls-files '*.cpp' '*.h')
if [[ ${1:-} == --check ]]; then
  bad=0
  for f in "${files[@]}"; do
    if ! clang-format --dry-run --Werror "$f" > /dev/null 2>&1; then
      echo "not formatted: $f (./scripts/format.sh)"
      bad=1
    fi
  done
  exit $bad
fi
clang-format -i "${files[@]}"
