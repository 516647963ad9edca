#!/usr/bin/env bash
# Checks the library layering: every project include in a library's folder names
# the library itself or one below it, and only regnet_nn and regnet_methods
# include LibTorch. Prints each offending line and exits 1 if there is one.
set -euo pipefail
cd "$(dirname "$0")/.."
# folder: the folders its files may include from (besides itself).
declare -A allowed=(
  [core/util]=""
  [core/geometry]="core/util"
  [core/solver]="core/util core/geometry"
  [core/nn]="core/util core/geometry core/solver"
  [core/methods]="core/util core/geometry core/solver core/nn"
  [core/eval]="core/util core/geometry core/solver core/nn core/methods"
  [loaders/io]="core/util core/geometry"
  [loaders/synth]="core/util core/geometry"
  [viz]="core/util core/geometry core/solver"
)
status=0
for lib in "${!allowed[@]}"; do
  ok=" $lib ${allowed[$lib]} "
  while IFS= read -r line; do
    file=${line%%:*}
    inc=$(sed -E 's/.*#include "([^"]+)".*/\1/' <<<"$line")
    dir=$(dirname "$inc")
    if [[ "$ok" != *" $dir "* ]]; then
      echo "layering: $file includes $inc ($lib may include only:$ok)"
      status=1
    fi
  done < <(grep -HE '^#include "' "$lib"/*.h "$lib"/*.cc 2>/dev/null || true)
  case "$lib" in
    core/nn | core/methods) ;;
    *)
      if grep -HnE '^#include <(torch|ATen|c10)/' "$lib"/*.h "$lib"/*.cc 2>/dev/null; then
        echo "layering: $lib includes LibTorch (only core/nn and core/methods may)"
        status=1
      fi
      ;;
  esac
done
exit $status
