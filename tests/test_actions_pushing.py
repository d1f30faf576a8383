"""The pushing sub-network in the real MuJoCo world, with the real iCub body schema and concept network."""

from __future__ import annotations

import numpy as np
import pytest

import pmp_schema as pmp
from pmp_schema.actions import PushingNetwork
from pmp_schema.concepts import ConceptNetwork

START_R = (-0.30, 0.15)  # in front of the right hand (m, root frame)
START_L = (-0.30, -0.15)  # the mirror, for the left hand
KINDS = ("ball", "cube", "heavy_box")


def tabletop(kind: str, *, color=None, position=START_R) -> pmp.world.Tabletop:
    return pmp.world.Tabletop([pmp.world.catalog(kind, color=color, position=position)])


@pytest.fixture(scope="module")
def schema() -> pmp.BodySchema:
    return pmp.BodySchema(pmp.robots.icub(), effectors=["r_hand", "l_hand"])


@pytest.fixture(scope="module")
def learnt(schema):
    """One network that explored the ball, the cube and the heavy box with the right hand."""
    net = PushingNetwork(ConceptNetwork(seed=0))
    explorations = {kind: net.explore(tabletop(kind), schema, kind, "r_hand") for kind in KINDS}
    return net, explorations


def percept(kind: str, **kwargs) -> pmp.concepts.Percept:
    return tabletop(kind, **kwargs).perceive()[kind]


def test_exploration_pushes_three_unit_forces_in_each_of_eight_directions(learnt):
    _, explorations = learnt
    for e in explorations.values():
        assert e.skipped == ()
        assert sorted(e.displacements) == list(range(8))
        assert all(len(d) == 3 for d in e.displacements.values())
        assert e.grew and e.grew_at == 0  # nothing like it was pushed before: growth after the first push


def test_learnt_mobility_orders_ball_cube_box_and_matches_the_world(learnt):
    net, explorations = learnt
    p = {kind: net.mobility(percept(kind)) for kind in KINDS}
    assert p["ball"] > p["cube"] > p["heavy_box"] > 0
    for kind in KINDS:
        assert abs(p[kind] - explorations[kind].mean) <= 0.2 * explorations[kind].mean
    # each object has its own pushing neuron
    assert len({net.neuron(percept(kind)) for kind in KINDS}) == 3


def test_learnt_mobility_predicts_fresh_pushes_elsewhere_on_the_table(learnt, schema):
    """Held out: pushes the network never saw, from another place, in directions between its neurons'."""
    from pmp_schema.actions.motor import Actor
    from pmp_schema.actions.strokes import Stroke, StrokeSettings, unit_stroke

    net, _ = learnt
    for kind in ("ball", "cube"):
        world = tabletop(kind, position=(-0.27, 0.19))
        predicted = net.mobility(world.perceive()[kind])
        actor = Actor(world, schema, "r_hand")
        observed = []
        for angle in (0.4, 2.0, 3.6):
            start = world.snapshot(), actor.state()
            s = unit_stroke(actor, kind, np.array([np.cos(angle), np.sin(angle), 0.0]), StrokeSettings())
            if isinstance(s, Stroke):
                observed.append(float(np.linalg.norm((s.after - s.before)[:2])))
            world.restore(start[0])
            actor.restore(start[1])
        assert len(observed) >= 2
        assert abs(predicted - np.mean(observed)) <= 0.2 * np.mean(observed), (kind, predicted, observed)


def test_virtual_trajectories_as_in_fig_9(learnt):
    net, _ = learnt
    plans = {}
    for kind in KINDS:
        p = percept(kind)
        start = np.asarray(p.position)
        goal = start + [-0.15, 0.0, 0.0]
        plans[kind] = net.plan(p, start, goal)
        assert plans[kind].converged and plans[kind].final_error < 0.01
    lengths = {k: v.virtual_length for k, v in plans.items()}
    assert lengths["ball"] < lengths["cube"] < lengths["heavy_box"]
    assert abs(lengths["cube"] - plans["cube"].predicted_length) < 0.2 * plans["cube"].predicted_length
    box = plans["heavy_box"]
    start = box.virtual_trajectory[0]
    beyond = (box.virtual_trajectory[-1] - start) @ np.array([-1.0, 0, 0])
    assert beyond > 0.15 + 0.05  # the box's virtual target goes well past the goal
    # time is implicit: the ball needs the fewest iterations, the box the most
    assert plans["ball"].iterations < plans["cube"].iterations < box.iterations
    # distributed direction code: pushing along -x activates 180 deg most, its neighbours too
    a = box.direction_activity[0]
    assert int(np.argmax(a)) == 4 and np.count_nonzero(a > 0.5) == 3


