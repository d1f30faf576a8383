"""Reaching demos: one hand (with or without the stick) and the bimanual reach of the paper's Fig. 5c-e."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from pmp_schema.network.rollout import Rollout
from pmp_schema.robots import example_robot, tool
from pmp_schema.schema import PAPER_STIFFNESS, BodySchema
from pmp_schema.viz import animate, plot_rollout
from pmp_schema.viz.page_scene import display_name
from pmp_schema.viz.stiffness_figure import plot_stiffness_modes


def _write(schema: BodySchema, rollout: Rollout, out: Path, stem: str, title: str) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    page = out / f"{stem}.html"
    figure = out / f"{stem}.png"
    animate(schema.body, [rollout], path=page, title=title)
    plot_rollout(rollout, figure, title=title)
    return [page, figure]


def reach(
    out_dir: Path, target: Sequence[float], *, robot: str = "icub", effector: str = "r_hand",
    stick: bool = False, duration: float = 1.0,
) -> tuple[Rollout, list[Path]]:
    """One effector (or the stick's tip) reaches ``target`` (m, root frame) in an overt movement.

    Returns:
        The rollout and the files written (page and figure).
    """
    body = example_robot(robot)
    schema = BodySchema(body, effectors=[effector])
    hand = effector
    if stick:
        effector = schema.attach_tool(effector, tool("stick"))
    r = schema.reach({effector: np.asarray(target, dtype=float)}, duration=duration, mode="overt")
    what = f"the {'stick held in the ' if stick else ''}{hand} reaches {np.round(target, 3).tolist()} m"
    files = _write(schema, r, Path(out_dir), f"{robot}_{effector}_reach", f"{display_name(robot)}: {what}")
    return r, files


def run_reach(out_dir: Path) -> list[str]:
    """The iCub's right hand reaches a point in front of it; the same reach in paper mode beside it."""
    target = (-0.30, 0.15, -0.05)
    r, files = reach(out_dir, target)
    schema = BodySchema(example_robot("icub"), effectors=["r_hand"])
    paper = schema.reach({"r_hand": np.asarray(target)}, mode="paper")
    figure = plot_stiffness_modes({"overt (normalised K = k (J A J^T + mu I)^-1)": r,
                                   f"paper (Eq. 3, K = {PAPER_STIFFNESS:g} N/m)": paper}, "r_hand",
                                  Path(out_dir) / "icub_r_hand_stiffness_modes.png",
                                  title="iCub: one reach, the paper's constant stiffness and the normalised one")
    return [f"reach: r_hand {r.summary()}", f"paper mode: r_hand {paper.summary()}",
            *(f"  wrote {f}" for f in [*files, figure])]


def run_bimanual(out_dir: Path) -> list[str]:
    """Fig. 5c-e: both hands reach at once, the waist shared through the sum and assignment nodes."""
    body = example_robot("icub")
    schema = BodySchema(body, effectors=["r_hand", "l_hand"])
    targets = {"r_hand": np.array([-0.30, 0.12, -0.02]), "l_hand": np.array([-0.28, -0.16, 0.05])}
    r = schema.reach(targets, mode="overt")
    files = _write(schema, r, Path(out_dir), "icub_bimanual_reach",
                   "iCub: both hands reach at once, sharing the waist (Fig. 5c-e)")
    waist = schema.network.joint_units["waist"].indices
    moved = np.degrees(np.abs(r.q_final[waist] - r.q[0, waist])).max()
    return [f"bimanual: {r.summary()}; waist moved up to {moved:.1f} deg", *(f"  wrote {f}" for f in files)]
