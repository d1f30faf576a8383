"""The ``pmp-schema map`` command: a reachability map written as .npz, a figure and a meshcat page."""

from __future__ import annotations

import argparse
from pathlib import Path


def _workers(text: str) -> int:
    """A --workers value: a positive number of processes or actors."""
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text!r}")
    return n


def directory(text: str) -> Path:
    """An --out value: "" would silently mean the current directory."""
    if not text.strip():
        raise argparse.ArgumentTypeError("must name a directory, got ''")
    return Path(text)


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Add the ``map`` subcommand to the ``pmp-schema`` parser."""
    m = sub.add_parser("map", help="map where an effector (a pair, a tool's tip) reaches; write .npz, figure, page")
    m.add_argument("--robot", default="icub", help="icub, panda, ur5, talos or any example-robot-data robot")
    m.add_argument("--effector", nargs="+", default=None, metavar="FRAME",
                   help="effector frame, or two for a bimanual map (default: the robot's first)")
    m.add_argument("--tool", choices=["stick"], default=None, help="hold a tool in the (first) effector; map its tip")
    m.add_argument("--resolution", type=float, default=0.03, help="grid spacing (m)")
    m.add_argument("--bounds", type=float, nargs=6, default=None, metavar=("X0", "X1", "Y0", "Y1", "Z0", "Z1"),
                   help="grid box (m); default: around what the effector reaches")
    m.add_argument("--separation", type=float, nargs=3, default=None, metavar=("DX", "DY", "DZ"),
                   help="bimanual: first target minus second (m); default 0 0.1 0")
    m.add_argument("--duration", type=float, default=1.0, help="movement time of each reach (s)")
    m.add_argument("--workers", type=_workers, default=None, help="local worker processes (or Ray actors)")
    m.add_argument("--ray", nargs="?", const="local", default=None, metavar="ADDRESS",
                   help="evaluate on Ray: a cluster address (host:port, ray://host:port, auto), or alone for "
                        "a local instance")
    m.add_argument("--out", type=directory, default=Path("out"), help="output directory")


def run(args: argparse.Namespace) -> int:
    """Make the map, write it, print a one-line summary and the files written."""
    import numpy as np

    from pmp_schema import robots
    from pmp_schema.files import output_directory
    from pmp_schema.maps.mapping import reachability
    from pmp_schema.maps.recipe import SchemaRecipe

    bare = robots.icub() if args.robot == "icub" else robots.example_robot(args.robot)
    hands = tuple(args.effector or bare.effectors[:1])
    recipe = SchemaRecipe(robot=args.robot, effectors=hands,
                          tools=((hands[0], args.tool),) if args.tool else ())
    schema = recipe.build()
    effector = (schema.effectors[-1],) if args.tool else hands
    bounds = None if args.bounds is None else np.reshape(args.bounds, (3, 2))
    backend = "local" if args.ray is None else "ray"
    address = None if args.ray in (None, "local") else args.ray
    m = reachability(schema, effector if len(effector) > 1 else effector[0], bounds=bounds,
                     resolution=args.resolution, backend=backend, workers=args.workers, address=address,
                     separation=args.separation, duration=args.duration, recipe=recipe, progress=True)
    output_directory(args.out, "--out")
    stem = f"{args.robot}_{'+'.join(effector)}_map"
    files = [m.save(args.out / f"{stem}.npz"), m.plot(args.out / f"{stem}.png"),
             m.page(schema.body, args.out / f"{stem}.html")]
    print(m.summary())
    for f in files:
        print(f"wrote {f}")
    return 0
