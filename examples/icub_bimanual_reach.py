"""The paper's Fig. 5c-e: the iCub reaches with both hands at once, the waist shared by both arms.

    python examples/icub_bimanual_reach.py --out out/bimanual
"""

import argparse
from pathlib import Path

from pmp_schema.demos.reach import run_bimanual

if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("out/bimanual"))
    for line in run_bimanual(parser.parse_args().out):
        print(line)
