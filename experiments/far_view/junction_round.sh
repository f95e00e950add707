#!/usr/bin/env bash
# m5_far8, one of the headline soup's three (models/chauffeurnet.pt): m5_far6's planner (its
# training heads start afresh) fine-tuned 1,500 steps on data/interactive, data/nudge_more and the
# rounds of m5_far5 and m5_far6 (from step 0), with one more closed-loop round at step 750 on
# intersection-v1 and our roundabout (12 rollouts each), two oncoming cars and recovery (6 each)
# (conf/experiment/m5_far_junction.yaml). Runs after experiments/far_view/ring_round.sh. Resumable.
set -euo pipefail
source "$(dirname "$0")/common.sh"
after_far6_stage "${FAR8:-runs/m5_far8}" m5_far_junction
