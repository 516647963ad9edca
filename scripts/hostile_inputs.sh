#!/usr/bin/env bash
# Throws bad inputs at the built `regnet`, by category, and classifies each
# outcome:
#   clean error          non-zero exit, stderr names the problem, no signal, no
#                        temporaries (.NAME.tmpPID_N) left anywhere;
#   expected success     a control case (e.g. --force) that must succeed did;
#   crash                ended by a signal (or a core dump);
#   hang                 still running after the per-command timeout;
#   silent wrong result  exit 0 where the command must fail;
#   unclean error        non-zero exit, but the message does not name the
#                        problem or temporaries were left behind;
#   unexpected failure   a control case failed.
# Prints one Markdown table per category and a summary table; exits non-zero
# when any crash, hang, silent wrong result, unclean error or unexpected
# failure was seen.
#
# usage: scripts/hostile_inputs.sh [REGNET] (default build/tools/regnet)
#   TIMEOUT=S   seconds per command (default 60)
# Run it with an X display (DISPLAY set, e.g. under xvfb-run): render, view and
# landscape check their display before some of their inputs.
set -u
cd "$(dirname "$0")/.."
ROOT=$(pwd)
REGNET=$(realpath "${1:-build/tools/regnet}")
TIMEOUT=${TIMEOUT:-60}
W=$(mktemp -d /tmp/regnet_hostile.XXXXXX)
chmod 755 "$W"
trap 'rm -rf "$W"' EXIT
export GLIBC_TUNABLES=glibc.malloc.mmap_max=0:glibc.malloc.trim_threshold=68719476736

declare -A TRIED CLEAN OK CRASH HANG SILENT UNCLEAN UNEXPECTED ROWS
CATEGORIES=()
N=0

# Hidden temporaries anywhere under the work directory.
debris() { find "$W" -name '.*.tmp[0-9]*_[0-9]*' 2>/dev/null; }

short() {  # the command as printed: paths relative to the work directory
  local s="$*"
  s=${s//$REGNET/regnet}
  s=${s//$W\//}
  s=${s//$ROOT\//}
  printf '%s' "${s//|/\\|}"
}

record() {  # record CATEGORY INPUT COMMAND EXIT OUTCOME NOTE
  local c=$1
  if [[ -z ${TRIED[$c]+x} ]]; then
    CATEGORIES+=("$c")
    TRIED[$c]=0 CLEAN[$c]=0 OK[$c]=0 CRASH[$c]=0 HANG[$c]=0 SILENT[$c]=0
    UNCLEAN[$c]=0 UNEXPECTED[$c]=0 ROWS[$c]=""
  fi
  TRIED[$c]=$((TRIED[$c] + 1))
  case $5 in
    "clean error") CLEAN[$c]=$((CLEAN[$c] + 1)) ;;
    "expected success") OK[$c]=$((OK[$c] + 1)) ;;
    crash) CRASH[$c]=$((CRASH[$c] + 1)) ;;
    hang) HANG[$c]=$((HANG[$c] + 1)) ;;
    "silent wrong result") SILENT[$c]=$((SILENT[$c] + 1)) ;;
    "unclean error") UNCLEAN[$c]=$((UNCLEAN[$c] + 1)) ;;
    *) UNEXPECTED[$c]=$((UNEXPECTED[$c] + 1)) ;;
  esac
  ROWS[$c]+="| $2 | \`$3\` | $4 | $5 | ${6//|/\\|} |"$'\n'
}

