"""Pick a run's checkpoint in closed loop, on tuning seeds disjoint from the evaluation seeds.

    python -m chauffeurnet.pick outputs/run/snapshots/*.pt outputs/run/best.pt \
        [--scenarios nudge recovery] [--episodes 20] [--seed-offset 100] \
        [--lookahead-s 0.6] [--rollout-override +rollout.controller.min_lookahead_m=2.0] \
        [--out outputs/run/pick]

The open-loop validation error that chooses ``best.pt`` does not rank checkpoints by how they
drive: neighbouring checkpoints of one run differed by up to 30 points of nudge passes. Each
checkpoint is evaluated on seeds seed_offset .. seed_offset + episodes - 1 of each scenario
(100..119 by default), which must lie within the tuning seeds 100..999 (chauffeurnet.seeds) and
clear of the evaluation seeds 0 .. evaluation_episodes - 1 (0..59: the paper's 0..19 and the 40
more this project reports), so the pick does not fit the test. Each
evaluation goes to ``OUT/<run>_<checkpoint stem>/`` with the settings it ran under; one already
there under the same settings is read, not rerun, so a killed pick resumes. The pick: highest
mean success rate over the scenarios, then the highest lowest rate, then the later checkpoint.
``OUT/pick.csv`` lists every checkpoint, and ``OUT/pick_inputs.json`` what the pick was asked.
``--rollout-override`` takes the Hydra overrides of conf/evaluate.yaml's ``rollout`` block that
``chauffeurnet.evaluate`` takes, so that a checkpoint can be picked under the rollout settings
it will be evaluated under. An evaluation in OUT made under other settings stops the pick,
unless ``--redo-stale`` (then it is renamed aside and made again). Each checkpoint runs under
the evaluation settings it carries where the options leave a field unset, as in
``chauffeurnet.evaluate``.
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import io
import json
import shutil
from pathlib import Path
from typing import Any

from hydra import compose, initialize_config_dir

from chauffeurnet.atomic import write_json_atomic, write_text_atomic
from chauffeurnet.evaluate import rollout_config
from chauffeurnet.evaluation.outcomes import SUCCESS
from chauffeurnet.evaluation.rollout import RolloutConfig
from chauffeurnet.evaluation.suite import evaluate
from chauffeurnet.planning.controller import ControllerConfig
from chauffeurnet.seeds import TUNING_SEEDS, require_within
from chauffeurnet.training.checkpoint import load_checkpoint

CONF = Path(__file__).resolve().parents[1] / "conf"
INPUTS_NAME = "pick_inputs.json"  # beside pick.csv


def success_rates(summary_csv: Path, scenarios: list[str]) -> dict[str, float]:
    """Percent of episodes with each scenario's success label, from a suite summary.csv."""
    with summary_csv.open() as f:
        rows = {row["scenario"]: row for row in csv.DictReader(f)}
    missing = [s for s in scenarios if s not in rows]
    if missing:
        raise ValueError(f"{summary_csv} has no rows for scenario(s) {missing}")
    return {s: float(rows[s][f"{SUCCESS.get(s, 'pass')}_pct"]) for s in scenarios}


def pick_key(row: dict[str, Any], scenarios: list[str]) -> tuple[float, float, int]:
    rates = [row[s] for s in scenarios]
    return (sum(rates) / len(rates), min(rates), row["step"])


def rollout_settings(overrides: list[str], lookahead_s: float | None = None,
                     checkpoint: Path | None = None) -> RolloutConfig:
    """conf/evaluate.yaml's ``rollout`` block under ``overrides`` (``rollout.*`` only), and the
    controller's look-ahead ``lookahead_s`` where given (it wins over an override's, as the
    study's --lookahead does in its evaluations); with ``checkpoint``, the settings it carries
    fill the controller fields neither sets."""
    stray = [o for o in overrides if not o.lstrip("+~").startswith("rollout.")]
    if stray:
        raise ValueError(f"--rollout-override {stray}: only rollout.* settings apply to a pick, "
                         "e.g. +rollout.controller.min_lookahead_m=2.0")
    lookahead = [] if lookahead_s is None else [
        f"++rollout.controller.lookahead_time_s={lookahead_s}"]
    with initialize_config_dir(config_dir=str(CONF), version_base=None):
        cfg = compose("evaluate", overrides=[*overrides, *lookahead])
    return rollout_config(cfg.rollout, None if checkpoint is None else str(checkpoint))


def set_aside(folder: Path, settings: dict[str, Any]) -> Path:
    """Rename an evaluation made under other ``settings`` out of the way (kept, not lost)."""
    digest = hashlib.blake2b(json.dumps(settings, sort_keys=True).encode(), digest_size=4)
    aside = folder.with_name(f"{folder.name}.settings-{digest.hexdigest()}")
    shutil.rmtree(aside, ignore_errors=True)  # an older copy of the same settings' results
    folder.rename(aside)
    return aside


