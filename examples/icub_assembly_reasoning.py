"""The iCub assembles a MECCANO-like face into a body after finding out, by simulation, what it must do first.

    python examples/icub_assembly_reasoning.py --scenario fig10 --out out/assembly
    python examples/icub_assembly_reasoning.py --scenario all
    python examples/icub_assembly_reasoning.py --scenario fig10 --robot   # through the iCub's own body
"""

import argparse
from pathlib import Path

from pmp_schema.demos.assembly import SCENARIOS, run


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("out/assembly"), help="directory for the pages and figures")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--scenario", choices=[*SCENARIOS, "all"], default="fig10")
    parser.add_argument("--robot", action="store_true", help="act through the iCub's own body in the world")
    args = parser.parse_args()
    for name in SCENARIOS if args.scenario == "all" else [args.scenario]:
        for line in run(args.out, seed=args.seed, scenario=name, robot=args.robot):
            print(line)
        print()


if __name__ == "__main__":
    main()