# run_case CATEGORY INPUT fail|ok NEEDLE CMD...: runs CMD (with `regnet` meaning
# the binary) under the timeout and classifies it. NEEDLE must appear in
# stderr for a clean error.
run_case() {
  local cat=$1 input=$2 expect=$3 needle=$4
  shift 4
  local args=("$@")
  [[ ${args[0]} == regnet ]] && args[0]=$REGNET
  N=$((N + 1))
  local err="$W/stderr_$N"
  (cd "$W" && timeout -k 5 "$TIMEOUT" "${args[@]}" >/dev/null 2>"$err" </dev/null)
  local rc=$?
  local left
  left=$(debris)
  local message
  message=$(grep -av '^\s*$' "$err" | head -n 1 | LC_ALL=C tr -cd '[:print:]' |
    cut -c1-140)
  local outcome note=$message
  if ((rc == 124)); then
    outcome=hang note="no exit after ${TIMEOUT} s"
  elif ((rc > 128)); then
    outcome=crash note="signal $((rc - 128)): $message"
  elif [[ $expect == ok ]]; then
    if ((rc == 0)) && [[ -z $left ]]; then outcome="expected success"
    else outcome="unexpected failure"; fi
  elif ((rc == 0)); then
    outcome="silent wrong result" note="exit 0"
  elif [[ -n $left ]]; then
    outcome="unclean error" note="left $left"
  elif ! grep -qF -- "$needle" "$err"; then
    outcome="unclean error" note="message lacks '$needle': $message"
  else
    outcome="clean error"
  fi
  [[ -n $left ]] && rm -rf $left
  record "$cat" "$input" "$(short "$@")" "$rc" "$outcome" "$note"
}

# signal_case CATEGORY INPUT SIGNAL EXIT WATCH_DIR TARGET NEEDLE CMD...: starts
# CMD, sends SIGNAL as soon as a temporary of it appears in WATCH_DIR, and
# expects exit code EXIT, NEEDLE on stderr, no temporary and no TARGET left.
signal_case() {
  local cat=$1 input=$2 sig=$3 want=$4 watch=$5 target=$6 needle=$7
  shift 7
  local args=("$@")
  args[0]=$REGNET
  N=$((N + 1))
  local err="$W/stderr_$N"
  "${args[@]}" >/dev/null 2>"$err" </dev/null &
  local pid=$! waited=0 mid=no
  while ((waited < TIMEOUT * 1000)); do
    if ls -A "$watch" 2>/dev/null | grep -q "\.tmp${pid}_"; then
      kill -s "$sig" "$pid"
      mid=yes
      break
    fi
    kill -0 "$pid" 2>/dev/null || break
    sleep 0.005
    waited=$((waited + 5))
  done
  [[ $mid == no ]] && kill -9 "$pid" 2>/dev/null
  wait "$pid"
  local rc=$?
  local left
  left=$(debris)
  local outcome note
  note=$(grep -av '^\s*$' "$err" | tail -n 1 | LC_ALL=C tr -cd '[:print:]' |
    cut -c1-140)
  if [[ $mid == no ]]; then
    outcome="unexpected failure" note="no temporary seen before the end"
  elif ((rc != want)); then
    outcome=crash note="exit $rc, expected $want: $note"
  elif [[ -n $left || -e $target ]]; then
    outcome="unclean error" note="left ${left:-$target}"
  elif ! grep -qF -- "$needle" "$err"; then
    outcome="unclean error" note="message lacks '$needle': $note"
  else
    outcome="clean error"
  fi
  [[ -n $left ]] && rm -rf $left
  record "$cat" "$input" "$(short "$@") + SIG$sig mid-write" "$rc" "$outcome" \
    "$note"
}

