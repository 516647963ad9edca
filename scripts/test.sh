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
# The install tree, the samples built against it and the Debian packages.
scripts/check_install.sh build
# The suites of the libraries that do not link LibTorch (util, geometry, io)
# and the fuzz tests that do not link it (DeMoN files, text, eval folders)
# again under AddressSanitizer and UndefinedBehaviorSanitizer, in a second
# build of only those targets.
# LibTorch's own libraries are not instrumented, so the suites that link it
# run in the plain build only.
sanitized=(core_util_test core_geometry_test loaders_io_test
           loaders_demon_fuzz_test loaders_text_fuzz_test
           core_eval_folder_fuzz_test)
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DREGNET_SANITIZE=ON \
  -DREGNET_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build build-asan -j"$(nproc)" --target "${sanitized[@]}"
for t in "${sanitized[@]}"; do
  echo "== $t (AddressSanitizer, UndefinedBehaviorSanitizer)"
  options=""
  # LeakSanitizer's exit-time tracer crashes in this binary ("Tracer caught
  # signal 11", after every test has passed): addresses and undefined
  # behaviour are still checked, leaks are not.
  [ "$t" = loaders_text_fuzz_test ] && options="detect_leaks=0"
  ASAN_OPTIONS="$options" build-asan/tests/"$t" --gtest_brief=1
done
