"""The iCub assembles a MECCANO-like face into a body after finding out, by simulation, that it must push first."""

import argparse
from pathlib import Path

from pmp_schema.demos.assembly import run


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", type=Path, default=Path("out/assembly"), help="directory for the page and figure")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    for line in run(args.out, seed=args.seed):
        print(line)


if __name__ == "__main__":
    main()
