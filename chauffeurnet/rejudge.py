"""``python -m chauffeurnet.rejudge FOLDER [--outcomes stuck ...] [--scenarios ...]``: judge an
evaluation's episodes again under this checkout's outcome rules, after they change.

The chosen episodes are driven again with the planner and settings their ``evaluation.json``
recorded (``--planner`` names the file where it has moved; its bytes are checked), each must
drive as recorded, and FOLDER's episodes.csv, summary.csv and summary.md are rewritten with the
new verdicts (or written to --out), with ``rejudged.json`` listing what changed."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from chauffeurnet.evaluation.rejudge import RejudgeError, rejudge
from chauffeurnet.evaluation.suite import summary_markdown


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        description="Judge an evaluation's episodes again under the current outcome rules.")
    parser.add_argument("folder", type=Path,
                        help="an evaluation's out_dir or a record folder (episodes.csv beside "
                             "evaluation.json, parts/*.json or the parts' folders)")
    parser.add_argument("--outcomes", nargs="+", default=None,
                        help="judge again only episodes with these outcomes (default: all)")
    parser.add_argument("--scenarios", nargs="+", default=None,
                        help="judge again only these scenarios (default: all)")
    parser.add_argument("--planner", default=None,
                        help="the evaluated planner file, where it is not at the recorded path")
    parser.add_argument("--workers", type=int, default=1, help="rollout processes")
    parser.add_argument("--out", type=Path, default=None, help="where to write (default: FOLDER)")
    args = parser.parse_args(argv)
    if args.workers < 1:
        sys.exit(f"rejudge: --workers must be at least 1, not {args.workers}")
    if not (args.folder / "episodes.csv").exists():
        sys.exit(f"rejudge: {args.folder} holds no episodes.csv")
    try:
        result = rejudge(args.folder, args.outcomes, args.scenarios, args.planner,
                         args.workers, args.out)
    except RejudgeError as e:
        sys.exit(f"rejudge: {e}")
    print(summary_markdown(result.summary, str(result.rows[0]["planner"])))
    for change in result.changed:
        print(f"{change['scenario']} seed {change['seed']}: {change['before']} -> "
              f"{change['after']}")
    print(f"{result.rerun} episodes driven again, {len(result.changed)} relabelled; in "
          f"{args.out or args.folder}")


if __name__ == "__main__":
    main()
