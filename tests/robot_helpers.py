"""Helpers shared by the robot tests: wait on a condition (never a fixed sleep), a refused port."""

from __future__ import annotations

import contextlib
import socket
import time
from collections.abc import Callable, Iterator


def wait_until(condition: Callable[[], object], timeout: float = 10.0, what: str = "") -> None:
    """Poll `condition` until it is true; fail the test after `timeout` seconds."""
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out after {timeout} s waiting for {what or condition}")
        time.sleep(0.01)


@contextlib.contextmanager
def refused_port() -> Iterator[int]:
    """A loopback port that refuses connections for the duration of the `with`.

    The socket stays bound without listening: a connection is refused, and no other test's
    server (another pytest-xdist worker included) can take the number meanwhile. A port bound
    and released at once could be given to the next server that asks for any free port.
    """
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        yield int(s.getsockname()[1])


@contextlib.contextmanager
def silent_port() -> Iterator[int]:
    """A loopback port that accepts TCP connections and never answers (for the `with`).

    The kernel completes the handshake from the listen backlog; nothing reads or writes. A
    robot client there waits for its connect timeout on every attempt, so what it does
    meanwhile (return at once, stay pending) is seen without a wall-clock bound.
    """
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen(8)
        yield int(s.getsockname()[1])
