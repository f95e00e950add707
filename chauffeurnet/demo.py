"""``make demo``: the pipeline at small scale, ending in a Markdown report.

collect expert episodes of every scenario -> pictures of their rasters -> [train a model] ->
closed-loop evaluation of the expert, constant velocity and a trained checkpoint on the paper's
three scenarios -> ``report.md`` with the tables, the rasters, the model's training curves and
rollout videos.

    python -m chauffeurnet.demo [--out outputs/demo] [--checkpoint PATH] [--episodes 2]
    python -m chauffeurnet.demo --train-steps 1500      # ``make demo-train``: train one too

By default the model is models/chauffeurnet.pt (model card models/chauffeurnet.md), evaluated
under the settings it carries; with ``--train-steps`` the demo collects ``--train-episodes``
more expert episodes and trains M4 on them at the cpu preset first.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from hydra import compose, initialize_config_dir

from chauffeurnet.atomic import write_text_atomic
from chauffeurnet.data.collection import collect, plan_jobs
from chauffeurnet.evaluation.planners import planner_rollout
from chauffeurnet.evaluation.rollout import RolloutConfig
from chauffeurnet.evaluation.suite import evaluate, summary_markdown
from chauffeurnet.planning.controller import ControllerConfig
from chauffeurnet.render import render_episode_frames
from chauffeurnet.scenario_names import SCENARIOS, file_stem
from chauffeurnet.training.loop import run_training
from chauffeurnet.training.plots import plot_training_curves

PAPER_SCENARIOS = ["nudge", "recovery", "slow-car"]
REPO = Path(__file__).resolve().parents[1]
# The product's model (model card models/chauffeurnet.md), the mean of three fine-tunes' weights,
# and the curves of the fifteen training stages of the first of them (m5_far6) in one CSV.
COMMITTED_CHECKPOINT = REPO / "models/chauffeurnet.pt"
COMMITTED_METRICS = REPO / "models/chauffeurnet_metrics.csv"
DEMO_SEED = 2000
TRAIN_SEED = 3000  # the demo's training episodes: apart from the suite's seeds and the demo's
# the paper's three scenarios weigh most, as in the ablation's data (conf/collect.yaml's names)
TRAIN_MIX = {"nudge": 4, "slow-car": 2, "recovery": 2, "curvy-road": 2,
             "signalized-intersection": 1, "highway": 1, "merge": 1, "roundabout": 1}


def train_demo_model(out_dir: Path, steps: int, episodes: int, workers: int) -> Path:
    """Collect ``episodes`` expert episodes and train M4 on them for ``steps`` steps (cpu preset,
    one thread, bf16 where the CPU has it natively, else fp32); returns the run folder."""
    data_dir = out_dir / "train_episodes"
    collect(plan_jobs(TRAIN_MIX, episodes, TRAIN_SEED), data_dir, workers=workers)
    run_dir = out_dir / "train"
    with initialize_config_dir(config_dir=str(REPO / "conf"), version_base=None):
        cfg = compose("train", overrides=[
            "experiment=m4", f"data.dir={data_dir}", f"out_dir={run_dir}", f"steps={steps}",
            f"val_every={max(steps // 5, 1)}", "threads=1", "precision=auto", "resume=true"])
    run_training(cfg)
    return run_dir


def run_demo(out_dir: Path, checkpoint: Path | None, episodes: int, workers: int,
             train_steps: int = 0, train_episodes: int = 60,
             lookahead_s: float | None = None) -> Path:
    """``lookahead_s``: the controller's look-ahead for the model (None: the one its checkpoint
    carries, else the controller's default)."""
    start = time.perf_counter()
    out_dir.mkdir(parents=True, exist_ok=True)
    data_dir = out_dir / "episodes"
    manifest = collect(plan_jobs(dict.fromkeys(SCENARIOS, 1), len(SCENARIOS), DEMO_SEED),
                       data_dir, workers=workers)
    pictures = []
    for name in SCENARIOS:
        path = data_dir / f"{file_stem(name, DEMO_SEED)}.npz"
        pictures += render_episode_frames(path, [40], out_dir / "pictures")  # takeover, 8 s
    metrics_csv = [COMMITTED_METRICS] if checkpoint == COMMITTED_CHECKPOINT else None
    if train_steps > 0:
        run_dir = train_demo_model(out_dir, train_steps, train_episodes, workers)
        checkpoint, metrics_csv = run_dir / "best.pt", [run_dir / "metrics.csv"]
    curves = None
    if metrics_csv is not None and all(path.exists() for path in metrics_csv):
        curves = plot_training_curves(metrics_csv, out_dir / "training_curves.png",
                                      f"training curves of {checkpoint.name}")
    planners = ["expert", "constant-velocity"] + ([str(checkpoint)] if checkpoint else [])
    base = RolloutConfig() if lookahead_s is None else RolloutConfig(
        controller=ControllerConfig(lookahead_time_s=lookahead_s))
    model_rollout = None if checkpoint is None else planner_rollout(
        str(checkpoint), base, given=[] if lookahead_s is None else ["lookahead_time_s"])
    tables = []
    for planner in planners:
        is_model = planner == str(checkpoint)
        label = Path(planner).stem if is_model else planner
        result = evaluate(planner, PAPER_SCENARIOS, episodes, out_dir / "evaluate" / label,
                          workers=workers, videos=1, compare_to_expert=planner != "expert",
                          rollout=model_rollout if is_model else None)
        tables.append((label, result))
    lines = ["# chauffeurnet demo", "",
             f"{manifest['episodes_total']} expert episodes ({manifest['frames_total']} frames) "
             f"collected into `{data_dir}`.", "", "## Input rasters (composite)", ""]
    lines += [f"![{p.stem}]({p.relative_to(out_dir)})" for p in pictures if "composite" in p.name]
    if curves is not None:
        lines += ["", f"## Training curves of `{checkpoint}`", "",
                  f"![training curves]({curves.relative_to(out_dir)})"]
    lines += ["", "## Closed loop on the paper's scenarios", ""]
    if model_rollout is not None:
        controller = model_rollout.controller
        hold = (f", held still while it plans under {controller.stand_hold_motion_m} m of motion"
                if controller.stand_hold_motion_m > 0 else "")
        beyond = (", beyond a plan's end along its last heading"
                  if controller.beyond_plan_end == "heading" else "")
        lines += [f"The model's plans are tracked with a {controller.lookahead_time_s} s "
                  f"controller look-ahead{beyond}{hold}.", ""]
    for label, result in tables:
        lines += [summary_markdown(result.summary, label), ""]
        lines += [f"![{v.stem}]({v.relative_to(out_dir)})"
                  for v in sorted((result.out_dir / "videos").glob("*.gif"))]
        lines.append("")
    lines.append(f"Wall time: {time.perf_counter() - start:.0f} s.")
    report = out_dir / "report.md"
    write_text_atomic(report, "\n".join(lines) + "\n")
    return report


def main() -> None:
    parser = argparse.ArgumentParser(description="chauffeurnet demo pipeline")
    parser.add_argument("--out", type=Path, default=Path("outputs/demo"))
    parser.add_argument("--checkpoint", type=Path, default=COMMITTED_CHECKPOINT,
                        help="a ChauffeurNet checkpoint to evaluate too ('none' to skip)")
    parser.add_argument("--episodes", type=int, default=2, help="seeds per scenario")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--train-steps", type=int, default=0,
                        help="train M4 for this many steps first and evaluate it instead")
    parser.add_argument("--train-episodes", type=int, default=60,
                        help="expert episodes collected for that training")
    parser.add_argument("--lookahead-s", type=float, default=None,
                        help="the controller's look-ahead time for the model (default: the "
                             "one its checkpoint carries, else the controller's own)")
    args = parser.parse_args()
    checkpoint = None if str(args.checkpoint) == "none" else args.checkpoint
    report = run_demo(args.out, checkpoint, args.episodes, args.workers, args.train_steps,
                      args.train_episodes, args.lookahead_s)
    print(f"report: {report.resolve()}")


if __name__ == "__main__":
    main()
