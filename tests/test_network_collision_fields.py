"""Fields on the body's volume: SelfCollision and obstacles on every link; their gradients, rows and verdict."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest

import pmp_schema as pmp
from pmp_schema.closest import closer, rollout_shortfall
from pmp_schema.errors import InvalidParameterError
from pmp_schema.network.contributions import FieldContext
from pmp_schema.network.engine.relaxation import collision_verdict
from pmp_schema.network.rollout import Rollout
from pmp_schema.recalibration import WHAT
from pmp_schema.robots.collision_spheres import fit, random_surface, surface_points

TABLE_TOP = -0.13


def _table() -> pmp.fields.Obstacle:
    return pmp.fields.Obstacle.box((-0.30, 0.0, TABLE_TOP - 0.05), (0.20, 0.40, 0.05), links="all", margin=0.0,
                                   effectors=())


@pytest.fixture(scope="module")
def panda() -> pmp.robots.Body:
    return pmp.robots.example_robot("panda")


def _context(body: pmp.robots.Body, q: np.ndarray) -> FieldContext:
    data = body.model.createData()
    pin.computeJointJacobians(body.model, data, q)
    return FieldContext(q, 0.0, body.model, data, body.lower, body.upper, np.arange(body.nq),
                        volume=lambda: body.volume)


def _world(body: pmp.robots.Body, q: np.ndarray, *, shapes: bool = False) -> np.ndarray:
    """Sphere centres at q from Pinocchio's forward kinematics (m); ``shapes``: the set obstacles keep out."""
    data = body.model.createData()
    pin.forwardKinematics(body.model, data, q)
    v = body.volume.shapes if shapes else body.volume
    return np.array([data.oMi[int(j)].act(c) for j, c in zip(v.joint, v.centre, strict=True)])


def _energy(gaps: np.ndarray, stiffness: float, influence: float) -> float:
    """The potential whose negative gradient in the gap is the field's ramp (J)."""
    g = np.minimum(gaps, influence)
    inside = stiffness * (influence / 2 - g)  # the ramp is flat at ``stiffness`` inside the clearance
    return float(np.sum(np.where(g < 0, inside, stiffness * (influence - g) ** 2 / (2 * influence))))


def _self_energy(body: pmp.robots.Body, q: np.ndarray, f: pmp.fields.SelfCollision) -> float:
    c, v = _world(body, q), body.volume
    a, b = v.pairs[:, 0], v.pairs[:, 1]
    gaps = np.linalg.norm(c[a] - c[b], axis=1) - v.radius[a] - v.radius[b] - f.margin
    return _energy(gaps, f.stiffness, f.influence)


def _box_energy(body: pmp.robots.Body, q: np.ndarray, box: pmp.fields.Obstacle) -> float:
    c, v = _world(body, q, shapes=True), body.volume.shapes
    moving = v.joint > 0
    d = np.abs(c[moving] - box.centre) - box.half_extents
    outside = np.linalg.norm(np.maximum(d, 0.0), axis=1)
    gaps = np.where(np.all(d <= 0, axis=1), d.max(axis=1), outside) - v.radius[moving] - box.margin
    return _energy(gaps, box.stiffness, box.influence)


def _gradient(fun, q: np.ndarray, eps: float = 1e-6) -> np.ndarray:
    out = np.empty_like(q)
    for i in range(len(q)):
        dq = np.zeros_like(q)
        dq[i] = eps
        out[i] = (fun(q + dq) - fun(q - dq)) / (2 * eps)
    return out


def _near_configuration(body: pmp.robots.Body, gap, rng: np.random.Generator) -> np.ndarray:
    for _ in range(2000):
        q = body.random_configuration(rng)
        if gap(q):
            return q
    raise AssertionError("no configuration with spheres in the repulsive zone")


@pytest.mark.parametrize(("field", "energy", "seed"), [
    (pmp.fields.SelfCollision(margin=0.01, influence=0.05), lambda body, q, f: _self_energy(body, q, f), 2),
    (pmp.fields.Obstacle.box((0.5, 0.0, 0.3), (0.15, 0.3, 0.1), links="all", effectors=(), influence=0.1),
     lambda body, q, f: _box_energy(body, q, f), 4),
], ids=["self_collision", "box_on_every_link"])
def test_a_volume_field_torque_is_the_gradient_of_its_potential(panda: pmp.robots.Body, field, energy,
                                                                seed: int) -> None:
    rng = np.random.default_rng(seed)
    q = _near_configuration(panda, lambda q: 0.0 < energy(panda, q, field), rng)
    ctx = _context(panda, q)
    tau = field.bind(ctx).torque(ctx)
    assert np.linalg.norm(tau) > 1e-3
    np.testing.assert_allclose(tau, -_gradient(lambda x: energy(panda, x, field), q), atol=1e-6)


