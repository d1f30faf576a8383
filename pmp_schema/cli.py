"""The ``pmp-schema`` command: reach with any robot, and run the paper's demos."""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path

from pmp_schema.errors import PmpError
from pmp_schema.maps import cli as map_cli

DEMOS = ("reach", "bimanual", "naming", "push", "assembly")


class _Parser(argparse.ArgumentParser):
    """Bad arguments give one line and exit code 2, never a usage dump or a traceback."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="pmp-schema", description="Passive Motion Paradigm body schema and DARWIN demos.")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    r = sub.add_parser("reach", help="reach a target with one effector and write a page and a figure")
    r.add_argument("--robot", default="icub", help="icub, panda, ur5, talos or any example-robot-data robot")
    r.add_argument("--effector", default=None, help="effector frame (default: the robot's first)")
    r.add_argument("--target", type=float, nargs=3, required=True, metavar=("X", "Y", "Z"), help="target (m)")
    r.add_argument("--tool", choices=["stick"], default=None, help="hold a tool and reach with its tip")
    r.add_argument("--duration", type=float, default=1.0, help="movement time (s)")
    r.add_argument("--out", type=Path, default=Path("out"), help="output directory")
    d = sub.add_parser("demo", help="run the paper's scenarios, write pages and figures")
    d.add_argument("which", nargs="?", default="all", choices=[*DEMOS, "all"])
    d.add_argument("--out", type=Path, default=Path("out"), help="output directory")
    d.add_argument("--seed", type=int, default=0)
    map_cli.add_parser(sub)
    return p


def _demo_runner(name: str, seed: int) -> Callable[[Path], list[str]]:
    if name == "reach":
        from pmp_schema.demos.reach import run_reach

        return run_reach
    if name == "bimanual":
        from pmp_schema.demos.reach import run_bimanual

        return run_bimanual
    import importlib

    module = importlib.import_module(f"pmp_schema.demos.{name}")
    return lambda out: module.run(out, seed=seed)


def _reach(args: argparse.Namespace) -> int:
    from pmp_schema.demos.reach import reach
    from pmp_schema.robots import example_robot

    effector = args.effector or example_robot(args.robot).effectors[0]
    t0 = time.perf_counter()
    r, files = reach(args.out, args.target, robot=args.robot, effector=effector, stick=args.tool == "stick",
                     duration=args.duration)
    verdict = "reached" if r.reached else "NOT reached"
    tip = next(iter(r.error))
    print(f"{verdict}: {tip} residual {1000 * r.error[tip]:.3f} mm, movement {r.duration:.2f} s, "
          f"computed in {1000 * (time.perf_counter() - t0):.0f} ms")
    for f in files:
        print(f"wrote {f}")
    return 0


def _demo(args: argparse.Namespace) -> int:
    names = DEMOS if args.which == "all" else (args.which,)
    for i, name in enumerate(names, 1):
        print(f"[{i}/{len(names)}] {name} ...", flush=True)
        t0 = time.perf_counter()
        for line in _demo_runner(name, args.seed)(args.out / name):
            print(f"  {line}")
        print(f"  ({time.perf_counter() - t0:.1f} s)", flush=True)
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``pmp-schema``; returns the exit code (2 for bad arguments or input)."""
    args = _parser().parse_args(argv)
    try:
        if args.command == "map":
            return map_cli.run(args)
        return _reach(args) if args.command == "reach" else _demo(args)
    except PmpError as exc:
        print(f"pmp-schema: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
