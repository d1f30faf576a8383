"""The sensory layer's output: colour, shape, S1, S2 and word vectors that feed the property-specific SOMs.

Each encoder turns one property of a :class:`~pmp_schema.concepts.percept.Percept` (or the teacher's words)
into the fixed-length vector that the matching growing SOM compares with its neurons' sensory weights.
"""

from __future__ import annotations

import hashlib
import re
from dataclasses import dataclass

import numpy as np

from pmp_schema.errors import InvalidParameterError

SHAPE_BITS = 120
"""Length of a shape identifier (bits): the paper passes shape to the concept system as a 120-bit vector."""

WORD_POSITIONS = 16
"""Letter positions of a word that the positional part of its code keeps."""

MAX_WORDS = 3
"""Longest phrase the teacher may use: size, colour, shape ("small red cube")."""

# Relative usage of the letters a..z in English text (%), the classic Lewand table.
_ENGLISH_LETTER_FREQUENCY = np.array(
    [
        8.167, 1.492, 2.782, 4.253, 12.702, 2.228, 2.015, 6.094, 6.966, 0.153, 0.772, 4.025, 2.406,
        6.749, 7.507, 1.929, 0.095, 5.987, 6.327, 9.056, 2.758, 0.978, 2.360, 0.150, 1.974, 0.074,
    ]
)
_LETTER_USAGE = _ENGLISH_LETTER_FREQUENCY / _ENGLISH_LETTER_FREQUENCY.max()
_WORD_RE = re.compile(r"^[a-z]+$")

WORD_DIM = WORD_POSITIONS + 26
"""Length of a word vector: positional letter usage, then the word's letter histogram."""

# S1 is coded on a log scale around a 5 cm object, S2 on a log scale; S3 (the orientation) depends on
# the observer, not on the object, and feeds neither map, so turning an object does not change it.
_S1_REFERENCE = 0.05


def encode_color(rgb: tuple[float, float, float] | np.ndarray) -> np.ndarray:
    """Colour vector: the RGB triad of the colour segmentation.

    Args:
        rgb: red, green, blue, each in [0, 1].

    Returns:
        float array of shape (3,).

    Raises:
        InvalidParameterError: if the triad is not three finite values in [0, 1].

    """
    c = np.asarray(rgb, dtype=float)
    if c.shape != (3,) or not np.all(np.isfinite(c)) or np.any(c < 0) or np.any(c > 1):
        raise InvalidParameterError(f"colour must be an RGB triad in [0, 1], got {rgb!r}")
    return c.copy()


def encode_shape(name: str) -> np.ndarray:
    """Shape vector: a 120-bit identifier, the same for the same name and unrelated for different names.

    The bits are the first 120 bits of the SHA-256 digest of the lower-cased name, so identifiers are
    stable across runs and machines; two names collide with probability 2**-120.

    Args:
        name: the shape's name ("cube", "cylinder", ...).

    Returns:
        float array of shape (120,) with entries 0.0 or 1.0.

    Raises:
        InvalidParameterError: if the name is empty or not a string.

    """
    if not isinstance(name, str) or not name.strip():
        raise InvalidParameterError(f"shape must be a non-empty name, got {name!r}")
    digest = hashlib.sha256(name.strip().lower().encode("utf-8")).digest()
    bits = np.unpackbits(np.frombuffer(digest, dtype=np.uint8))[:SHAPE_BITS]
    return bits.astype(float)


def _size(size: tuple[float, float, float] | np.ndarray) -> np.ndarray:
    s = np.asarray(size, dtype=float)
    if s.shape != (3,) or not np.all(np.isfinite(s)) or s[0] <= 0 or s[1] <= 0:
        raise InvalidParameterError(f"size must be (S1 > 0, S2 > 0, S3) finite, got {size!r}")
    return s


