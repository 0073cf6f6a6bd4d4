#!/usr/bin/env bash
# Formatting as a habit: every C++ line changed since the format base (.clang-format-base, the
# commit from which the rule holds; or the commit given as $1) must be as clang-format-14 writes it
# with the repository's .clang-format. Lines nobody touched are left as they are. Prints the diff
# that would fix the lines and exits 1 if any are off; skips (exit 0, saying so) in a clone that
# does not have the base commit (a shallow clone).
set -euo pipefail
cd "$(dirname "$0")/.."
base=${1:-$(tr -d '[:space:]' < .clang-format-base)}
if ! git rev-parse -q --verify "${base}^{commit}" >/dev/null; then
  echo "check_format: the format base ${base} is not in this clone; skipped"
  exit 0
fi
formatter=$(command -v clang-format-14 || command -v clang-format)
out=$(git clang-format-14 --binary "$formatter" --diff --extensions cc,h "$base" -- . 2>&1 || true)
if grep -q '^diff --git\|^@@' <<<"$out"; then
  echo "$out"
  echo "check_format: C++ lines changed since ${base:0:12} are not formatted (.clang-format);"
  echo "check_format: fix them with: git clang-format-14 ${base:0:12}"
  exit 1
fi
echo "check_format: the C++ lines changed since ${base:0:12} are formatted"
