#!/usr/bin/env bash
# m5_far5, the stage whose round m5_far6 (models/chauffeurnet_m5_far6.pt) includes: m5_far4's
# exported planner (models/chauffeurnet_m5_far4.pt; its training heads start afresh) fine-tuned
# 1,500 steps with a second closed-loop round at step 750 on its own drives at the parked car (one
# and two oncoming cars), at highway-env's merge and intersection and in recovery
# (conf/experiment/m5_far_mixed.yaml: 36 rollouts, a 0.3 share), on data/interactive and
# data/nudge_more (experiments/far_view/train.sh collects both).
# No earlier round: the stage needs only m5_far4 and the expert data. Resumable.
set -euo pipefail
source "$(dirname "$0")/common.sh"
INIT=${INIT:-models/chauffeurnet_m5_far4.pt}
FAR5=${FAR5:-runs/m5_far5}
short_stage "$FAR5" "$INIT" m5_far_mixed
