"""`http://` / `https://`: a robot that offers the small JSON API of `http_api`.

Requests run on a worker thread of the client's loop (stdlib `urllib`, no proxy, TLS verified
for https); the goal is then polled (`poll=0.25` seconds in the URL's query) until it ends.
Retries: a POST that never reached the robot (connection refused, or no answer) is retried with
the same `Idempotency-Key`, which the API promises to treat as the same goal, so a retry can
never start a second goal.
"""

from __future__ import annotations

import asyncio
import json
import urllib.error
import urllib.request
from typing import Any

from vantage.core.robot.client import NotASimulator, RobotClient
from vantage.core.robot.frames import Pose2D
from vantage.core.robot.goals import GoalHandle, GoalStatus
from vantage.core.robot.http_api import parse_goal_state, parse_pose, pose_body
from vantage.core.robot.messages import MalformedMessage
from vantage.core.robot.safety import ClientOptions, Endpoint, EndpointError

__all__ = ["HttpClient", "HttpError"]

MAX_BODY_BYTES = 1 << 20
POLL_FAILURES = 3  # consecutive failed polls that count as a lost connection


class HttpError(Exception):
    def __init__(self, status: int, text: str) -> None:
        super().__init__(f"HTTP {status}: {text}")
        self.status = status
        self.text = text


