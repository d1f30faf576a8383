"""No overt action for a covert failure: a movement imagination judged failed is refused, and nothing moves."""

import numpy as np
import pytest

import pmp_schema as pmp
from pmp_schema.actions.motor import Actor, Refusal
from pmp_schema.actions.strokes import Stroke, StrokeSettings, stroke, stroke_start
from pmp_schema.reasoning.act import Executor
from pmp_schema.reasoning.memory import SiteKnowledge
from pmp_schema.world import Tabletop, catalog

#: A table long enough to hold a cube far beyond either arm of the iCub (m, root frame).
LONG_TABLE = (-1.10, -0.10)


def _far_world(robot=None):
    return Tabletop([catalog("cube", position=(-1.0, 0.15)), catalog("ball", position=(-0.28, 0.12))],
                    table_x=LONG_TABLE, robot=robot)


def test_a_path_the_body_schema_cannot_follow_is_refused_by_the_robots_body(icub, icub_schema):
    world = _far_world(icub)
    actor = Actor(world, icub_schema, "r_hand", handling=("cube",))
    q, count, time = world.q.copy(), world.execution_count, world.time
    far = np.array([-1.0, 0.15, -0.05])
    done = actor.follow(np.array([actor.hand, far]), duration=1.0)
    assert isinstance(done, Refusal)
    assert done.rollout is not None and not done.rollout.reached
    missed = float(done.rollout.error["r_hand"])
    assert missed > 0.3  # the arm is well short of a point a metre out
    assert f"r_hand ended {1000 * missed:.1f} mm from its target" in done.why
    # The world was not touched: no execution, no time passed, the body where it stood.
    assert world.execution_count == count and world.time == time
    np.testing.assert_array_equal(world.q, q)
    np.testing.assert_array_equal(actor.q, world.q_command)
    # A path it can follow is done, from the same place.
    near = actor.hand + [0.0, 0.0, 0.04]
    done = actor.follow(np.array([actor.hand, near]), duration=0.5)
    assert not isinstance(done, Refusal)
    assert world.execution_count == count + 1
    assert np.linalg.norm(world.effector_position("r_hand") - near) < 5e-3


def test_an_exploratory_grasp_of_a_part_out_of_reach_is_refused_and_teaches_nothing(icub, icub_schema):
    world = _far_world(icub)
    run = Executor(world, icub_schema)
    cube = world.object_position("cube").copy()
    assert run.explore_grasp("cube", "r_hand", world.q_command) is None
    refused = [a for a in run.actions if a.refused]
    assert refused and refused[0].kind == "reach" and refused[0].goal == "above cube"
    assert "imagination judged the movement failed" in refused[0].refused
    assert not refused[0].executions and not refused[0].rollouts  # the refused movement was never executed
    assert "refused" in refused[0].report()
    assert not any(a.kind == "explore" for a in run.actions)  # no grasp was tried
    np.testing.assert_allclose(world.object_position("cube"), cube, atol=1e-4)


def test_an_assembly_whose_carry_is_refused_stops_there_and_says_so(icub, icub_schema):
    """The face is grasped and lifted; the hole is a metre out: the carry over it is refused, the face let go."""
    world = Tabletop([catalog("face", position=(-0.27, 0.15)), catalog("body", position=(-1.0, 0.15))],
                     table_x=LONG_TABLE, robot=icub)
    sites = SiteKnowledge()
    seen = world.perceive()
    for name, site in (("face", "screw"), ("body", "hole")):
        sites.learn(seen[name], {site: world.site_position(f"{name}/{site}")})
    run = Executor(world, icub_schema, sites=sites)
    count = world.execution_count
    distance = run.assemble("face", "body", "r_hand", world.q_command, tallest=world.table.height + 0.06)
    kinds = [a.kind for a in run.actions]
    assert distance == float("inf") and kinds[:3] == ["reach", "reach", "grasp"] and run.actions[2].ok
    assert run.stopped_by is not None and run.stopped_by.kind == "carry" and run.stopped_by.goal == "face over body"
    assert "r_hand ended" in run.stopped_by.refused and not run.stopped_by.executions
    assert "insert" not in kinds and "release" in kinds  # nothing after the refusal but letting go
    executed = sum(len(a.executions) for a in run.actions)
    assert world.execution_count - count == executed  # every execution belongs to an action that was done
    assert world.holding("r_hand") is None


