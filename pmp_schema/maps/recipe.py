"""How a body schema was built, so that another process or machine can build the same one.

Pinocchio objects are not sent between processes: a worker gets a :class:`SchemaRecipe` (names,
paths and numbers) and builds its own :class:`~pmp_schema.schema.BodySchema` once.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from pmp_schema.errors import InvalidParameterError, PmpError
from pmp_schema.robots import available_robots, available_tools, example_robot, from_urdf, icub, tool
from pmp_schema.robots.body import Body
from pmp_schema.schema import BodySchema


@dataclass(frozen=True)
class SchemaRecipe:
    """The ingredients of a body schema: a body by robot name or URDF, tools, effectors and stiffnesses.

    Attributes:
        robot: an example-robot-data name (see :func:`pmp_schema.robots.example_robot`), or None.
        urdf: a URDF path, when ``robot`` is None; ``urdf_options`` are the keyword arguments of
            :func:`pmp_schema.robots.from_urdf` (groups, locked, effectors, home, package_dirs, name).
        urdf_options: see ``urdf``.
        upper_body: for the iCub only: lock legs and neck (see :func:`pmp_schema.robots.icub`).
        effectors: the schema's effectors before tools are attached (default: the body's).
        tools: (effector, tool name) pairs, attached in order with the default grip.
        admittance: joint group -> admittance (rad/s per N m).
        posture_stiffness: the schema's posture stiffness (N m/rad).

    """

    robot: str | None = None
    urdf: str | None = None
    urdf_options: Mapping[str, Any] = field(default_factory=dict)
    upper_body: bool = True
    effectors: tuple[str, ...] | None = None
    tools: tuple[tuple[str, str], ...] = ()
    admittance: Mapping[str, float] = field(default_factory=dict)
    posture_stiffness: float = 0.5

    def __post_init__(self) -> None:
        if (self.robot is None) == (self.urdf is None):
            raise InvalidParameterError(f"a recipe names a robot or a URDF, not both nor neither "
                                        f"(robot={self.robot!r}, urdf={self.urdf!r})")

    def body(self) -> Body:
        """The bare body, without tools."""
        if self.urdf is not None:
            return from_urdf(self.urdf, **dict(self.urdf_options))
        if self.robot == "icub":
            return icub(upper_body=self.upper_body)
        return example_robot(str(self.robot))

    def build(self) -> BodySchema:
        """A new body schema made from this recipe."""
        schema = BodySchema(self.body(), self.effectors, admittance=dict(self.admittance) or None,
                            posture_stiffness=self.posture_stiffness)
        for effector, name in self.tools:
            schema.attach_tool(effector, tool(name))
        return schema

    def describe(self) -> str:
        """One line naming the body and its tools, for maps and messages."""
        what = self.robot if self.robot is not None else f"urdf {self.urdf}"
        tools = "".join(f" + {name} at {e}" for e, name in self.tools)
        return f"{what}{'' if self.upper_body else ' (whole body)'}{tools}"


def _candidates(schema: BodySchema) -> list[SchemaRecipe]:
    name = schema.body.name
    if name not in available_robots():
        return []
    bare = [e for e in schema.effectors if not any(e == f"{h}_{t}_tip" for h in schema.effectors
                                                      for t in available_tools())]
    tips = [(h, t) for e in schema.effectors for h in bare for t in available_tools() if e == f"{h}_{t}_tip"]
    uppers = (True, False) if name == "icub" else (True,)
    return [SchemaRecipe(robot=name, upper_body=u, effectors=tuple(bare), tools=tuple(tips),
                         posture_stiffness=schema.posture_stiffness) for u in uppers]


def same_schema(a: BodySchema, b: BodySchema, *, seed: int = 0) -> bool:
    """Two schemas of the same joints and effectors that reach a probe target alike (to 1e-12)."""
    if a.body.joint_names != b.body.joint_names or a.effectors != b.effectors:
        return False
    home = a.body.neutral()
    if not np.array_equal(home, b.body.neutral()):
        return False
    q = a.body.random_configuration(np.random.default_rng(seed))
    xa, xb = a.forward(q), b.forward(q)
    if any(np.max(np.abs(xa[e] - xb[e])) > 1e-12 for e in a.effectors):
        return False
    # a point beside the effectors' home positions: it exercises stiffnesses, admittances and retries
    goal = {e: p + 0.05 for e, p in a.forward(home).items()}
    ra, rb = a.reach(goal), b.reach(goal)
    return bool(np.max(np.abs(ra.q_final - rb.q_final)) <= 1e-12)


def recipe_of(schema: BodySchema, recipe: SchemaRecipe | None = None) -> SchemaRecipe:
    """The recipe that rebuilds ``schema``: the one given, or one inferred from its robot's name and tools.

    The recipe is checked: the schema it builds must have the same joints and effectors, the same
    forward kinematics and reach the same probe target to the same configuration.

    Raises:
        PmpError: no recipe rebuilds this schema (a URDF body, other grips, admittances):
            pass one explicitly.

    """
    for candidate in [recipe] if recipe is not None else _candidates(schema):
        try:
            rebuilt = candidate.build()
        except PmpError:
            continue
        if same_schema(schema, rebuilt):
            return candidate
    hint = "the recipe given does not" if recipe is not None else "no recipe inferred from its name does"
    raise InvalidParameterError(
        f"cannot rebuild the schema of body {schema.body.name!r} with effectors {list(schema.effectors)} in "
        f"another process: {hint} build an equal schema; pass recipe=SchemaRecipe(robot=... or urdf=..., "
        "tools=..., admittance=...)")
