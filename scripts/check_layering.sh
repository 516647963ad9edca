#!/usr/bin/env bash
# Checks the library layering: every project include in a library's folder names
# the library itself or one below it, and only the files built into
# libregnet_learned.so (the sources of regnet_nn_torch and regnet_learned in
# core/nn/CMakeLists.txt and core/methods/CMakeLists.txt) include LibTorch or
# the core/nn headers that include it. Prints each offending line and exits 1
# if there is one.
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
  [tools]="core/util core/geometry core/solver core/nn core/methods core/eval loaders/io loaders/synth viz"
)
# The sources of a CMake target: the lines after `add_library(TARGET ...` up
# to the closing parenthesis, prefixed with the folder.
target_sources() {
  sed -n "/^add_library($2[ )]/,/)/p" "$1/CMakeLists.txt" |
    grep -oE '[A-Za-z0-9_]+\.cc' | sed "s|^|$1/|"
}
learned_files="$(target_sources core/nn regnet_nn_torch | tr '\n' ' ')"
learned_files+="$(target_sources core/methods regnet_learned | tr '\n' ' ')"
torch_headers="$(grep -lE '^#include <(torch|ATen|c10)/' core/nn/*.h | tr '\n' ' ')"
# An include of LibTorch or of one of those headers.
torch_include='^#include (<(torch|ATen|c10)/|"('"$(tr ' ' '|' <<<"${torch_headers% }")"')")'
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
  # LibTorch, or a core/nn header that includes it, outside the learned
  # library's files.
  for file in "$lib"/*.h "$lib"/*.cc; do
    [[ -e "$file" ]] || continue
    [[ " $learned_files $torch_headers " == *" $file "* ]] && continue
    if grep -HnE "$torch_include" "$file"; then
      echo "layering: $file includes LibTorch (only the files of" \
        "libregnet_learned.so may)"
      status=1
    fi
  done
done
exit $status