@pytest.mark.parametrize("reach", [0.05, 1.2])
def test_a_floating_push_stroke_beyond_the_body_schemas_reach_is_refused(icub_schema, reach):
    """The floating hands too are driven only along what the body schema did: a stroke it cannot follow is refused."""
    world = Tabletop([catalog("cube", position=(-0.30, 0.15))], table_x=LONG_TABLE)
    actor = Actor(world, icub_schema, "r_hand", handling=("cube",))
    settings = StrokeSettings()
    u = np.array([-1.0, 0.0, 0.0])
    start = stroke_start(actor, "cube", world.object_position("cube"), u, settings)
    before = world.object_position("cube").copy()
    s = stroke(actor, "cube", np.array([start, start + u * (settings.gap + reach)]), settings)
    moved = float(np.linalg.norm((world.object_position("cube") - before)[:2]))
    if reach > 1.0:  # a metre past the object: far beyond the right arm
        assert isinstance(s, Refusal) and "r_hand ended" in s.why
        assert moved < 1e-3  # the hand came to the approach point, the object was not pushed
    else:
        assert isinstance(s, Stroke) and moved > 0.01


def test_a_push_whose_stroke_is_refused_ends_refused_with_the_reason(icub_schema):
    concepts = pmp.concepts.ConceptNetwork(seed=0)
    pushing = pmp.actions.PushingNetwork(concepts)
    world = Tabletop([catalog("cube", position=(-0.30, 0.15))], table_x=LONG_TABLE)
    pushing.explore(world, icub_schema, "cube", effector="r_hand", pushes=1)
    out = pushing.push(world, icub_schema, "cube", (-1.0, 0.15), effector="r_hand", max_rounds=40)
    assert not out.arrived and out.reason == "refused"
    assert out.refused.startswith("the body schema cannot reach") or "r_hand ended" in out.refused


def test_a_movement_is_judged_with_the_residual_its_action_needs(icub_schema):
    """A hand that must only come within touching distance is not refused for a miss inside it; a wider one is."""
    from pmp_schema.actions.motor import judged_failed

    r = icub_schema.reach({"r_hand": [-0.30, 0.15, 0.40]}, settings=pmp.schema.OVERT)  # above the arm's reach
    miss = float(r.error["r_hand"])
    assert not r.reached and miss > 0.01
    assert judged_failed(r).startswith("imagination judged the movement failed")
    assert judged_failed(r, tolerance=miss + 1e-4) == ""
    assert f"{1000 * miss:.1f} mm" in judged_failed(r, tolerance=miss - 1e-4)
    near = icub_schema.reach({"r_hand": [-0.30, 0.15, 0.0]}, settings=pmp.schema.OVERT)
    assert near.reached and judged_failed(near) == "" and judged_failed(near, tolerance=0.0) == ""


def test_a_movement_that_leaps_is_judged_failed_whatever_its_end(icub, icub_schema):
    """A relaxation that reaches its target after a leap between two samples is refused, and nothing moves."""
    import dataclasses

    from pmp_schema.actions.motor import LEAP, judged_failed

    world = Tabletop([], robot=icub)
    r = icub_schema.reach({"r_hand": world.effector_position("r_hand") + [-0.05, 0.0, 0.0]}, q0=world.q_command,
                          settings=pmp.schema.OVERT)
    assert r.reached and judged_failed(r) == ""
    q = r.q.copy()
    k = len(q) // 2
    q[k:k + 3, icub.joint_names.index("r_shoulder_pitch")] -= 0.6  # three samples far off the path, then back
    x = {e: np.array([icub.frame_position(qq, e) for qq in q]) for e in r.x}
    leapt = dataclasses.replace(r, q=q, x=x)
    far = float(np.max(np.linalg.norm(np.diff(x["r_hand"], axis=0), axis=1)))
    assert far > LEAP and leapt.reached
    why = judged_failed(leapt, tolerance=0.01)
    assert f"r_hand leapt {1000 * far:.1f} mm between two samples" in why
    actor = Actor(world, icub_schema, "r_hand")
    before = world.q_command
    assert isinstance(actor.drive(leapt, duration=r.duration), Refusal)
    np.testing.assert_array_equal(world.q_command, before)


def test_a_wrist_goal_is_judged_with_its_own_angle(icub_schema):
    """A carry's wrist goal allows its own turn: the movement is refused past it, not for less."""
    from pmp_schema.actions.motor import judged_failed

    q = icub_schema.body.neutral()
    flipped = icub_schema.body.frame_placement(q, "r_hand").rotation @ np.diag([1.0, -1.0, -1.0])  # palm turned over
    wrist = pmp.fields.Orientation(effector="r_hand", rotation=flipped, tolerance=None)
    r = icub_schema.reach({"r_hand": [-0.30, 0.15, 0.0]}, q0=q, settings=pmp.schema.OVERT, fields=[wrist])
    turn = float(r.angle_error["r_hand"])
    assert turn > 0.02 and not r.reached  # the forearm cannot turn the palm all the way over
    wide = max(float(r.error["r_hand"]), r.tolerance) + 1e-4
    assert judged_failed(r, tolerance=wide, angle_tolerance=turn + 1e-3) == ""
    assert f"r_hand ended {turn:.3f} rad off its wrist goal" in judged_failed(r, tolerance=wide,
                                                                                angle_tolerance=turn - 1e-3)
