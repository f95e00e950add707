#!/usr/bin/env bash
# models/chauffeurnet.pt in one command, from the M4 it is fine-tuned from (models/chauffeurnet_m4.pt):
#   bash experiments/headline/train.sh            (from the repository root, the venv active)
# 1. the interactive expert data (conf/collect_interactive.yaml, 336 episodes);
# 2. m5 on it: 3,000 steps from the M4 with one closed-loop aggregation round at step 1,500
#    (24 rollouts over conf/train.yaml's aggregation mix, a quarter of the samples after it);
# 3. m5_lights (models/chauffeurnet_m5_lights.pt): 1,500 more steps from m5 on the same data and
#    the same round's forks, with every standing frame of the expert kept and the frames whose
#    red light turns green within the label horizon left out (conf/experiment/m5_lights.yaml),
#    exported with its evaluation settings (0.6 s look-ahead, the controller's standstill hold
#    under 0.5 m of planned motion, and the look-ahead beyond a plan's end along its last
#    heading);
# 4. m5_far .. m5_far4: m5_lights widened to see 115 m ahead and fine-tuned in four stages, the
#    last with a round at the parked car (experiments/far_view/train.sh); m5_far4's export, with
#    the same evaluation settings, is models/chauffeurnet_m5_far4.pt;
# 5. m5_far5: 1,500 steps from m5_far4 with a round on its own drives
#    (experiments/far_view/mixed_round.sh), whose round the next stage includes;
# 6. m5_far6 (models/chauffeurnet_m5_far6.pt): 1,500 steps from m5_far4 with m5_far5's round
#    and one more at our roundabout, merge-v0, two oncoming cars and both recoveries
#    (experiments/far_view/ring_round.sh);
# 7. m5_far7 and m5_far8: 1,500 steps each from m5_far6 with both rounds, one with half of the
#    perturbations small (small_perturbations.sh), one with a round at intersection-v1, our
#    roundabout, two oncoming cars and recovery (junction_round.sh);
# 8. m5_soup, the mean of m5_far6's, m5_far7's and m5_far8's weights
#    (chauffeurnet.training.soup): models/chauffeurnet.pt.
# Every step resumes where it stopped: rerun the same command after an interruption.
set -euo pipefail
# PY and PRECISION (bf16 as recorded; PRECISION=auto on an AVX2-only CPU)
source experiments/far_view/common.sh
# m5_lights' run carries the 0.6 s look-ahead alone; its export adds the hold and the heading
# past a plan's end: the headline's evaluation settings, which the far_view stages' runs record
EVALUATION=conf/evaluation/headline.yaml
BASE=${BASE:-models/chauffeurnet_m4.pt}
RUN=${RUN:-runs/m5_interactive}
LIGHTS=${LIGHTS:-runs/m5_lights}
FAR4=${FAR4:-runs/m5_far4}
FAR5=${FAR5:-runs/m5_far5}
FAR6=${FAR6:-runs/m5_far6}
FAR7=${FAR7:-runs/m5_far7}
FAR8=${FAR8:-runs/m5_far8}
LIGHTS_OUT=${LIGHTS_OUT:-models/chauffeurnet_m5_lights.pt}
FAR4_OUT=${FAR4_OUT:-models/chauffeurnet_m5_far4.pt}
FAR6_OUT=${FAR6_OUT:-models/chauffeurnet_m5_far6.pt}
OUT=${OUT:-models/chauffeurnet.pt}
COMMON=(data.dir=data/interactive optim.warmup_steps=100 ema_decay=0.998
        data.perturbed_imitation_weight=1.0 threads=1 "precision=$PRECISION" val_every=500
        val_batches=20 snapshot_every=500 +evaluation.controller.lookahead_time_s=0.6
        progress=false resume=true)

"$PY" -m chauffeurnet.collect --config-name collect_interactive workers=2
"$PY" -m chauffeurnet.train experiment=m5 init_from="$BASE" out_dir="$RUN" steps=3000 \
    optim.lr=2e-4 aggregation.rounds=1 aggregation.rollouts=24 aggregation.samples_per_fork=2 \
    aggregation.share=0.25 "${COMMON[@]}"
"$PY" -m chauffeurnet.train experiment=m5_lights init_from="$RUN/last.pt" out_dir="$LIGHTS" \
    steps=1500 optim.lr=1e-4 aggregation.rounds=0 "aggregation.include=[$RUN/aggregated/round_0]" \
    aggregation.share=0.25 "${COMMON[@]}"
"$PY" -m chauffeurnet.training.export "$LIGHTS/last.pt" "$LIGHTS_OUT" --evaluation "$EVALUATION"
RUN="$RUN" LIGHTS="$LIGHTS" FAR4="$FAR4" PY="$PY" PRECISION="$PRECISION" bash experiments/far_view/train.sh
cp "$FAR4/planner.pt" "$FAR4_OUT.tmp" && mv "$FAR4_OUT.tmp" "$FAR4_OUT"
INIT="$FAR4/planner.pt" FAR5="$FAR5" PY="$PY" bash experiments/far_view/mixed_round.sh
INIT="$FAR4/planner.pt" FAR5="$FAR5" FAR6="$FAR6" PY="$PY" bash experiments/far_view/ring_round.sh
cp "$FAR6/planner.pt" "$FAR6_OUT.tmp" && mv "$FAR6_OUT.tmp" "$FAR6_OUT"
FAR5="$FAR5" FAR6="$FAR6" FAR7="$FAR7" PY="$PY" bash experiments/far_view/small_perturbations.sh
FAR5="$FAR5" FAR6="$FAR6" FAR8="$FAR8" PY="$PY" bash experiments/far_view/junction_round.sh
"$PY" -m chauffeurnet.training.soup "$FAR6/planner.pt" "$FAR7/planner.pt" "$FAR8/planner.pt" \
    --out "$OUT"
