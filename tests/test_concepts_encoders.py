import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pmp_schema.concepts.encoders import (
    SHAPE_BITS,
    WORD_DIM,
    encode_color,
    encode_phrase,
    encode_shape,
    encode_size,
    encode_word,
)
from pmp_schema.concepts.percept import Percept, size_from_extents
from pmp_schema.errors import InvalidParameterError

words = st.text(alphabet="abcdefghijklmnopqrstuvwxyz", min_size=1, max_size=14)


@given(st.text(min_size=1, max_size=20).filter(str.strip))
def test_shape_id_is_120_bits_and_stable(name):
    a, b = encode_shape(name), encode_shape(name)
    assert a.shape == (SHAPE_BITS,)
    assert set(np.unique(a)) <= {0.0, 1.0}
    assert np.array_equal(a, b)


@given(words, words)
def test_distinct_shape_names_have_distinct_ids(a, b):
    if a.lower() != b.lower():
        assert np.abs(encode_shape(a) - encode_shape(b)).sum() > 20  # far apart in Hamming distance


@given(words, words)
def test_words_with_different_letters_are_far_apart(a, b):
    if sorted(a) != sorted(b):
        assert np.linalg.norm(encode_word(a) - encode_word(b)) > 0.05
    assert encode_word(a).shape == (WORD_DIM,)


def test_word_code_keeps_letter_order():
    assert not np.allclose(encode_word("dog"), encode_word("god"))
    assert np.allclose(encode_word("Red"), encode_word("red"))


def test_phrase_superposes_up_to_three_words():
    p = encode_phrase("small red cube")
    assert p.words == ("small", "red", "cube")
    assert np.allclose(p.superposed, encode_word("small") + encode_word("red") + encode_word("cube"))
    assert encode_phrase(["Red", "cube"]).words == ("red", "cube")


@pytest.mark.parametrize("bad", ["", "   ", "a b c d", "red cub3", "naïve", "red-cube"])
def test_bad_phrases_raise_naming_the_value(bad):
    with pytest.raises(InvalidParameterError) as e:
        encode_phrase(bad)
    assert repr(bad) in str(e.value) or repr(bad.split()[-1]) in str(e.value)


@pytest.mark.parametrize("bad", [(np.nan, 0, 0), (1.2, 0, 0), (0, 0), (-0.1, 0, 0)])
def test_bad_colours_raise(bad):
    with pytest.raises(InvalidParameterError):
        encode_color(bad)


@settings(max_examples=50)
@given(st.floats(0.01, 1.0), st.floats(0.01, 1.0), st.floats(0.01, 1.0))
def test_size_code_is_orderly(a, b, c):
    s = size_from_extents((a, b, c))
    v = encode_size(s)
    assert np.all(np.isfinite(v)) and v.shape == (3,)
    assert s[1] >= 1.0
    bigger = encode_size((2 * s[0], s[1], s[2]))
    assert bigger[0] == pytest.approx(v[0] + 1.0)  # log2 magnitude: doubling adds one


def test_stick_and_cube_differ_in_magnitude_and_proportion():
    cube = encode_size(size_from_extents((0.05, 0.05, 0.05)))
    stick = encode_size(size_from_extents((0.30, 0.02, 0.02)))
    assert stick[0] - cube[0] > 2 and stick[1] - cube[1] > 3


def test_percept_rejects_nan_colour():
    with pytest.raises(InvalidParameterError, match="nan"):
        Percept(color=(float("nan"), 0, 0))
