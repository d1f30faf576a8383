"""The fast paths of the concept dynamics against brute-force references (exact, not approximate)."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from pmp_schema.concepts import ConceptNetwork, Dynamics, Percept, size_from_extents
from pmp_schema.concepts.dynamics import EPS, reachable
from pmp_schema.concepts.som import GrowingSOM

bits = st.lists(st.integers(0, 1), min_size=70, max_size=70).map(lambda v: np.array(v, dtype=float))


def reference_activity(som: GrowingSOM, s: np.ndarray) -> np.ndarray:
    return np.exp(-np.sum((np.asarray(som.weights) - s) ** 2, axis=1) / (2 * som.sigma**2))


@settings(max_examples=40, deadline=None)
@given(st.lists(bits, min_size=1, max_size=12), bits, st.floats(0.5, 4.0))
def test_binary_map_activity_is_the_gaussian_kernel_of_the_hamming_distance(codes, probe, sigma):
    som = GrowingSOM("shape", 70, sigma=sigma)
    for c in codes:
        som.grow(c)
    assert np.array_equal(som.activity(probe), reference_activity(som, probe))


@settings(max_examples=25, deadline=None)
@given(st.lists(bits, min_size=2, max_size=6), bits, st.floats(0.05, 0.95))
def test_a_map_whose_weights_leave_zero_one_still_computes_the_kernel(codes, probe, rate):
    som = GrowingSOM("shape", 70, sigma=3.0, grow_below=0.01, learning_rate=rate)
    for c in codes:
        som.grow(c)
    half = codes[0].copy()
    half[0] = 1.0 - half[0]
    som.learn(half)  # one bit away: the winner moves part of the way, its weights leave {0, 1}
    assert np.allclose(som.activity(probe), reference_activity(som, probe), rtol=1e-12, atol=0)
    assert np.allclose(som.activity(probe * 0.5), reference_activity(som, probe * 0.5), rtol=1e-12, atol=0)


def _world(n: int, seed: int) -> ConceptNetwork:
    rng = np.random.default_rng(seed)
    cn = ConceptNetwork(seed=seed, dynamics=Dynamics(recognise=float(rng.choice([0.3, 0.6, 0.86, 1.0]))))
    for _ in range(n):
        p = Percept(
            color=tuple(rng.choice([0.0, 0.5, 1.0], 3)),
            shape=f"s{rng.integers(n // 2 + 1)}",
            size=size_from_extents((0.03 * 2 ** rng.integers(3), 0.04, 0.05)),
        )
        if rng.random() < 0.5:
            cn.teach(p, ["w" + "abcdefgh"[rng.integers(8)], "q" + "abcdefgh"[rng.integers(8)]])
        else:
            cn.learn_object(p if rng.random() < 0.8 else Percept(shape=p.shape, size=p.size))
    return cn


@settings(max_examples=15, deadline=None)
@given(st.integers(2, 30), st.integers(0, 10_000))
def test_live_connectors_are_those_with_enough_live_inputs(n, seed):
    """Reference: every connector counted input by input from the hubs' member lists."""
    cn = _world(n, seed)
    rng = np.random.default_rng(seed + 1)
    p = Percept(color=tuple(rng.random(3)), shape=f"s{rng.integers(n)}", size=size_from_extents((0.05, 0.04, 0.05)))
    w = cn.wiring()
    s = np.zeros(w.n_maps)
    for m, v in cn._sensory(p, None).items():
        s[slice(*w.offsets[m])] = v
    maps, hubs, conns = reachable(w, s, dynamics=cn.dynamics)
    on = set(hubs.tolist())
    expected = [
        j for j, members in sorted(cn.connector.members.items())
        if sum(k in on for _, k in members) >= cn.dynamics.recognise * len(members) - 1e-9
    ]
    assert conns.tolist() == expected
    assert set(np.flatnonzero(s > EPS).tolist()) <= set(maps.tolist())


def test_connector_activity_is_the_mean_of_its_inputs_for_every_object():
    """Connectors that cannot be recognised sit exactly at their fixed point; the stepped ones within tol."""
    cn = _world(40, 3)
    p = Percept(color=(0.5, 0.5, 0.0), shape="s3", size=size_from_extents((0.06, 0.04, 0.05)))
    state = cn.perceive(p, learn=False)
    w = cn.wiring()
    s = np.zeros(w.n_maps)
    for m, v in cn._sensory(p, None).items():
        s[slice(*w.offsets[m])] = v
    stepped = set(reachable(w, s, dynamics=cn.dynamics)[2].tolist())
    h = state.activity["hub"]
    exact = 0
    for j, members in cn.connector.members.items():
        mean = np.mean([h[k] for _, k in members])
        assert abs(state.connector[j] - mean) < 2e-3
        if j not in stepped:
            assert state.connector[j] == mean
            exact += 1
    assert exact > 0  # the fixed-point path was exercised
