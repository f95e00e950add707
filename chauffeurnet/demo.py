"""``make demo``: the pipeline at small scale, ending in a Markdown report.

collect expert episodes of every scenario -> pictures of their rasters -> closed-loop
evaluation of the expert, constant velocity and a trained checkpoint (by default the committed
M2 model) on the paper's three scenarios -> ``report.md``.

    python -m chauffeurnet.demo [--out outputs/demo] [--checkpoint PATH] [--episodes 2]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from chauffeurnet.data.collection import collect, plan_jobs
from chauffeurnet.evaluation.suite import evaluate, summary_markdown
from chauffeurnet.render import render_episode_frames
from chauffeurnet.scenario_names import SCENARIOS, file_stem

PAPER_SCENARIOS = ["nudge", "recovery", "slow-car"]
# The M2 model of experiments/results/training/README.md (model card there).
COMMITTED_CHECKPOINT = (Path(__file__).resolve().parents[1]
                        / "experiments/results/training/m2_cpu_best.pt")
DEMO_SEED = 2000


def run_demo(out_dir: Path, checkpoint: Path | None, episodes: int, workers: int) -> Path:
    start = time.perf_counter()
    out_dir.mkdir(parents=True, exist_ok=True)
    data_dir = out_dir / "episodes"
    manifest = collect(plan_jobs(dict.fromkeys(SCENARIOS, 1), len(SCENARIOS), DEMO_SEED),
                       data_dir, workers=workers)
    pictures = []
    for name in SCENARIOS:
        path = data_dir / f"{file_stem(name, DEMO_SEED)}.npz"
        pictures += render_episode_frames(path, [40], out_dir / "pictures")  # takeover, 8 s
    planners = ["expert", "constant-velocity"] + ([str(checkpoint)] if checkpoint else [])
    tables = []
    for planner in planners:
        label = Path(planner).stem if planner == str(checkpoint) else planner
        result = evaluate(planner, PAPER_SCENARIOS, episodes, out_dir / "evaluate" / label,
                          workers=workers, videos=1, compare_to_expert=planner != "expert")
        tables.append((label, result))
    lines = ["# chauffeurnet demo", "",
             f"{manifest['episodes_total']} expert episodes ({manifest['frames_total']} frames) "
             f"collected into `{data_dir}`.", "", "## Input rasters (composite)", ""]
    lines += [f"![{p.stem}]({p.relative_to(out_dir)})" for p in pictures if "composite" in p.name]
    lines += ["", "## Closed loop on the paper's scenarios", ""]
    for label, result in tables:
        lines += [summary_markdown(result.summary, label), ""]
        lines += [f"![{v.stem}]({v.relative_to(out_dir)})"
                  for v in sorted((result.out_dir / "videos").glob("*.gif"))]
        lines.append("")
    lines.append(f"Wall time: {time.perf_counter() - start:.0f} s.")
    report = out_dir / "report.md"
    report.write_text("\n".join(lines) + "\n")
    return report


def main() -> None:
    parser = argparse.ArgumentParser(description="chauffeurnet demo pipeline")
    parser.add_argument("--out", type=Path, default=Path("outputs/demo"))
    parser.add_argument("--checkpoint", type=Path, default=COMMITTED_CHECKPOINT,
                        help="a ChauffeurNet checkpoint to evaluate too ('none' to skip)")
    parser.add_argument("--episodes", type=int, default=2, help="seeds per scenario")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    checkpoint = None if str(args.checkpoint) == "none" else args.checkpoint
    report = run_demo(args.out, checkpoint, args.episodes, args.workers)
    print(f"report: {report.resolve()}")


if __name__ == "__main__":
    main()
