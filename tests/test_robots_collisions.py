"""Collision geometry of bodies: exact distances (against coal directly and trimesh), contacts, pairs, cache."""

from __future__ import annotations

import json

import coal
import numpy as np
import pinocchio as pin
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st

import pmp_schema as pmp
from pmp_schema.robots import collision_pairs
from pmp_schema.robots.collisions import Collider


@pytest.fixture(scope="module")
def panda() -> pmp.robots.Body:
    return pmp.robots.example_robot("panda")


def _coal_distance(body: pmp.robots.Body, q: np.ndarray, i: int, j: int) -> float:
    """Signed distance of geometry objects i and j at q, asked of coal directly (no Pinocchio geometry data)."""
    geom = body.collision_model
    data = body.model.createData()
    pin.forwardKinematics(body.model, data, q)
    placed = []
    for k in (i, j):
        obj = geom.geometryObjects[k]
        m = data.oMi[obj.parentJoint] * obj.placement
        placed.append((obj.geometry, coal.Transform3s(m.rotation, m.translation)))
    (g1, t1), (g2, t2) = placed
    req, res = coal.CollisionRequest(), coal.CollisionResult()
    req.enable_contact = True
    if coal.collide(g1, t1, g2, t2, req, res):
        return min(c.penetration_depth for c in res.getContacts())
    dres = coal.DistanceResult()
    return coal.distance(g1, t1, g2, t2, coal.DistanceRequest(), dres)


def _trimesh(body: pmp.robots.Body, q: np.ndarray, k: int) -> trimesh.Trimesh:
    """Geometry object k at q as a trimesh (its vertices and triangles, placed)."""
    obj = body.collision_model.geometryObjects[k]
    data = body.model.createData()
    pin.forwardKinematics(body.model, data, q)
    m = (data.oMi[obj.parentJoint] * obj.placement).homogeneous
    shape = obj.geometry
    faces = np.array([[t[0], t[1], t[2]] for t in (shape.tri_indices(n) for n in range(shape.num_tris))])
    return trimesh.Trimesh(vertices=np.asarray(shape.vertices()), faces=faces, process=False).apply_transform(m)


def test_distances_agree_with_coal_itself(panda: pmp.robots.Body) -> None:
    rng = np.random.default_rng(3)
    collider = panda.collider
    for _ in range(5):
        q = panda.random_configuration(rng)
        ours = panda.distances(q)
        assert len(ours) == len(collider.pairs)
        theirs: dict[tuple[str, str], list[float]] = {}
        for k, (i, j) in enumerate(collider.pairs.tolist()):
            theirs.setdefault(collider.links(k), []).append(_coal_distance(panda, q, i, j))
        for links, values in theirs.items():  # a link may carry several geometry objects
            mine = sorted(c.distance for c in ours if c.links == links)
            np.testing.assert_allclose(mine, sorted(values), atol=1e-9)


def test_mesh_distance_agrees_with_trimesh() -> None:
    """Separated mesh pairs: coal's distance against trimesh's closest points from dense surface samples."""
    body = pmp.robots.example_robot("ur5")
    collider = body.collider
    meshes = [k for k, (i, j) in enumerate(collider.pairs.tolist())
              if all(isinstance(body.collision_model.geometryObjects[n].geometry, coal.BVHModelOBBRSS)
                     for n in (i, j))]
    assert meshes
    rng = np.random.default_rng(5)
    checked = 0
    for _ in range(2):
        q = body.random_configuration(rng)
        for k in meshes[-3:]:
            i, j = collider.pairs[k].tolist()
            ours = next(c for c in body.distances(q) if c.links == collider.links(k))  # one object per link
            if ours.distance < 0.005:
                continue
            a, b = _trimesh(body, q, i), _trimesh(body, q, j)
            _, gap, _ = trimesh.proximity.closest_point(b, a.sample(1500, seed=1))
            # the samples' nearest point over-estimates the gap by at most about their spacing (< 1 cm)
            assert ours.distance <= gap.min() + 1e-6
            assert ours.distance >= gap.min() - 0.01
            assert np.linalg.norm(ours.points[1] - ours.points[0]) == pytest.approx(ours.distance, abs=1e-9)
            # the witness points lie on the two surfaces
            assert trimesh.proximity.closest_point(a, ours.points[:1])[1][0] < 1e-5
            assert trimesh.proximity.closest_point(b, ours.points[1:])[1][0] < 1e-5
            checked += 1
    assert checked >= 4


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_min_distance_is_the_minimum_over_every_pair(seed: int) -> None:
    body = pmp.robots.example_robot("xarm")
    q = body.random_configuration(np.random.default_rng(seed))
    every = [c.distance for c in body.collider.clearances(q)]
    assert body.collider.min_distance(q) == pytest.approx(min(every), abs=1e-12)


