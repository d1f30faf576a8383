"""What a URDF offers a body schema: the joints to lock, the joint groups, the effector frames.

Found from the kinematic tree and from names, for a URDF nobody has curated: fingers, grippers,
heads (and sensor mounts), wheels and floating bases are locked; the moving joints split into chains
at the branch points of the tree (a torso, then one chain per arm); the effectors are leaf frames at
the ends of the chains, preferring names such as tcp, tool, ee, gripper or hand over sensor frames.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pinocchio as pin

# "index", "middle", "ring" name fingers only next to "hand" or "finger", and those words say it already
FINGER = frozenset({"finger", "fingers", "gripper", "jaw", "thumb", "knuckle", "claw", "hand"})
HEAD = frozenset({"head", "neck", "eye", "eyes", "gaze", "camera", "laser", "lidar", "velodyne", "kinect"})
WHEEL = frozenset({"wheel", "wheels", "caster", "castor", "suspension", "rotor", "propeller"})
#: Effector names, best first.
EFFECTOR_WORDS = ("tcp", "tool", "eef", "ee", "end", "effector", "gripper", "grasp", "hand", "palm", "wrist")
#: Frames that carry a sensor or a part, not a place to reach with.
SENSOR_WORDS = frozenset({"camera", "cam", "optical", "stereo", "rgbd", "depth", "range", "accelerometer", "imu",
                          "laser", "lidar", "sonar", "led", "sensor", "ft", "antenna", "motor", "mount", "kinect",
                          "visual", "collision", "display", "itb", "logo", "microphone", "speaker"})
#: Frame words that mark a finger (excluded from the effector candidates).
FINGER_FRAME = frozenset({"finger", "fingers", "fingertip", "fingertips", "jaw", "thumb", "index", "middle", "ring",
                          "little", "pinky", "knuckle", "claw"})


def tokens(name: str) -> list[str]:
    """Lower-case words of a joint or frame name: split at non-letters, digits and camelCase."""
    spaced = re.sub(r"([A-Z]+)([A-Z][a-z])", r"\1 \2", re.sub(r"([a-z])([A-Z])", r"\1 \2", name))
    return [w.lower() for w in re.findall(r"[A-Za-z]+", spaced)]


def joint_role(model: pin.Model, joint: int) -> str | None:
    """Why a joint of a full model is locked by default, or None for a joint that moves.

    Returns:
        "base" (more than one coordinate: floating, planar), "inverted limits" (lower > upper),
        "no range" (no interval of finite width),
        "finger", "wheel", "head" (by name), or None.

    """
    jm = model.joints[joint]
    if jm.nq != 1 or jm.nv != 1:
        return "base"
    words = set(tokens(model.names[joint]))
    for role, vocabulary in (("finger", FINGER), ("wheel", WHEEL), ("head", HEAD)):
        if words & vocabulary:
            return role
    lo, hi = float(model.lowerPositionLimit[jm.idx_q]), float(model.upperPositionLimit[jm.idx_q])
    if math.isfinite(lo) and math.isfinite(hi) and hi < lo:
        return "inverted limits"
    # a span that overflows (limits of +-1e308) is no interval a joint can be sampled or normalised in
    if not (math.isfinite(hi - lo) and hi > lo):
        return "no range"
    return None


def default_locks(model: pin.Model) -> dict[str, str]:
    """Joint name -> the role that locks it by default (see :func:`joint_role`), in model order.

    A robot that is all fingers (a hand) or all head keeps them: locks by name apply only while
    some joint still moves.
    """
    out = {}
    for j in range(1, model.njoints):
        role = joint_role(model, j)
        if role is not None:
            out[model.names[j]] = role
    if len(out) == model.njoints - 1:
        out = {name: role for name, role in out.items() if role in ("base", "no range") or not _has_range(model, name)}
    return out


def _has_range(model: pin.Model, joint: str) -> bool:
    jm = model.joints[model.getJointId(joint)]
    if jm.nq != 1:
        return False
    lo, hi = model.lowerPositionLimit[jm.idx_q], model.upperPositionLimit[jm.idx_q]
    return bool(np.isfinite(lo) and np.isfinite(hi) and hi > lo)


def _chain_length(model: pin.Model, frame: pin.Frame) -> int:
    return sum(1 for j in model.supports[frame.parentJoint] if j > 0)


def _rank(name: str) -> tuple[int, int]:
    words = tokens(name)
    penalty = int(any(w in SENSOR_WORDS for w in words))
    ranks = [EFFECTOR_WORDS.index(w) for w in words if w in EFFECTOR_WORDS]
    return penalty, min(ranks, default=len(EFFECTOR_WORDS))


def _candidate_frames(model: pin.Model) -> list[int]:
    parents = {f.parentFrame for i, f in enumerate(model.frames) if f.parentFrame != i}
    counts: dict[str, int] = {}
    for f in model.frames:
        counts[f.name] = counts.get(f.name, 0) + 1
    kinds = (pin.FrameType.BODY, pin.FrameType.OP_FRAME)
    # a name that several frames share cannot be looked up, so it cannot be an effector
    leaves = [
        i for i, f in enumerate(model.frames)
        if f.type in kinds and i not in parents and f.parentJoint > 0 and counts[f.name] == 1
    ]
    # a robot that is all fingers (a hand) reaches with its fingertips
    leaves = [i for i in leaves if not set(tokens(model.frames[i].name)) & FINGER_FRAME] or leaves
    leaves.sort(key=lambda i: (-_chain_length(model, model.frames[i]), *_rank(model.frames[i].name),
                               len(model.frames[i].name), model.frames[i].name))
    return leaves


def effector_candidates(model: pin.Model) -> list[str]:
    """Leaf frames that move, best first: longest chain, then no sensor word, then effector words.

    A leaf is a link or operational frame that no other frame hangs from, locked joints cut (a palm
    whose fingers are locked is a leaf); frames of fingers (unless
    there is nothing else), frames that no moving joint carries and names that several frames share
    are left out.
    """
    return [model.frames[i].name for i in _candidate_frames(model)]


def _children(model: pin.Model) -> dict[int, list[int]]:
    out: dict[int, list[int]] = {j: [] for j in range(model.njoints)}
    for j in range(1, model.njoints):
        out[int(model.parents[j])].append(j)
    return out


def default_effectors(model: pin.Model) -> tuple[str, ...]:
    """One effector per end of the moving tree: the best candidate carried by each terminal joint."""
    children = _children(model)
    candidates = _candidate_frames(model)
    out = []
    for j in range(1, model.njoints):
        mine = [model.frames[i].name for i in candidates if model.frames[i].parentJoint == j]
        if mine and not children[j]:
            out.append(mine[0])
    return tuple(out)


def _chain_name(joints: list[str]) -> str:
    split = [[w for w in n.split("_") if w.lower() != "joint"] for n in joints]
    common = []
    for words in zip(*split, strict=False):
        if len(set(words)) != 1:
            break
        common.append(words[0])
    return "_".join(common) if len(joints) > 1 else "_".join(split[0])


def default_groups(model: pin.Model) -> dict[str, tuple[str, ...]]:
    """The moving joints split into chains at the branch points of the tree, named after their joints.

    A tree with a single chain gives one group "chain"; otherwise each chain is named by the words
    its joint names share ("left" for left_s0 ... left_w2), or after its first joint.
    """
    children = _children(model)
    starts = [j for j in range(1, model.njoints) if len(children[int(model.parents[j])]) != 1 or model.parents[j] == 0]
    chains = []
    for j in starts:
        chain = [j]
        while len(children[chain[-1]]) == 1:
            chain.append(children[chain[-1]][0])
        chains.append([model.names[k] for k in chain])
    if len(chains) == 1:
        return {"chain": tuple(chains[0])}
    names = [_chain_name(c) for c in chains]
    out: dict[str, tuple[str, ...]] = {}
    for name, chain in zip(names, chains, strict=True):
        if not name or names.count(name) > 1:
            name = "_".join(w for w in chain[0].split("_") if w.lower() != "joint") or chain[0]
        out[name] = tuple(chain)
    return out