def test_contact_rows_predict_how_the_gap_closes(panda: pmp.robots.Body) -> None:
    """A step into the table: its rows times the step equal the change of the deepest sphere's gap, to first order."""
    box = pmp.fields.Obstacle.box((0.5, 0.0, 0.3), (0.15, 0.3, 0.1), links="all", effectors=())
    rng = np.random.default_rng(6)
    q = _near_configuration(panda, lambda q: 0.0 < _box_energy(panda, q, box), rng)
    ctx = _context(panda, q)
    supply = box.bind(ctx)
    for _ in range(50):
        dq = rng.normal(0, 0.05, panda.nq)
        found = supply.contacts(ctx, dq)
        if found is not None:
            break
    assert found is not None
    rows, _ = found
    c0, c1 = _world(panda, q, shapes=True), _world(panda, q + 1e-4 * dq / np.linalg.norm(dq), shapes=True)
    r = panda.volume.shapes.radius
    gap0, _ = box.clearances(c0, r)
    gap1, _ = box.clearances(c1, r)
    change = (gap1 - gap0) / (1e-4 / np.linalg.norm(dq))
    assert any(np.isclose(row @ dq, change, atol=1e-4).any() for row in rows)


def test_spheres_cover_every_vertex_of_the_meshes() -> None:
    body = pmp.robots.example_robot("ur5")
    for obj in body.collision_model.geometryObjects:
        points = surface_points(obj.geometry)
        centres, radii = fit(points)
        reach = np.min(np.linalg.norm(points[:, None] - centres[None], axis=2) - radii[None], axis=1)
        assert reach.max() <= 1e-9  # every vertex inside a sphere: the tolerance is round-off
        assert len(radii) <= 16


def _colliding(panda: pmp.robots.Body) -> np.ndarray:
    """A configuration of the panda in self-collision (seeded)."""
    rng = np.random.default_rng(7)
    while not panda.self_collisions(q := panda.random_configuration(rng)):
        pass
    return q


def _through(r: Rollout, q: np.ndarray) -> Rollout:
    """The rollout with q among its samples, before its last."""
    return replace(r, q=np.vstack([r.q[:-1], q, r.q[-1:]]))


def test_the_verdict_catches_a_colliding_sample(panda: pmp.robots.Body) -> None:
    schema, q = pmp.BodySchema(panda), _colliding(panda)
    effector = panda.effectors[0]
    r = schema.reach({effector: schema.forward(panda.neutral())[effector] + 0.05})
    assert r.reached and r.collision_free is None  # no collision field: not checked
    net = schema.network_for((effector,))
    clean = collision_verdict(net, [pmp.fields.SelfCollision()], r)
    assert clean.collision_free and clean.reached and clean.min_distance > 0
    bad = collision_verdict(net, [pmp.fields.SelfCollision()], _through(r, q))
    assert not bad.collision_free and not bad.reached
    assert bad.min_distance == pytest.approx(-panda.self_collisions(q)[0].depth, abs=1e-9)


def test_a_miss_is_the_closest_collision_free_attempt_before_any_colliding_one(panda: pmp.robots.Body) -> None:
    """Attempts are ranked by their shortfall, and one that a collision verdict found colliding after all others."""
    schema, q = pmp.BodySchema(panda), _colliding(panda)
    effector = panda.effectors[0]
    x = schema.forward(panda.neutral())[effector]
    near, far = (schema.reach({effector: x + np.array([d, 0.0, 0.0])}, retries=0) for d in (0.9, 1.2))
    assert not near.reached and not far.reached and near.residual < far.residual
    net, field = schema.network_for((effector,)), [pmp.fields.SelfCollision()]
    colliding = collision_verdict(net, field, _through(near, q))
    free = collision_verdict(net, field, far)
    assert colliding.collision_free is False and free.collision_free
    assert closer(rollout_shortfall(free), rollout_shortfall(colliding))
    assert closer(rollout_shortfall(near), rollout_shortfall(far))  # unchecked (no verdict): the nearer


