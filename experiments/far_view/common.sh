# Sourced by experiments/far_view/*.sh: the settings every cpu_far fine-tuning stage shares,
# the headline's evaluation settings among them (conf/evaluation/headline.yaml, which each run
# records), and the export of a run's planning weights, which carries them on.
PY=${PY:-python}
MORE=${MORE:-data/nudge_more}
# the recorded runs' bf16; on a CPU without native bf16 (AVX2 only) PRECISION=auto gives fp32
PRECISION=${PRECISION:-bf16}
SHARED=(steps=2500 optim.lr=1e-4 data.dir=data/interactive optim.warmup_steps=100 ema_decay=0.998
        data.perturbed_imitation_weight=1.0 threads=1 "precision=$PRECISION" val_every=500 val_batches=20
        snapshot_every=500 progress=false resume=true +evaluation=headline)
# a stage with a closed-loop round: 0.3 of its samples from aggregated episodes after the round
ROUND=(aggregation.share=0.3 aggregation.samples_per_fork=2 aggregation.workers=2
       "data.extra_dirs=[$MORE]")

export_planner() {  # RUN_DIR: RUN_DIR/last.pt -> RUN_DIR/planner.pt, with the run's settings
    "$PY" -m chauffeurnet.training.export "$1/last.pt" "$1/planner.pt"
}

short_stage() {  # OUT_DIR INIT EXPERIMENT [OVERRIDE...]: 1,500 steps after m5_far4, exported
    # precision=auto (bf16 where the CPU has it natively, else fp32): such a stage fits in an
    # hour on an AVX2-only CPU, where bf16 is emulated
    local out_dir=$1 init=$2 experiment=$3
    shift 3
    "$PY" -m chauffeurnet.train experiment="$experiment" init_from="$init" out_dir="$out_dir" \
        "${SHARED[@]}" "${ROUND[@]}" steps=1500 precision=auto "$@"
    export_planner "$out_dir"
}

after_far6_stage() {  # OUT_DIR EXPERIMENT: a candidate after m5_far6, from its planner, with
    # m5_far5's and m5_far6's rounds from step 0 (FAR5, FAR6: their runs)
    local far5=${FAR5:-runs/m5_far5} far6=${FAR6:-runs/m5_far6}
    short_stage "$1" "$far6/planner.pt" "$2" \
        "aggregation.include=[$far5/aggregated/round_0,$far6/aggregated/round_0]"
}
