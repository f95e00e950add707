#!/usr/bin/env bash
# m5_far7, one of the headline soup's three (models/chauffeurnet.pt): m5_far6's planner (its
# training heads start afresh) fine-tuned 1,500 steps on data/interactive, data/nudge_more and both
# rounds before it (m5_far5's and m5_far6's, from step 0), with half of the perturbations small
# (conf/experiment/m5_far_small.yaml). Runs after experiments/far_view/ring_round.sh. Resumable.
set -euo pipefail
source "$(dirname "$0")/common.sh"
after_far6_stage "${FAR7:-runs/m5_far7}" m5_far_small
