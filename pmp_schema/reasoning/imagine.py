"""The imagined world and its simulations: where the agent believes things are, and covert actions in it.

An :class:`ImaginedWorld` is what the agent believes (object centres and their fixing sites, what the
hands hold); the :class:`Simulator` runs covert body-schema rollouts and learnt forward models on it,
counted and timed. Nothing here touches the physics.
"""

from __future__ import annotations

import time
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field, replace

import numpy as np

from pmp_schema.errors import UnknownObjectError
from pmp_schema.network.contributions import Obstacle, SelfCollision
from pmp_schema.network.rollout import Rollout
from pmp_schema.reasoning import wrist
from pmp_schema.robots.collision_check import deepest_contact
from pmp_schema.robots.hand_depth import hand_links, sparing
from pmp_schema.robots.tools import Tool
from pmp_schema.schema import BodySchema
from pmp_schema.world.scene import Table

#: How far (m) the acting hand's exact geometry may go into a keep-out shape: round-off, not a contact.
HAND_TOLERANCE = 1e-3


@dataclass(frozen=True)
class ImaginedWorld:
    """Where the agent believes the objects (and their fixing sites) are; not a physics run.

    Attributes:
        positions: object name -> centre (m, (3,), root frame).
        sites: site name ("<object>/screw", "<object>/hole") -> position (m, (3,)); a site moves with
            its object.
        held: effector -> the object it holds in this imagined state.
        tools: hand -> the name of the tool it holds in this imagined state.
        note: what produced this state ("perceived", "after pushing body", ...).

    """

    positions: Mapping[str, np.ndarray]
    sites: Mapping[str, np.ndarray] = field(default_factory=dict)
    held: Mapping[str, str] = field(default_factory=dict)
    tools: Mapping[str, str] = field(default_factory=dict)
    note: str = "perceived"

    def position(self, name: str) -> np.ndarray:
        """Believed centre of an object (m, (3,))."""
        if name not in self.positions:
            raise UnknownObjectError(str(name), self.positions)
        return np.array(self.positions[name], dtype=float)

    def site(self, name: str) -> np.ndarray:
        """Believed position of a site (m, (3,))."""
        if name not in self.sites:
            raise UnknownObjectError(str(name), self.sites)
        return np.array(self.sites[name], dtype=float)

    def moved(self, name: str, centre: np.ndarray, *, note: str | None = None) -> ImaginedWorld:
        """The same world with one object translated to a new centre (its sites with it).

        Args:
            name: the object.
            centre: its new centre (m, (3,)); a (2,) point keeps the current height.
            note: what the new state stands for.

        """
        old = self.position(name)
        new = np.array(centre, dtype=float)
        if new.shape == (2,):
            new = np.array([new[0], new[1], old[2]])
        shift = new - old
        positions = {n: (new if n == name else np.array(p)) for n, p in self.positions.items()}
        sites = {s: (np.array(p) + shift if s.split("/")[0] == name else np.array(p)) for s, p in self.sites.items()}
        return ImaginedWorld(positions=positions, sites=sites, held=dict(self.held), tools=dict(self.tools),
                             note=note if note is not None else f"after moving {name}")

    def holding(self, effector: str, name: str | None) -> ImaginedWorld:
        """The same world with an effector holding an object (or nothing)."""
        held = {e: o for e, o in self.held.items() if e != effector}
        if name is not None:
            held[effector] = name
        return ImaginedWorld(positions=dict(self.positions), sites=dict(self.sites), held=held, tools=dict(self.tools),
                             note=self.note)

    def wielding(self, hand: str, tool: str | None) -> ImaginedWorld:
        """The same world with a hand holding a tool (or none): the body schema re-wired in imagination."""
        tools = {h: t for h, t in self.tools.items() if h != hand}
        if tool is not None:
            tools[hand] = tool
        note = f"{hand} holds the {tool}" if tool is not None else f"{hand} put its tool down"
        return ImaginedWorld(positions=dict(self.positions), sites=dict(self.sites), held=dict(self.held),
                             tools=tools, note=note)

    def distance(self, a: str, b: str) -> float:
        """Horizontal distance between two objects' centres (m)."""
        return float(np.linalg.norm(self.position(a)[:2] - self.position(b)[:2]))


@dataclass(frozen=True)
class Chain:
    """A sequence of covert reaches, each starting where the previous one ended.

    Attributes:
        rollouts: the rollouts, up to and including the first that missed its target.
        feasible: every target was reached.
        residual: the largest final error (m); for an infeasible chain, the missed target's error.
        q_final: the configuration at the end.
        failed_at: index of the missed target, or None.
        collision: for a chain stopped by a collision, what went into what and how deep ("r_forearm
            12.3 mm into the table"); empty otherwise.

    """

    rollouts: tuple[Rollout, ...]
    feasible: bool
    residual: float
    q_final: np.ndarray
    failed_at: int | None
    collision: str = ""

    def path(self, effector: str) -> np.ndarray:
        """The simulated effector path over the whole chain (m, (N, 3))."""
        return np.vstack([r.x[effector] for r in self.rollouts])

    def then(self, other: Chain) -> Chain:
        """This chain followed by another that starts where it ended (one chain of both's reaches)."""
        failed = None if other.failed_at is None else len(self.rollouts) + other.failed_at
        residual = max(self.residual, other.residual) if other.feasible else other.residual
        return Chain(self.rollouts + other.rollouts, self.feasible and other.feasible, residual, other.q_final,
                     failed, other.collision)


