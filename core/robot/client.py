"""One client interface for every robot endpoint, usable from any thread (CLI, GUI, tests).

Each client owns one background thread running an asyncio loop; every network read, timer and
callback happens there, so the caller never blocks on the robot unless it asks to
(`GoalHandle.wait`, `wait_connected`, `localize`). A GUI sends a goal, keeps the handle, shows
`handle.state()` (or listens with `handle.add_listener`, handing states to its own thread), and
calls `handle.cancel()` from its button; `close()` cancels whatever is still running.

Safety rules every endpoint inherits from here:
- connect with a timeout, retrying with backoff a bounded number of times (connecting only: a
  goal the robot may have taken is never sent again);
- every goal has a deadline (`safety.goal_deadline_s`, growing with the distance); past it the
  goal is reported `timed_out` and a cancel is sent;
- cancel on request, on time-out and on `close()`; a cancel the robot does not confirm within
  `cancel_timeout_s` ends the goal as `failed`, saying so;
- a dropped connection ends the goals in flight as `failed` (the robot may still be moving:
  endpoints that can then send a cancel over a new connection do so).
"""

from __future__ import annotations

import asyncio
import atexit
import concurrent.futures
import contextlib
import math
import threading
from abc import ABC, abstractmethod
from collections.abc import Coroutine
from typing import Any, TypeVar

from vantage.core.robot.frames import Pose2D
from vantage.core.robot.goals import Goal, GoalHandle, GoalStatus, new_goal_id
from vantage.core.robot.safety import (
    ClientOptions,
    Endpoint,
    goal_deadline_s,
    parse_endpoint,
)

__all__ = [
    "NotASimulator",
    "RobotClient",
    "RobotUnavailable",
    "connect",
]

T = TypeVar("T")


class RobotUnavailable(ConnectionError):
    """The robot could not be reached (after the bounded retries) or the link was lost."""


class NotASimulator(RuntimeError):
    """A simulator-only call (true pose, reset) made to an endpoint that is not a simulator."""


