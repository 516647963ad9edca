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
# Every test again under AddressSanitizer and UndefinedBehaviorSanitizer, in a
# second build (REGNET_SANITIZE: -O1, line tables only; no benchmarks).
# LibTorch, OpenCV, VTK and Mesa are not instrumented: ASan checks the
# accesses of our code, LeakSanitizer every allocation (none of them reports
# a leak, so no suppressions file is needed).
# intercept_tls_get_addr=0: GCC 12's sanitizer runtime takes some dynamic TLS
# blocks of glibc >= 2.25 for an older layout and reads a bogus range from
# them, and LeakSanitizer's exit-time tracer then crashes ("Tracer caught
# signal 11") scanning it; without the interceptor leaks are still checked.
# The sanitizer options are set before the build too: gtest_discover_tests
# runs each test binary to list its tests.
export ASAN_OPTIONS=halt_on_error=1:print_stacktrace=1:intercept_tls_get_addr=0
export UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=Release -DREGNET_SANITIZE=ON \
  -DREGNET_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build build-asan -j"$(nproc)"
# `layering` reads only the sources: the plain build has run it. The other
# script tests (libtorch_on_demand, vector_figures, report_html_in_chromium)
# run the instrumented `regnet` and its on-demand libraries, so they run here
# too.
ctest --test-dir build-asan --output-on-failure -j"$(nproc)" --timeout 900 \
  -E '^layering$'
