"""Joining a running Ray cluster by its address: a real head in another process gives the local map.

The head is started as a user would (``ray start --head``), in its own session, and stopped by
signalling that session; the test checks that none of its processes outlive it.
"""

import contextlib
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

import pmp_schema as pmp
from pmp_schema import maps
from pmp_schema.errors import ClusterConnectionError, InvalidParameterError
from pmp_schema.maps.ray_backend import check_reachable, host_port

ROOT = str(Path(pmp.__file__).resolve().parent.parent)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _session_processes(sid: int) -> list[int]:
    """Processes of the session ``sid`` still alive (zombies excluded)."""
    alive = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                # the command name may hold spaces and parentheses: the fields after its last ')'
                fields = (d / "stat").read_text().rsplit(")", 1)[1].split()
            except (OSError, IndexError):
                continue
            if int(fields[3]) == sid and fields[0] != "Z":
                alive.append(int(d.name))
    return alive


def _wait_for_port(port: int, head: subprocess.Popen, timeout: float) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if head.poll() is not None:
            raise RuntimeError(f"ray start --head exited with {head.returncode}")
        try:
            socket.create_connection(("127.0.0.1", port), timeout=1).close()
            return
        except OSError:
            time.sleep(0.2)
    raise RuntimeError(f"the Ray head did not listen on port {port} within {timeout} s")


def _stop(head: subprocess.Popen) -> None:
    """SIGTERM to the blocking ``ray start`` (it stops what it started), then SIGKILL to anything left."""
    with contextlib.suppress(ProcessLookupError):
        head.send_signal(signal.SIGTERM)
    with contextlib.suppress(subprocess.TimeoutExpired):
        head.wait(timeout=30)
    with contextlib.suppress(ProcessLookupError):
        os.killpg(head.pid, signal.SIGKILL)
    head.wait(timeout=10)
    deadline = time.monotonic() + 10
    while _session_processes(head.pid) and time.monotonic() < deadline:
        time.sleep(0.2)


@contextlib.contextmanager
def ray_head(cpus: int) -> Iterator[tuple[str, int]]:
    """A Ray head of ``cpus`` CPUs in a new session: yields its address and the session id."""
    port = _free_port()
    temp = tempfile.mkdtemp(prefix="rayh", dir="/tmp")  # short: Ray's socket paths live in it
    ports = [str(_free_port()) for _ in range(2)]  # not the fixed defaults, which another instance may hold
    cmd = [sys.executable, "-m", "ray.scripts.scripts", "start", "--head", "--block", "--num-cpus", str(cpus),
           "--port", str(port), "--include-dashboard=false", "--disable-usage-stats", "--temp-dir", temp,
           "--dashboard-agent-listen-port", ports[0], "--dashboard-agent-grpc-port", ports[1]]
    # the head's workers import this copy of the package
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in (ROOT, os.environ.get("PYTHONPATH")) if p)}
    head = subprocess.Popen(cmd, env=env, start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    try:
        _wait_for_port(port, head, timeout=60)
        yield f"127.0.0.1:{port}", head.pid
    finally:
        _stop(head)
        shutil.rmtree(temp, ignore_errors=True)


@pytest.fixture(scope="module")
def arm(icub) -> pmp.BodySchema:
    return pmp.BodySchema(icub, effectors=["r_hand"])


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="the head's processes are found in /proc")
def test_a_map_on_a_running_head_equals_the_local_map(arm) -> None:
    ray = pytest.importorskip("ray", reason="Ray is not installed: pip install 'pmp_schema[cluster]'")
    c = arm.forward(arm.body.neutral())["r_hand"]
    bounds = np.stack([c - np.array([0.25, 0.1, 0.1]), c + np.array([0.05, 0.1, 0.1])], axis=1)
    local = maps.reachability(arm, "r_hand", bounds=bounds, resolution=0.1)
    assert not ray.is_initialized()
    with ray_head(cpus=2) as (address, session):
        try:
            remote = maps.reachability(arm, "r_hand", bounds=bounds, resolution=0.1, backend="ray",
                                       address=address, chunk_size=5)
            # joined the head, not a local instance of its own: the head's port and its 2 CPUs
            assert ray.get_runtime_context().gcs_address.rsplit(":", 1)[1] == address.rsplit(":", 1)[1]
            assert ray.cluster_resources()["CPU"] == 2
            # a third actor would never start on the head's 2 CPUs, nor would its chunks end
            with pytest.raises(InvalidParameterError, match="workers=3 Ray actors need 3 CPUs; the cluster has 2"):
                maps.reachability(arm, "r_hand", bounds=bounds, resolution=0.1, backend="ray", address=address,
                                  workers=3)
        finally:
            ray.shutdown()
        assert _session_processes(session)  # the head ran until here
    assert not _session_processes(session), "the Ray head left processes behind"
    assert 0 < local.reached.sum() < len(local)  # both verdicts occur, so agreement means something
    np.testing.assert_array_equal(remote.reached, local.reached)
    np.testing.assert_allclose(remote.residual, local.residual, rtol=0, atol=1e-9)
    np.testing.assert_allclose(remote.limit_margin, local.limit_margin, rtol=0, atol=1e-9)
    assert remote.meta["backend"] == "ray" and remote.meta["cpu_seconds"] > 0
    assert remote.meta["workers"] == 2  # workers=None: an actor on every CPU of the cluster


@pytest.mark.parametrize(("address", "expected"), [
    ("headnode:6379", ("headnode", 6379)), ("ray://10.0.0.7:10001", ("10.0.0.7", 10001)),
    ("[::1]:6379", ("::1", 6379)), ("auto", None),
])
def test_addresses_are_read_as_ray_reads_them(address, expected) -> None:
    assert host_port(address) == expected


@pytest.mark.parametrize("address", ["headnode", "headnode:", ":6379", "headnode:0", "headnode:70000",
                                     "headnode:port", 6379])
def test_a_malformed_address_is_named(arm, address) -> None:
    with pytest.raises(InvalidParameterError, match="a Ray address is") as info:
        maps.reachability(arm, "r_hand", bounds=[(0, 0), (0, 0), (0, 0)], backend="ray", address=address)
    assert repr(address) in str(info.value)


def test_an_address_needs_the_ray_backend(arm) -> None:
    with pytest.raises(InvalidParameterError, match="needs backend='ray'"):
        maps.reachability(arm, "r_hand", bounds=[(0, 0), (0, 0), (0, 0)], address="headnode:6379")


def test_an_address_that_does_not_answer_is_an_error_not_a_hang() -> None:
    pytest.importorskip("ray", reason="Ray is not installed: pip install 'pmp_schema[cluster]'")
    # TEST-NET-2 (RFC 5737) routes nowhere: the connection fails, or a proxy accepts it and no head answers
    with pytest.raises(ClusterConnectionError, match=r"no Ray cluster answers at '198\.51\.100\.1:6379'"):
        check_reachable("198.51.100.1:6379", timeout=3)
    with socket.socket() as s:  # something that accepts connections but is no Ray head
        s.bind(("127.0.0.1", 0))
        s.listen()
        with pytest.raises(ClusterConnectionError, match="could not join it within 3 s"):
            check_reachable(f"127.0.0.1:{s.getsockname()[1]}", timeout=3)