class RobotClient(ABC):
    """Send goals to one robot endpoint; see the module docstring for the threading model."""

    def __init__(self, endpoint: Endpoint, options: ClientOptions) -> None:
        self.endpoint = endpoint
        self.options = options
        self._loop = asyncio.new_event_loop()
        self._thread = threading.Thread(
            target=self._loop.run_forever, name=f"vantage-robot-{endpoint.scheme}", daemon=True
        )
        self._thread.start()
        self._lock = threading.Lock()
        self._handles: dict[str, GoalHandle] = {}
        self._sent: set[str] = set()
        self._pose: Pose2D | None = None
        self._connected = False
        self._connecting: asyncio.Future[None] | None = None
        self._closed = False
        self._tasks: set[asyncio.Task[Any]] = set()  # cancels in flight: awaited by close()
        # Cancel on shutdown even when the owner forgets to close (an app that just exits).
        atexit.register(self.close)

    # --- the public face ------------------------------------------------------------------------

    def send_goal(
        self, pose: Pose2D, *, goal_id: str | None = None, timeout_s: float | None = None
    ) -> GoalHandle:
        """Send the base to `pose` (map frame) without blocking; the handle tracks the goal.

        Args:
            pose: where the robot's base should end, in its map frame.
            goal_id: the goal's id (default: a new UUID); kept across the endpoint's retries.
            timeout_s: the goal's deadline; default from the options (grows with distance).
        """
        if self._closed:
            raise RuntimeError("this robot client is closed")
        if not pose.is_finite():
            raise ValueError(f"goal pose must be finite, got {pose}")
        handle = GoalHandle(Goal(goal_id or new_goal_id(), pose), self._request_cancel)
        with self._lock:
            if handle.goal_id in self._handles:
                raise ValueError(f"goal id {handle.goal_id!r} is already in use")
            self._handles[handle.goal_id] = handle
        self._spawn(self._drive(handle, timeout_s))
        return handle

    def current_pose(self) -> Pose2D | None:
        """The pose the robot last reported (map frame), or None before the first report."""
        with self._lock:
            return self._pose

    def wait_connected(self, timeout: float | None = None) -> None:
        """Connect now (with the bounded retries) and block until connected.

        Raises:
            RobotUnavailable: the endpoint could not be reached.
        """
        self._run(self._ensure_connected(), timeout)

    def localize(self, timeout_s: float = 3.0) -> Pose2D | None:
        """A fresh fix from the robot's localiser (e.g. `/amcl_pose`), or None if it has none.

        Unlike `current_pose` (what the robot navigates by) this is an independent estimate of
        where the robot is; a closed-loop correction compares the two."""
        return self._run(self._localize(timeout_s), timeout_s + 1.0)

    def sim_true_pose(self) -> Pose2D:
        """Simulator only, for evaluation: the robot's true pose (map frame)."""
        return self._run(self._sim_true_pose(), self.options.connect_timeout_s + 5.0)

    def sim_reset(self, pose: Pose2D) -> None:
        """Simulator only: put the robot at `pose` (map frame), true and believed alike."""
        self._run(self._sim_reset(pose), self.options.connect_timeout_s + 5.0)

    def close(self) -> None:
        """Cancel every goal still running (waiting up to `cancel_timeout_s` for the robot to
        confirm), close the connection and stop the client's thread. Idempotent."""
        if self._closed:
            return
        if threading.current_thread() is self._thread:
            raise RuntimeError("close() called from the robot client's own thread")
        self._closed = True
        atexit.unregister(self.close)
        active = [h for h in self._active_handles()]
        for handle in active:
            handle.cancel()
        deadline = self.options.cancel_timeout_s + 1.0
        for handle in active:
            handle.wait(deadline)
        with contextlib.suppress(Exception):  # closing anyway
            asyncio.run_coroutine_threadsafe(self._finish_up(), self._loop).result(
                self.options.cancel_timeout_s + 5.0
            )
        for handle in self._active_handles():
            handle.finish(GoalStatus.FAILED, "client closed before the goal ended")
        self._loop.call_soon_threadsafe(self._loop.stop)
        self._thread.join(5.0)
        if not self._thread.is_alive():
            self._loop.close()

    def __enter__(self) -> RobotClient:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # --- what endpoints implement (coroutines on the client's loop) -----------------------------

    @abstractmethod
    async def _open(self) -> None:
        """One connection attempt; raise OSError / ConnectionError / TimeoutError on failure."""

    @abstractmethod
    async def _send(self, handle: GoalHandle) -> None:
        """Send the goal; later reports arrive through `handle.report` / `handle.finish`."""

    @abstractmethod
    async def _cancel(self, handle: GoalHandle) -> None:
        """Ask the robot to cancel the goal (confirmation arrives as a report)."""

    @abstractmethod
    async def _shutdown(self) -> None:
        """Close connections (goals are cancelled by then)."""

    async def _localize(self, timeout_s: float) -> Pose2D | None:
        return None

    async def _sim_true_pose(self) -> Pose2D:
        raise NotASimulator(f"{self.endpoint.display} is not a simulator: it has no true pose")

    async def _sim_reset(self, pose: Pose2D) -> None:
        raise NotASimulator(f"{self.endpoint.display} is not a simulator: it cannot be reset")

    # --- helpers for endpoints ---------------------------------------------------------------

    def _set_pose(self, pose: Pose2D) -> None:
        with self._lock:
            self._pose = pose

    def _connection_lost(self, reason: str) -> None:
        """Called by an endpoint (on the loop) when its link drops."""
        self._connected = False
        for handle in self._active_handles():
            if handle.goal_id in self._sent:
                handle.finish(
                    GoalStatus.FAILED,
                    f"connection lost mid-goal ({reason}); the robot may still be moving",
                )

    def _active_handles(self) -> list[GoalHandle]:
        with self._lock:
            return [h for h in self._handles.values() if not h.done()]

    def _handle(self, goal_id: Any) -> GoalHandle | None:
        with self._lock:
            return self._handles.get(str(goal_id)) if goal_id is not None else None

    # --- the machinery ------------------------------------------------------------------------

    def _background(self, coro: Coroutine[Any, Any, Any]) -> asyncio.Task[Any]:
        """A task on the loop that `close()` waits for (bounded) before disconnecting."""
        task = self._loop.create_task(coro)
        self._tasks.add(task)
        task.add_done_callback(self._tasks.discard)
        return task

    async def _finish_up(self) -> None:
        if self._tasks:
            await asyncio.wait(list(self._tasks), timeout=self.options.cancel_timeout_s)
        for task in list(self._tasks):
            task.cancel()
        await self._shutdown()

    def _spawn(self, coro: Coroutine[Any, Any, Any]) -> None:
        def start() -> None:
            self._loop.create_task(coro)

        self._loop.call_soon_threadsafe(start)

    def _run(self, coro: Coroutine[Any, Any, T], timeout: float | None) -> T:
        if threading.current_thread() is self._thread:
            raise RuntimeError("blocking robot call from the robot client's own thread")
        future = asyncio.run_coroutine_threadsafe(coro, self._loop)
        try:
            return future.result(timeout)
        except concurrent.futures.TimeoutError:
            future.cancel()
            raise TimeoutError(f"{self.endpoint.display} did not answer in time") from None

    async def _ensure_connected(self) -> None:
        if self._connected:
            return
        if self._connecting is None or self._connecting.done():
            self._connecting = self._loop.create_future()
            self._loop.create_task(self._connect_with_retries(self._connecting))
        await asyncio.shield(self._connecting)

    async def _connect_with_retries(self, result: asyncio.Future[None]) -> None:
        o = self.options
        attempts = max(1, o.connect_attempts)
        delay = o.backoff_s
        last = ""
        for attempt in range(1, attempts + 1):
            try:
                await asyncio.wait_for(self._open(), o.connect_timeout_s)
            except (OSError, ConnectionError, TimeoutError) as exc:
                last = _describe(exc)
                if attempt < attempts and not self._closed:
                    await asyncio.sleep(delay)
                    delay *= 2.0
                continue
            except Exception as exc:  # noqa: BLE001 - a handshake refused, a bad reply...
                last = _describe(exc)
                break
            self._connected = True
            result.set_result(None)
            return
        result.set_exception(
            RobotUnavailable(
                f"could not connect to {self.endpoint.display} after {attempt} attempt(s): {last}"
            )
        )
        result.exception()  # retrieved: a failed connect no goal waits on is not an error

    async def _drive(self, handle: GoalHandle, timeout_s: float | None) -> None:
        """Connect, send, and arm the goal's deadline."""
        try:
            await self._ensure_connected()
        except RobotUnavailable as exc:
            handle.finish(GoalStatus.FAILED, str(exc))
            return
        if handle.done():  # cancelled while connecting
            return
        if handle.cancel_requested:
            handle.finish(GoalStatus.CANCELED, "canceled before it was sent")
            return
        pose = self.current_pose()
        distance = None if pose is None else pose.distance_to(handle.goal.pose)
        deadline = timeout_s if timeout_s is not None else goal_deadline_s(self.options, distance)
        handle.report(deadline_s=deadline)
        timer = self._loop.call_later(deadline, self._on_deadline, handle, deadline)
        handle.add_listener(lambda state: _cancel_timer(self._loop, timer, state.status))
        self._sent.add(handle.goal_id)
        try:
            await self._send(handle)
        except Exception as exc:  # noqa: BLE001 - reported, never raised on the loop
            handle.finish(GoalStatus.FAILED, f"could not send the goal: {_describe(exc)}")

    def _on_deadline(self, handle: GoalHandle, deadline: float) -> None:
        if handle.done():
            return
        handle.finish(
            GoalStatus.TIMED_OUT,
            f"no result within the goal's deadline of {deadline:.1f} s; a cancel was sent",
        )
        self._background(self._cancel_quietly(handle))

    async def _cancel_quietly(self, handle: GoalHandle) -> None:
        with contextlib.suppress(Exception):  # best effort: the goal has already ended here
            await asyncio.wait_for(self._cancel(handle), self.options.cancel_timeout_s)

    def _request_cancel(self, handle: GoalHandle) -> None:
        if self._loop.is_closed():
            handle.finish(GoalStatus.FAILED, "client closed")
            return
        self._loop.call_soon_threadsafe(lambda: self._background(self._user_cancel(handle)))

    async def _user_cancel(self, handle: GoalHandle) -> None:
        if handle.done():
            return
        if handle.goal_id not in self._sent:
            handle.finish(GoalStatus.CANCELED, "canceled before it was sent")
            return
        timeout = self.options.cancel_timeout_s
        try:
            await asyncio.wait_for(self._cancel(handle), timeout)
        except Exception as exc:  # noqa: BLE001
            handle.finish(
                GoalStatus.FAILED,
                f"could not send the cancel ({_describe(exc)}); the robot may still be moving",
            )
            return

        def unconfirmed() -> None:
            handle.finish(
                GoalStatus.FAILED,
                f"cancel sent but not confirmed within {timeout:g} s; the robot may still be "
                "moving",
            )

        timer = self._loop.call_later(timeout, unconfirmed)
        handle.add_listener(lambda state: _cancel_timer(self._loop, timer, state.status))


