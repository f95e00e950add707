#!/usr/bin/env bash
# m5_far9, a candidate after m5_far6: m5_far6's planner (its training heads start afresh)
# fine-tuned 1,500 steps on data/interactive, data/nudge_more and both rounds before it (m5_far5's
# and m5_far6's, from step 0), with the sub-cell offset's loss weighted 3 times (conf/experiment/
# m5_far_subpixel.yaml). Runs after experiments/far_view/ring_round.sh. Resumable.
set -euo pipefail
source "$(dirname "$0")/common.sh"
after_far6_stage "${FAR9:-runs/m5_far9}" m5_far_subpixel