# killed_case CATEGORY INPUT WATCH_DIR CMD -- NEXT...: SIGKILLs CMD mid-write
# (its temporary stays), then runs NEXT, which must remove it and succeed.
killed_case() {
  local cat=$1 input=$2 watch=$3
  shift 3
  local cmd=() next=()
  while [[ $1 != -- ]]; do cmd+=("$1"); shift; done
  shift
  next=("$@")
  cmd[0]=$REGNET
  next[0]=$REGNET
  "${cmd[@]}" >/dev/null 2>&1 </dev/null &
  local pid=$! waited=0 mid=no
  while ((waited < TIMEOUT * 1000)); do
    if ls -A "$watch" | grep -q "\.tmp${pid}_"; then
      kill -9 "$pid"
      mid=yes
      break
    fi
    kill -0 "$pid" 2>/dev/null || break
    sleep 0.005
    waited=$((waited + 5))
  done
  wait "$pid" 2>/dev/null
  local stale
  stale=$(debris)
  N=$((N + 1))
  local err="$W/stderr_$N"
  timeout -k 5 "$TIMEOUT" "${next[@]}" >/dev/null 2>"$err" </dev/null
  local rc=$?
  local left
  left=$(debris)
  local outcome note="next run: $(grep -m1 '^removed' "$err" | cut -c1-120)"
  if [[ $mid == no || -z $stale ]]; then
    outcome="unexpected failure" note="no temporary left by the killed run"
  elif ((rc != 0)); then
    outcome="unexpected failure" note="next run exit $rc"
  elif [[ -n $left ]]; then
    outcome="unclean error" note="left $left"
  else
    outcome="clean error"
  fi
  [[ -n $left ]] && rm -rf $left
  record "$cat" "$input" "$(short "${cmd[@]}") + SIGKILL, then $(short "${next[@]}")" \
    "$rc" "$outcome" "$note"
}

# ------------------------------------------------------------------ the data
R=$REGNET
$R synth --out "$W/good.h5" --pairs 3 --size 64x48 --seed 1 --quiet >/dev/null
$R convert "$W/good.h5" --to "$W/good_dir" --quiet
$R synth --out "$W/many.h5" --pairs 300 --size 32x24 --seed 2 --quiet >/dev/null
PAIR=$($R info "$W/good.h5" --json | grep -o '"name": "[^"]*"' | head -1 | cut -d'"' -f4)
MODEL=$ROOT/samples/models/regnet_cpu.pt
mkfifo "$W/fifo.h5" "$W/fifo.pt" "$W/fifo.json" "$W/fifo.ckpt"
mkdir -p "$W/a_dir.h5" "$W/a_dir.pt"
# Unreadable files: root reads everything, so those cases run as nobody.
AS_NOBODY=()
if ((EUID == 0)); then AS_NOBODY=(setpriv --reuid=65534 --regid=65534 --clear-groups); fi
cp "$W/good.h5" "$W/unreadable.h5" && chmod 000 "$W/unreadable.h5"
cp "$MODEL" "$W/unreadable.pt" && chmod 000 "$W/unreadable.pt"
mkdir -p "$W/ro" && chmod 555 "$W/ro"

SIZE=$(stat -c %s "$W/good.h5")
head -c $((SIZE / 2)) "$W/good.h5" >"$W/truncated.h5"
: >"$W/empty.h5"
head -c 20000 /dev/urandom >"$W/garbage.h5"
echo "not an hdf5 file" >"$W/text.h5"
cp "$W/good.h5" "$W/header.h5"
printf '\xff\xff\xff\xff\xff\xff\xff\xff' | dd of="$W/header.h5" bs=1 seek=0 conv=notrunc status=none
# The WebP container of the third image (v0 of the second pair) damaged; and
# the payload of a lossless image (VP8L is strictly entropy coded, so damage
# is detected; a lossy VP8 payload carries no checksum and may decode to
# another image, which DeMoN's format cannot tell).
cp "$W/good.h5" "$W/webp.h5"
RIFF=$(grep -obUaP "RIFF" "$W/webp.h5" | sed -n 3p | cut -d: -f1)
printf 'XXXXXXXX' | dd of="$W/webp.h5" bs=1 seek=$((RIFF + 8)) conv=notrunc status=none
$R synth --out "$W/lossless.h5" --pairs 3 --size 64x48 --seed 1 --lossless --quiet >/dev/null
RIFF=$(grep -obUaP "RIFF" "$W/lossless.h5" | sed -n 3p | cut -d: -f1)
head -c 50 /dev/urandom | dd of="$W/lossless.h5" bs=1 seek=$((RIFF + 30)) conv=notrunc status=none
head -c 2000 /dev/urandom >"$W/garbage.pt"
head -c $(($(stat -c %s "$MODEL") / 2)) "$MODEL" >"$W/truncated.pt"

