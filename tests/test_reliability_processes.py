"""Connections time out with a clear error; the processes the package starts end with the interpreter.

Every address is a loopback one.
"""

import gc
import os
import socket
import subprocess
import sys
import textwrap
import time

import pytest

import pmp_schema as pmp
from pmp_schema.errors import ClusterConnectionError, InvalidParameterError, ServerConnectionError

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _alive(pid: int) -> bool:
    """The process runs (a zombie, ended but not yet reaped, does not)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except FileNotFoundError:
        return False


def _gone(pids, within: float = 20.0) -> bool:
    deadline = time.monotonic() + within
    while any(_alive(p) for p in pids) and time.monotonic() < deadline:
        time.sleep(0.1)
    return not any(_alive(p) for p in pids)


def _run(script: str, timeout: float = 600) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", textwrap.dedent(script)], capture_output=True, text=True,
                          timeout=timeout, env={**os.environ, "PYTHONPATH": ROOT})


# -- timeouts -------------------------------------------------------------------------------------------------

#: A bound far above any timeout here: what these tests tell apart is an error from a hang (before: forever).
HANG = 30.0


def test_a_viewer_at_a_refused_address_fails_at_once() -> None:
    viewer = pmp.viz.Viewer  # the viz layer imported before the clock starts
    t0 = time.monotonic()
    with pytest.raises(ServerConnectionError, match=r"no meshcat server at 'tcp://127.0.0.1:1'"):
        viewer(zmq_url="tcp://127.0.0.1:1")
    assert time.monotonic() - t0 < HANG


def test_a_viewer_at_an_address_that_never_answers_fails_after_its_timeout() -> None:
    with socket.socket() as silent:  # accepts connections, never answers
        silent.bind(("127.0.0.1", 0))
        silent.listen(4)
        url = f"tcp://127.0.0.1:{silent.getsockname()[1]}"
        t0 = time.monotonic()
        with pytest.raises(ServerConnectionError, match="within 0.5 s"):
            pmp.viz.Viewer(zmq_url=url, timeout=0.5)
        assert 0.5 <= time.monotonic() - t0 < HANG


@pytest.mark.parametrize("url", ["127.0.0.1:7000", "tcp://127.0.0.1", "tcp://127.0.0.1:0", "http://x:1", 7000])
def test_a_viewer_address_that_is_not_tcp_host_port_is_refused(url) -> None:
    with pytest.raises(InvalidParameterError, match="tcp://host:port"):
        pmp.viz.Viewer(zmq_url=url)


def test_a_ray_head_that_refuses_fails_at_once() -> None:
    pytest.importorskip("ray")
    from pmp_schema.maps.ray_backend import check_reachable

    t0 = time.monotonic()
    with pytest.raises(ClusterConnectionError, match="nothing accepts connections"):
        check_reachable("127.0.0.1:1")
    assert time.monotonic() - t0 < HANG


def test_a_ray_head_that_never_answers_fails_after_its_timeout() -> None:
    pytest.importorskip("ray")
    from pmp_schema.maps.ray_backend import check_reachable

    with socket.socket() as silent:
        silent.bind(("127.0.0.1", 0))
        silent.listen(4)
        with pytest.raises(ClusterConnectionError, match="within 3 s"):
            check_reachable(f"127.0.0.1:{silent.getsockname()[1]}", timeout=3.0)


# -- processes end with the interpreter -------------------------------------------------------------------

def test_a_viewer_joins_a_running_server_and_leaves_it_running() -> None:
    with pmp.viz.Viewer() as own:
        server = own.server
        other = pmp.viz.Viewer(zmq_url=own.visualizer.window.zmq_url)
        assert other.url() == own.url()
        other.close()
        assert server.poll() is None  # not the joined viewer's to stop
    assert _gone([server.pid])


def test_a_viewer_garbage_collected_stops_its_server() -> None:
    v = pmp.viz.Viewer()
    pid = v.server.pid
    assert _alive(pid)
    del v
    gc.collect()
    assert _gone([pid])


@pytest.mark.parametrize("end", ["exit", "SIGTERM", "SIGKILL"])
def test_a_viewer_never_closed_stops_its_server_however_the_interpreter_ends(end) -> None:
    p = _run(f"""
        import os, signal
        import pmp_schema as pmp
        keep = pmp.viz.Viewer()  # never closed
        print("server", keep.server.pid, flush=True)
        if {end!r} != "exit":
            os.kill(os.getpid(), getattr(signal, {end!r}))  # no exit handler runs
    """)
    assert p.returncode == {"exit": 0, "SIGTERM": -15, "SIGKILL": -9}[end], p.stderr[-2000:]
    pid = int(p.stdout.split("server ")[1].split()[0])
    assert _gone([pid]), f"meshcat server {pid} outlived the interpreter"


@pytest.mark.slow
def test_local_worker_processes_end_with_the_interpreter() -> None:
    p = _run("""
        import numpy as np, multiprocessing
        import pmp_schema as pmp
        arm = pmp.BodySchema(pmp.robots.example_robot("ur5"))
        e = arm.effectors[0]
        c = arm.forward(arm.body.neutral())[e]
        pmp.maps.reachability(arm, e, bounds=np.stack([c, c + 0.1], axis=1), resolution=0.1, workers=2)
        print("workers", *[w.pid for w in multiprocessing.active_children()], flush=True)
    """)
    assert p.returncode == 0, p.stderr[-2000:]
    pids = [int(w) for w in p.stdout.split("workers")[1].split()]
    assert len(pids) >= 2
    assert _gone(pids), "worker processes outlived the interpreter"


@pytest.mark.slow
def test_a_local_ray_instance_ends_with_the_interpreter() -> None:
    pytest.importorskip("ray")
    p = _run("""
        import os, numpy as np
        import pmp_schema as pmp
        arm = pmp.BodySchema(pmp.robots.example_robot("ur5"))
        e = arm.effectors[0]
        c = arm.forward(arm.body.neutral())[e]
        pmp.maps.reachability(arm, e, bounds=np.stack([c, c + 0.1], axis=1), resolution=0.1, backend="ray",
                              workers=1)
        mine = [p for p in os.listdir("/proc") if p.isdigit() and int(p) != os.getpid()
                and open(f"/proc/{p}/stat").read().rsplit(")", 1)[1].split()[1] == str(os.getpid())]
        print("children", *mine, flush=True)
    """)
    assert p.returncode == 0, p.stderr[-2000:]
    pids = [int(w) for w in p.stdout.split("children")[1].split()]
    assert pids, "the Ray instance started no process of its own"
    assert _gone(pids, within=60.0), "Ray processes outlived the interpreter"