def test_home_of_the_icub_collides_with_its_chest(icub: pmp.robots.Body) -> None:
    """The iCub's home (elbows bent, arms in) puts a forearm in the chest: named, with coal's depth."""
    contacts = icub.self_collisions(icub.neutral())
    assert contacts and contacts[0].links == ("chest", "r_forearm")
    collider = icub.collider
    k = next(k for k in range(len(collider.pairs)) if collider.links(k) == ("chest", "r_forearm"))
    i, j = collider.pairs[k].tolist()
    assert contacts[0].depth == pytest.approx(-_coal_distance(icub, icub.neutral(), i, j), abs=1e-9)
    assert contacts[0].depth > 0.01


def test_srdf_pairs_are_read_and_sampling_adds_the_rest(panda: pmp.robots.Body, icub: pmp.robots.Body) -> None:
    pairs = panda.collision_pairs
    assert pairs.srdf.endswith("panda.srdf") and pairs.counts()["srdf"] > 10
    assert pairs.disabled[("panda_link0", "panda_link1")] == "adjacent"
    assert pairs.disabled[("panda_link0", "panda_link3")] == "srdf"
    # icub.srdf is a quadruped's: it names none of the iCub's links; adjacency and sampling find the
    # pairs that touch in (almost) every configuration, and none of them is checked
    assert icub.collision_pairs.counts()["srdf"] == 0
    checked = {icub.collider.links(k) for k in range(len(icub.collider.pairs))}
    collider = Collider(icub.model, icub.collision_model, collision_pairs.candidate_pairs(icub.collision_model))
    rng = np.random.default_rng(11)
    touching = [{collider.links(k) for k in collider.colliding(icub.random_configuration(rng))} for _ in range(20)]
    always = {p for p in set().union(*touching) if sum(p in t for t in touching) >= 19}
    assert always and not always & checked
    assert all(icub.collision_pairs.disabled[p] in ("adjacent", "always") for p in always)


def test_pairs_are_cached_by_content_and_a_bad_file_is_recomputed(tmp_path, monkeypatch) -> None:
    monkeypatch.setenv("PMP_SCHEMA_CACHE", str(tmp_path))
    body = pmp.robots.example_robot("z1")
    first = collision_pairs.compute(body, body.collision_model, samples=50, seed=2)
    files = list((tmp_path / "collision_pairs").glob("*.json"))
    assert len(files) == 1
    saved = json.loads(files[0].read_text())
    saved["disabled"] = [[a, b, "never"] for a, b, _ in saved["disabled"]][:1]
    files[0].write_text(json.dumps(saved))  # a changed file is what the cache returns: it is read, not recomputed
    assert collision_pairs.compute(body, body.collision_model, samples=50, seed=2).disabled != first.disabled
    files[0].write_text("{not json")
    again = collision_pairs.compute(body, body.collision_model, samples=50, seed=2)
    assert again.disabled == first.disabled and np.array_equal(again.active, first.active)
    other = collision_pairs.compute(body, body.collision_model, samples=50, seed=3)
    assert other.seed == 3 and len(list((tmp_path / "collision_pairs").glob("*.json"))) == 2


def test_a_held_tool_has_geometry_checked_against_the_arm(panda: pmp.robots.Body) -> None:
    body, tip = pmp.robots.attach(panda, "panda_hand", pmp.robots.tool("stick"))
    assert body.collision_model.ngeoms == panda.collision_model.ngeoms + 1
    names = {n for k in range(len(body.collider.pairs)) for n in body.collider.links(k)}
    assert tip in names
    # the stick's far end pushed back into the upper arm: the wrist folded fully
    rng = np.random.default_rng(0)
    hits = 0
    for _ in range(300):
        q = body.random_configuration(rng)
        hits += any(tip in c.links for c in body.self_collisions(q))
    assert hits > 0


