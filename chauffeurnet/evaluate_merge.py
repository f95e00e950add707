"""``python -m chauffeurnet.evaluate_merge ROOT [--out DIR]``: the parts of a split evaluation
(``python -m chauffeurnet.evaluate -m ... out_dir=ROOT``) as one episodes.csv, summary.csv and
summary.md, in ROOT unless --out names another folder."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from chauffeurnet.evaluation.merge import MergeError, merge
from chauffeurnet.evaluation.suite import summary_markdown


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        description="Merge the parts of a split evaluation into one.")
    parser.add_argument("root", type=Path, help="the sweep's out_dir, holding one folder a part")
    parser.add_argument("--out", type=Path, default=None, help="where to write (default: ROOT)")
    args = parser.parse_args(argv)
    try:
        result = merge(args.root, args.out)
    except MergeError as e:
        sys.exit(f"evaluate_merge: {e}")
    print(summary_markdown(result.summary, result.rows[0]["planner"]))
    print(f"{len(result.rows)} episodes: episodes.csv, summary.csv and summary.md in "
          f"{result.out_dir}")


if __name__ == "__main__":
    main()
