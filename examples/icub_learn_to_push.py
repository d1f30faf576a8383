"""The paper's Figs. 7-9: the iCub learns how a ball, a cube and a heavy box move when pushed, then pushes them.

    python examples/icub_learn_to_push.py --out out/push
"""

import argparse
from pathlib import Path

from pmp_schema.demos.push import run

if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("out/push"))
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    for line in run(args.out, seed=args.seed):
        print(line)
