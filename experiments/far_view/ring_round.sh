#!/usr/bin/env bash
# m5_far6 (models/chauffeurnet_m5_far6.pt): m5_far4's exported planner
# (models/chauffeurnet_m5_far4.pt; its training heads start afresh) fine-tuned 1,500 steps on
# data/interactive, data/nudge_more and m5_far5's round on m5_far4's own drives (from step 0), with
# one more closed-loop round at step 750 on our roundabout, merge-v0, two oncoming cars and both
# recoveries (conf/experiment/m5_far_ring.yaml: 36 rollouts, a 0.3 share of the samples from
# aggregated episodes). Runs after experiments/far_view/mixed_round.sh, whose round it includes.
# Resumable.
set -euo pipefail
source "$(dirname "$0")/common.sh"
INIT=${INIT:-models/chauffeurnet_m5_far4.pt}
FAR5=${FAR5:-runs/m5_far5}
FAR6=${FAR6:-runs/m5_far6}
short_stage "$FAR6" "$INIT" m5_far_ring "aggregation.include=[$FAR5/aggregated/round_0]"
