"""The reference interpreter: the implicit step computed by walking the network's graph, node by node.

Slow on purpose, and plain Python: where the compiled engine multiplies stacked arrays, this walks
the Fig. 5b graph. A force on an effector unit's force node goes down its Jacobian links (J^T, each
link evaluated by Pinocchio on its joint unit's columns), the sum node adds what several effectors
load onto a shared joint unit, the joint unit's admittance turns torque into motion, the assignment
node gives that motion to every chain through the unit, and the Jacobian links carry it up to each
effector's displacement node. The step's compliance J A J^T is assembled column by column from such
walks of unit forces.

It is a second definition of the step and of the torques J^T F + tau_int, on purpose: the engine's
compiled kernels (:mod:`~pmp_schema.network.engine.kernels`, :func:`~pmp_schema.network.engine.forces.joint_torques`)
multiply stacked arrays, this walks the graph, and the tests compare the two on the same plans, step
by step and sample by sample (``tests/test_network_engine.py``, to 1e-9). The graph's sum and
assignment nodes are walked by the network itself (:meth:`~pmp_schema.network.assembly.Network.load`,
:meth:`~pmp_schema.network.assembly.Network.assign`), as :meth:`~pmp_schema.network.assembly.Network.joint_torques`
walks them.
"""

from __future__ import annotations

import numpy as np

from pmp_schema.network.assembly import Network
from pmp_schema.network.contributions.base import linear_torque
from pmp_schema.network.engine.bound import BoundNetwork, Pose

Hard = tuple[np.ndarray, np.ndarray] | None


