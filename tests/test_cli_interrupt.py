"""Ctrl-C in a computing command is a request, never an exception inside a compiled kernel.

Python's KeyboardInterrupt, raised while numba's parallel surface kernel ran, ended
`vantage optimize` with a SystemError traceback or a segmentation fault (reproduced here on
the old code: SIGINT 4 s into a 663-walk scene). The tests below pin the mechanism itself:
the signal sets a flag and raises nothing, the optimizer stops at its next poll, and work that
does not poll ends `GRACE_S` later, or at once on a second Ctrl-C.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import threading

import pytest

from vantage.app.cli.interrupt import EXIT_INTERRUPTED, GRACE_S, interrupt_requests


def test_the_signal_sets_the_flag_and_raises_nothing() -> None:
    with interrupt_requests() as requested:
        assert not requested()
        os.kill(os.getpid(), signal.SIGINT)  # delivered to this (the main) thread
        assert requested()  # the handler ran before kill returned, and raised nothing
    # Afterwards Ctrl-C is Python's again.
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_the_optimizer_stops_at_its_next_poll(tmp_path) -> None:
    from vantage.core.io.demo import demo_scene
    from vantage.core.optimize import optimize
    from vantage.core.optimize.placement import Cancelled

    polls = []

    with interrupt_requests() as requested:

        def should_cancel() -> bool:
            polls.append(1)
            if len(polls) == 3:  # the user presses Ctrl-C in the middle of the search
                os.kill(os.getpid(), signal.SIGINT)
            return requested()

        with pytest.raises(Cancelled):
            optimize(demo_scene(), should_cancel=should_cancel)
    assert len(polls) == 3


def _script(body: str, grace_s: float = GRACE_S) -> list[str]:
    code = textwrap.dedent(
        f"""
        import time
        import vantage.app.cli.interrupt as interrupt
        interrupt.GRACE_S = {grace_s!r}
        with interrupt.interrupt_requests() as requested:
            print("ready", flush=True)
        """
    ) + textwrap.indent(textwrap.dedent(body), "    ")
    return [sys.executable, "-c", code]


def test_work_that_does_not_poll_ends_after_the_grace_time() -> None:
    proc = subprocess.Popen(
        _script("while True:\n    sum(range(1000))  # never polls\n"),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert proc.stdout is not None and proc.stdout.readline() == "ready\n"
    proc.send_signal(signal.SIGINT)
    assert proc.wait(GRACE_S + 30) == EXIT_INTERRUPTED
    assert proc.stderr is not None and proc.stderr.read().strip() == "interrupted"


def test_a_second_ctrl_c_ends_it_at_once() -> None:
    # A grace time of an hour: only the second Ctrl-C can end it within the test's wait.
    proc = subprocess.Popen(
        _script(
            """
            while not requested():
                time.sleep(0.001)
            print("asked once", flush=True)
            while True:
                sum(range(1000))
            """,
            grace_s=3600.0,
        ),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert proc.stdout is not None and proc.stdout.readline() == "ready\n"
    proc.send_signal(signal.SIGINT)
    assert proc.stdout.readline() == "asked once\n"
    proc.send_signal(signal.SIGINT)
    assert proc.wait(60) == EXIT_INTERRUPTED


def test_outside_the_main_thread_nothing_is_installed() -> None:
    seen = []

    def worker() -> None:
        with interrupt_requests() as requested:
            seen.append((requested(), signal.getsignal(signal.SIGINT)))

    thread = threading.Thread(target=worker)
    thread.start()
    thread.join(10)
    assert seen == [(False, signal.default_int_handler)]
