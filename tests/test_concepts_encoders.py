import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pmp_schema.concepts.encoders import (
    SHAPE_BITS,
    WORD_DIM,
    encode_color,
    encode_magnitude,
    encode_phrase,
    encode_proportion,
    encode_shape,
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
@given(st.floats(0.01, 1.0), st.floats(0.01, 1.0), st.floats(0.01, 1.0), st.floats(0, np.pi / 2))
def test_size_codes_are_orderly_and_ignore_orientation(a, b, c, turn):
    s = size_from_extents((a, b, c))
    m, p = encode_magnitude(s), encode_proportion(s)
    assert m.shape == p.shape == (1,) and np.all(np.isfinite(m)) and p[0] >= 0.0  # S2 >= 1
    assert encode_magnitude((2 * s[0], s[1], s[2]))[0] == pytest.approx(m[0] + 1.0)  # doubling adds one
    assert encode_proportion((2 * s[0], s[1], s[2]))[0] == p[0]  # S2 does not see the magnitude
    turned = size_from_extents((a, b, c), orientation=turn)
    assert encode_magnitude(turned) == m and encode_proportion(turned) == p


def test_stick_and_cube_differ_in_magnitude_and_proportion():
    cube = size_from_extents((0.05, 0.05, 0.05))
    stick = size_from_extents((0.30, 0.02, 0.02))
    assert encode_magnitude(stick)[0] - encode_magnitude(cube)[0] > 2
    assert encode_proportion(stick)[0] - encode_proportion(cube)[0] > 3


@pytest.mark.parametrize("bad", [(0.0, 1, 0), (0.05, 0, 0), (np.inf, 1, 0), (0.05, 1)])
def test_bad_sizes_raise(bad):
    for encode in (encode_magnitude, encode_proportion):
        with pytest.raises(InvalidParameterError, match="size"):
            encode(bad)


def test_percept_rejects_nan_colour():
    with pytest.raises(InvalidParameterError, match="nan"):
        Percept(color=(float("nan"), 0, 0))
