#!/usr/bin/env bash
# Runs `regnet train` data-parallel as N ranks on this machine (torch c10d,
# Gloo over loopback): sets MASTER_ADDR, MASTER_PORT, WORLD_SIZE, RANK and
# LOCAL_RANK for each rank, waits for all, and stops the others as soon as one
# fails. Every other argument goes to `regnet train`.
#
#   scripts/train_distributed.sh 2 --synth 1000 --steps 2000 --batch 2 \
#       --threads 1 --out model.pt
#
# REGNET names the executable (default build/tools/regnet); MASTER_PORT
# defaults to 29500 (choose another to run two jobs at once).
set -euo pipefail
if [ $# -lt 1 ] || ! [[ $1 =~ ^[1-9][0-9]*$ ]]; then
  echo "usage: $0 NUM_RANKS [regnet train flags...]" >&2
  exit 2
fi
num_ranks=$1
shift
regnet=${REGNET:-"$(dirname "$0")/../build/tools/regnet"}
export MASTER_ADDR=${MASTER_ADDR:-127.0.0.1}
export MASTER_PORT=${MASTER_PORT:-29500}
export WORLD_SIZE=$num_ranks
pids=()
trap 'kill "${pids[@]}" 2>/dev/null || true' INT TERM
for ((rank = 0; rank < num_ranks; rank++)); do
  RANK=$rank LOCAL_RANK=$rank "$regnet" train "$@" &
  pids+=($!)
done
status=0
for ((left = num_ranks; left > 0; left--)); do
  code=0
  wait -n || code=$?
  if [ "$code" -ne 0 ] && [ "$status" -eq 0 ]; then
    status=$code
    echo "train_distributed: a rank exited with $code; stopping the others" >&2
    kill "${pids[@]}" 2>/dev/null || true
  fi
done
exit "$status"
