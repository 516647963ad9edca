#!/usr/bin/env bash
# The built `regnet` loads LibTorch only for what runs a network: `help`,
# `info`, `synth`, `convert` and classical registration never map it (the
# dynamic loader's own log, LD_DEBUG=libs), training and a learned method do,
# and a missing libregnet_learned.so fails the learned command with the path
# and the loader's reason while classical methods keep working. `help` loads
# none of the commands' libraries; `info` on a DeMoN file loads neither
# OpenImageIO (only EXR depth files, `convert` to a directory, need it) nor
# VTK nor Open3D.
# Usage: libtorch_on_demand_test.sh REGNET_EXECUTABLE
set -euo pipefail
regnet=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
failures=0

# run NAME EXPECT(torch|no-torch) ARGS...: runs `regnet ARGS...` with the
# loader's log in $tmp/NAME.ld.* and checks whether LibTorch was loaded.
run() {
  local name=$1 expect=$2
  shift 2
  if ! LD_DEBUG=libs LD_DEBUG_OUTPUT="$tmp/$name.ld" "$regnet" "$@" \
      >"$tmp/$name.out" 2>&1; then
    echo "FAIL $name: regnet $* exited non-zero:"
    cat "$tmp/$name.out"
    failures=$((failures + 1))
    return
  fi
  local loaded=no-torch
  if grep -qs "calling init: .*libtorch_cpu" "$tmp/$name.ld".*; then
    loaded=torch
  fi
  if [[ $loaded != "$expect" ]]; then
    echo "FAIL $name: expected $expect, got $loaded (regnet $*)"
    failures=$((failures + 1))
  else
    echo "ok   $name: $loaded"
  fi
}

# expect_library NAME PATTERN yes|no: whether run NAME loaded a library whose
# path matches PATTERN.
expect_library() {
  local got=no
  if grep -qs "calling init: .*$2" "$tmp/$1.ld".*; then got=yes; fi
  if [[ $got != "$3" ]]; then
    echo "FAIL $1: $2 loaded: expected $3, got $got"
    failures=$((failures + 1))
  else
    echo "ok   $1: $2 loaded: $got"
  fi
}

# Every listed command runs from the library the launcher opens for it.
for command in $("$regnet" help | sed -n 's/^  \([a-z-]*\) .*/\1/p'); do
  [[ $command == help || $command == version ]] && continue
  if ! "$regnet" "$command" --help >"$tmp/help.out" 2>&1 ||
      ! grep -q "Usage: regnet $command" "$tmp/help.out"; then
    echo "FAIL $command --help:"
    cat "$tmp/help.out"
    failures=$((failures + 1))
  fi
done

data=$tmp/s.h5
run help no-torch help
run synth no-torch synth --out "$data" --pairs 2 --size 128x96 --quiet
run info no-torch info "$data"
run convert no-torch convert "$data" --to "$tmp/dir"
run info-dir no-torch info "$tmp/dir"
expect_library help libregnet_commands no
expect_library help libopencv_core no
expect_library info libOpenImageIO no
expect_library info libvtkRenderingCore no
expect_library info libOpen3D no
expect_library info libregnet_data_commands yes
expect_library convert libOpenImageIO yes
expect_library info-dir libOpenImageIO yes
for method in conventional sift-pnp opencv-rgbd sift-pnp+conventional; do
  run "register-$method" no-torch register "$data" --method "$method" --quiet
done
run train torch train --config tiny --synth 2 --stage-steps 1,0,0,0 \
  --batch 2 --val-fraction 0 --checkpoint-every 0 --quiet --out "$tmp/m.pt"
run register-regnet torch register "$data" --method regnet \
  --model "$tmp/m.pt" --quiet
run register-composed torch register "$data" --method conventional+regnet \
  --model "$tmp/m.pt" --quiet

# A missing library: the learned command names it and dlerror()'s reason.
missing=/nonexistent/libregnet_learned.so
if REGNET_LEARNED_LIBRARY=$missing "$regnet" register "$data" --method regnet \
    --model "$tmp/m.pt" --quiet >"$tmp/missing.out" 2>&1; then
  echo "FAIL missing: the learned method ran without its library"
  failures=$((failures + 1))
elif ! grep -q "cannot load $missing: .*cannot open shared object file" \
    "$tmp/missing.out"; then
  echo "FAIL missing: unclear message:"
  cat "$tmp/missing.out"
  failures=$((failures + 1))
else
  echo "ok   missing: $(head -c 200 "$tmp/missing.out")"
fi
if ! REGNET_LEARNED_LIBRARY=$missing "$regnet" register "$data" \
    --method conventional --quiet >"$tmp/missing_classical.out" 2>&1; then
  echo "FAIL missing-classical: conventional failed without the library"
  cat "$tmp/missing_classical.out"
  failures=$((failures + 1))
else
  echo "ok   missing-classical"
fi
exit $((failures > 0))