class GraphSolver:
    """Solves the implicit step by walking the network (see the module docstring)."""

    reads_data = True  # its Jacobian links are evaluated from the data at q

    def __init__(self, network: Network) -> None:
        self.net = network
        self._links = {(link.effector.name, link.joints.name): link for link in network.links}

    # -- the walks -------------------------------------------------------------------------------
    def _blocks(self, plan: BoundNetwork, hard: Hard) -> list[tuple[str | None, dict[str, np.ndarray]]]:
        """Per group of 3 task rows (and per hard row): its effector and the J of each of its links."""
        net, model, data = self.net, plan.model, plan.data
        blocks = []
        for task in plan.tasks:
            rows = slice(3, 6) if task.angular else slice(0, 3)
            links = {link.joints.name: task.weight * link.jacobian(model, data, rows=rows)
                     for link in net.links if link.effector.name == task.effector}
            blocks.append((task.effector, links))
        if hard is not None:  # a contact row is not an effector unit: it loads every joint unit directly
            for row in hard[0]:
                blocks.append((None, {u: row[None, unit.indices] for u, unit in net.joint_units.items()}))
        return blocks

    def _torque(self, blocks: list, force: np.ndarray) -> dict[str, np.ndarray]:
        """Force nodes -> J^T links -> sum nodes: the torque on every joint unit (N m)."""
        by_unit: dict[str, dict[str, np.ndarray]] = {u: {} for u in self.net.joint_units}
        direct = {u: np.zeros(unit.dim) for u, unit in self.net.joint_units.items()}
        i = 0
        for effector, links in blocks:
            n = next(iter(links.values())).shape[0]
            f = force[i : i + n]
            i += n
            for u, jac in links.items():
                if effector is None:
                    direct[u] += jac.T @ f
                else:
                    by_unit[u][effector] = by_unit[u].get(effector, 0.0) + self._links[effector, u].torque(jac, f)
        return {u: total + direct[u] for u, total in self.net.load(by_unit).items()}

    def _motion(self, torque: dict[str, np.ndarray], av: np.ndarray) -> dict[str, np.ndarray]:
        """Joint units' admittance links: torque -> joint motion (rad)."""
        return {u: av[self.net.joint_units[u].indices] * tau for u, tau in torque.items()}

    def _displacement(self, blocks: list, motion: dict[str, np.ndarray]) -> np.ndarray:
        """Assignment nodes -> J links -> displacement nodes: each row's motion (m)."""
        views = self.net.assign(motion)
        out = []
        for effector, links in blocks:
            mine = views.get(effector, {}) if effector is not None else motion
            n = next(iter(links.values())).shape[0]
            out.append(sum((jac @ mine[u] for u, jac in links.items() if u in mine), np.zeros(n)))
        return np.concatenate(out)

    def _joint_vector(self, motion: dict[str, np.ndarray], nq: int) -> np.ndarray:
        dq = np.zeros(nq)
        for u, m in motion.items():
            dq[self.net.joint_units[u].indices] = m
        return dq

    def _per_unit(self, vector: np.ndarray) -> dict[str, np.ndarray]:
        return {u: vector[unit.indices].copy() for u, unit in self.net.joint_units.items()}

    # -- the solver protocol ----------------------------------------------------------------------
    def _solve(self, plan: BoundNetwork, av: np.ndarray, scale: float, damping: float, err: np.ndarray,
               shift: np.ndarray,
               hard: Hard, remaining: np.ndarray | None = None) -> np.ndarray:
        """One linear solve of the implicit step: dq = A J^T (G F) + shift.

        ``remaining``: the stopped joints' (scale - 1) d, whose displacement the task rows take off their error.
        """
        from pmp_schema.network.engine.step import CONTACT_DAMPING

        blocks = self._blocks(plan, hard)
        r = plan.rows + (0 if hard is None else len(hard[1]))
        compliance = np.empty((r, r))
        for i in range(r):  # one walk per unit force: the compliance J A J^T, column by column
            unit_force = np.zeros(r)
            unit_force[i] = 1.0
            compliance[:, i] = self._displacement(blocks, self._motion(self._torque(blocks, unit_force), av))
        t = plan.rows
        compliance[:t, :t] *= scale
        compliance[np.arange(t), np.arange(t)] += damping
        compliance[np.arange(t, r), np.arange(t, r)] += CONTACT_DAMPING * damping
        rhs = err if hard is None else np.concatenate([err, hard[1]])
        rhs = rhs - self._displacement(blocks, self._per_unit(shift))
        if remaining is not None:  # the stopped joints' pulled motion is part of the task rows' step
            rhs[:t] -= self._displacement(blocks, self._per_unit(remaining))[:t]
        force_g = self.force_g = np.linalg.solve(compliance, rhs)
        return self._joint_vector(self._motion(self._torque(blocks, force_g), av), plan.model.nq) + shift

    def step(self, plan: BoundNetwork, pose: Pose, q: np.ndarray, err: np.ndarray, h: float, tau: np.ndarray,
             scale: float,
             damping: float, hard: Hard, *, passes: int, stops: bool) -> np.ndarray:
        """See :class:`pmp_schema.network.engine.step.Solver`: the joint range stops in plain Python.

        Hard rows are inequalities, as in :func:`~pmp_schema.network.engine.contact_steps.hard_step_into`:
        the rows whose multiplier pulls their pair together are dropped and the step taken again.
        """
        from pmp_schema.network.engine.contact_steps import DROPS

        for _ in range(DROPS):
            new = self._step(plan, q, err, h, tau, scale, damping, hard, passes=passes, stops=stops)
            if hard is None:
                return new
            pushing = self.force_g[plan.rows:] >= 0.0
            if pushing.all():
                return new
            hard = (hard[0][pushing], hard[1][pushing]) if pushing.any() else None
        return self._step(plan, q, err, h, tau, scale, damping, hard, passes=passes, stops=stops)

    def _step(self, plan: BoundNetwork, q: np.ndarray, err: np.ndarray, h: float, tau: np.ndarray, scale: float,
              damping: float,
              hard: Hard, *, passes: int, stops: bool) -> np.ndarray:
        av = plan.a.copy()
        tau_all = linear_torque(plan.lin_b, plan.lin_k, q) + tau
        shift = self._joint_vector(self._motion(self._per_unit(h * tau_all), av), plan.model.nq)
        intrinsic = shift.copy()
        dq = self._solve(plan, av, scale, damping, err, shift, hard)
        new = q + dq
        if not stops:
            return new
        for _ in range(passes):
            out = (av > 0) & ((new < plan.lower) | (new > plan.upper))
            if not out.any():
                return new
            shift[out] = np.clip(new[out], plan.lower[out], plan.upper[out]) - q[out]  # stopped at the limit
            av[out] = 0.0
            if not (av > 0).any():
                return q + shift
            stopped = (plan.a > 0) & (av == 0)
            remaining = np.where(stopped, (scale - 1.0) * (shift - intrinsic), 0.0)
            dq = self._solve(plan, av, scale, damping, err, shift, hard, remaining)
            new = q + dq
        return np.clip(new, plan.lower, plan.upper)

    def torques(self, plan: BoundNetwork, jacs: np.ndarray, forces: np.ndarray, intrinsic: np.ndarray) -> np.ndarray:
        """Every sample's joint force nodes, walked down the links from the effector forces (N m)."""
        out = intrinsic.copy()
        for n in range(len(jacs)):
            blocks = []
            for i, task in enumerate(plan.tasks):
                rows = jacs[n][3 * i : 3 * i + 3]
                blocks.append((task.effector, {link.joints.name: rows[:, link.joints.indices]
                                               for link in self.net.links if link.effector.name == task.effector}))
            for u, tau in self._torque(blocks, forces[n]).items():
                out[n, self.net.joint_units[u].indices] += tau
        return out
