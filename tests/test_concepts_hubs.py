import numpy as np
import pytest

from pmp_schema.concepts.hubs import Hub, attachment_weights, preferential_attachment
from pmp_schema.concepts.network import ConceptNetwork
from pmp_schema.concepts.percept import Percept, size_from_extents
from pmp_schema.errors import InvalidParameterError


def hub(level="provincial", capacity=4, seed=0):
    return Hub("hub" if level == "provincial" else "connector", level, rng=np.random.default_rng(seed),
               capacity=capacity)


def test_dual_dyad_binds_both_winners_to_one_fresh_neuron():
    h = hub()
    k = h.bind([("color", 2), ("word", 5)])
    assert h.members[k] == (("color", 2), ("word", 5))
    assert h.matrix("color", 3)[k, 2] == 1 and h.matrix("word", 6)[k, 5] == 1
    # never a direct map-to-map link: the hub is the only place the two maps meet
    assert h.bind([("word", 5), ("color", 2)]) == k  # same pair, same neuron
    k2 = h.bind([("color", 1), ("word", 4)])
    assert k2 != k


def test_hub_neurons_come_from_the_zero_weight_pool_and_pool_grows():
    h = hub(capacity=4)
    ks = [h.bind([("color", i), ("word", i)]) for i in range(9)]
    assert len(set(ks)) == 9 and h.capacity == 16
    seeds = {tuple(Hub("hub", "provincial", rng=np.random.default_rng(s), capacity=36).bind([("c", 0)])
                   for _ in range(1)) for s in range(10)}
    assert len(seeds) > 1  # which fresh neuron is taken depends on the draw


def test_bottom_up_is_the_mean_of_inputs():
    h = hub()
    k = h.bind([("color", 0), ("word", 1)])
    bu = h.bottom_up({"color": np.array([1.0, 0.0]), "word": np.array([0.0, 0.5])})
    assert bu[k] == pytest.approx(0.75)
    assert np.count_nonzero(bu) == 1


def test_preferential_attachment_follows_the_fitness_gradient():
    rng = np.random.default_rng(0)
    ph, ch = hub("provincial"), hub("connector")
    assert all(preferential_attachment("map", [ph, ch], rng) is ph for _ in range(20))
    assert all(preferential_attachment("provincial", [ph, ch], rng) is ch for _ in range(20))
    with pytest.raises(InvalidParameterError):
        preferential_attachment("connector", [ph, ch], rng)


def test_rich_get_richer_between_equally_fit_hubs():
    rng = np.random.default_rng(1)
    a, b = hub(capacity=64, seed=1), hub(capacity=64, seed=2)
    for i in range(30):
        a.bind([("c", i), ("w", i)])
    picks = [preferential_attachment("map", [a, b], rng) is a for _ in range(300)]
    assert np.mean(picks) > 0.9


def test_fitness_changes_with_learning_so_the_chosen_hub_differs():
    a, b = hub(capacity=16, seed=1), hub(capacity=16, seed=2)
    b.bind([("c", 100), ("w", 100)])
    chosen, fitness = [], []
    for i in range(17):
        w = attachment_weights("map", [a, b])
        assert np.allclose(w, [a.fitness("map") * (1 + a.connections), b.fitness("map") * (1 + b.connections)])
        chosen.append("ab"[int(np.argmax(w))])
        fitness.append(a.fitness("map"))
        if i < 16:
            a.bind([("c", i), ("w", i)])
    # b first (a is empty), then a (rich gets richer), then b again once a's pool is full
    assert chosen[0] == "b" and "a" in chosen[1:10] and chosen[-1] == "b"
    assert fitness == sorted(fitness, reverse=True) and fitness[-1] == pytest.approx(1 / 17)
    a.bind([("c", 99), ("w", 99)])  # the full pool doubles: fitness recovers
    assert a.capacity == 32 and a.fitness("map") == pytest.approx(16 / 33)
    picks = [preferential_attachment("map", [a, b], np.random.default_rng(s)) is a for s in range(200)]
    assert np.mean(picks) > 0.8  # 16/33 * 35 against 16/17 * 3


def test_sparse_cost_grows_with_connections_not_neurons_squared():
    cn = ConceptNetwork(seed=0)
    nnz, neurons = [], []
    for n in (20, 40, 80):
        while cn.neurons["connector"] < 2 * n:
            i = cn.neurons["connector"] // 2
            rgb = ((i * 37) % 101 / 100, (i * 53) % 101 / 100, (i * 71) % 101 / 100)
            p = Percept(color=rgb, shape=f"shape{i}", size=size_from_extents((0.03 + 0.01 * i, 0.05, 0.05)))
            cn.learn_object(p)
        total = sum(cn.provincial.matrix(m, cn.maps[m].size).nnz for m in cn.maps)
        total += cn.connector.matrix("hub", cn.provincial.capacity).nnz
        nnz.append(total)
        neurons.append(sum(cn.neurons.values()))
    # doubling the objects doubles the stored connections (linear), far from the 4x of a dense N^2 matrix
    for a, b in zip(nnz, nnz[1:], strict=False):
        assert 1.7 < b / a < 2.3
    dense = [n * n for n in neurons]
    assert dense[-1] / dense[0] > 8 and nnz[-1] / nnz[0] < 5
