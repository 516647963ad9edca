#!/usr/bin/env bash
# Benchmark (not a test): `regnet convert` throughput DeMoN h5 -> directory on the
# 89 dev pairs of ../shared/data/demon, in pairs/s, and peak memory (max RSS of the
# largest file's run), at --jobs 1 and --jobs 2. Prints a Markdown table.
#   bench/convert_bench.sh [path/to/regnet]     (default build/tools/regnet)
set -euo pipefail
cd "$(dirname "$0")/.."
regnet=${1:-build/tools/regnet}
data=${REGNET_SHARED_DIR:-../shared}/data/demon
[ -x "$regnet" ] || { echo "no regnet binary at $regnet" >&2; exit 1; }
[ -d "$data" ] || { echo "no DeMoN data at $data" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo "| --jobs | pairs | wall s | pairs/s | peak RSS MiB |"
echo "| --- | --- | --- | --- | --- |"
for jobs in 1 2; do
  pairs=0
  peak_kb=0
  start=$(date +%s.%N)
  for f in "$data"/*_dev.h5; do
    out="$tmp/$(basename "$f" .h5)_j$jobs"
    /usr/bin/time -f "%M" -o "$tmp/rss" "$regnet" convert "$f" --to "$out" \
      --jobs "$jobs" --quiet
    kb=$(tail -1 "$tmp/rss")
    [ "$kb" -gt "$peak_kb" ] && peak_kb=$kb
    pairs=$((pairs + $(find "$out" -name cameras.json | wc -l)))
    rm -rf "$out"
  done
  end=$(date +%s.%N)
  awk -v j="$jobs" -v n="$pairs" -v s="$start" -v e="$end" -v kb="$peak_kb" \
    'BEGIN { t = e - s; printf "| %d | %d | %.2f | %.1f | %.0f |\n", j, n, t, n / t, kb / 1024 }'
done
