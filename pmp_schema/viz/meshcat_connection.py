"""Starting and connecting to a meshcat server with a timeout: meshcat itself waits for an answer forever.

meshcat's ``Visualizer(zmq_url=...)`` sends a request on a ZeroMQ REQ socket and blocks until a
reply comes; at an address where nothing listens, or where something that is not meshcat does, it
never returns. The server is asked first here, on a socket of our own that gives up after the
timeout, and the visualizer's own socket then gets the same bound on every reply.

A server this package starts runs in a session of its own (an interrupt of the interpreter does
not reach it) and, on Linux, gets a signal when the interpreter dies, however it dies: killed, its
exit handlers never run, it still does not outlive the interpreter.
"""

from __future__ import annotations

import contextlib
import ctypes
import select
import signal
import socket
import subprocess
import sys
import time

import zmq

from pmp_schema.errors import InvalidParameterError, ServerConnectionError

_PR_SET_PDEATHSIG = 1  # prctl(2)


def _die_with_parent() -> None:
    """In the child, before meshcat's server runs: end it when the process that started it ends."""
    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)


def start_server(*, timeout: float) -> tuple[subprocess.Popen, str]:
    """Start meshcat's server on loopback; its process and ZeroMQ address.

    Raises:
        ServerConnectionError: the server exits, or does not say its address within ``timeout`` (s).

    """
    proc = subprocess.Popen([sys.executable, "-u", "-m", "meshcat.servers.zmqserver"], stdout=subprocess.PIPE,
                            stderr=subprocess.DEVNULL, start_new_session=True,
                            preexec_fn=_die_with_parent if sys.platform.startswith("linux") else None)
    deadline = time.monotonic() + timeout
    line = ""
    while not line.startswith("zmq_url="):
        ready, _, _ = select.select([proc.stdout], [], [], max(0.0, deadline - time.monotonic()))
        line = proc.stdout.readline().decode("utf-8").strip() if ready else ""
        if (not ready and time.monotonic() >= deadline) or (not line and proc.poll() is not None):
            proc.kill()
            proc.wait()
            raise ServerConnectionError(f"meshcat's server did not start within {timeout:g} s "
                                        f"(exit code {proc.poll()})")
    return proc, line.removeprefix("zmq_url=")


def host_port(zmq_url: object) -> tuple[str, int]:
    """Host and port of a ``tcp://host:port`` address.

    Raises:
        InvalidParameterError: any other form.

    """
    text = zmq_url if isinstance(zmq_url, str) else ""
    host, sep, port = text.removeprefix("tcp://").rpartition(":")
    if not (text.startswith("tcp://") and sep and host and port.isdigit() and 0 < int(port) < 65536):
        raise InvalidParameterError(f"zmq_url must be a meshcat server's 'tcp://host:port', got {zmq_url!r}")
    return host.strip("[]"), int(port)


def check_answers(zmq_url: str, *, timeout: float) -> None:
    """Raise ServerConnectionError unless a meshcat server at ``zmq_url`` answers within ``timeout`` (s).

    A refused address fails at once; one that accepts connections but does not answer meshcat's
    "url" request fails after the timeout.
    """
    target = host_port(zmq_url)
    try:
        socket.create_connection(target, timeout=timeout).close()
    except OSError as exc:
        raise ServerConnectionError(f"no meshcat server at {zmq_url!r} (nothing accepts connections: "
                                    f"{exc.strerror or exc}); start one with `meshcat-server` or omit zmq_url "
                                    "to start one") from None
    sock = zmq.Context.instance().socket(zmq.REQ)
    sock.setsockopt(zmq.LINGER, 0)
    try:
        sock.connect(zmq_url)
        sock.send(b"url")
        if not sock.poll(int(timeout * 1000), zmq.POLLIN):
            raise ServerConnectionError(f"no meshcat server answers at {zmq_url!r} within {timeout:g} s "
                                        "(something accepts connections there, but not as meshcat does)")
        sock.recv()
    finally:
        sock.close()


def bound_replies(window: object, *, timeout: float) -> None:
    """Give the visualizer's socket a bound on each reply, so that a server that dies cannot hang a call."""
    sock = getattr(window, "zmq_socket", None)
    if sock is not None:
        sock.setsockopt(zmq.RCVTIMEO, int(timeout * 1000))
        sock.setsockopt(zmq.LINGER, 0)