class HttpClient(RobotClient):
    """A `RobotClient` for the JSON API (see `http_api` for the routes and bodies)."""

    def __init__(self, endpoint: Endpoint, options: ClientOptions) -> None:
        unknown = sorted(set(endpoint.query) - {"poll"})
        if unknown:
            raise EndpointError(f"unknown option(s) {', '.join(unknown)} for {endpoint.display}")
        try:
            self.poll_s = float(endpoint.query.get("poll", 0.25))
        except ValueError as exc:
            raise EndpointError(f"{endpoint.display}: poll: {exc}") from None
        super().__init__(endpoint, options)
        self._opener = urllib.request.build_opener(urllib.request.ProxyHandler({}))
        self._base = endpoint.display.rstrip("/")
        self._polls: dict[str, asyncio.Task[None]] = {}

    # --- requests ---------------------------------------------------------------------------

    def _request_sync(
        self, method: str, path: str, body: Any = None, headers: dict[str, str] | None = None
    ) -> tuple[int, Any]:
        data = None if body is None else json.dumps(body).encode()
        request = urllib.request.Request(self._base + path, data=data, method=method)
        request.add_header("Accept", "application/json")
        if data is not None:
            request.add_header("Content-Type", "application/json")
        token = self.options.token_for(self.endpoint)
        if token is not None:
            request.add_header("Authorization", f"Bearer {token.reveal()}")
        for key, value in (headers or {}).items():
            request.add_header(key, value)
        try:
            with self._opener.open(request, timeout=self.options.connect_timeout_s) as response:
                status, raw = response.status, response.read(MAX_BODY_BYTES + 1)
        except urllib.error.HTTPError as exc:
            status, raw = exc.code, exc.read(MAX_BODY_BYTES + 1)
        except urllib.error.URLError as exc:
            reason = exc.reason
            if isinstance(reason, OSError):
                raise reason from None
            raise ConnectionError(str(reason)) from None
        except TimeoutError:
            raise TimeoutError("no answer") from None
        if len(raw) > MAX_BODY_BYTES:
            raise MalformedMessage("response body too large")
        try:
            parsed = json.loads(raw) if raw.strip() else None
        except ValueError:
            if status >= 400:
                return status, raw.decode("utf-8", "replace").strip()
            raise MalformedMessage(f"{method} {path}: response is not JSON") from None
        return status, parsed

    async def _request(
        self, method: str, path: str, body: Any = None, headers: dict[str, str] | None = None
    ) -> tuple[int, Any]:
        loop = asyncio.get_running_loop()
        return await loop.run_in_executor(
            None, lambda: self._request_sync(method, path, body, headers)
        )

    # --- RobotClient --------------------------------------------------------------------------

    async def _open(self) -> None:
        if self.options.token is not None and self.options.token_for(self.endpoint) is None:
            self.options.note(
                f"not sending the token to {self.endpoint.display}: tokens go only over "
                "https:// or to this machine"
            )
        status, body = await self._request("GET", "/pose")
        if status == 401:
            raise PermissionError(f"{self.endpoint.display} refused the token (HTTP 401)")
        if status != 200:
            raise ConnectionError(f"GET /pose answered HTTP {status}")
        self._set_pose(parse_pose(body.get("pose") if isinstance(body, dict) else None))

    async def _send(self, handle: GoalHandle) -> None:
        body = {"goal_id": handle.goal_id, "pose": pose_body(handle.goal.pose), "frame": "map"}
        headers = {"Idempotency-Key": handle.goal_id}
        delay = self.options.backoff_s
        for attempt in range(1, max(1, self.options.connect_attempts) + 1):
            try:
                status, reply = await self._request("POST", "/goals", body, headers)
                break
            except (OSError, ConnectionError, TimeoutError):
                if attempt >= self.options.connect_attempts or handle.done():
                    raise
                await asyncio.sleep(delay)  # same Idempotency-Key: the same goal, never two
                delay *= 2.0
        if status == 401:
            handle.finish(GoalStatus.FAILED, "the robot refused the token (HTTP 401)")
            return
        if status not in (200, 201):
            handle.finish(GoalStatus.FAILED, f"the robot refused the goal: HTTP {status} {reply}")
            return
        if not self._apply(handle, reply):
            return
        self._polls[handle.goal_id] = asyncio.get_running_loop().create_task(self._poll(handle))

    def _apply(self, handle: GoalHandle, body: Any) -> bool:
        """Report a state body; False once the goal has ended (or the body is malformed)."""
        try:
            status, pose, distance, message = parse_goal_state(body, handle.goal_id)
        except MalformedMessage as exc:
            handle.finish(GoalStatus.FAILED, f"malformed answer from the robot ({exc})")
            self._background(self._cancel_quietly(handle))
            return False
        if pose is not None:
            self._set_pose(pose)
        if status.terminal:
            handle.finish(status, message, pose=pose)
            return False
        handle.report(status, pose=pose, distance_remaining_m=distance, message=message or None)
        return True

    async def _poll(self, handle: GoalHandle) -> None:
        failures = 0
        while not handle.done():
            await asyncio.sleep(self.poll_s)
            if handle.done():
                return
            try:
                status, body = await self._request("GET", f"/goals/{handle.goal_id}")
            except (OSError, ConnectionError, TimeoutError, MalformedMessage) as exc:
                failures += 1
                if failures >= POLL_FAILURES:
                    handle.finish(
                        GoalStatus.FAILED,
                        f"lost the robot mid-goal ({exc}); it may still be moving",
                    )
                    self._connected = False
                    return
                continue
            failures = 0
            if status == 404:
                handle.finish(GoalStatus.FAILED, "the robot no longer knows this goal (HTTP 404)")
                return
            if status != 200 or not self._apply(handle, body):
                if status != 200:
                    handle.finish(GoalStatus.FAILED, f"GET /goals answered HTTP {status}")
                return

    async def _cancel(self, handle: GoalHandle) -> None:
        status, body = await self._request("DELETE", f"/goals/{handle.goal_id}")
        if status == 200:
            self._apply(handle, body)
        elif status == 404:
            handle.finish(GoalStatus.FAILED, "cancel: the robot does not know this goal")

    async def _shutdown(self) -> None:
        for task in self._polls.values():
            task.cancel()

    async def _localize(self, timeout_s: float) -> Pose2D | None:
        await self._ensure_connected()
        status, body = await self._request("GET", "/pose")
        if status != 200 or not isinstance(body, dict) or body.get("localization") is None:
            return None
        return parse_pose(body["localization"], "localization")

    async def _sim_true_pose(self) -> Pose2D:
        await self._ensure_connected()
        status, body = await self._request("GET", "/sim/true_pose")
        if status != 200 or not isinstance(body, dict):
            raise NotASimulator(f"{self.endpoint.display} is not a Vantage simulator")
        return parse_pose(body.get("pose"))

    async def _sim_reset(self, pose: Pose2D) -> None:
        await self._ensure_connected()
        status, _ = await self._request("POST", "/sim/reset", {"pose": pose_body(pose)})
        if status != 200:
            raise NotASimulator(f"{self.endpoint.display} is not a Vantage simulator")
        self._set_pose(pose)