def test_direction_neurons_code_any_direction_exactly():
    from pmp_schema.actions import directions

    for angle in np.linspace(-np.pi, np.pi, 37)[:-1]:
        a = directions.activity(angle)
        assert 2 <= np.count_nonzero(a > 1e-9) <= 4
        assert np.isclose(np.cos(directions.decode(a) - angle), 1.0)


def test_a_blue_cube_uses_the_red_cubes_neuron_and_a_ball_grows_one(schema):
    net = PushingNetwork(ConceptNetwork(seed=0))
    red = net.explore(tabletop("cube", color=(1, 0, 0)), schema, "cube", "r_hand")
    assert len(net.som) == 1
    blue_world = tabletop("cube", color=(0, 0, 1))
    blue = blue_world.perceive()["cube"]
    assert net.neuron(blue) == red.neuron
    predicted = net.mobility(blue)
    e = net.explore(blue_world, schema, "cube", "r_hand")
    assert e.predicted == pytest.approx(predicted)
    assert abs(predicted - e.mean) <= 0.2 * e.mean
    assert not e.grew and len(net.som) == 1 and e.neuron == red.neuron
    ball = net.explore(tabletop("ball"), schema, "ball", "r_hand")
    assert ball.predicted is None and ball.grew_at == 0 and len(net.som) == 2


def test_the_end_effector_does_not_matter(schema):
    right = PushingNetwork(ConceptNetwork(seed=0))
    right.explore(tabletop("cube"), schema, "cube", "r_hand")
    left = PushingNetwork(ConceptNetwork(seed=0))
    e = left.explore(tabletop("cube", position=START_L), schema, "cube", "l_hand")
    assert e.skipped == ()
    pr, pl = right.mobility(percept("cube")), left.mobility(percept("cube", position=START_L))
    assert abs(pr - pl) <= 0.2 * pr
    # the stick: a tip effector carried by the right hand, pushing with the same world effector size
    with_stick = pmp.BodySchema(pmp.robots.icub(), effectors=["r_hand"])
    tip = with_stick.attach_tool("r_hand", pmp.robots.tool("stick"))
    world = pmp.world.Tabletop([pmp.world.catalog("cube", position=START_R)], effectors={tip: 0.02})
    stick = PushingNetwork(ConceptNetwork(seed=0))
    e = stick.explore(world, with_stick, "cube", tip)
    assert e.skipped == ()
    ps = stick.mobility(percept("cube"))
    assert abs(ps - pr) <= 0.2 * pr and abs(ps - pl) <= 0.2 * pr


def test_affordances_after_exploration(learnt):
    net, _ = learnt
    assert net.hub.affords(percept("cube"), "push")
    assert net.hub.affordances(percept("cube"))["grasp"] == 0.0
    fresh = PushingNetwork(ConceptNetwork(seed=0))
    fresh.concepts.learn_object(percept("cylinder"))
    assert not fresh.hub.affords(percept("cylinder"), "push")


def test_bad_input_is_a_clear_error_and_leaves_the_world_unchanged(learnt, schema):
    net, _ = learnt
    world = tabletop("cube")
    start, time = world.object_position("cube"), world.time
    with pytest.raises(pmp.errors.UnknownObjectError, match="cub"):
        net.push(world, schema, "cub", (-0.3, 0.0))
    with pytest.raises(pmp.errors.InvalidTargetError, match="off the table"):
        net.push(world, schema, "cube", (-0.9, 0.0))
    with pytest.raises(pmp.errors.UnknownEffectorError, match="l_foot"):
        net.push(world, schema, "cube", (-0.3, 0.05), effector="l_foot")
    with pytest.raises(pmp.errors.UnknownEffectorError):
        net.explore(world, schema, "cube", effector="l_foot")
    with pytest.raises(pmp.errors.InvalidTargetError):
        net.push(world, schema, "cube", (np.nan, 0.0))
    np.testing.assert_array_equal(world.object_position("cube"), start)
    assert world.time == time
    unknown = PushingNetwork(ConceptNetwork(seed=0))
    with pytest.raises(pmp.errors.NoExperienceError):
        unknown.push(world, schema, "cube", (-0.3, 0.05))


def test_a_short_push_to_a_goal_arrives(learnt, schema):
    net, _ = learnt
    world = tabletop("cube")
    goal = np.array(START_R) + [-0.08, 0.06]
    outcome = net.push(world, schema, "cube", goal)
    assert outcome.reason == "arrived" and outcome.final_error < 0.02
    assert np.linalg.norm(world.object_position("cube")[:2] - goal) < 0.02
    r = outcome.rounds[0]
    assert r.stroke.move.touched == ("cube",)
    assert outcome.rollouts and all(ro.reached for ro in outcome.rollouts[:1])


