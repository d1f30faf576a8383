"""Jacobian links against central finite differences of Pinocchio's forward kinematics."""

import numpy as np
import pytest
from conftest import assert_links_match_finite_differences

import pmp_schema as pmp
from pmp_schema.network import assemble


@pytest.mark.parametrize("robot", ["icub", "panda", "ur5", "talos"])
def test_every_jacobian_link_matches_finite_differences(robot: str) -> None:
    body = pmp.robots.example_robot(robot)
    net = assemble(body.model, list(body.effectors), groups=body.groups)
    assert_links_match_finite_differences(body, net, np.random.default_rng(3))


def test_network_text_names_units_links_and_branching_nodes(icub_schema) -> None:
    text = str(icub_schema.network)
    for word in ("work unit 'r_hand'", "work unit 'waist'", "Jacobian link 'l_hand' <-> 'waist'",
                 "sum node on 'waist'", "assignment node on 'waist'", "admittance", "stiffness"):
        assert word in text


def test_without_groups_shared_ancestors_become_their_own_unit(icub) -> None:
    net = assemble(icub.model, ["r_hand", "l_hand"])
    shared = [u for u in net.joint_units if u.startswith("shared")]
    assert len(shared) == 1
    assert [icub.joint_names[i] for i in net.joint_units[shared[0]].indices] == list(icub.groups["waist"])
    assert len(net.sum_nodes) == 1 and net.sum_nodes[0].unit.name == shared[0]


def test_single_chain_has_no_branching_nodes(icub) -> None:
    net = assemble(icub.model, ["r_hand"], groups=icub.groups)
    assert not net.sum_nodes and not net.assignment_nodes
    assert set(net.joint_units) == {"waist", "right_arm"}