def _cancel_timer(loop: asyncio.AbstractEventLoop, timer: asyncio.TimerHandle, status: Any) -> None:
    if status.terminal and not loop.is_closed():
        loop.call_soon_threadsafe(timer.cancel)


def _describe(exc: BaseException) -> str:
    text = str(exc).strip()
    if isinstance(exc, ConnectionRefusedError):
        return "connection refused"
    if isinstance(exc, TimeoutError | asyncio.TimeoutError) and not text:
        return "timed out"
    return text or type(exc).__name__


def connect(url: str, options: ClientOptions | None = None, **sim_options: Any) -> RobotClient:
    """A client for `url`; its scheme picks the protocol (`sim://`, `ws(s)://`, `http(s)://`).

    Returns at once: the connection is made in the background when the first goal (or
    `wait_connected`) needs it.

    Raises:
        EndpointError: a URL Vantage will not use (unknown scheme, host not allowed).
    """
    options = options or ClientOptions()
    endpoint = parse_endpoint(url, options.allowed_hosts)
    if endpoint.scheme == "sim":
        from vantage.core.robot.sim_endpoint import SimEndpoint

        return SimEndpoint(endpoint, options, **sim_options)
    if sim_options:
        raise TypeError("simulator options apply to sim:// endpoints only")
    if endpoint.scheme in ("ws", "wss"):
        from vantage.core.robot.rosbridge_client import RosbridgeClient

        return RosbridgeClient(endpoint, options)
    from vantage.core.robot.http_client import HttpClient

    return HttpClient(endpoint, options)


def finite_or_none(value: float | None) -> float | None:
    return value if value is not None and math.isfinite(value) else None