def random_goals(n: int, kind: str, rng: np.random.Generator) -> list[np.ndarray]:
    world = tabletop(kind)
    half = 0.5 * np.hypot(*world.spec(kind).extents[:2])
    (x0, x1), (y0, y1) = world.table.x_range, world.table.y_range
    goals = []
    while len(goals) < n:
        a, d = rng.uniform(0, 2 * np.pi), rng.uniform(0.10, 0.20)
        g = np.array(START_R) + d * np.array([np.cos(a), np.sin(a)])
        if x0 + half <= g[0] <= x1 - half and y0 + half <= g[1] <= y1 - half:
            goals.append(g)
    return goals


@pytest.mark.slow
def test_pushing_to_random_goals_in_the_world(learnt, schema):
    net, _ = learnt
    rates = {}
    for kind in KINDS:
        errors = []
        for goal in random_goals(20, kind, np.random.default_rng(1)):
            outcome = net.push(tabletop(kind), schema, kind, goal)
            errors.append(outcome.final_error)
        rates[kind] = float(np.mean(np.array(errors) < 0.02))
    print(f"within 2 cm of 20 random goals: {rates}")
    assert rates["cube"] >= 0.9
    assert rates["heavy_box"] >= 0.9


NAMES = {"ball": "orange ball", "cube": "red cube", "heavy_box": "yellow box"}


@pytest.fixture(scope="module")
def named(learnt):
    """The explored network, with the objects then named by the teacher (naming adds no object neuron)."""
    net, explorations = learnt
    before = dict(net.concepts.neurons)
    for kind, words in NAMES.items():
        net.concepts.teach(percept(kind), words)
    assert net.concepts.neurons["connector"] == before["connector"]
    return net, explorations


def test_reverse_inference_names_the_object_from_one_observed_push(named):
    """Figs. 7-9 backwards: each single push seen while exploring tells which object it was."""
    net, explorations = named
    hits, total = 0, 0
    for kind, words in NAMES.items():
        for d in (x for v in explorations[kind].displacements.values() for x in v):
            ranked = net.identify(d)
            assert sum(r.probability for r in ranked) == pytest.approx(1.0)
            assert [r.probability for r in ranked] == sorted((r.probability for r in ranked), reverse=True)
            hits += ranked[0].words == tuple(words.split())
            total += 1
    assert hits >= 0.9 * total, (hits, total)
    for kind, words in NAMES.items():
        best = net.identify(explorations[kind].mean)[0]
        assert best.words == tuple(words.split()) and best.probability > 0.9


def test_reverse_inference_among_objects_in_view_with_a_colour_never_seen(named):
    net, explorations = named
    green_cube = percept("cube", color=(0.0, 0.8, 0.2))  # green was never seen, nor named
    ball, box = percept("ball"), percept("heavy_box")
    in_view = [ball, green_cube, box]
    best = net.identify(explorations["cube"].mean, among=in_view)[0]
    assert best.words == ("cube",) and best.probability > 0.9
    assert net.identify(explorations["ball"].mean, among=in_view)[0].words == ("orange", "ball")
    assert net.identify(explorations["heavy_box"].mean, among=in_view)[0].words == ("yellow", "box")


def test_reverse_inference_rejects_bad_input(named):
    net, _ = named
    for bad in (-0.01, float("nan"), "far"):
        with pytest.raises(pmp.errors.InvalidParameterError):
            net.identify(bad)
    with pytest.raises(pmp.errors.NoExperienceError):
        PushingNetwork(ConceptNetwork(seed=0)).identify(0.05)


def test_eq4_as_printed_and_as_the_linear_response(learnt):
    """VT += (1/P)(cos h, sin h) in unit pushes, against one unit push of effector per unit force."""
    from pmp_schema.actions import UNIT_PUSH

    net, _ = learnt
    for kind in KINDS:
        p = percept(kind)
        start = np.asarray(p.position)
        goal = start + [-0.15, 0.0, 0.0]
        linear, paper = net.plan(p, start, goal), net.plan(p, start, goal, eq4="paper")
        mobility = linear.mobility
        np.testing.assert_allclose(paper.predicted_path, linear.predicted_path)  # Eq. 5 is the same
        steps = np.linalg.norm(np.diff(paper.virtual_trajectory, axis=0), axis=1)
        full = steps[:-1]  # the last iteration is shortened at the goal
        np.testing.assert_allclose(full, 0.2 * UNIT_PUSH * UNIT_PUSH / mobility)
        ratio = paper.virtual_length / linear.virtual_length
        assert ratio == pytest.approx(UNIT_PUSH / mobility, rel=1e-6)
    with pytest.raises(pmp.errors.InvalidParameterError, match="eq4"):
        net.plan(percept("cube"), (-0.3, 0.15), (-0.4, 0.15), eq4="literal")
