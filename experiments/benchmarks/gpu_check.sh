#!/usr/bin/env bash
# The prepared GPU check (the GPU preset's speed, and how long the study takes there),
# written to fit one call of a borrowed GPU machine (about 5-8 minutes):
#   1. model throughput of the paper and cpu presets at the GPU preset's batch (64), fp32 and
#      bf16
#      (model_speed.py --device cuda; no data loading)
#   2. the real trainer at hardware=gpu (400 x 400, batch 64) on the study's episodes: M4 for
#      STEPS steps, stopped halfway and resumed (a resume on the GPU), and M0 for STEPS / 2
#   3. each run's median samples/s from its metrics.csv, and the hours the five models of the
#      study take at those rates at the GPU preset's steps
#
#   bash experiments/benchmarks/gpu_check.sh DATA_DIR RESULTS_DIR [DEVICE]
#
# DATA_DIR: collected episodes (the study's outputs/paper_ablation/data, 22 MB, travels as a
# carried path). RESULTS_DIR gets log.txt, model_speed.txt, summary.txt and the two metrics.csv
# (few files: a device call returns at most 8). DEVICE: cuda (default) or cpu, which runs the
# same steps here as a rehearsal (a short one: STEPS=4 MODEL_PRESETS=cpu WORKERS=1
# TRAIN_OVERRIDES="batch_size=2 val_batches=1").
#
# The GPU machine has torch, OpenCV, tqdm and tensorboard but not Hydra, OmegaConf or
# gymnasium. Their wheels travel in .whl/ (git-ignored through .git/info/exclude), made here
# once per checkout:
#   pip download --no-deps --only-binary=:all: --python-version 3.12 --implementation cp \
#       --platform manylinux_2_28_x86_64 --platform any -d .whl hydra-core==1.3.8 \
#       omegaconf==2.3.1 gymnasium==1.4.0 farama-notifications==0.0.6
#   pip wheel --no-deps -w .whl antlr4-python3-runtime==4.9.3   # an sdist only: built here
# A device call carries the whole working tree, at most 64 MiB with the carried paths. At
# commit 9b75e92 the tracked files alone are 77.5 MB (29 MB of them the study's handover, 28 MB
# GIFs), so the tree must be slimmed before the call, or a subset of the data carried. Then the
# call carries .whl and the data folder:
#   run(command="bash experiments/benchmarks/gpu_check.sh outputs/paper_ablation/data $OUT",
#       carry=[".whl", "outputs/paper_ablation/data"], timeout_s=540)
set -euo pipefail

DATA_DIR=${1:?usage: gpu_check.sh DATA_DIR RESULTS_DIR [DEVICE]}
RESULTS_DIR=${2:?usage: gpu_check.sh DATA_DIR RESULTS_DIR [DEVICE]}
DEVICE=${3:-cuda}
STEPS=${STEPS:-600}              # M4's steps; a multiple of 2
WORKERS=${WORKERS:-12}           # loader processes (the machine has 16 cores)
MODEL_PRESETS=${MODEL_PRESETS:-"paper cpu"}
TRAIN_OVERRIDES=${TRAIN_OVERRIDES:-}   # further Hydra overrides of both runs
WORK_DIR=${WORK_DIR:-$(mktemp -d /tmp/gpu_check.XXXXXX)}
HALF=$((STEPS / 2))
mkdir -p "$RESULTS_DIR"
exec > >(tee "$RESULTS_DIR/log.txt") 2>&1
export PYTHONUNBUFFERED=1 OMP_WAIT_POLICY=PASSIVE

