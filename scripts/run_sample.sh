#!/usr/bin/env bash
# The README's main command: installs what is missing, builds (Release), and runs the
# main job on the bundled sample (samples/data/sample_256x192.h5, made by
# `regnet synth`; see samples/README.md). Outputs go to out/sample/:
#   info.json               pairs, cameras and ground-truth motion
#   converted/              the first pairs as plain files (PNG, EXR, cameras.json)
#   register_*.json         one registration per method from a `paper` distorted start
#   eval/                   the convergence study of every method on the same trials
#                           (report.json, summary.json, summary.md, CSV, PNG charts)
#   figure.png, cloud.png   the qualitative figure (conventional) and point clouds of one pair
#   figure_regnet.png       the same pair registered by regnet
#   figure_sift-pnp+regnet.png  and by the composed method sift-pnp+regnet
#   landscape/              the photometric energy-landscape slice (rx, tz) of that pair
#   landscape_model/        the model's feature-metric slice, learned vs numerical Jacobian
#   landscape_composed/     the slice sift-pnp+regnet hands to regnet, its poses marked
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install_deps.sh
scripts/build.sh
export GLIBC_TUNABLES=glibc.malloc.mmap_max=0:glibc.malloc.trim_threshold=68719476736

regnet=build/tools/regnet
sample=samples/data/sample_256x192.h5
model=samples/models/regnet_cpu.pt
feature_model=samples/models/learned_feature_cpu.pt
out=out/sample
pair=synth_00000000
rm -rf "$out"
mkdir -p "$out"

# Rendering needs an X display (Debian's VTK is GLX-only); without DISPLAY the
# rendering commands start a private Xvfb themselves.

$regnet info "$sample"
$regnet info "$sample" --json >"$out/info.json"
$regnet convert "$sample" --to "$out/converted" --select 0:4

methods=(conventional opencv-rgbd open3d sift sift-pnp)
for m in "${methods[@]}"; do
  $regnet register "$sample" --pair "$pair" --method "$m" --init distorted:paper,1 \
    --json >"$out/register_$m.json"
done
if [ -f "$model" ]; then
  for m in regnet sift-pnp+regnet; do
    $regnet register "$sample" --pair "$pair" --method "$m" --model "$model" \
      --init distorted:paper,1 --json >"$out/register_$m.json"
  done
fi

# The convergence study on the first 8 pairs, 10 distorted starts each.
eval_methods=$(IFS=,; echo "${methods[*]}")
$regnet eval --data "$sample" --methods "$eval_methods" --mode rgbd --trials 10 \
  --preset paper --iters 5 --seed 1 --pairs 'synth_0000000[0-7]' --jobs 2 \
  --out "$out/eval"
if [ -f "$model" ]; then
  $regnet eval --data "$sample" --methods regnet,regnet-nj --model "$model" \
    --mode rgbd --trials 10 --preset paper --iters 5 --seed 1 \
    --pairs 'synth_0000000[0-7]' --jobs 2 --out "$out/eval_regnet"
fi
if [ -f "$feature_model" ]; then
  $regnet eval --data "$sample" --methods learned-feature --model "$feature_model" \
    --mode rgbd --trials 10 --preset paper --iters 5 --seed 1 \
    --pairs 'synth_0000000[0-7]' --jobs 2 --out "$out/eval_learned_feature"
fi

$regnet render "$sample" --pair "$pair" --result "$out/register_conventional.json" \
  --out "$out/figure.png" --cloud "$out/cloud.png" --ply "$out/cloud.ply"
if [ -f "$model" ]; then
  $regnet render "$sample" --pair "$pair" --result "$out/register_regnet.json" \
    --out "$out/figure_regnet.png"
  $regnet render "$sample" --pair "$pair" \
    --result "$out/register_sift-pnp+regnet.json" \
    --out "$out/figure_sift-pnp+regnet.png"
fi
$regnet landscape "$sample" --pair "$pair" --axes rx,tz --range 10deg,0.2 --grid 15 \
  --iterations 3 --out "$out/landscape"
# The model's feature-metric landscape at level 0, learned vs numerical Jacobian.
[ -f "$model" ] && $regnet landscape "$sample" --pair "$pair" --axes rx,tz \
  --range 10deg,0.2 --grid 15 --iterations 3 --model "$model" \
  --jacobian learned,numerical --level 0 --threads 2 --out "$out/landscape_model"
# The composed method's landscape: regnet's problem around the ground truth, with
# sift-pnp's pose (regnet's start) and the final pose marked, registered from the
# start of figure_sift-pnp+regnet.png.
[ -f "$model" ] && $regnet landscape "$sample" --pair "$pair" --axes rx,tz \
  --range 10deg,0.2 --grid 15 --iterations 3 --method sift-pnp+regnet \
  --model "$model" --init distorted:paper,1 --threads 2 \
  --out "$out/landscape_composed"
echo "run_sample: outputs in $out (summary: $out/eval/summary.md)"