class Simulator:
    """Runs covert actions on the body schema and keeps count of them and of the time they take.

    Args:
        schema: the body schema (the same network that executes overt actions).
        tools: tool name -> tool, the tools the body may hold in imagination.
        keep_out: name -> obstacle whose shape every imagined movement keeps every link out of (the
            table top, the objects not handled: ``Obstacle.box(..., links="all")``), the acting
            hand's links excepted (:func:`~pmp_schema.robots.hand_depth.sparing`). This is the one
            place where imagined movements get the body's volume.
        self_collision: with ``keep_out``, keep the body out of itself too
            (:class:`~pmp_schema.fields.SelfCollision`).
        wrist: a hand carrying a part keeps its grasp's wrist pose (:mod:`~pmp_schema.reasoning.wrist`),
            as the robot's own hand does in the world (floating hands carry without turning).

    """

    def __init__(self, schema: BodySchema, tools: Mapping[str, Tool] | None = None, *,
                 keep_out: Mapping[str, Obstacle] | None = None, self_collision: bool = True,
                 wrist: bool = False) -> None:
        self.schema = schema
        self.tools = dict(tools or {})
        self.count = 0
        self.seconds = 0.0
        self.keep_out = dict(keep_out or {})
        self.self_collision = bool(self_collision) and bool(self.keep_out)
        self.wrist = bool(wrist)
        #: The objects not handled by the movements being imagined, where imagined (see :meth:`among`).
        self.objects: dict[str, Obstacle] = {}
        #: The objects the acting hand works beside, kept out of every other link (see :meth:`among`).
        self.beside: dict[str, Obstacle] = {}

    @contextmanager
    def among(self, objects: Mapping[str, Obstacle], *, beside: Mapping[str, Obstacle] | None = None) -> Iterator[None]:
        """Keep the enclosed block's movements out of these objects too (those not handled, where imagined).

        ``beside``: objects the acting hand works beside (the one a part goes into), kept out of every
        link but the acting hand's, as the table is: the forearm must not knock the body over.
        """
        before, self.objects = (self.objects, self.beside), dict(objects)
        self.beside = dict(beside or {})
        try:
            yield
        finally:
            self.objects, self.beside = before

    def kept_out(self, effector: str) -> dict[str, Obstacle]:
        """The keep-out obstacles of a movement of ``effector``: on every link but the acting hand's."""
        kept = {n: sparing(o, self.schema.body, effector) for n, o in {**self.keep_out, **self.beside}.items()}
        return {**kept, **self.objects} if self.keep_out else {}

    def fields(self, effector: str) -> list:
        """The fields every imagined movement of ``effector`` gets: the body's volume kept out (none without)."""
        return [*self.kept_out(effector).values(), *([SelfCollision()] if self.self_collision else [])]

    def _collision(self, r: Rollout, effector: str, target: np.ndarray, q0: np.ndarray, fields: Sequence = ()) -> str:
        """For a reach the body's volume stopped, what would go into what; empty if the volume did not stop it.

        A reach that collides says so; one that the fields held back is simulated once more without
        them: if that one reaches, the way there goes through what they kept the body out of. Links
        in contact at the reach's start are left out of it (the iCub's home has its forearms in its
        chest), as the verdict leaves them out.
        """
        if not self.keep_out:
            return ""
        if r.collision_free is not False:
            self.count += 1
            r = self.schema.reach({effector: target}, q0=q0, mode="covert", fields=list(fields))
            if not r.reached:
                return ""
        body = self.schema.body
        kept = self.kept_out(effector)
        start = frozenset(c.links for c in body.collider.contacts(r.q[0])) if self.self_collision else frozenset()
        depth, what = min((deepest_contact(body.collider, q, kept, self_collision=self.self_collision, besides=start)
                           for q in r.q[1:]), key=lambda c: c[0])
        depth, what = min((depth, what), self._hand_into(r, effector), key=lambda c: c[0])
        if depth >= 0.0:
            return ""
        head, _, tail = what.partition(" into ")
        return f"{head} {-1000 * depth:.1f} mm into {tail}"

    def _hand_into(self, r: Rollout, effector: str) -> tuple[float, str]:
        """How deep the acting hand's exact geometry goes into the keep-out shapes over a rollout, and where.

        The fields spare the acting hand (its height over a top is set by its targets); its exact
        geometry is checked here instead, at every sample.
        """
        hand = hand_links(self.schema.body, effector)
        if not hand or not self.keep_out:
            return float("inf"), ""
        shapes = {n: replace(o, links=hand) for n, o in self.keep_out.items()}
        return min((deepest_contact(self.schema.body.collider, q, shapes, self_collision=False) for q in r.q[1:]),
                   key=lambda c: c[0])

    def _checked(self, r: Rollout, effector: str) -> Rollout:
        """A reached rollout whose acting hand goes into a keep-out shape (past :data:`HAND_TOLERANCE`): not reached."""
        if not r.reached or not self.keep_out:
            return r
        depth, _ = self._hand_into(r, effector)
        if depth >= -HAND_TOLERANCE:
            return r
        return replace(r, reached=False, collision_free=False, min_distance=depth)

    @contextmanager
    def wielding(self, held: Mapping[str, str]) -> Iterator[dict[str, str]]:
        """Re-wire the body schema for the enclosed block: each hand in ``held`` holds its tool, no other does.

        A tool the body already holds (attached for real) stays when ``held`` has it; one that ``held``
        puts down is detached for the block (imagination does not count its geometry) and attached
        again on leaving; the others are attached with :meth:`BodySchema.attach_tool` and detached again.

        Yields:
            hand -> the tool tip's effector name.

        """
        tips: dict[str, str] = {}
        added: list[str] = []
        put_down = [(hand, name) for hand in self.schema.effectors for name in self.tools
                    if f"{hand}_{name}_tip" in self.schema.effectors and held.get(hand) != name]
        try:
            with self.timing():
                for hand, name in put_down:
                    self.schema.detach_tool(f"{hand}_{name}_tip")
                for hand, name in held.items():
                    tip = f"{hand}_{name}_tip"
                    if tip not in self.schema.effectors:
                        tip = self.schema.attach_tool(hand, self.tools[name])
                        added.append(tip)
                    tips[hand] = tip
            yield tips
        finally:
            with self.timing():
                for tip in reversed(added):
                    self.schema.detach_tool(tip)
                for hand, name in put_down:
                    self.schema.attach_tool(hand, self.tools[name])

    def reach_each(self, effector: str, targets: Sequence[np.ndarray], q0: np.ndarray) -> list[Rollout]:
        """Covert reaches of independent targets, each from ``q0``: the one place to batch them."""
        with self.timing():
            out = [self._checked(self.schema.reach({effector: np.asarray(t, dtype=float)}, q0=q0, mode="covert",
                                                   fields=self.fields(effector)), effector) for t in targets]
            self.count += len(out)
            return out

    @contextmanager
    def timing(self) -> Iterator[None]:
        """Add the wall time of the enclosed block to :attr:`seconds`."""
        t0 = time.perf_counter()
        try:
            yield
        finally:
            self.seconds += time.perf_counter() - t0

    def carrying(self, effector: str, q: np.ndarray, *, turn: float = 0.0) -> tuple:
        """The fields of a carry by ``effector`` that grasped at ``q``: its wrist pose kept (with :attr:`wrist`).

        ``turn``: the turn about the vertical (rad) the part must make to point into the hole.
        """
        return (wrist.grasp_wrist(self.schema, q, effector, turn=turn),) if self.wrist else ()

    def chain(self, effector: str, targets: Sequence[np.ndarray], q0: np.ndarray, *,
              fields: Sequence = ()) -> Chain:
        """Reach the targets one after another, covertly; stop at the first one missed.

        ``fields``: added to every reach of the chain (e.g. :meth:`carrying`'s wrist pose).
        """
        with self.timing():
            q = np.asarray(q0, dtype=float)
            rollouts: list[Rollout] = []
            for i, target in enumerate(targets):
                r = self._checked(self.schema.reach({effector: np.asarray(target, dtype=float)}, q0=q, mode="covert",
                                                    fields=[*self.fields(effector), *fields]), effector)
                self.count += 1
                rollouts.append(r)
                if not r.reached:
                    why = self._collision(r, effector, np.asarray(target, dtype=float), q, fields)
                    return Chain(tuple(rollouts), False, r.residual, r.q_final, i, why)
                q = r.q_final
            residual = max((r.residual for r in rollouts), default=0.0)
            return Chain(tuple(rollouts), True, residual, q, None)

    def follow(self, effector: str, path: np.ndarray, q0: np.ndarray, *, duration: float) -> Rollout:
        """Follow a path as a moving attractor, covertly; its residual is the largest tracking error."""
        with self.timing():
            self.count += 1
            return self._checked(self.schema.follow({effector: np.asarray(path, dtype=float)}, q0=q0,
                                                    duration=duration, fields=self.fields(effector)), effector)

    def predict(self, fn, *args, **kwargs):  # noqa: ANN001, ANN002, ANN003, ANN201 (any forward model)
        """Run one prediction of another learnt model (e.g. the pushing network's plan), counted and timed."""
        with self.timing():
            self.count += 1
            return fn(*args, **kwargs)


def table_obstacle(table: Table) -> dict[str, Obstacle]:
    """The table top as the one obstacle every imagined movement keeps every link out of (:meth:`Table.obstacle`)."""
    return {"the table": table.obstacle()}


def tracking_error(rollout: Rollout, effector: str) -> float:
    """Largest distance between an effector and its moving attractor over a rollout (m)."""
    return float(np.max(np.linalg.norm(rollout.x[effector] - rollout.target[effector], axis=1)))
