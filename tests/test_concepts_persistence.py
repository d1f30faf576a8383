import os
import stat
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pmp_schema.concepts import ConceptNetwork, Percept, size_from_extents
from pmp_schema.errors import CorruptStateError, MissingPathError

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


# ---------------------------------------------------------------- damaged, edited and hostile files

def _edit(path, change):
    """Rewrite a saved state with ``change(meta, arrays)`` applied and a valid checksum recomputed."""
    import json

    from pmp_schema.concepts import persistence

    with np.load(path, allow_pickle=False) as z:
        data = {k: z[k] for k in z.files}
    meta = json.loads(str(data.pop("meta")))
    data.pop("checksum")
    change(meta, data)
    text = json.dumps(meta, sort_keys=True)
    np.savez(path, **data, meta=np.array(text), checksum=np.array(persistence._checksum(text, data)))


def _set_edge(meta, data):
    meta["maps"]["color"]["edges"] = [[0, 999]]


def _nan_sigma(meta, data):
    meta["maps"]["shape"]["sigma"] = float("nan")


def _nan_weight(meta, data):
    data["weights_color"][0, 0] = np.nan


def _bad_member(meta, data):
    meta["provincial"]["members"][0][1][0][1] = 10_000


def _huge_capacity(meta, data):
    meta["connector"]["capacity"] = 10**12


def _labels(meta, data):
    meta["maps"]["color"]["labels"] = meta["maps"]["color"]["labels"][:-1]


def _free_bound(meta, data):
    k = meta["provincial"]["members"][0][0]
    meta["provincial"]["free"].append(k)


def _sigma_text(meta, data):
    meta["maps"]["magnitude"]["sigma"] = "wide"


@pytest.mark.parametrize("change", [_set_edge, _nan_sigma, _nan_weight, _bad_member, _huge_capacity, _labels,
                                    _free_bound, _sigma_text])
def test_edited_content_with_a_valid_checksum_is_refused(tmp_path, change):
    path = tmp_path / "c.npz"
    taught().save(path)
    _edit(path, lambda m, d: None)
    assert ConceptNetwork.load(path).neurons == taught().neurons  # the editing itself keeps a good file good
    _edit(path, change)
    with pytest.raises(CorruptStateError, match="inconsistent"):
        ConceptNetwork.load(path)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.data())
def test_any_damage_is_a_corrupt_state_error_or_changes_nothing(tmp_path, data):
    path = tmp_path / "c.npz"
    if not path.exists():
        taught().save(path)
    good = path.read_bytes()
    raw = bytearray(good)
    how = data.draw(st.sampled_from(["flip", "truncate", "splice"]))
    if how == "flip":
        for i in data.draw(st.lists(st.integers(0, len(raw) - 1), min_size=1, max_size=8)):
            raw[i] ^= data.draw(st.integers(1, 255))
    elif how == "truncate":
        raw = raw[: data.draw(st.integers(0, len(raw) - 1))]
    else:
        i = data.draw(st.integers(0, len(raw) - 1))
        raw[i:i] = data.draw(st.binary(min_size=1, max_size=64))
    damaged = tmp_path / "damaged.npz"
    damaged.write_bytes(bytes(raw))
    try:
        loaded = ConceptNetwork.load(damaged)
    except CorruptStateError:
        return
    reference = ConceptNetwork.load(path)  # a flip in zip metadata (a timestamp) may leave the content whole
    for m in reference.maps:
        assert np.array_equal(reference.maps[m].weights, loaded.maps[m].weights)


def test_an_oversized_archive_is_refused_before_it_is_read(tmp_path, monkeypatch):
    from pmp_schema.concepts import persistence

    path = tmp_path / "c.npz"
    taught().save(path)
    monkeypatch.setattr(persistence, "MAX_BYTES", 1000)
    with pytest.raises(CorruptStateError, match="over the limit"):
        ConceptNetwork.load(path)


def test_save_keeps_the_mode_of_the_file_and_new_files_follow_the_umask(tmp_path):
    path = tmp_path / "c.npz"
    old = os.umask(0o022)
    try:
        taught().save(path)
    finally:
        os.umask(old)
    assert stat.S_IMODE(path.stat().st_mode) == 0o644
    path.chmod(0o640)
    taught().save(path)
    assert stat.S_IMODE(path.stat().st_mode) == 0o640


def test_a_save_removes_the_temporaries_of_killed_saves_only(tmp_path):
    path = tmp_path / "c.npz"
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    stale = tmp_path / f".c.npz.{dead.pid}.0a1b2c3d.tmp"
    alive = tmp_path / f".c.npz.{os.getppid()}.0a1b2c3d.tmp"  # a save still under way in a live process
    stale.write_bytes(b"half a file")
    alive.write_bytes(b"half a file")
    taught().save(path)
    assert not stale.exists() and alive.exists()
    assert ConceptNetwork.load(path).neurons == taught().neurons


def test_missing_directory_and_file_give_a_clear_error(tmp_path):
    with pytest.raises(MissingPathError, match="no directory") as info:
        taught().save(tmp_path / "nowhere" / "c.npz")
    assert isinstance(info.value, FileNotFoundError)
    with pytest.raises(MissingPathError, match="no saved concept network"):
        ConceptNetwork.load(tmp_path / "c.npz")
    assert list(tmp_path.iterdir()) == []
