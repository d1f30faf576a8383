"""Assembly of the body-schema network from a Pinocchio model, for any set of effector frames."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from pmp_schema.errors import InvalidParameterError, UnknownFrameError, UnknownJointError
from pmp_schema.network.branching import AssignmentNode, SumNode
from pmp_schema.network.links import Admittance, JacobianLink
from pmp_schema.network.work_unit import UnitKind, WorkUnit
from pmp_schema.pinocchio_data import thread_data


@dataclass(frozen=True)
class LinkContribution:
    """What one Jacobian link carries at a configuration, for inspecting the network."""

    effector: str
    unit: str
    jacobian: np.ndarray  # 3 x unit joints
    torque: np.ndarray  # J^T F on the unit's joints (N m)


class Network:
    """The PMP graph of one body-schema configuration: work units, links and branching nodes.

    Built by :func:`assemble`; re-assembling is cheap, so tasks re-wire the schema at run time.

    Attributes:
        model: the Pinocchio model it evaluates.
        effector_units: effector name -> effector work unit.
        joint_units: joint unit name -> joint work unit.
        links: every Jacobian link, effector by effector.
        sum_nodes: one per joint unit loaded by more than one effector.
        assignment_nodes: one per joint unit shared by more than one chain.
        admittance: joint unit name -> admittance.
        columns: indices of the joints the network moves (the union of its joint units).

    """

    def __init__(
        self,
        model: pin.Model,
        effector_units: dict[str, WorkUnit],
        joint_units: dict[str, WorkUnit],
        chains: dict[str, tuple[str, ...]],
        admittance: dict[str, Admittance],
    ) -> None:
        self.model = model
        self.effector_units = effector_units
        self.joint_units = joint_units
        self.chains = chains
        self.admittance = admittance
        self.links = [JacobianLink(effector_units[e], joint_units[u]) for e, units in chains.items() for u in units]
        users: dict[str, list[str]] = {u: [] for u in joint_units}
        for e, units in chains.items():
            for u in units:
                users[u].append(e)
        shared = {u: tuple(es) for u, es in users.items() if len(es) > 1}
        self.sum_nodes = [SumNode(joint_units[u], es) for u, es in shared.items()]
        self.assignment_nodes = [AssignmentNode(joint_units[u], es) for u, es in shared.items()]
        self._sum_of = {n.unit.name: n for n in self.sum_nodes}
        self._assign_of = {n.unit.name: n for n in self.assignment_nodes}
        self.columns = np.array(sorted({int(i) for u in joint_units.values() for i in u.indices}), dtype=int)
        a = np.zeros(model.nq)
        for name, unit in joint_units.items():
            a[unit.indices] = admittance[name].a
        # Joints outside the network keep admittance 0: they never move, and the relaxation keeps
        # every Jacobian column, which saves slicing at every step.
        self.admittance_full = a
        self.moving = a > 0
        self.lower = np.array(model.lowerPositionLimit, dtype=float)
        self.upper = np.array(model.upperPositionLimit, dtype=float)
        self.joint_names = tuple(model.names[1:])
        self.units = (*effector_units.values(), *joint_units.values())
        self._held: list[object] = [None]  # the rollout whose final values the units' nodes hold
        for unit in self.units:
            unit.share(self._held)
        self._effectors = tuple(effector_units)
        #: builds the body's volume for the fields that keep its links apart and out of shapes (its schema sets it)
        self.volume: Callable[[], object] | None = None

    @property
    def data(self) -> pin.Data:
        """This thread's Pinocchio data of the model."""
        return thread_data(self.model)

    def hold(self, rollout: object) -> None:
        """Every work unit's nodes take the rollout's final values (views of it, read when first asked for)."""
        self._held[0] = rollout

    @property
    def effectors(self) -> tuple[str, ...]:
        """Effector names, in the order of the stacked force vector."""
        return self._effectors

    def contributions(self, q: np.ndarray, forces: Mapping[str, np.ndarray]) -> list[LinkContribution]:
        """Each Jacobian link's J and J^T F at configuration q for the given effector forces (N)."""
        data = self.data
        pin.computeJointJacobians(self.model, data, q)
        pin.updateFramePlacements(self.model, data)
        out = []
        for link in self.links:
            jac = link.jacobian(self.model, data)
            force = np.asarray(forces[link.effector.name], dtype=float)
            out.append(LinkContribution(link.effector.name, link.joints.name, jac, link.torque(jac, force)))
        return out

    def joint_torques(self, q: np.ndarray, forces: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        """Torque of every joint unit's force node (N m): through the sum node where chains share it."""
        by_unit: dict[str, dict[str, np.ndarray]] = {u: {} for u in self.joint_units}
        for c in self.contributions(q, forces):
            by_unit[c.unit][c.effector] = c.torque
        return self.load(by_unit)

    def load(self, torques: Mapping[str, Mapping[str, np.ndarray]]) -> dict[str, np.ndarray]:
        """Each joint unit's torque from what its Jacobian links carry down (N m): the graph's sum nodes.

        Args:
            torques: joint unit -> effector -> the J^T F of that effector's link to the unit.

        Returns:
            joint unit -> torque: the sum node's total where chains share the unit, else its one
            link's (zero without any).
        """
        out = {}
        for name, contribs in torques.items():
            node = self._sum_of.get(name)
            out[name] = node.combine(contribs) if node is not None else sum(contribs.values(),
                                                                             np.zeros(self.joint_units[name].dim))
        return out

    def assign(self, motion: Mapping[str, np.ndarray]) -> dict[str, dict[str, np.ndarray]]:
        """Each chain's view of the joint units' motions (rad): the graph's assignment nodes.

        Args:
            motion: joint unit -> the motion of its joints.

        Returns:
            effector -> joint unit -> motion, for the units of the effector's chain: a shared unit
            reaches every chain through its assignment node (a copy each).
        """
        views: dict[str, dict[str, np.ndarray]] = {e: {} for e in self.chains}
        for name, dq in motion.items():
            node = self._assign_of.get(name)
            if node is not None:
                for e, view in node.assign(dq).items():
                    views[e][name] = view
            else:
                for e, units in self.chains.items():
                    if name in units:
                        views[e][name] = dq
        return views

    def chain_motion(self, dq: np.ndarray) -> dict[str, dict[str, np.ndarray]]:
        """Each chain's view of a joint motion (rad): shared units reach every chain by assignment."""
        return self.assign({name: dq[unit.indices].copy() for name, unit in self.joint_units.items()})

    def __str__(self) -> str:
        lines = [f"PMP network: {len(self.effector_units)} effector units, {len(self.joint_units)} joint units"]
        lines += ["  " + u.describe() for u in (*self.effector_units.values(), *self.joint_units.values())]
        lines += [f"  stiffness K in {e!r}: displacement error -> force" for e in self.effector_units]
        lines += [
            f"  admittance A = {self.admittance[u].a:g} in {u!r}: torque -> joint velocity" for u in self.joint_units
        ]
        lines += ["  " + link.describe() for link in self.links]
        lines += ["  " + n.describe() for n in (*self.sum_nodes, *self.assignment_nodes)]
        lines += [f"  chain {e!r}: " + " -> ".join(units) for e, units in self.chains.items()]
        return "\n".join(lines)


def _support_joints(model: pin.Model, frame: str) -> list[int]:
    if not model.existFrame(frame):
        raise UnknownFrameError(frame, [f.name for f in model.frames])
    parent = model.frames[model.getFrameId(frame)].parentJoint
    return [int(j) for j in model.supports[parent] if j > 0]


def assemble(
    model: pin.Model,
    effectors: Sequence[str],
    *,
    groups: Mapping[str, Sequence[str]] | None = None,
    admittance: Mapping[str, float] | None = None,
) -> Network:
    """Assemble the network that couples the given effector frames to their chains.

    Walks the tree from each effector frame to the root. Joints of a named group form one joint
    unit; joints of no group form units of their own, one per set of effectors that share them, so
    shared ancestors (a waist) become a unit with a sum and an assignment node. Joints outside every
    chain are not in the network (locked for its relaxations).

    Args:
        model: a Pinocchio model whose joints are all 1-DoF.
        effectors: frame names, at least one, no repeats.
        groups: joint group name -> joint names.
        admittance: joint unit name -> admittance (default 1 rad/s per N m).

    Raises:
        UnknownFrameError: an effector is not a frame of the model.
        UnknownJointError: a group or admittance names something unknown.

    """
    if not effectors or len(set(effectors)) != len(effectors):
        raise InvalidParameterError(f"effectors must be distinct frame names, got {list(effectors)!r}")
    names = list(model.names)
    group_of: dict[int, str] = {}
    for gname, joints in (groups or {}).items():
        for j in joints:
            if j not in names:
                raise UnknownJointError(j, names[1:])
            group_of[names.index(j)] = gname
    supports = {e: _support_joints(model, e) for e in effectors}
    users: dict[int, tuple[str, ...]] = {}
    for j in sorted({j for js in supports.values() for j in js}):
        users[j] = tuple(e for e in effectors if j in supports[e])
    unit_joints: dict[str, list[int]] = {}
    for j, es in users.items():
        unit = group_of.get(j) or ("shared(" + ",".join(es) + ")" if len(es) > 1 else f"{es[0]}_chain")
        unit_joints.setdefault(unit, []).append(j)
    joint_units = {
        u: WorkUnit(u, UnitKind.JOINT, indices=np.array([model.joints[j].idx_q for j in js], dtype=int))
        for u, js in unit_joints.items()
    }
    effector_units = {e: WorkUnit(e, UnitKind.EFFECTOR, frame_id=int(model.getFrameId(e))) for e in effectors}
    chains = {
        e: tuple(u for u, js in unit_joints.items() if any(j in supports[e] for j in js)) for e in effectors
    }
    adm = dict(admittance or {})
    for u in adm:
        if u not in joint_units:
            raise UnknownJointError(u, joint_units)
    return Network(model, effector_units, joint_units, chains, {u: Admittance(adm.get(u, 1.0)) for u in joint_units})
