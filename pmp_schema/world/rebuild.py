"""A world rebuilt with more in it (a tool's tip), everything already there carried over in the state it is in.

A MuJoCo model is compiled once, so a tool's tip that was not built with the world cannot be added to
it. Instead the scene is compiled again with the tip, and the state of everything the two models share
is copied across by name: every joint's position and velocity, every servo's target, every grasp (a
weld's activity and relative pose), the simulated time and the perception noise's generator. The
floating effectors keep their parking spots; what the robot wields it wields again.
"""

from __future__ import annotations

import copy
from typing import TYPE_CHECKING, Any

import mujoco
import numpy as np

from pmp_schema.errors import InvalidParameterError, InvalidTypeError, UnknownEffectorError
from pmp_schema.robots.tools import Tool

if TYPE_CHECKING:
    from pmp_schema.world.tabletop import Tabletop

#: MuJoCo joint type -> (qpos width, qvel width).
_WIDTH = {mujoco.mjtJoint.mjJNT_FREE: (7, 6), mujoco.mjtJoint.mjJNT_BALL: (4, 3),
          mujoco.mjtJoint.mjJNT_SLIDE: (1, 1), mujoco.mjtJoint.mjJNT_HINGE: (1, 1)}


def _named(model: mujoco.MjModel, kind: mujoco.mjtObj, count: int) -> dict[str, int]:
    out = {}
    for i in range(count):
        name = mujoco.mj_id2name(model, kind, i)
        if name:
            out[name] = i
    return out


def carry_state(old: mujoco.MjModel, old_data: mujoco.MjData, new: mujoco.MjModel, new_data: mujoco.MjData) -> None:
    """Copy the state of every joint, servo and weld the new model shares with the old one, by name."""
    new_joints = _named(new, mujoco.mjtObj.mjOBJ_JOINT, new.njnt)
    for name, j in _named(old, mujoco.mjtObj.mjOBJ_JOINT, old.njnt).items():
        k = new_joints.get(name)
        if k is None:
            continue
        nq, nv = _WIDTH[mujoco.mjtJoint(old.jnt_type[j])]
        qa, qb, va, vb = old.jnt_qposadr[j], new.jnt_qposadr[k], old.jnt_dofadr[j], new.jnt_dofadr[k]
        new_data.qpos[qb:qb + nq] = old_data.qpos[qa:qa + nq]
        new_data.qvel[vb:vb + nv] = old_data.qvel[va:va + nv]
        new_data.qacc_warmstart[vb:vb + nv] = old_data.qacc_warmstart[va:va + nv]
    new_actuators = _named(new, mujoco.mjtObj.mjOBJ_ACTUATOR, new.nu)
    for name, a in _named(old, mujoco.mjtObj.mjOBJ_ACTUATOR, old.nu).items():
        if name in new_actuators:
            new_data.ctrl[new_actuators[name]] = old_data.ctrl[a]
    new_welds = _named(new, mujoco.mjtObj.mjOBJ_EQUALITY, new.neq)
    for name, e in _named(old, mujoco.mjtObj.mjOBJ_EQUALITY, old.neq).items():
        if name in new_welds:
            new_data.eq_active[new_welds[name]] = old_data.eq_active[e]
            new.eq_data[new_welds[name]] = old.eq_data[e]
    new_data.time = old_data.time
    mujoco.mj_forward(new, new_data)


def rebuilt(world: Tabletop, **changes: Any) -> Tabletop:
    """A new world built from ``world``'s arguments with ``changes``, in ``world``'s state.

    Args:
        world: the world as it is now.
        changes: arguments of :class:`~pmp_schema.world.Tabletop` to build with instead (``effectors``,
            ``tools``); the floating effectors already there keep their parking spots.

    """
    from pmp_schema.world.tabletop import Tabletop

    args = {**world._init_args, **changes}
    parks = {n: np.asarray(p) for n, p in world._hands.parks.items()}
    args["parks"] = {**parks, **(changes.get("parks") or {})}
    twin = Tabletop(**args)
    carry_state(world.model, world.data, twin.model, twin.data)
    twin._rng.bit_generator.state = copy.deepcopy(world._rng.bit_generator.state)
    twin._sync_holds()
    twin.execution_log.extend(world.execution_log)
    twin.execution_count = world.execution_count
    for hand, tool in world.wielded.items():
        twin.wield(hand, tool)
    mujoco.mj_forward(twin.model, twin.data)
    return twin


def add_tool_tip(world: Tabletop, hand: str, tool: Tool) -> str:
    """Make a tool's tip, held in ``hand``, an effector of ``world``; returns its name, ``<hand>_<tool>_tip``.

    A world built without that effector is rebuilt with it, in place and in the state it is in (see
    :func:`rebuilt`): with floating effectors the tip is a floating effector of its own, as big as the
    hand's contact sphere, parked until the hand picks the tool up (the shaft is not simulated); with
    the robot, every gripping hand carries the tool as if the world had been built with it.

    Raises:
        UnknownEffectorError: ``hand`` is not an effector of the world.
        InvalidTypeError: ``tool`` is not a :class:`~pmp_schema.robots.tools.Tool`.
        InvalidParameterError: a robot hand that cannot grip the tool.

    """
    if not isinstance(tool, Tool):
        raise InvalidTypeError(f"tool must be a pmp.robots.Tool (e.g. pmp.robots.tool('stick')), got {tool!r}")
    if hand not in world.effectors:
        raise UnknownEffectorError(str(hand), world.effectors)
    tip = f"{hand}_{tool.name}_tip"
    if tip in world.effectors:
        return tip
    if world.robot is None:
        changes: dict[str, Any] = {"effectors": {**world._radii, tip: world._radii[hand]}}
    else:
        changes = {"tools": (*world._init_args["tools"], tool)}
    vars(world).update(vars(rebuilt(world, **changes)))
    if tip not in world.effectors:
        raise InvalidParameterError(f"robot hand {hand!r} cannot grip the {tool.name}: the world's tool tips are "
                                    f"{[e for e in world.effectors if e.endswith('_tip')]}")
    return tip


def can_hold(world: Tabletop, hand: str) -> bool:
    """Whether :func:`add_tool_tip` can put a tool in ``hand``: a floating effector, or a robot hand with a grip."""
    if hand not in world.effectors:
        return False
    return world.robot is None or hand in world.robot.grips
