#!/usr/bin/env bash
# Checks that the suite installs and can be used as a library, from an already
# built build folder (default build/):
#   1. `cmake --install` into a fresh prefix: the executable, the on-demand
#      libraries, the static libraries, the public headers (none that includes
#      LibTorch) and the CMake package RegNet;
#   2. every installed header compiles against find_package(RegNet), and the
#      sample programs (samples/programs/) build against it and run on
#      samples/data, one with a learned method through libregnet_learned.so;
#   3. the installed `regnet` finds its libraries and registers with regnet;
#   4. `cpack -G DEB`: the packages' contents and Depends, and the `regnet`
#      of the runtime package, extracted into an empty root, runs.
# Its files go to BUILD/install_check/ (kept, so that reruns build the
# samples incrementally). Rendering needs an X display; without DISPLAY viz
# starts a private Xvfb.
set -euo pipefail
cd "$(dirname "$0")/.."
source_dir=$PWD
build=$(cd "${1:-build}" && pwd)
work=$build/install_check
prefix=$work/prefix
sample=$source_dir/samples/data/sample_256x192.h5
model=$source_dir/samples/models/regnet_cpu.pt
unset LD_LIBRARY_PATH

fail() {
  echo "check_install: FAILED: $*" >&2
  exit 1
}
# Runs a command and fails unless its output matches the regex $1.
expect() {
  local pattern=$1 output
  shift
  output=$("$@" 2>&1) || fail "$* exited with $?: $output"
  grep -qE "$pattern" <<<"$output" || fail "$* printed no /$pattern/: $output"
  printf '%s\n' "$output"
}

rm -rf "$prefix" "$work/out" "$work/deb" "$work/root"
mkdir -p "$work/out"

echo "== cmake --install $build --prefix $prefix"
cmake --install "$build" --prefix "$prefix" >"$work/install.log"
for f in bin/regnet lib/regnet/libregnet_learned.so lib/regnet/libregnet_exr.so \
  lib/regnet/libregnet_commands.so lib/regnet/libregnet_data_commands.so \
  lib/libregnet_util.a lib/libregnet_viz.a include/regnet/core/geometry/rigid3.h \
  include/regnet/core/methods/registration_method.h \
  lib/cmake/RegNet/RegNetConfig.cmake lib/cmake/RegNet/RegNetConfigVersion.cmake \
  lib/cmake/RegNet/RegNetTargets.cmake; do
  [ -e "$prefix/$f" ] || fail "$f is not installed"
done
torch_headers=$(grep -rlE '^#include <(torch|ATen|c10)/' "$prefix/include" || true)
[ -z "$torch_headers" ] || fail "installed headers include LibTorch: $torch_headers"
! grep -qiE 'torch|OpenImageIO' "$prefix"/lib/cmake/RegNet/RegNetTargets*.cmake ||
  fail "an exported target depends on LibTorch or OpenImageIO"
