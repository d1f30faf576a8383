"""Any chain, with an obstacle field superposed: the Panda's hand goes round a sphere on its way.

    python examples/panda_reach_around_obstacle.py --out out/panda
"""

import argparse
from pathlib import Path

import numpy as np

import pmp_schema as pmp

if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("out/panda"))
    out = parser.parse_args().out
    out.mkdir(parents=True, exist_ok=True)
    body = pmp.robots.example_robot("panda")
    schema = pmp.BodySchema(body, effectors=["panda_hand_tcp"])
    start = schema.forward(body.neutral())["panda_hand_tcp"]
    target = start + np.array([0.0, 0.3, -0.15])
    sphere = pmp.fields.Obstacle.sphere((start + target) / 2, 0.06, margin=0.01)
    r = schema.reach({"panda_hand_tcp": target}, fields=[sphere], mode="overt", duration=2.0)
    clearance = min(sphere.clearance(p)[0] for p in r.x["panda_hand_tcp"])
    print(f"{r.summary()}; closest approach {1000 * clearance:.1f} mm outside the clearance surface")
    markers = [pmp.viz.Marker("sphere", sphere.centre, radius=0.06, color=(0.8, 0.2, 0.2), opacity=0.5),
               pmp.viz.Marker("sphere", target, radius=0.015, color=(0.9, 0.8, 0.1))]
    pmp.viz.animate(body, [r], path=out / "panda_obstacle.html", markers=markers, title="Panda round an obstacle")
    pmp.viz.plot_rollout(r, out / "panda_obstacle.png", title="Panda reaching round an obstacle")
    print(f"wrote {out / 'panda_obstacle.html'} and {out / 'panda_obstacle.png'}")