def test_check_reports_the_collision_geometry_and_a_home_in_collision() -> None:
    from pmp_schema.urdf_report import check_urdf

    root = pmp.robots.robots_dir()
    report = check_urdf(root / "icub_description/robots/icub.urdf", package_dirs=[root.parent.parent], samples=4)
    text = "\n".join(report.lines())
    assert "collision geometry: 28 objects" in text
    assert "disabled (adjacent, 33):" in text and "from icub.srdf" in text
    home = report.collisions.index(next(line for line in report.collisions if "home posture in collision" in line))
    contacts = report.collisions[home + 1:]
    assert any(line.startswith("    chest-r_forearm") for line in contacts)  # the URDF's zero posture: arms in
    assert "fitted spheres:" in text and "on 28 of 56 links" in text
    assert "true contacts of the meshes" in text and "shortest shift that separates the meshes" in text


def test_check_of_the_panda_names_the_srdf_pairs_that_touch_at_home() -> None:
    from pmp_schema.urdf_report import check_urdf

    root = pmp.robots.robots_dir()
    report = check_urdf(root / "panda_description/urdf/panda.urdf", package_dirs=[root.parent.parent], samples=4)
    left_out = next(line for line in report.collisions if "left out" in line)
    assert "panda_link5-panda_hand (srdf)" in left_out
    assert report.collisions[-1] == "  home posture: collision free (checked pairs)"


def test_a_draw_checks_the_pairs_that_its_joints_move(icub: pmp.robots.Body) -> None:
    """The resting left arm's contact with the chest at home does not reject draws of the right arm."""
    from pmp_schema.robots import sampling

    joints = icub.group_joints(["waist", "right_arm"])
    idx = icub.joint_indices(joints)
    collider = icub.collider
    moved = set(sampling.moved_pairs(icub.model, collider.geom, collider.pairs, idx).tolist())
    # independently: the pairs whose relative placement changes between two draws of those joints
    rng = np.random.default_rng(3)
    relative = []
    for _ in range(2):
        collider.place(icub.random_configuration(rng, joints=joints))
        placed = collider.gdata.oMg
        relative.append([(placed[i].inverse() * placed[j]).homogeneous for i, j in collider.pairs.tolist()])
    changed = {k for k in range(len(collider.pairs)) if not np.allclose(relative[0][k], relative[1][k], atol=1e-9)}
    assert moved == changed
    assert {collider.links(k) for k in collider.colliding(icub.neutral())} - {collider.links(k) for k in moved}
    draw = sampling.collision_free(icub, collider, np.random.default_rng(0), idx)
    assert draw.draws >= 1 and not set(collider.colliding(draw.q).tolist()) & moved
    rest = np.setdiff1d(np.arange(icub.nq), idx)
    assert np.array_equal(draw.q[rest], icub.neutral()[rest])


@settings(max_examples=10, deadline=None)
@given(overlap=st.floats(0.001, 0.05), r1=st.floats(0.05, 0.2), r2=st.floats(0.05, 0.2))
def test_separation_is_the_penetration_depth_of_spheres_and_boxes(overlap: float, r1: float, r2: float) -> None:
    from pmp_schema.robots.penetration import separation

    a, b = coal.Sphere(r1), coal.Sphere(r2)
    pa, pb = pin.SE3.Identity(), pin.SE3(np.eye(3), np.array([0.0, r1 + r2 - overlap, 0.0]))
    assert overlap - 1e-4 <= separation(a, pa, b, pb) <= 1.03 * overlap + 1e-4
    box, wide = coal.Box(0.1, 0.1, 0.1), coal.Box(2 * r1, 2 * r1, 2 * r1)  # side lengths (m)
    pb = pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.05 + r1 - overlap]))
    assert overlap - 1e-4 <= separation(box, pa, wide, pb) <= 1.03 * overlap + 1e-4
    apart = pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.05 + r1 + 0.01]))
    assert separation(box, pa, wide, apart) == 0.0


def test_the_icub_home_contact_is_shallower_than_coal_s_triangle_depth() -> None:
    """The issue's "forearm 22 mm into the chest" is one pair of triangles: the meshes part after about 5 mm."""
    from pmp_schema.robots.collision_report import home_contacts

    body = pmp.robots.example_robot("icub")
    contacts = {c.links: c for c in home_contacts(body)}
    chest = contacts[("chest", "r_forearm")]
    assert chest.coal_depth > 0.02 and 0.002 < chest.separation < 0.01 and 0.0 < chest.rate < 0.95