P0=$(ls "$W/good_dir" | head -1)
bad_dir() {  # bad_dir NAME: a copy of good_dir to corrupt
  cp -r "$W/good_dir" "$W/$1"
  printf '%s' "$W/$1/$P0"
}
d=$(bad_dir cams_truncated); head -c 100 "$W/good_dir/$P0/cameras.json" >"$d/cameras.json"
d=$(bad_dir cams_nan); sed -i '0,/[0-9]\.[0-9]*/s//NaN/' "$d/cameras.json"
d=$(bad_dir cams_text); echo '{"v0": "x"}' >"$d/cameras.json"
d=$(bad_dir png_garbage); head -c 500 /dev/urandom >"$d/v0.png"
d=$(bad_dir png_missing); rm "$d/v1.png"
d=$(bad_dir exr_garbage); head -c 300 /dev/urandom >"$d/v0_depth.exr"
d=$(bad_dir png_fifo); rm "$d/v0.png"; mkfifo "$d/v0.png"

TUM_SRC=/work/shared/data/tum_fr1_xyz
TUM=()
if [[ -d $TUM_SRC ]]; then
  tum() {  # tum NAME: a copy of the fr1 sequence to corrupt (fr1 in the name)
    cp -r "$TUM_SRC" "$W/fr1_$1"
    printf '%s' "$W/fr1_$1"
  }
  t=$(tum garbage_line); echo "this is not a timestamp line" >>"$t/rgb.txt"
  t=$(tum few_columns); sed -i '4s/ .*//' "$t/rgb.txt"
  t=$(tum text_time); sed -i '4s/^[0-9.]*/12abc/' "$t/rgb.txt"
  t=$(tum unordered); sed -n 4p "$t/rgb.txt" >>"$t/rgb.txt"
  t=$(tum empty_rgb); : >"$t/rgb.txt"
  t=$(tum binary_rgb); head -c 3000 /dev/urandom >"$t/rgb.txt"
  t=$(tum fifo_rgb); rm "$t/rgb.txt"; mkfifo "$t/rgb.txt"
  t=$(tum dir_gt); rm "$t/groundtruth.txt"; mkdir "$t/groundtruth.txt"
  t=$(tum bad_quat); sed -i '5s/ [^ ]*$/ 7.0/' "$t/groundtruth.txt"
  t=$(tum nan_pose); sed -i '5s/^\([0-9.]*\) [^ ]*/\1 nan/' "$t/groundtruth.txt"
  t=$(tum missing_png); rm "$(ls "$t"/rgb/*.png | head -1)"
  t=$(tum garbage_png); head -c 400 /dev/urandom >"$(ls "$t"/rgb/*.png | head -1)"
  t=$(tum depth_8bit); first=$(ls "$t"/depth/*.png | head -1); cp "$(ls "$t"/rgb/*.png | head -1)" "$first"
  t=$(tum no_depth_txt); rm "$t/depth.txt"
  for t in "$W"/fr1_*; do TUM+=("${t#"$W"/fr1_}"); done
fi

# ------------------------------------------------------------------ paths
C=paths
run_case $C "missing file" fail "no such file" regnet info "$W/missing.h5"
run_case $C "missing file" fail "no such file" regnet register "$W/missing.h5" --method conventional
run_case $C "missing file" fail "no such file" regnet eval --data "$W/missing.h5" --methods conventional --out "$W/e_missing"
run_case $C "missing file" fail "missing.h5" regnet convert "$W/missing.h5" --to "$W/c_missing.h5"
run_case $C "missing file" fail "missing.pt" regnet register "$W/good.h5" --method regnet --model "$W/missing.pt"
run_case $C "missing file" fail "--model" regnet eval --data "$W/good.h5" --methods regnet --model "$W/missing.pt" --out "$W/e_missing_model"
run_case $C "missing file" fail "--resume" regnet train --synth 4 --out "$W/m.pt" --resume "$W/missing.ckpt"
run_case $C "missing file" fail "--result" regnet render "$W/good.h5" --pair "$PAIR" --result "$W/missing.json" --out "$W/f.png"
run_case $C "missing directory" fail "--textures" regnet synth --out "$W/s_tex.h5" --pairs 1 --textures "$W/missing_dir"
run_case $C "directory as file" fail "a_dir.pt" regnet register "$W/good.h5" --method regnet --model "$W/a_dir.pt"
run_case $C "directory as file" fail "--model" regnet eval --data "$W/good.h5" --methods regnet --model "$W/a_dir.pt" --out "$W/e_dir_model"
run_case $C "directory as file" fail "--resume" regnet train --synth 4 --out "$W/m.pt" --resume "$W/a_dir.pt"
run_case $C "directory as file" fail "--result" regnet render "$W/good.h5" --pair "$PAIR" --result "$W/a_dir.pt" --out "$W/f.png"
run_case $C "directory as file" fail "a_dir.h5" regnet info "$W/a_dir.h5"
run_case $C "directory as file" fail "a_dir.pt" regnet landscape "$W/good.h5" --pair "$PAIR" --model "$W/a_dir.pt" --out "$W/l_dir"
run_case $C "FIFO" fail "fifo.h5" regnet info "$W/fifo.h5"
run_case $C "FIFO" fail "fifo.h5" regnet convert "$W/fifo.h5" --to "$W/c_fifo.h5"
run_case $C "FIFO" fail "fifo.pt" regnet register "$W/good.h5" --method regnet --model "$W/fifo.pt"
run_case $C "FIFO" fail "--model" regnet eval --data "$W/good.h5" --methods regnet --model "$W/fifo.pt" --out "$W/e_fifo"
run_case $C "FIFO" fail "--model" regnet landscape "$W/good.h5" --pair "$PAIR" --model "$W/fifo.pt" --out "$W/l_fifo"
run_case $C "FIFO" fail "--resume" regnet train --synth 4 --out "$W/m.pt" --resume "$W/fifo.ckpt"
run_case $C "FIFO" fail "--result" regnet render "$W/good.h5" --pair "$PAIR" --result "$W/fifo.json" --out "$W/f.png"
run_case $C "FIFO image in a directory dataset" fail "v0.png" regnet info "$W/png_fifo"
[[ -d $W/fr1_fifo_rgb ]] && run_case $C "FIFO rgb.txt" fail "rgb.txt" regnet info "$W/fr1_fifo_rgb"
run_case $C "unreadable file" fail "unreadable.h5" "${AS_NOBODY[@]}" "$REGNET" info "$W/unreadable.h5"
run_case $C "unreadable file" fail "unreadable.pt" "${AS_NOBODY[@]}" "$REGNET" register "$W/good.h5" --method regnet --model "$W/unreadable.pt"
run_case $C "unwritable directory" fail "ro/s.h5" "${AS_NOBODY[@]}" "$REGNET" synth --out "$W/ro/s.h5" --pairs 1 --size 32x24 --quiet
run_case $C "unwritable directory" fail "ro/pairs" "${AS_NOBODY[@]}" "$REGNET" convert "$W/good.h5" --to "$W/ro/pairs" --quiet

# ------------------------------------------------------------------ options
C=options
E=(regnet eval --data "$W/good.h5" --methods conventional --no-charts --quiet)
run_case $C "out of bounds" fail "--jobs" "${E[@]}" --out "$W/e1" --jobs 100000
run_case $C "out of bounds" fail "--threads" "${E[@]}" --out "$W/e2" --threads 100000
run_case $C "out of bounds" fail "--iters" "${E[@]}" --out "$W/e3" --iters 100001
run_case $C "out of bounds" fail "--trials" "${E[@]}" --out "$W/e4" --trials 1000000000
run_case $C "out of bounds" fail "--size" "${E[@]}" --out "$W/e5" --size 100000x100000
run_case $C "out of bounds" fail "--iters" regnet register "$W/good.h5" --method conventional --iters 100001
run_case $C "out of bounds" fail "--threads" regnet register "$W/good.h5" --method conventional --threads 0
run_case $C "out of bounds" fail "--size" regnet register "$W/good.h5" --method conventional --size 100000x100000
run_case $C "out of bounds" fail "--size" regnet register "$W/good.h5" --method regnet --model "$MODEL" --size 100000x100000
run_case $C "out of bounds" fail "--pairs" regnet synth --out "$W/s1.h5" --pairs 0
run_case $C "out of bounds" fail "--pairs" regnet synth --out "$W/s1.h5" --pairs 100000001
run_case $C "out of bounds" fail "--jobs" regnet synth --out "$W/s1.h5" --pairs 1 --jobs 2000
run_case $C "out of bounds" fail "--size" regnet synth --out "$W/s1.h5" --pairs 1 --size 100000x100000
run_case $C "out of bounds" fail "--grid" regnet landscape "$W/good.h5" --pair "$PAIR" --grid 4 --out "$W/l1"
run_case $C "out of bounds" fail "--grid" regnet landscape "$W/good.h5" --pair "$PAIR" --grid 1003 --out "$W/l1"
run_case $C "out of bounds" fail "--threads" regnet landscape "$W/good.h5" --pair "$PAIR" --threads 100000 --out "$W/l1"
run_case $C "out of bounds" fail "--jobs" regnet convert "$W/good.h5" --to "$W/c1.h5" --jobs 0
run_case $C "out of bounds" fail "--quality" regnet convert "$W/good.h5" --to "$W/c1.h5" --quality 101
run_case $C "out of bounds" fail "--shard" regnet convert "$W/good.h5" --to "$W/c1.h5" --shard 3/2
run_case $C "out of bounds" fail "--jobs" regnet info "$W/good.h5" --jobs 0
run_case $C "out of bounds" fail "--threads" regnet render "$W/good.h5" --pair "$PAIR" --method conventional --threads 0 --out "$W/f.png"
run_case $C "out of bounds" fail "--threads" regnet train --synth 4 --out "$W/m.pt" --threads 100000
run_case $C "negative" fail "--seed" regnet synth --out "$W/s2.h5" --pairs 1 --seed -1
run_case $C "negative" fail "--seed" "${E[@]}" --out "$W/e6" --seed -1
run_case $C "negative" fail "--seed" regnet train --synth 4 --out "$W/m.pt" --seed -1
run_case $C "negative" fail "--trials" "${E[@]}" --out "$W/e7" --trials -1
run_case $C "negative" fail "--iters" regnet register "$W/good.h5" --method conventional --iters -1
run_case $C "negative" fail "--max-points" "${E[@]}" --out "$W/e8" --max-points -1
run_case $C "negative" fail "--tum-stride" regnet info "$W/good.h5" --tum-stride -1
run_case $C "negative" fail "--size" regnet register "$W/good.h5" --method conventional --size -64x48
run_case $C "non-numeric" fail "--trials" "${E[@]}" --out "$W/e9" --trials many
run_case $C "non-numeric" fail "--seed" "${E[@]}" --out "$W/e10" --seed 1.5
run_case $C "non-numeric" fail "--pairs" regnet synth --out "$W/s3.h5" --pairs ten
run_case $C "non-numeric" fail "--threads" regnet register "$W/good.h5" --method conventional --threads x
run_case $C "non-numeric" fail "--grid" regnet landscape "$W/good.h5" --pair "$PAIR" --grid x --out "$W/l2"
run_case $C "non-numeric" fail "--size" regnet synth --out "$W/s3.h5" --pairs 1 --size axb
run_case $C "non-numeric" fail "--init" regnet register "$W/good.h5" --method conventional --init distorted:a,b,c
run_case $C "empty selection" fail "--pairs 'zzz*'" "${E[@]}" --out "$W/e11" --pairs 'zzz*'
run_case $C "empty selection" fail "--shard 5/5" "${E[@]}" --out "$W/e12" --shard 5/5
run_case $C "empty selection" fail "matches none" regnet convert "$W/good.h5" --to "$W/c2.h5" --select 'zzz*'
run_case $C "empty selection" fail "nope" regnet register "$W/good.h5" --method conventional --pair nope
run_case $C "unknown value" fail "bogus" regnet register "$W/good.h5" --method bogus
run_case $C "unknown value" fail "bogus" regnet eval --data "$W/good.h5" --methods conventional,bogus --out "$W/e13" --no-charts --quiet

# ------------------------------------------------------------------ data
C=data
for f in truncated empty garbage text header; do
  run_case $C "DeMoN h5: $f" fail "$f.h5" regnet info "$W/$f.h5"
  run_case $C "DeMoN h5: $f" fail "$f.h5" regnet convert "$W/$f.h5" --to "$W/c_$f" --quiet
done
run_case $C "DeMoN h5: corrupted WebP" fail "v0/image" regnet convert "$W/webp.h5" --to "$W/c_webp" --quiet
run_case $C "DeMoN h5: corrupted WebP" fail "v0/image" regnet convert "$W/webp.h5" --to "$W/c_webp.h5" --jobs 2 --quiet
run_case $C "DeMoN h5: corrupted WebP" fail "v0/image" regnet info "$W/webp.h5"
run_case $C "DeMoN h5: corrupted lossless WebP payload" fail "v0/image" regnet convert "$W/lossless.h5" --to "$W/c_lossless" --quiet
run_case $C "DeMoN h5: corrupted lossless WebP payload" fail "v0/image" regnet info "$W/lossless.h5"
run_case $C "model: garbage" fail "garbage.pt" regnet register "$W/good.h5" --method regnet --model "$W/garbage.pt"
run_case $C "model: truncated" fail "truncated.pt" regnet register "$W/good.h5" --method regnet --model "$W/truncated.pt"
run_case $C "model: truncated" fail "truncated.pt" regnet landscape "$W/good.h5" --pair "$PAIR" --model "$W/truncated.pt" --out "$W/l3"
for d in cams_truncated cams_nan cams_text png_garbage png_missing exr_garbage; do
  run_case $C "directory: $d" fail "$P0" regnet info "$W/$d"
done
run_case $C "directory: png_garbage" fail "$P0" regnet convert "$W/png_garbage" --to "$W/c_png.h5" --quiet
for t in "${TUM[@]}"; do
  [[ $t == fifo_rgb ]] && continue
  run_case $C "TUM: $t" fail "fr1_$t" regnet info "$W/fr1_$t"
done

# ------------------------------------------------------------------ outputs
C=outputs
cp "$W/good.h5" "$W/exists.h5"
mkdir -p "$W/exists_dir" && echo x >"$W/exists_dir/keep.txt"
echo x >"$W/exists.png" && echo x >"$W/exists.pt"
$R eval --data "$W/good.h5" --methods conventional --trials 1 --no-charts --quiet --out "$W/eval_done" >/dev/null
$R eval --data "$W/good.h5" --methods conventional --trials 0 --no-charts --quiet --out "$W/eval_other" >/dev/null
run_case $C "existing file" fail "--out" regnet synth --out "$W/exists.h5" --pairs 1 --size 32x24 --quiet
run_case $C "existing directory" fail "--out" regnet synth --out "$W/exists_dir" --pairs 1 --size 32x24 --quiet
run_case $C "existing file" fail "--to" regnet convert "$W/good.h5" --to "$W/exists.h5" --quiet
run_case $C "existing directory" fail "--to" regnet convert "$W/good.h5" --to "$W/exists_dir" --quiet
run_case $C "existing file" fail "--out" regnet train --synth 4 --out "$W/exists.pt" --steps 1
run_case $C "existing file" fail "--out" regnet render "$W/good.h5" --pair "$PAIR" --method conventional --out "$W/exists.png"
run_case $C "existing file" fail "--ply" regnet render "$W/good.h5" --pair "$PAIR" --method conventional --out "$W/new.png" --ply "$W/exists.png"
run_case $C "existing file" fail "--out" regnet view "$W/good.h5" --pair "$PAIR" --gt --out "$W/exists.png"
run_case $C "existing directory" fail "--out" regnet landscape "$W/good.h5" --pair "$PAIR" --out "$W/exists_dir"
run_case $C "existing evaluation" fail "--out" regnet eval-merge "$W/eval_done" --out "$W/eval_other" --no-charts
run_case $C "output is an input" fail "--out" regnet eval-merge "$W/eval_done" --out "$W/eval_done" --no-charts --force
run_case $C "existing non-evaluation directory" fail "--out" "${E[@]}" --out "$W/exists_dir"
run_case $C "existing non-evaluation directory" fail "--out" "${E[@]}" --out "$W/exists_dir" --force
run_case $C "existing file" fail "--out" "${E[@]}" --out "$W/exists.png"
run_case $C "control: --force replaces a file" ok "" regnet synth --out "$W/exists.h5" --pairs 1 --size 32x24 --quiet --force
run_case $C "control: --force replaces a directory" ok "" regnet convert "$W/good.h5" --to "$W/exists_dir" --quiet --force
run_case $C "control: an evaluation resumes" ok "" "${E[@]}" --trials 1 --out "$W/eval_done"

# ------------------------------------------------------------------ signals
C=signals
mkdir -p "$W/sig"
signal_case $C "SIGINT during synth (h5)" INT 130 "$W/sig" "$W/sig/s.h5" "interrupted (SIGINT)" \
  regnet synth --out "$W/sig/s.h5" --pairs 100000 --size 64x48 --jobs 1 --quiet
signal_case $C "SIGTERM during synth (directory)" TERM 143 "$W/sig" "$W/sig/s_dir" "terminated (SIGTERM)" \
  regnet synth --out "$W/sig/s_dir" --pairs 100000 --size 64x48 --jobs 2 --quiet
signal_case $C "SIGINT during convert (directory)" INT 130 "$W/sig" "$W/sig/c_dir" "interrupted (SIGINT)" \
  regnet convert "$W/many.h5" --to "$W/sig/c_dir" --jobs 2 --quiet
signal_case $C "SIGTERM during convert (h5)" TERM 143 "$W/sig" "$W/sig/c.h5" "terminated (SIGTERM)" \
  regnet convert "$W/many.h5" --to "$W/sig/c.h5" --quiet
killed_case $C "SIGKILL during synth, then a new run" "$W/sig" \
  regnet synth --out "$W/sig/k.h5" --pairs 100000 --size 64x48 --quiet -- \
  regnet synth --out "$W/sig/k2.h5" --pairs 1 --size 32x24 --quiet
killed_case $C "SIGKILL during convert, then a new run" "$W/sig" \
  regnet convert "$W/many.h5" --to "$W/sig/k_dir" --quiet -- \
  regnet convert "$W/good.h5" --to "$W/sig/k3.h5" --quiet

# ------------------------------------------------------------------ report
total_bad=0
printf '| category | tried | clean errors | expected successes | crashes | hangs | silent wrong results | unclean errors | unexpected failures |\n'
printf '|---|---|---|---|---|---|---|---|---|\n'
for c in "${CATEGORIES[@]}"; do
  printf '| %s | %d | %d | %d | %d | %d | %d | %d | %d |\n' "$c" "${TRIED[$c]}" \
    "${CLEAN[$c]}" "${OK[$c]}" "${CRASH[$c]}" "${HANG[$c]}" "${SILENT[$c]}" \
    "${UNCLEAN[$c]}" "${UNEXPECTED[$c]}"
  total_bad=$((total_bad + CRASH[$c] + HANG[$c] + SILENT[$c] + UNCLEAN[$c] + UNEXPECTED[$c]))
done
for c in "${CATEGORIES[@]}"; do
  printf '\n### %s\n\n| input | command | exit | outcome | message |\n|---|---|---|---|---|\n' "$c"
  printf '%s' "${ROWS[$c]}"
done
exit $((total_bad > 0))
