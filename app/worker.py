"""One background thread that runs only the newest job: the app's recompute loop.

GUI callbacks arrive on viser's thread pool, up to one per 50 ms per dragged control. Running the
optimizer there would freeze the page and pile up work; instead each edit submits a job here and
returns at once. A newer job supersedes an older one: a pending job is replaced outright, and the
running one sees `is_stale()` turn true so it can stop early and must not publish.
"""

from __future__ import annotations

import functools
import logging
import threading
from collections.abc import Callable

log = logging.getLogger(__name__)

Job = Callable[[Callable[[], bool]], None]
"""A unit of work; it is called with `is_stale`, true once a newer job has been submitted."""


class LatestWinsWorker:
    """Runs submitted jobs one at a time on its own thread, newest first, dropping the superseded.

    Args:
        on_busy: called with True when the worker starts working after being idle and with False
            when it runs out of work (drives the page's busy indicator); runs on the worker thread.
    """

    def __init__(self, *, on_busy: Callable[[bool], None] | None = None, name: str = "vantage"):
        self._cond = threading.Condition()
        self._pending: tuple[int, Job] | None = None
        self._generation = 0
        self._busy = False
        self._stopped = False
        self._on_busy = on_busy
        self.completed = 0  # jobs that ran to the end (for tests and benchmarks)
        self.superseded = 0  # jobs dropped before they started
        self._thread = threading.Thread(target=self._run, name=f"{name}-worker", daemon=True)
        self._thread.start()

    @property
    def generation(self) -> int:
        """The newest submitted job's number."""
        with self._cond:
            return self._generation

    def submit(self, job: Job) -> int:
        """Queue `job`, superseding whatever is pending or running; returns its generation."""
        with self._cond:
            if self._stopped:
                return self._generation
            self._generation += 1
            if self._pending is not None:
                self.superseded += 1
            self._pending = (self._generation, job)
            self._cond.notify_all()
            return self._generation

    def is_current(self, generation: int) -> bool:
        with self._cond:
            return generation == self._generation

    def wait_idle(self, timeout: float | None = None) -> bool:
        """Block until nothing is pending or running; False on timeout."""
        with self._cond:
            return self._cond.wait_for(lambda: not self._busy and self._pending is None, timeout)

    @property
    def busy(self) -> bool:
        with self._cond:
            return self._busy or self._pending is not None

    def stop(self, timeout: float = 5.0) -> None:
        with self._cond:
            self._stopped = True
            self._generation += 1  # makes a running job stale
            self._pending = None
            self._cond.notify_all()
        if threading.current_thread() is not self._thread:
            self._thread.join(timeout)

    def _is_stale(self, generation: int) -> bool:
        return not self.is_current(generation)

    def _run(self) -> None:
        while True:
            with self._cond:
                self._cond.wait_for(lambda: self._pending is not None or self._stopped)
                if self._stopped:
                    return
                generation, job = self._pending  # type: ignore[misc]
                self._pending = None
                became_busy = not self._busy
                self._busy = True
            if became_busy:
                self._notify_busy(True)
            try:
                job(functools.partial(self._is_stale, generation))
                self.completed += 1
            except Exception:  # a bug in a job must not kill the loop the whole app depends on
                log.exception("background job failed")
            with self._cond:
                idle = self._pending is None
                if idle:
                    self._busy = False
                    self._cond.notify_all()
            if idle:
                self._notify_busy(False)

    def _notify_busy(self, busy: bool) -> None:
        if self._on_busy is None:
            return
        try:
            self._on_busy(busy)
        except Exception:
            log.exception("busy indicator failed")
