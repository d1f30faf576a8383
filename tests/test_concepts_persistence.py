import numpy as np
import pytest

from pmp_schema.concepts import ConceptNetwork, Percept, size_from_extents
from pmp_schema.errors import CorruptStateError

P = Percept
OBJECTS = {
    "yellow cylinder": P(color=(1, 1, 0), shape="cylinder", size=size_from_extents((0.06, 0.06, 0.12))),
    "red pyramid": P(color=(1, 0, 0), shape="pyramid", size=size_from_extents((0.08, 0.08, 0.07))),
    "green cube": P(color=(0, 1, 0), shape="cube", size=size_from_extents((0.05, 0.05, 0.05))),
}
PROBES = [P(color=(1, 0, 0)), P(color=(0, 0, 1), shape="cube", size=size_from_extents((0.05,) * 3)),
          P(color=(0.4, 0.1, 0.9), shape="torus", size=size_from_extents((0.3, 0.3, 0.05)))]


def taught():
    cn = ConceptNetwork(seed=7)
    for w, p in OBJECTS.items():
        cn.teach(p, w)
    return cn


def responses(cn):
    out = []
    for p in PROBES:
        s = cn.perceive(p, learn=True)  # learning included: the copies must also grow alike
        out.append((s.winners, s.saliency, cn.recall_words(s), cn.object_activity(p)))
    s = cn.imagine("red cube")
    out.append((s.winners, s.saliency, cn.recall_words(s)))
    cn.teach(PROBES[2], "violet torus")  # later teaching draws the same fresh hub neurons
    out.append((cn.object_neuron(PROBES[2]), cn.neurons))
    return out


def test_save_then_load_gives_identical_responses(tmp_path):
    cn = taught()
    path = tmp_path / "concepts.npz"
    cn.save(path)
    loaded = ConceptNetwork.load(path)
    for m in cn.maps:
        assert np.array_equal(cn.maps[m].weights, loaded.maps[m].weights)
    assert responses(cn) == responses(loaded)


def test_truncated_file_raises_and_previous_file_is_intact(tmp_path):
    cn = taught()
    path = tmp_path / "concepts.npz"
    cn.save(path)
    good = path.read_bytes()
    broken = tmp_path / "broken.npz"
    broken.write_bytes(good[: len(good) // 2])
    with pytest.raises(CorruptStateError):
        ConceptNetwork.load(broken)
    assert path.read_bytes() == good
    assert ConceptNetwork.load(path).neurons == cn.neurons


@pytest.mark.parametrize("damage", ["garbage", "flip", "empty"])
def test_corrupt_files_raise(tmp_path, damage):
    path = tmp_path / "c.npz"
    taught().save(path)
    raw = bytearray(path.read_bytes())
    if damage == "garbage":
        raw = bytearray(b"not a saved network at all" * 10)
    elif damage == "flip":
        i = raw.find(b"weights_color") + 200  # inside the colour weights' data
        raw[i] ^= 0xFF
    else:
        raw = bytearray()
    path.write_bytes(bytes(raw))
    with pytest.raises(CorruptStateError):
        ConceptNetwork.load(path)


def test_failed_save_leaves_old_file_and_no_temporaries(tmp_path, monkeypatch):
    cn = taught()
    path = tmp_path / "c.npz"
    cn.save(path)
    good = path.read_bytes()

    def boom(*a, **k):
        raise OSError("disk full")

    monkeypatch.setattr(np, "savez", boom)
    with pytest.raises(OSError):
        cn.save(path)
    assert path.read_bytes() == good
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.npz"]
