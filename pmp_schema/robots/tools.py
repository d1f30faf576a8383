"""Tools that extend the body schema: a URDF of our own, attached to an effector frame at run time."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np
import pinocchio as pin

from pmp_schema.errors import RobotLoadError, UnknownFrameError
from pmp_schema.robots.body import Body


@dataclass(frozen=True)
class Tool:
    """A rigid tool: its tip placement and visuals, in the frame where it is held (the grip).

    Attributes:
        name: the tool's name ("stick").
        urdf: its description.
        tip: placement of the tip frame in the grip frame.
        visuals: the tool's visual geometry, placed in the grip frame.
        collisions: the tool's collision geometry, placed in the grip frame.

    """

    name: str
    urdf: Path
    tip: pin.SE3
    visuals: tuple[pin.GeometryObject, ...]
    collisions: tuple[pin.GeometryObject, ...] = ()

    @property
    def length(self) -> float:
        """Distance from grip to tip (m)."""
        return float(np.linalg.norm(self.tip.translation))


def urdf_dir() -> Path:
    """The descriptions the package ships: ``pmp_schema/urdf`` when installed, the checkout's ``urdf/`` otherwise.

    The wheel maps the repository's top-level ``urdf/`` folder into the package (see setup.py); a
    source checkout or an editable install reads the folder where it is.
    """
    installed = Path(str(resources.files("pmp_schema"))) / "urdf"
    # an empty pmp_schema/urdf (left behind in a checkout by the move to the top level) does not count
    if installed.is_dir() and any(installed.iterdir()):
        return installed
    return Path(__file__).resolve().parents[2] / "urdf"


def available_tools() -> list[str]:
    """Names accepted by :func:`tool`."""
    folder = urdf_dir() / "tools"
    return sorted(p.name.removesuffix(".urdf") for p in folder.iterdir() if p.name.endswith(".urdf"))


def tool(name: str) -> Tool:
    """Load one of our tools (``urdf/tools/<name>.urdf``): its frames ``<name>_grip`` and ``<name>_tip``.

    Raises:
        RobotLoadError: no such tool, or its URDF lacks the grip or tip frame.

    """
    if not isinstance(name, str) or name not in available_tools():
        raise RobotLoadError(f"unknown tool {name!r}; tools: {', '.join(available_tools())}")
    path = urdf_dir() / "tools" / f"{name}.urdf"
    if not path.is_file():
        raise RobotLoadError(f"unknown tool {name!r}; tools: {', '.join(available_tools())}")
    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    for frame in (f"{name}_grip", f"{name}_tip"):
        if not model.existFrame(frame):
            raise RobotLoadError(f"tool {name!r} has no frame {frame!r}")
    grip = data.oMf[model.getFrameId(f"{name}_grip")]
    tip = grip.actInv(data.oMf[model.getFrameId(f"{name}_tip")])
    parts = []
    for kind in (pin.GeometryType.VISUAL, pin.GeometryType.COLLISION):
        placed_parts = []
        for g in pin.buildGeomFromUrdf(model, str(path), kind).geometryObjects:
            placed = pin.GeometryObject(g)
            placed.placement = grip.actInv(data.oMf[g.parentFrame] * g.placement) \
                if g.parentFrame < model.nframes else grip.actInv(g.placement)
            placed_parts.append(placed)
        parts.append(tuple(placed_parts))
    return Tool(name, path, tip, parts[0], parts[1])


def attach(body: Body, effector: str, item: Tool, *, grip: pin.SE3 | None = None) -> tuple[Body, str]:
    """A copy of ``body`` holding ``item`` at ``effector``: a new tip frame and the tool's visuals.

    Args:
        body: the bare body (unchanged).
        effector: the frame that holds the tool.
        item: the tool.
        grip: placement of the tool's grip frame in the effector frame; default the body's grip for
            that effector (e.g. the iCub's palm), else the effector frame itself.

    Returns:
        The new body and the name of the tip frame (``<effector>_<tool>_tip``), which is one of its
        effectors. The tip's Jacobian includes the tool's offset, being that of a frame on the hand.

    """
    fid = body.frame_id(effector)
    tip_name = f"{effector}_{item.name}_tip"
    if body.model.existFrame(tip_name):
        raise UnknownFrameError(f"{tip_name} (a {item.name} is already attached to {effector})", body.effectors)
    grip = grip if grip is not None else body.grips.get(effector, pin.SE3.Identity())
    model = pin.Model(body.model)
    hand = model.frames[fid]
    placement = hand.placement * grip * item.tip
    tip_id = model.addFrame(pin.Frame(tip_name, hand.parentJoint, fid, placement, pin.FrameType.OP_FRAME))

    def held(loader: Callable[[], pin.GeometryModel] | None,
             parts: tuple[pin.GeometryObject, ...]) -> Callable[[], pin.GeometryModel] | None:
        """The body's geometry with the tool's parts on the hand (None: neither has any)."""
        if loader is None and not parts:
            return None

        def load() -> pin.GeometryModel:
            geom = pin.GeometryModel(loader()) if loader is not None else pin.GeometryModel()
            for g in parts:
                placed = pin.GeometryObject(g)
                placed.name = f"{effector}_{item.name}/{g.name}"
                placed.parentJoint = hand.parentJoint
                placed.parentFrame = tip_id  # named after the tool: the SRDF's pairs of the hand do not cover it
                placed.placement = hand.placement * grip * g.placement
                geom.addGeometryObject(placed)
            return geom

        return load

    new = dataclasses.replace(body, model=model, visual_loader=held(body.visual_loader, item.visuals),
                              collision_loader=held(body.collision_loader, item.collisions),
                              groups=dict(body.groups), effectors=(*body.effectors, tip_name), home=body.neutral(),
                              grips=dict(body.grips))
    return new, tip_name