if [ -d .whl ]; then
    python3 -m pip install -q --no-index --no-deps --no-compile --no-cache-dir --upgrade \
        --target /tmp/gpu_check_site .whl/*.whl
    export PYTHONPATH="/tmp/gpu_check_site:$PWD${PYTHONPATH:+:$PYTHONPATH}"
else
    export PYTHONPATH="$PWD${PYTHONPATH:+:$PYTHONPATH}"
fi
echo "== $(date -u +%FT%TZ) commit $(git rev-parse --short HEAD 2>/dev/null || echo unknown)," \
    "device $DEVICE, $(nproc) cores, data $DATA_DIR ($(ls "$DATA_DIR" | grep -c '\.npz$') episodes)"
if [ "$DEVICE" != cpu ]; then nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv; fi

# a missing package fails here in seconds, not after minutes
python3 -c "import chauffeurnet.train, chauffeurnet.training.loop, hydra, omegaconf, gymnasium"
BATCH=$(python3 -c "from omegaconf import OmegaConf
print(OmegaConf.load('conf/hardware/gpu.yaml').batch_size)")  # the trainer's, below

echo "== 1. model throughput"
# Not fatal: the trainer's timings below are the point of the call.
# shellcheck disable=SC2086  # MODEL_PRESETS is a list
python3 experiments/benchmarks/model_speed.py --device "$DEVICE" --batch "$BATCH" --threads 1 \
    --rounds 3 --presets $MODEL_PRESETS | tee "$RESULTS_DIR/model_speed.txt" ||
    echo "model_speed.py FAILED (above); going on with the training"

echo "== 2. training at hardware=gpu"
train() {  # NAME EXPERIMENT STEPS [OVERRIDES...]
    local name=$1 experiment=$2 steps=$3
    shift 3
    # shellcheck disable=SC2086  # TRAIN_OVERRIDES is a list
    python3 -m chauffeurnet.train hardware=gpu "experiment=$experiment" "device=$DEVICE" \
        "data.dir=$DATA_DIR" "data.workers=$WORKERS" "out_dir=$WORK_DIR/$name" \
        "steps=$steps" "val_every=$HALF" val_batches=5 progress=false \
        "hydra.run.dir=$WORK_DIR/hydra_$name" $TRAIN_OVERRIDES "$@"
}
start=$(date +%s)
train m4 m4 "$STEPS" "stop_at_step=$HALF"
train m4 m4 "$STEPS" resume=true  # the resume on this device
echo "M4: $((STEPS)) steps in $(($(date +%s) - start)) s, with a stop and a resume"
start=$(date +%s)
train m0 m0 "$HALF"
echo "M0: $HALF steps in $(($(date +%s) - start)) s"
cp "$WORK_DIR/m4/metrics.csv" "$RESULTS_DIR/m4_metrics.csv"
cp "$WORK_DIR/m0/metrics.csv" "$RESULTS_DIR/m0_metrics.csv"

echo "== 3. rates and the study's time"
python3 - "$WORK_DIR" "$STEPS" <<'EOF' | tee "$RESULTS_DIR/summary.txt"
import csv
import statistics
import sys
from pathlib import Path

import torch
from omegaconf import OmegaConf

work, steps = Path(sys.argv[1]), int(sys.argv[2])
last = torch.load(work / "m4" / "last.pt", map_location="cpu", weights_only=False)
resumed = last["step"] == steps
print(f"M4 resumed to step {last['step']} of {steps}: {'ok' if resumed else 'FAILED'}")
# The study's GPU run: conf/hardware/gpu.yaml's steps and batch; M0 and M1 train without the
# environment heads (M0's rate), M2..M4 with them (M4's rate).
preset = OmegaConf.load("conf/hardware/gpu.yaml")
gpu_steps, batch = int(preset.steps), int(preset.batch_size)
hours = {}
for model in ("m0", "m4"):
    with (work / model / "metrics.csv").open() as f:
        rows = [r for r in csv.DictReader(f) if r.get("train/samples_per_s")]
    rates = [float(r["train/samples_per_s"]) for r in rows[len(rows) // 5:]]  # past warm-up
    rate = statistics.median(rates)
    hours[model] = gpu_steps * batch / rate / 3600
    print(f"{model}: median {rate:.0f} samples/s over {len(rates)} log rows "
          f"(first fifth skipped); {gpu_steps} steps at batch {batch}: {hours[model]:.2f} h")
print(f"study's training at the GPU preset, one GPU, one model at a time: "
      f"{2 * hours['m0'] + 3 * hours['m4']:.1f} h (2 x M0's rate + 3 x M4's)")
sys.exit(0 if resumed else 1)
EOF
# let tee write the log's end before the script exits
exec >&- 2>&-
wait
