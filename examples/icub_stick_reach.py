"""Tool use extends the body schema: a target beyond the iCub's hand is reached with a stick.

    python examples/icub_stick_reach.py --out out/stick
"""

import argparse
from pathlib import Path

import numpy as np

import pmp_schema as pmp

if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("out/stick"))
    out = parser.parse_args().out
    out.mkdir(parents=True, exist_ok=True)
    body = pmp.robots.icub()
    schema = pmp.BodySchema(body, effectors=["r_hand"])
    target = np.array([-0.64, 0.21, 0.05])
    bare = schema.reach({"r_hand": target})
    print(f"bare hand: {bare.summary()}")
    tip = schema.attach_tool("r_hand", pmp.robots.tool("stick"))
    r = schema.reach({tip: target}, mode="overt")
    print(f"with the stick: {r.summary()}")
    marker = pmp.viz.Marker("sphere", target, radius=0.015, color=(0.9, 0.8, 0.1))
    pmp.viz.animate(schema.body, [r], path=out / "icub_stick_reach.html", markers=[marker], title="iCub with a stick")
    pmp.viz.plot_rollout(r, out / "icub_stick_reach.png", title="reaching with the stick's tip")
    print(f"wrote {out / 'icub_stick_reach.html'} and {out / 'icub_stick_reach.png'}")