@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_sphere_bounds_are_each_pairs_least_sphere_gap(icub: pmp.robots.Body, seed: int) -> None:
    """The compiled bounds (roots skipped where no nearer) equal the least gap over each pair's spheres, less pads.

    So do a movement's, its spheres placed in the same call, and their least.
    """
    from pmp_schema.robots.collision_check import SphereBounds

    bounds = SphereBounds(icub.model, icub.volume, icub.collider)
    rng = np.random.default_rng(seed)
    qs = np.array([icub.random_configuration(rng) for _ in range(3)])
    c = bounds.centres(qs)
    v, a, b = icub.volume, bounds.pairs[:, 0], bounds.pairs[:, 1]
    gap = (np.linalg.norm(c[:, a] - c[:, b], axis=2) - v.radius[a] - v.radius[b] - v.pad[v.owner[a]]
           - v.pad[v.owner[b]])
    pair = np.searchsorted(bounds.pair_starts, np.arange(len(a)), side="right") - 1
    expected = np.full((len(qs), bounds.n_pairs), np.inf)
    for k in range(len(bounds.pair_starts)):
        expected[:, bounds.pair_ids[k]] = gap[:, pair == k].min(axis=1)
    np.testing.assert_allclose(bounds.self_bounds(c), expected, rtol=0, atol=1e-12)
    over, least = bounds.movement(qs)
    np.testing.assert_allclose(over, expected, rtol=0, atol=1e-12)
    assert least == pytest.approx(expected.min(), abs=1e-12)


@settings(max_examples=8, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_signed_distances_are_coals_pair_distances_and_hulls_bound_them(panda: pmp.robots.Body, seed: int) -> None:
    """signed_distance (distance first, penetration only where it is not positive) is Pinocchio's pair query.

    And the convex hulls' distance never exceeds the meshes' where they are apart: what lets the verdict
    skip the exact meshes where the hulls are (their penetration depths are not each other's bound).
    """
    from pmp_schema.robots.collisions import signed_distance

    collider = panda.collider
    rng = np.random.default_rng(seed)
    objects = collider.geom.geometryObjects
    for _ in range(3):
        collider.pose(panda.random_configuration(rng))
        for k, (i, j) in enumerate(collider.pairs.tolist()):
            exact = collider.pair_distance(k)
            mine = signed_distance(objects[i].geometry, collider.gdata.oMg[i], objects[j].geometry,
                                   collider.gdata.oMg[j])
            assert mine == pytest.approx(exact, abs=1e-6)
            assert collider.hull_distance(k) <= max(exact, 0.0) + 1e-6


def test_the_hulls_of_concave_links_bound_their_meshes(icub: pmp.robots.Body) -> None:
    """The iCub's chest and root link are concave: their hulls' distance is still no more than their meshes'.

    (Their triangles taken as a convex shape, GJK's support search stopped short: 59 mm apart where the
    meshes were 2.5 mm into each other, and the verdict called that movement collision-free.)
    """
    collider, rng = icub.collider, np.random.default_rng(5)
    waist = [icub.joint_names.index(j) for j in icub.group_joints(["waist"])]
    pairs = [k for k in range(len(collider.pairs)) if collider.links(k) == ("root_link", "chest")]
    assert pairs
    for _ in range(40):
        q = icub.neutral()
        q[waist] = rng.uniform(icub.lower[waist], icub.upper[waist])
        collider.pose(q)
        for k in pairs:
            assert collider.hull_distance(k) <= max(collider.pair_distance(k), 0.0) + 1e-6


@settings(max_examples=8, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_a_pairs_depth_is_coals_penetration_or_zero_apart(icub: pmp.robots.Body, seed: int) -> None:
    """The collision query alone: minus coal's penetration depth for a pair in collision, 0 for one apart."""
    rng = np.random.default_rng(seed)
    q = icub.random_configuration(rng)
    collider = icub.collider
    collider.pose(q)
    for k, (i, j) in enumerate(collider.pairs.tolist()):
        assert collider.pair_depth(k) == pytest.approx(min(_coal_distance(icub, q, i, j), 0.0), abs=1e-12)
