"""The ``pmp-schema`` command: reach with any robot, run the paper's demos, check a URDF."""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path

from pmp_schema.errors import InvalidParameterError, PmpError
from pmp_schema.files import output_directory
from pmp_schema.maps import cli as map_cli

DEMOS = ("reach", "bimanual", "naming", "push", "assembly")
#: Set to 1 to see the traceback of an internal error instead of its one-line summary.
TRACEBACK_VARIABLE = "PMP_SCHEMA_TRACEBACK"


class _Parser(argparse.ArgumentParser):
    """Bad arguments give one line and exit code 2, never a usage dump or a traceback."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")


def _seed(text: str) -> int:
    """A --seed value: a non-negative integer (numpy's generators refuse negative seeds)."""
    try:
        n = int(text)
    except ValueError:
        n = -1
    if n < 0:
        raise argparse.ArgumentTypeError(f"must be a non-negative integer, got {text!r}")
    return n


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="pmp-schema", description="Passive Motion Paradigm body schema and DARWIN demos.")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    r = sub.add_parser("reach", help="reach a target with one effector and write a page and a figure")
    r.add_argument("--robot", default="icub", help="icub, panda, ur5, talos or any example-robot-data robot")
    r.add_argument("--effector", default=None, help="effector frame (default: the robot's first)")
    r.add_argument("--target", type=float, nargs=3, required=True, metavar=("X", "Y", "Z"), help="target (m)")
    r.add_argument("--tool", choices=["stick"], default=None, help="hold a tool and reach with its tip")
    r.add_argument("--duration", type=float, default=1.0, help="movement time (s)")
    r.add_argument("--out", type=map_cli.directory, default=Path("out"), help="output directory")
    d = sub.add_parser("demo", help="run the paper's scenarios, write pages and figures")
    d.add_argument("which", nargs="?", default="all", choices=[*DEMOS, "all"])
    d.add_argument("--out", type=map_cli.directory, default=Path("out"), help="output directory")
    d.add_argument("--seed", type=_seed, default=0, help="seed of the demos' random draws (>= 0)")
    c = sub.add_parser("check", help="check a URDF: kinematics (Pinocchio vs yourdfpy, Jacobians), limits, meshes")
    c.add_argument("urdf", type=Path, nargs="+", help="the URDF file(s)")
    c.add_argument("--package-dir", type=Path, action="append", default=[], dest="package_dirs",
                   help="a directory that resolves package:// paths (repeatable)")
    c.add_argument("--effector", default=None, help="effector frame (default: the last frame of the tree)")
    c.add_argument("--samples", type=int, default=20, help="random configurations compared")
    c.add_argument("--skip-unloadable", action="store_true",
                   help="report files that make no body (no moving joint, unparsable) without failing")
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


def _check(args: argparse.Namespace) -> int:
    from pmp_schema.urdf_report import check_urdf

    if args.samples < 1:
        raise InvalidParameterError(f"--samples must be >= 1, got {args.samples}")
    failed, skipped = [], []
    for urdf in args.urdf:
        report = check_urdf(urdf, package_dirs=args.package_dirs, effector=args.effector, samples=args.samples)
        print("\n".join(report.lines()), end="\n\n" if len(args.urdf) > 1 else "\n", flush=True)
        if not report.ok:
            (skipped if args.skip_unloadable and not report.loads else failed).append(str(urdf))
    if len(args.urdf) > 1:
        passed = len(args.urdf) - len(failed) - len(skipped)
        print(f"{passed} passed, {len(skipped)} make no body (skipped"
              + (f": {', '.join(Path(f).name for f in skipped)}" if skipped else "") + f"), {len(failed)} failed"
              + (f": {', '.join(failed)}" if failed else ""))
    return 1 if failed else 0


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
        if args.command == "check":
            return _check(args)
        # before anything is computed; a map creates it only once it has something to write
        output_directory(args.out, "--out", create=args.command != "map")
        if args.command == "map":
            return map_cli.run(args)
        return _reach(args) if args.command == "reach" else _demo(args)
    except PmpError as exc:
        print(f"pmp-schema: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("pmp-schema: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # noqa: BLE001 - a user sees one line, never a traceback
        print(f"pmp-schema: internal error: {type(exc).__name__}: {exc} (please report it; set "
              f"{TRACEBACK_VARIABLE}=1 for the traceback)", file=sys.stderr)
        if os.environ.get(TRACEBACK_VARIABLE):
            raise
        return 1


if __name__ == "__main__":
    sys.exit(main())
