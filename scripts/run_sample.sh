#!/usr/bin/env bash
# The README's main command: installs what is missing, builds, and runs the main job
# on the bundled sample, writing its outputs to out/sample/.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install_deps.sh
scripts/build.sh
out=out/sample
mkdir -p "$out"
regnet=build/tools/regnet
sample=samples/data/sample_256x192.h5
$regnet info "$sample"
$regnet info "$sample" --json > "$out/info.json"
rm -rf "$out/converted"
$regnet convert "$sample" --to "$out/converted"
echo "run_sample: outputs in $out"