! grep -q "$build" "$prefix"/lib/cmake/RegNet/*.cmake ||
  fail "the CMake package names the build folder"
# No run path into the build folder, and every library resolves without one.
for f in "$prefix"/bin/regnet "$prefix"/lib/regnet/*.so; do
  ! readelf -d "$f" | grep -E 'R(UN)?PATH' | grep -q "$build" ||
    fail "$f keeps a run path into the build folder"
  ! ldd "$f" | grep "not found" || fail "$f: a library is not found"
done

echo "== the headers and the samples against find_package(RegNet)"
configure_and_build() {  # source folder, build folder
  cmake -S "$1" -B "$2" -G Ninja -DCMAKE_BUILD_TYPE=Release \
    -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_CXX_COMPILER_LAUNCHER="$(command -v ccache || true)" \
    >"$2.log" 2>&1 || { cat "$2.log"; fail "configuring $1"; }
  cmake --build "$2" >>"$2.log" 2>&1 || { cat "$2.log"; fail "building $1"; }
}
headers=$work/headers
mkdir -p "$headers"
(cd "$prefix/include/regnet" && find . -name '*.h' | sort | sed 's|^\./|#include "|; s|$|"|') \
  >"$headers/all_headers.cc.new"
echo 'int main() { return 0; }' >>"$headers/all_headers.cc.new"
cmp -s "$headers/all_headers.cc.new" "$headers/all_headers.cc" ||
  mv "$headers/all_headers.cc.new" "$headers/all_headers.cc"
cat >"$headers/CMakeLists.txt" <<'EOF'
cmake_minimum_required(VERSION 3.22)
project(regnet_all_headers LANGUAGES CXX)
find_package(RegNet 0.1 CONFIG REQUIRED)
add_executable(all_headers all_headers.cc)
target_compile_features(all_headers PRIVATE cxx_std_17)
target_link_libraries(all_headers PRIVATE RegNet::util RegNet::geometry
  RegNet::solver RegNet::nn RegNet::methods RegNet::eval RegNet::io
  RegNet::synth RegNet::viz)
EOF
configure_and_build "$headers" "$work/build-headers"
for program in register_pair figure_and_slice; do
  configure_and_build "$source_dir/samples/programs/$program" "$work/build-$program"
done
register_pair=$work/build-register_pair/register_pair
figure_and_slice=$work/build-figure_and_slice/figure_and_slice
expect "^usage: register_pair" "$register_pair" --help
expect "^usage: figure_and_slice" "$figure_and_slice" --help
if "$register_pair" /nonexistent.h5 >"$work/out/error.txt" 2>&1; then
  fail "register_pair accepted a missing file"
fi
grep -q "^register_pair: error: .*nonexistent.h5" "$work/out/error.txt" ||
  fail "register_pair's error does not name the file: $(cat "$work/out/error.txt")"
expect "rotation error: [0-9.]+ deg" "$register_pair" "$sample" --method conventional
expect "rotation error: [0-9.]+ deg" "$register_pair" "$sample" --method regnet \
  --model "$model"
if "$figure_and_slice" "$sample" "$work/out/bad" --grid 4 >"$work/out/error.txt" 2>&1; then
  fail "figure_and_slice accepted an even --grid"
fi
grep -q "^figure_and_slice: error: --grid must be odd" "$work/out/error.txt" ||
  fail "figure_and_slice's error does not name --grid: $(cat "$work/out/error.txt")"
expect "wrote .*slice.csv" "$figure_and_slice" "$sample" "$work/out/slice_1d" --axes rx --grid 21
expect "wrote .*slice.csv" "$figure_and_slice" "$sample" "$work/out/slice_2d" --axes rx,tz --grid 11
for f in slice_1d/figure.png slice_1d/slice.png slice_2d/slice.png; do
  [ "$(head -c 4 "$work/out/$f" | od -An -c | tr -d ' ')" = "211PNG" ] ||
    fail "$f is not a PNG"
done
[ "$(wc -l <"$work/out/slice_2d/slice.csv")" -eq 122 ] ||
  fail "slice_2d/slice.csv does not have a header and 11 x 11 rows"

echo "== the installed regnet"
expect "^regnet 0\." "$prefix/bin/regnet" version
expect "^synth_00000000 +[0-9.]+" "$prefix/bin/regnet" register "$sample" --pair synth_00000000 \
  --method regnet --model "$model" --quiet

echo "== cpack -G DEB"
(cd "$build" && cpack -G DEB -B "$work/deb" >"$work/cpack.log" 2>&1) ||
  { cat "$work/cpack.log"; fail "cpack"; }
deb=$(ls "$work"/deb/regnet_*_amd64.deb)
dev_deb=$(ls "$work"/deb/regnet-dev_*_amd64.deb)
contents=$(dpkg-deb -c "$deb")
for f in ./usr/bin/regnet ./usr/lib/regnet/libregnet_learned.so \
  ./usr/lib/regnet/libregnet_exr.so ./usr/lib/regnet/libregnet_commands.so \
  ./usr/lib/regnet/libregnet_data_commands.so; do
  grep -q " $f\$" <<<"$contents" || fail "$(basename "$deb") lacks $f"
done
dev_contents=$(dpkg-deb -c "$dev_deb")
for f in ./usr/lib/cmake/RegNet/RegNetConfig.cmake ./usr/lib/libregnet_methods.a \
  ./usr/include/regnet/core/geometry/rigid3.h; do
  grep -q " $f\$" <<<"$dev_contents" || fail "$(basename "$dev_deb") lacks $f"
done
depends=$(dpkg-deb -f "$deb" Depends)
echo "$(basename "$deb") Depends: $depends"
for p in libopencv-core libvtk9 libhdf5 libtorch libopenimageio libopen3d; do
  grep -q "$p" <<<"$depends" || fail "Depends of $(basename "$deb") names no $p"
done
echo "$(basename "$dev_deb") Depends: $(dpkg-deb -f "$dev_deb" Depends)"
dpkg-deb -x "$deb" "$work/root"
expect "^regnet 0\." "$work/root/usr/bin/regnet" version
expect "register" "$work/root/usr/bin/regnet" help
expect "^synth_00000000 +[0-9.]+" "$work/root/usr/bin/regnet" register "$sample" \
  --pair synth_00000000 --method regnet --model "$model" --quiet
echo "check_install: OK"
