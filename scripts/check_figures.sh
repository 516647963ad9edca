#!/usr/bin/env bash
# Vector figures end to end, headless: with DISPLAY unset, `regnet render` and
# `regnet eval` (which start their own Xvfb) write PDF and SVG figures; each PDF
# must render with poppler's pdftoppm into a non-blank page and carry text, each
# SVG must parse as XML and hold <text> elements.
# Usage: scripts/check_figures.sh path/to/regnet
set -euo pipefail
regnet=$1
cd "$(dirname "$0")/.."
data=samples/data/sample_256x192.h5
pair=synth_00000000
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
unset DISPLAY

"$regnet" render "$data" --pair "$pair" --method conventional --out "$out/fig.png" \
  --cloud "$out/cloud.png" --viewpoint overview --format pdf,svg \
  --figure-size "17cm" >/dev/null
"$regnet" eval --data "$data" --methods conventional --trials 2 --pairs "$pair" \
  --quiet --format pdf,svg --figure-size "8.5cm x 6cm" --out "$out/ev" >/dev/null

check_pdf() {
  log=$(pdftoppm -r 30 -gray -singlefile "$1" "$1.page" 2>&1)
  [ -z "$log" ] || { echo "$1: pdftoppm reports: $log"; exit 1; }
  # A blank page has one or two grey levels.
  levels=$(od -An -v -tu1 "$1.page.pgm" | tr -s ' ' '\n' | sort -u | wc -l)
  [ "$levels" -gt 20 ] || { echo "$1 renders blank ($levels grey levels)"; exit 1; }
  [ -n "$(pdftotext "$1" - | tr -d '[:space:]')" ] || { echo "$1 has no text"; exit 1; }
}
check_svg() {
  xmllint --noout "$1"
  texts=$(xmllint --xpath "count(//*[local-name()='text'])" "$1")
  [ "$texts" -gt 0 ] || { echo "$1 has no <text> elements"; exit 1; }
}
for stem in "$out/fig" "$out/cloud" "$out/ev/cdf_sample_256x192" \
            "$out/ev/success_by_bin_sample_256x192"; do
  check_pdf "$stem.pdf"
  check_svg "$stem.svg"
  echo "ok: $stem.pdf $stem.svg"
done
