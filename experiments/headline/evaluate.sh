#!/usr/bin/env bash
# A headline candidate's closed-loop evaluation in parts, each resumable (a part with its
# summary.md is skipped, so rerun the same command after an interruption):
#   bash experiments/headline/evaluate.sh tuning  PLANNER OUT_DIR   # the pick's 280 episodes
#   bash experiments/headline/evaluate.sh heldout PLANNER OUT_DIR   # the goal's suite, to report
# tuning: seeds 100.. of both nudges and recovery (40 each), our roundabout (60), both
# intersections, intersection-v1, highway-v0 and merge-v0 (20 each). heldout: the paper's nudge
# and recovery on seeds 0..59 and slow car 0..19, everything else 10000..10049 (n = 50).
# Then join the parts (python -m chauffeurnet.evaluate_merge OUT_DIR --out JOINED) and pair
# them against another planner's on the same seeds (python -m chauffeurnet.compare).
# WORKERS (default 2) processes per part; PY the interpreter.
set -euo pipefail
PY=${PY:-python}
WORKERS=${WORKERS:-2}
if [[ $# -ne 3 || ( $1 != tuning && $1 != heldout ) ]]; then
    echo "usage: $0 tuning|heldout PLANNER OUT_DIR" >&2
    exit 2
fi
SET=$1 PLANNER=$2 OUT=$3
[[ -e $PLANNER ]] || { echo "$0: no planner at $PLANNER" >&2; exit 2; }

part() {  # NAME SCENARIOS EPISODES SEED_OFFSET
    [[ -e $OUT/$1/summary.md ]] && return
    "$PY" -m chauffeurnet.evaluate planner="$PLANNER" "scenarios=$2" episodes="$3" \
        seed_offset="$4" workers="$WORKERS" videos=0 compare_to_expert=false progress=false \
        out_dir="$OUT/$1"
}

if [[ $SET == tuning ]]; then
    part recovery '[recovery]' 40 100
    part nudge '[nudge-two-oncoming,nudge]' 40 100
    part extra '[stock/merge-v0,roundabout]' 20 100
    part roundabout_120 '[roundabout]' 40 120
    part rest '[signalized-intersection,busy-intersection,stock/intersection-v1,'\
'stock/highway-v0]' 20 100
else
    part recovery '[recovery]' 60 0
    part nudge '[nudge]' 60 0
    part slow '[slow-car]' 20 0
    part hard_recovery '[hard-recovery]' 50 10000
    part nudge2 '[nudge-two-oncoming]' 50 10000
    part int_merge '[stock/intersection-v1,stock/merge-v0]' 50 10000
    part roundabout '[stock/roundabout-v0]' 50 10000
    part ours_roundabout '[roundabout]' 50 10000
    part dense '[dense-highway]' 50 10000
    part hwy '[stock/highway-v0]' 50 10000
    part ours_rest '[highway,merge,curvy-road]' 50 10000
    part busy '[busy-intersection]' 50 10000
    part signalized '[signalized-intersection]' 50 10000
fi
