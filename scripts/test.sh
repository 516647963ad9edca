#!/usr/bin/env bash
# The README's test command: installs what is missing, builds, runs every test.
# Rendering tests need an X display (Debian's VTK has no offscreen backend): one
# Xvfb server is started when none is set.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install_deps.sh
scripts/build.sh
xvfb_pid=""
if [ -z "${DISPLAY:-}" ] && command -v Xvfb >/dev/null; then
  export DISPLAY=:$((90 + RANDOM % 100))
  Xvfb "$DISPLAY" -screen 0 1280x1024x24 -nolisten tcp >/dev/null 2>&1 &
  xvfb_pid=$!
  trap 'kill $xvfb_pid 2>/dev/null || true' EXIT
  sleep 1
fi
cd build
ctest --output-on-failure -j"$(nproc)" --timeout 900
cd ..
# The fuzz label again under AddressSanitizer, in a second small build: its one
# target compiles only the DeMoN HDF5 sources (no LibTorch), about a minute.
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DREGNET_ASAN=ON \
  -DREGNET_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build build-asan -j"$(nproc)" --target loaders_demon_fuzz_test
(cd build-asan && ctest -L fuzz --output-on-failure --timeout 900)