def pick_inputs(checkpoints: list[Path], scenarios: list[str], episodes: int, seed_offset: int,
                lookahead_s: float | None, rollout_overrides: list[str]) -> dict[str, Any]:
    """The pick's command-line inputs, as recorded in INPUTS_NAME."""
    return {"checkpoints": [str(c) for c in checkpoints], "scenarios": list(scenarios),
            "episodes": episodes, "seed_offset": seed_offset, "lookahead_s": lookahead_s,
            "rollout_overrides": list(rollout_overrides)}


def run_name(checkpoint: Path) -> str:
    """The run folder's name: the parent of ``snapshots/``, else the checkpoint's folder."""
    folder = checkpoint.resolve().parent
    return folder.parent.name if folder.name == "snapshots" else folder.name


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkpoints", nargs="+", type=Path)
    parser.add_argument("--scenarios", nargs="+", default=["nudge", "recovery"])
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--seed-offset", type=int, default=100)
    parser.add_argument("--lookahead-s", type=float, default=None,
                        help="the controller's look-ahead time (default: the overrides', else "
                             f"the controller's {ControllerConfig.lookahead_time_s} s)")
    parser.add_argument("--rollout-override", nargs="+", action="extend", default=[],
                        metavar="rollout.KEY=VALUE",
                        help="Hydra overrides of conf/evaluate.yaml's rollout block, as "
                             "chauffeurnet.evaluate takes them")
    parser.add_argument("--evaluation-episodes", type=int, default=60,
                        help="the evaluation seeds 0..N-1, which tuning must not touch")
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--out", type=Path, default=None,
                        help="default: pick/ inside the first checkpoint's folder")
    parser.add_argument("--redo-stale", action="store_true",
                        help="evaluate again a checkpoint evaluated in --out under other "
                             "settings (the old evaluation is renamed aside), rather than stop")
    args = parser.parse_args()
    try:
        require_within(args.seed_offset, args.episodes, TUNING_SEEDS, "checkpoint pick")
    except ValueError as e:
        parser.error(str(e))
    # an evaluation of more than the evaluation range's seeds reaches into the tuning seeds
    if args.seed_offset < args.evaluation_episodes:
        parser.error(f"--seed-offset {args.seed_offset} overlaps the evaluation seeds "
                     f"0..{args.evaluation_episodes - 1}: tune on other seeds")
    out = args.out or args.checkpoints[0].parent / "pick"
    rollout_settings(args.rollout_override, args.lookahead_s)  # a stray override stops here
    rows = []
    for checkpoint in args.checkpoints:
        step = int(load_checkpoint(checkpoint)["step"])  # also names a bad file early
        rollout = rollout_settings(args.rollout_override, args.lookahead_s, checkpoint)
        settings = {"scenarios": args.scenarios, "episodes": args.episodes,
                    "seed_offset": args.seed_offset,
                    "lookahead_time_s": rollout.controller.lookahead_time_s}
        if args.rollout_override:  # only then: picks made before the option keep their settings
            settings["rollout_overrides"] = args.rollout_override
        folder = out / f"{run_name(checkpoint)}_{checkpoint.stem}"
        summary, ran_with = folder / "summary.csv", folder / "pick_settings.json"
        earlier = json.loads(ran_with.read_text()) if ran_with.exists() else None
        if summary.exists() and earlier not in (None, settings):
            if not args.redo_stale:
                raise ValueError(f"{folder} was evaluated under other settings ({earlier}): "
                                 "choose another --out, or --redo-stale")
            aside = set_aside(folder, earlier)
            print(f"{folder}: evaluated under other settings, moved to {aside}", flush=True)
        if not (summary.exists() and ran_with.exists()):
            evaluate(str(checkpoint.resolve()), args.scenarios, args.episodes, folder,
                     args.seed_offset, args.workers, videos=0, compare_to_expert=False,
                     rollout=rollout, progress=False)
            write_json_atomic(ran_with, settings)
        rates = success_rates(summary, args.scenarios)
        rows.append({"checkpoint": str(checkpoint), "step": step, **rates})
        print(f"{checkpoint} (step {step}): "
              + ", ".join(f"{s} {r:.0f} %" for s, r in rates.items()), flush=True)
    best = max(rows, key=lambda row: pick_key(row, args.scenarios))
    table = io.StringIO()
    writer = csv.DictWriter(table, ["checkpoint", "step", *args.scenarios, "picked"])
    writer.writeheader()
    for row in rows:
        writer.writerow({**{k: row[k] for k in ("checkpoint", "step", *args.scenarios)},
                         "picked": row is best})
    # what the pick was asked, for a caller to tell whether it is still the pick it wants
    # (before pick.csv, which a finished pick writes last)
    write_json_atomic(out / INPUTS_NAME, pick_inputs(
        args.checkpoints, args.scenarios, args.episodes, args.seed_offset, args.lookahead_s,
        args.rollout_override))
    write_text_atomic(out / "pick.csv", table.getvalue())
    print(f"picked {best['checkpoint']} (seeds {args.seed_offset}.."
          f"{args.seed_offset + args.episodes - 1}); table in {out / 'pick.csv'}")


if __name__ == "__main__":
    main()
