#!/usr/bin/env bash
# The report_html_in_chromium test: the report.html of a small synthetic
# evaluation loads in headless Chromium without console errors, every image
# decodes and the charts are not blank (scripts/check_report_html.py). Exits 77
# (skipped) without Chromium, or without an X display and xvfb-run (the charts
# and figures need one).
# usage: test_report_html.sh REGNET_EXECUTABLE WORK_DIR
set -euo pipefail
regnet=$1
work=$2
if ! command -v chromium >/dev/null; then
  echo "chromium is not installed: skipped"
  exit 77
fi
if [ -z "${DISPLAY:-}" ]; then
  if command -v xvfb-run >/dev/null; then
    exec xvfb-run -a -s "-screen 0 1280x1024x24" "$0" "$@"
  fi
  echo "no X display and no xvfb-run: skipped"
  exit 77
fi
rm -rf "$work"
mkdir -p "$work"
"$regnet" synth --out "$work/synth.h5" --pairs 2 --size 128x96 --motion small \
  --seed 3 --quiet
"$regnet" eval --data "$work/synth.h5" --methods conventional,opencv-rgbd \
  --trials 4 --iters 3 --out "$work/eval" --report-pairs 1 --quiet
python3 "$(dirname "$0")/check_report_html.py" "$work/eval/report.html" \
  --screenshot "$work/screenshot.png" --min-charts 2