def test_prepared_reaches_with_the_field_carry_their_samples_verdict(panda: pmp.robots.Body) -> None:
    """The compiled reaches of a prepared plan (retargeted, not rebound) check every movement exactly."""
    schema, field = pmp.BodySchema(panda), pmp.fields.SelfCollision()
    effector, rng = panda.effectors[0], np.random.default_rng(3)
    for _ in range(4):
        target = schema.forward(panda.random_configuration(rng, collision_free=True))[effector]
        r = schema.reach({effector: target}, fields=[field])
        distance = panda.volume.check(r.q, (), True, 0.0)
        assert r.min_distance == pytest.approx(distance, abs=1e-12)
        assert r.collision_free == (distance >= 0.0) == (not any(len(panda.collider.colliding(q)) for q in r.q[1:]))
        assert r.reached == (r.error[effector] <= r.tolerance and r.collision_free)


def test_a_reach_near_the_table_keeps_the_hand_out_of_it_only_with_the_field(icub_schema: pmp.BodySchema) -> None:
    table = _table()
    check = icub_schema.body.volume.check
    target = {"r_hand": np.array([-0.26, 0.14, TABLE_TOP + 0.045])}
    plain = icub_schema.reach(target)
    assert plain.reached and check(plain.q, (table,), False) < -0.02  # the hand's mesh 2 cm in the table
    kept = icub_schema.reach(target, fields=[table])
    assert kept.reached and kept.collision_free and kept.min_distance >= 0.0


def test_self_collision_keeps_reached_postures_out_of_the_body(panda: pmp.robots.Body) -> None:
    schema = pmp.BodySchema(panda)
    effector = panda.effectors[0]
    rng = np.random.default_rng(1)
    found = 0
    for _ in range(200):
        q = panda.random_configuration(rng)
        if panda.self_collisions(q):
            continue
        r = schema.reach({effector: panda.frame_position(q, effector)}, fields=[pmp.fields.SelfCollision()])
        assert r.collision_free is not None
        if r.reached:
            assert all(not panda.self_collisions(x) for x in r.q)
            found += 1
        if found == 5:
            break
    assert found == 5


@pytest.mark.parametrize("bad", [{"margin": -0.01}, {"margin": True}, {"stiffness": float("nan")},
                                 {"influence": 0.0}, {"influence": "3 cm"}])
def test_bad_self_collision_settings_are_refused_by_name(bad) -> None:
    with pytest.raises(InvalidParameterError, match=f"SelfCollision {next(iter(bad))}"):
        pmp.fields.SelfCollision(**bad)


def test_bad_collision_fields_are_refused() -> None:
    with pytest.raises(InvalidParameterError):
        pmp.fields.Obstacle.box((0, 0, 0), (0.1, 0.1, 0.1), links="r_hand")
    model = pin.buildSampleModelManipulator()
    data = model.createData()
    q = pin.neutral(model)
    ctx = FieldContext(q, 0.0, model, data, model.lowerPositionLimit, model.upperPositionLimit, np.arange(model.nq))
    with pytest.raises(InvalidParameterError, match="collision geometry"):
        pmp.fields.SelfCollision().bind(ctx)


@pytest.mark.slow
def test_batches_and_maps_carry_the_collision_verdicts(panda: pmp.robots.Body) -> None:
    """Targets by the panda's base: reached through its own links without the field; with it, the one inside
    the base column not at all, the one beside it only when its spheres are recalibrated there, collision-free."""
    schema = pmp.BodySchema(panda)
    effector = panda.effectors[0]
    points = np.array([[0.05, 0.0, 0.15], [0.0, 0.08, 0.3], [0.4, 0.0, 0.4]])
    plain = schema.reach_many({effector: points})
    assert plain.collision_free is None and plain.reached.all()
    inside = [bool(panda.self_collisions(q)) for q in plain.q_final]
    assert inside[:2] == [True, True] and not inside[2]
    kept = schema.reach_many({effector: points}, fields=[pmp.fields.SelfCollision()], rollouts=True)
    np.testing.assert_array_equal(kept.collision_free, [r.collision_free for r in kept.rollouts])
    np.testing.assert_array_equal(kept.min_distance, [r.min_distance for r in kept.rollouts])
    assert kept.reached.tolist()[0::2] == [False, True]
    for r in kept.rollouts:  # reached: every sample clear of every pair by coal, whatever the field saw
        assert not r.reached or not any([panda.self_collisions(q) for q in r.q])
    assert not kept.reached[1] or WHAT in kept.rollouts[1].changed
    assert np.all(kept.min_distance[kept.reached] >= 0)
    bounds = ((0.0, 0.05), (0.0, 0.08), (0.15, 0.3))
    m = pmp.maps.reachability(schema, effector, bounds=bounds, resolution=0.2, self_collision=True)
    assert not m.reached.any() and m.meta["self_collision"]
    with pytest.raises(InvalidParameterError):
        pmp.maps.reachability(schema, effector, bounds=bounds, resolution=0.2, obstacles=[object()])