def encode_magnitude(size: tuple[float, float, float] | np.ndarray) -> np.ndarray:
    """Input of the S1 (magnitude) map: log2(S1 / 5 cm): a 6 cm object is 0.26 from a 5 cm one, a 30 cm one 2.6.

    Args:
        size: (S1 > 0 in m, S2 > 0, S3 in rad), as built by
            :func:`~pmp_schema.concepts.percept.size_from_extents`.

    Returns:
        float array of shape (1,).

    Raises:
        InvalidParameterError: if the triple is not finite or S1 or S2 is not positive.

    """
    return np.array([np.log2(_size(size)[0] / _S1_REFERENCE)])


def encode_proportion(size: tuple[float, float, float] | np.ndarray) -> np.ndarray:
    """Input of the S2 (proportion) map: log2(S2), 0 for a cube, about 3.9 for a 30 cm x 2 cm stick.

    Args:
        size: (S1 > 0 in m, S2 > 0, S3 in rad), as for :func:`encode_magnitude`.

    Returns:
        float array of shape (1,).

    Raises:
        InvalidParameterError: if the triple is not finite or S1 or S2 is not positive.

    """
    return np.array([np.log2(_size(size)[1])])


def encode_word(word: str) -> np.ndarray:
    """Word vector from English letter-usage frequencies.

    The first :data:`WORD_POSITIONS` entries hold, letter by letter, the usage frequency in English of
    the letter at that position (relative to 'e', the most used), so that order matters; the last 26 hold
    the word's own letter histogram (counts over length), so that words with the same letters in similar
    places but different letters overall stay apart.

    Args:
        word: one lower- or upper-case word of letters a-z only.

    Returns:
        float array of shape (:data:`WORD_DIM`,).

    Raises:
        InvalidParameterError: if the word is empty or has anything but letters.

    """
    if not isinstance(word, str):
        raise InvalidParameterError(f"a word must be a string, got {word!r}")
    w = word.strip().lower()
    if not _WORD_RE.match(w):
        raise InvalidParameterError(f"a word must be letters a-z only, got {word!r}")
    idx = np.frombuffer(w.encode("ascii"), dtype=np.uint8) - ord("a")
    v = np.zeros(WORD_DIM)
    n = min(len(idx), WORD_POSITIONS)
    v[:n] = _LETTER_USAGE[idx[:n]]
    np.add.at(v, WORD_POSITIONS + idx, 1.0 / len(idx))
    return v


@dataclass(frozen=True)
class Phrase:
    """The teacher's words, split and encoded.

    Attributes:
        words: the words in the order they were said, lower case.
        vectors: one word vector per word, shape (len(words), WORD_DIM).

    """

    words: tuple[str, ...]
    vectors: np.ndarray

    @property
    def superposed(self) -> np.ndarray:
        """The superposition of the word vectors: what the keyboard channel carries in one window."""
        return self.vectors.sum(axis=0)


def encode_phrase(phrase: str | list[str] | tuple[str, ...]) -> Phrase:
    """Split and encode a phrase of one to three words ("small red cube").

    Args:
        phrase: the words as one string separated by spaces, or as a sequence of words.

    Returns:
        the :class:`Phrase`.

    Raises:
        InvalidParameterError: if the phrase is empty, has more than three words, or a word is not
            letters only.

    """
    if isinstance(phrase, str):
        words = tuple(phrase.split())
    elif isinstance(phrase, (list, tuple)):
        words = tuple(phrase)
    else:
        raise InvalidParameterError(f"words must be a phrase or a sequence of words, got {phrase!r}")
    if not words:
        raise InvalidParameterError(f"a phrase needs at least one word, got {phrase!r}")
    if len(words) > MAX_WORDS:
        raise InvalidParameterError(f"a phrase has at most {MAX_WORDS} words, got {len(words)}: {phrase!r}")
    vectors = np.stack([encode_word(w) for w in words])
    return Phrase(words=tuple(w.strip().lower() for w in words), vectors=vectors)
