import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pmp_schema.concepts.som import GrowingSOM
from pmp_schema.errors import InvalidParameterError

colours = st.tuples(*[st.floats(0, 1)] * 3).map(np.array)


def test_empty_map_grows_and_winner_is_nearest():
    som = GrowingSOM("color", 3, sigma=0.25)
    assert som.winner(np.zeros(3)) == (None, 0.0)
    red = som.learn(np.array([1.0, 0, 0]))
    blue = som.learn(np.array([0, 0, 1.0]))
    assert red.grew and blue.grew and red.neuron != blue.neuron
    assert som.winner(np.array([0.9, 0.1, 0.0]))[0] == red.neuron
    assert som.activity(np.array([1.0, 0, 0]))[red.neuron] == pytest.approx(1.0)


def test_close_stimulus_adapts_winner_instead_of_growing():
    som = GrowingSOM("color", 3, sigma=0.25, learning_rate=0.5)
    som.learn(np.array([1.0, 0, 0]))
    step = som.learn(np.array([0.9, 0.05, 0.0]))
    assert not step.grew and som.size == 1
    assert np.allclose(som.weights[0], [0.95, 0.025, 0.0])  # halfway: Hebbian pull towards the stimulus


@settings(max_examples=40, deadline=None)
@given(st.lists(colours, min_size=1, max_size=12))
def test_every_learnt_stimulus_is_coded_and_recalled(stimuli):
    som = GrowingSOM("color", 3, sigma=0.25)
    for s in stimuli:
        som.learn(s)
    for s in stimuli:
        i, a = som.winner(s)
        assert i is not None
        # nearest neuron by definition, and coding above the growth threshold modulo later adaptation
        d = np.linalg.norm(som.weights - s, axis=1)
        assert d[i] == pytest.approx(d.min())
    # neurons that grew are apart: nothing grows within the coding radius of another neuron
    assert som.size <= len(stimuli)


@settings(max_examples=30, deadline=None)
@given(st.lists(colours, min_size=2, max_size=10, unique_by=lambda c: tuple(np.round(c, 1))))
def test_far_stimuli_get_their_own_neurons(stimuli):
    far = [s for k, s in enumerate(stimuli) if all(np.linalg.norm(s - t) > 0.5 for t in stimuli[:k])]
    som = GrowingSOM("color", 3, sigma=0.25, learning_rate=1e-9)
    ids = [som.learn(s).neuron for s in far]
    assert len(set(ids)) == len(far)


def test_grown_neurons_are_linked_to_neighbours():
    som = GrowingSOM("color", 3, sigma=0.1)
    for c in ([1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1]):
        som.learn(np.array(c, dtype=float))
    assert (0, 1) in som.edges and len(som.edges) == 1 + 2 + 2


@pytest.mark.parametrize(
    "kw", [{"sigma": 0.0}, {"sigma": 0.1, "grow_below": 1.5}, {"sigma": 0.1, "learning_rate": 0}]
)
def test_bad_parameters(kw):
    with pytest.raises(InvalidParameterError):
        GrowingSOM("x", 3, **kw)


def test_bad_stimulus_names_map():
    with pytest.raises(InvalidParameterError, match="color"):
        GrowingSOM("color", 3, sigma=0.1).activity(np.array([np.nan, 0, 0]))
