#!/usr/bin/env bash
# The headline's stages after m5_lights, seeing 115 m ahead instead of 64 m (conf/experiment/
# m5_far.yaml); experiments/headline/train.sh runs them after runs/m5_lights, and so can this,
# from the repository root with the venv active, once runs/m5_lights/last.pt exists:
# 1. runs/m5_lights/last.pt widened to the cpu_far presets (chauffeurnet.training.widen: the
#    same weights, the raster's rows added ahead, one more FeatureNet level that adds nothing
#    until trained);
# 2. 2,500 steps of m5_far from it on the same data and the same aggregation round's forks, and
#    2,500 more in a second run from that one's last.pt (a fresh warm-up and cosine);
# 3. m5_far3: 128 more expert episodes at the parked car (data/nudge_more, training seeds
#    3000..) and 2,500 more steps with them beside data/interactive;
# 4. m5_far4 (models/chauffeurnet_m5_far4.pt): 2,500 more steps with one closed-loop round at
#    step 1,250 on the parked car with oncoming cars (conf/experiment/m5_far_oncoming.yaml: 36
#    rollouts, a 0.3 share of the samples from aggregated episodes, m5's round kept);
# mixed_round.sh and ring_round.sh go on from m5_far4 to m5_far6 (models/chauffeurnet_m5_far6.pt),
# small_perturbations.sh and junction_round.sh from m5_far6 to m5_far7 and m5_far8, whose soup
# with m5_far6 is models/chauffeurnet.pt (experiments/headline/train.sh).
# each run's planning weights exported with the headline's evaluation settings as it ends.
# Every step resumes where it stopped: rerun the same command after an interruption.
set -euo pipefail
source "$(dirname "$0")/common.sh"
RUN=${RUN:-runs/m5_interactive}
LIGHTS=${LIGHTS:-runs/m5_lights}
FAR=${FAR:-runs/m5_far}
FAR2=${FAR2:-runs/m5_far2}
FAR3=${FAR3:-runs/m5_far3}
FAR4=${FAR4:-runs/m5_far4}

if [ ! -f "$LIGHTS/last.pt" ]; then
    echo "$LIGHTS/last.pt is missing: run experiments/headline/train.sh" >&2
    exit 1
fi
[ -f "${FAR}_init.pt" ] || "$PY" -m chauffeurnet.training.widen "$LIGHTS/last.pt" "${FAR}_init.pt" \
    --preset cpu_far
M5_ROUND="aggregation.include=[$RUN/aggregated/round_0]"
COMMON=(experiment=m5_far aggregation.rounds=0 aggregation.share=0.25 "$M5_ROUND" "${SHARED[@]}")
"$PY" -m chauffeurnet.train init_from="${FAR}_init.pt" out_dir="$FAR" "${COMMON[@]}"
export_planner "$FAR"
"$PY" -m chauffeurnet.train init_from="$FAR/last.pt" out_dir="$FAR2" "${COMMON[@]}"
export_planner "$FAR2"
"$PY" -m chauffeurnet.collect '~mix' '+mix={nudge:1,nudge-two-oncoming:3}' episodes=128 \
    base_seed=3000 out_dir="$MORE" workers=2 progress=false
"$PY" -m chauffeurnet.train init_from="$FAR2/last.pt" out_dir="$FAR3" "${COMMON[@]}" \
    "data.extra_dirs=[$MORE]"
export_planner "$FAR3"
"$PY" -m chauffeurnet.train experiment=m5_far_oncoming init_from="$FAR3/last.pt" out_dir="$FAR4" \
    "$M5_ROUND" "${SHARED[@]}" "${ROUND[@]}"
export_planner "$FAR4"
