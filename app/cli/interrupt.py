"""Ctrl-C during a computation: stop at the next safe point, never inside a compiled kernel.

Python raises `KeyboardInterrupt` in the main thread wherever it is. Inside numba's parallel
kernels that unwound the main thread while the worker threads still wrote into its arrays:
`vantage optimize` interrupted two to four seconds in crashed with a segmentation fault (3 of
4 tries) or a `SystemError` traceback (found by a review, 2026-12-25). So a computing command
takes Ctrl-C as a request instead: the optimizer and the video pipeline poll it between
refinements or frames and stop with "interrupted", exit 130. Work that does not poll (the
simulated installations, a long write) is ended by a hard exit `GRACE_S` later; a second Ctrl-C
ends it at once. Output files are written atomically (temporary file, then rename), so an
interrupted run never leaves a half-written output behind.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
from collections.abc import Callable, Iterator

from vantage.app.cli.output import log

EXIT_INTERRUPTED = 130  # 128 + SIGINT, what shells report for a Ctrl-C
GRACE_S = 2.0  # for work that does not poll: then the process ends anyway


def _exit_now() -> None:
    log("interrupted")
    with contextlib.suppress(Exception):
        sys.stdout.flush()
    os._exit(EXIT_INTERRUPTED)


@contextlib.contextmanager
def interrupt_requests() -> Iterator[Callable[[], bool]]:
    """While open, Ctrl-C sets a flag; yields the poll (`should_cancel`) for the computation.

    Outside the main thread (a test runner's worker) signals cannot be caught: the poll then
    never fires and Ctrl-C keeps Python's default."""
    requested = threading.Event()
    if threading.current_thread() is not threading.main_thread():
        yield requested.is_set
        return
    finished = threading.Event()

    def exit_unless_finished() -> None:
        if not finished.wait(GRACE_S):
            _exit_now()

    def on_sigint(signum: int, frame: object) -> None:
        if requested.is_set():  # asked twice: do not wait for the next safe point
            _exit_now()
        requested.set()
        threading.Thread(target=exit_unless_finished, name="interrupt-grace", daemon=True).start()

    previous = signal.signal(signal.SIGINT, on_sigint)
    try:
        yield requested.is_set
    finally:
        finished.set()
        signal.signal(signal.SIGINT, previous)
