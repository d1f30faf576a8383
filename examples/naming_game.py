"""The paper's naming games: teach five objects, then partial cues, imagination, contradictions, novelty."""

import argparse
from pathlib import Path

from pmp_schema.demos.naming import run


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", type=Path, default=Path("out/naming"), help="directory for the figures")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    for line in run(args.out, seed=args.seed):
        print(line)
    print(f"figures in {args.out}")


if __name__ == "__main__":
    main()