def test_silent_fields_leave_the_compiled_movement_as_the_python_loop_takes_it(panda: pmp.robots.Body) -> None:
    """Far from any contact the fields add nothing: the compiled movement equals the Python loop's with them."""
    schema = pmp.BodySchema(panda)
    effector = panda.effectors[0]
    target = {effector: schema.forward(panda.neutral())[effector] + np.array([0.05, 0.05, -0.05])}
    fields = [pmp.fields.SelfCollision(), _table()]
    fast = schema.reach(target, fields=fields)
    loop = schema.reach(target, fields=fields, engine="reference")
    plain = schema.reach(target)
    np.testing.assert_array_equal(fast.q, plain.q)  # the silent path returned the compiled movement
    np.testing.assert_allclose(fast.q, loop.q, rtol=0, atol=1e-8)
    assert fast.collision_free and loop.collision_free and fast.min_distance == pytest.approx(loop.min_distance)


def _every_sample(body: pmp.robots.Body, qs: np.ndarray, table: pmp.fields.Obstacle) -> float:
    """The smallest signed distance over every sample with coal on every pair and object (the start's contacts out)."""
    from pmp_schema.robots.collision_check import _guarded_objects, obstacle_shape

    collider = body.collider
    touching = set(collider.colliding(qs[0]).tolist())
    shape, placement = obstacle_shape(table)
    objects = _guarded_objects(collider, table)
    collider.place(qs[0])
    objects = [g for g in objects.tolist() if collider.object_distance(g, shape, placement) >= 0]
    best = np.inf
    for q in qs:
        collider.place(q)
        best = min([best, *(collider.pair_distance(k) for k in range(len(collider.pairs)) if k not in touching),
                    *(collider.object_distance(g, shape, placement) for g in objects)])
    return best


@pytest.mark.parametrize("robot", ["panda", "z1"])
def test_the_sphere_shortcut_gives_the_verdict_of_coal_on_every_sample(robot: str) -> None:
    """Movements through random postures, some in collision: the verdict of coal, its distance below the margin."""
    body = pmp.robots.example_robot(robot)
    rng = np.random.default_rng(5)
    table = pmp.fields.Obstacle.box((0.45, 0.0, 0.05), (0.15, 0.3, 0.05), links="all", effectors=())
    checked = colliding = 0
    for _ in range(8):
        start = body.random_configuration(rng)
        qs = np.linspace(start, body.random_configuration(rng), 6)
        exact = _every_sample(body, qs, table)
        fast = body.volume.check(qs, (table,), True, 0.02)
        assert (fast >= 0) == (exact >= 0)
        if exact < 0.02:
            assert fast == pytest.approx(exact, abs=1e-6)  # (coal's penetration depths are iterative)
            checked += 1
        else:
            assert 0.02 <= fast <= exact + 1e-9
        colliding += exact < 0
    assert checked >= 2 and colliding >= 1


@pytest.mark.parametrize("robot", ["panda", "z1"])
def test_the_fitted_spheres_and_their_pad_hold_every_face(robot: str) -> None:
    """Random points on every surface (not the points the pad was measured on) are covered, to 1 mm."""
    body = pmp.robots.example_robot(robot)
    v = body.volume
    for g, obj in enumerate(body.collision_model.geometryObjects):
        local = random_surface(obj.geometry, np.random.default_rng(100 + g))
        if local is None:
            continue
        points = local @ obj.placement.rotation.T + obj.placement.translation
        mine = v.owner == g
        outside = np.min(np.linalg.norm(points[:, None] - v.centre[mine][None], axis=2) - v.radius[mine], axis=1)
        assert outside.max() <= v.pad[g] + 1e-3
