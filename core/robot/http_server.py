"""The JSON API of `http_api` in front of the simulated robot (`vantage robot-sim --http-port`).

A stdlib `ThreadingHTTPServer` on its own thread; every request is handed to the robot's asyncio
loop (`run_coroutine_threadsafe`), so the robot is only ever touched from its loop.
"""

from __future__ import annotations

import asyncio
import hmac
import json
import threading
from collections.abc import Callable
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any

from vantage.core.robot.frames import Pose2D
from vantage.core.robot.http_api import parse_pose, pose_body
from vantage.core.robot.messages import MalformedMessage
from vantage.core.robot.safety import Secret
from vantage.core.robot.sim_robot import SimGoal, SimulatedRobot

__all__ = ["SimHttpServer"]

MAX_REQUEST_BYTES = 64 * 1024


class SimHttpServer:
    """Serve the JSON API for `robot` (which runs on `loop`) on host:port (0: a free port)."""

    def __init__(
        self,
        robot: SimulatedRobot,
        loop: asyncio.AbstractEventLoop,
        *,
        host: str = "127.0.0.1",
        port: int = 8081,
        token: Secret | None = None,
        log: Callable[[str], None] | None = None,
    ) -> None:
        self.robot = robot
        self.loop = loop
        self.token = token
        self.log = log or (lambda text: None)
        self._bodies: dict[str, dict[str, float]] = {}  # idempotency key -> pose body
        api = self

        class Handler(BaseHTTPRequestHandler):
            server_version = "vantage-robot-sim"

            def log_message(self, format: str, *args: Any) -> None:  # noqa: A002 - stdlib name
                return  # requests are not logged (they could carry a token in a header)

            def do_GET(self) -> None:  # noqa: N802 - stdlib name
                api._handle(self, "GET")

            def do_POST(self) -> None:  # noqa: N802
                api._handle(self, "POST")

            def do_DELETE(self) -> None:  # noqa: N802
                api._handle(self, "DELETE")

        self._server = ThreadingHTTPServer((host, port), Handler)
        self._server.daemon_threads = True
        self.port = int(self._server.server_address[1])
        self._thread = threading.Thread(
            target=self._server.serve_forever, name="robot-sim-http", daemon=True
        )

    def start(self) -> int:
        self._thread.start()
        return self.port

    def stop(self) -> None:
        self._server.shutdown()
        self._server.server_close()
        self._thread.join(5.0)

    # --- requests -----------------------------------------------------------------------------

    def _on_loop(self, fn: Callable[[], Any]) -> Any:
        async def run() -> Any:
            return fn()

        return asyncio.run_coroutine_threadsafe(run(), self.loop).result(5.0)

    def _state(self, goal: SimGoal) -> dict[str, object]:
        pose = self.robot.odom_pose()
        return goal.as_dict(pose, self.robot.distance_remaining(goal))

    def _handle(self, request: BaseHTTPRequestHandler, method: str) -> None:
        try:
            status, body = self._route(request, method)
        except MalformedMessage as exc:
            status, body = 400, {"error": str(exc)}
        except Exception as exc:  # noqa: BLE001 - a simulator must answer, not hang
            status, body = 500, {"error": f"{type(exc).__name__}: {exc}"}
        data = (json.dumps(body) + "\n").encode()
        request.send_response(status)
        request.send_header("Content-Type", "application/json")
        request.send_header("Content-Length", str(len(data)))
        if status == 401:
            request.send_header("WWW-Authenticate", "Bearer")
        request.end_headers()
        request.wfile.write(data)

    def _authorized(self, request: BaseHTTPRequestHandler) -> bool:
        if self.token is None:
            return True
        given = request.headers.get("Authorization", "")
        return hmac.compare_digest(given.encode(), f"Bearer {self.token.reveal()}".encode())

    def _body(self, request: BaseHTTPRequestHandler) -> Any:
        length = int(request.headers.get("Content-Length") or 0)
        if length > MAX_REQUEST_BYTES:
            raise MalformedMessage("request body too large")
        raw = request.rfile.read(length) if length else b""
        try:
            return json.loads(raw) if raw else None
        except ValueError:
            raise MalformedMessage("request body is not JSON") from None

    def _route(self, request: BaseHTTPRequestHandler, method: str) -> tuple[int, Any]:
        if not self._authorized(request):
            return 401, {"error": "unauthorized"}
        path = request.path.split("?", 1)[0].rstrip("/")
        robot = self.robot
        if method == "GET" and path == "/pose":
            pose, loc = self._on_loop(lambda: (robot.odom_pose(), robot.localization()))
            return 200, {"pose": pose_body(pose), "frame": "map", "localization": pose_body(loc)}
        if method == "GET" and path == "/sim/true_pose":
            return 200, {"pose": pose_body(self._on_loop(robot.true_pose)), "frame": "map"}
        if method == "POST" and path == "/sim/reset":
            body = self._body(request)
            pose = parse_pose(body.get("pose") if isinstance(body, dict) else None)
            self._on_loop(lambda: robot.reset(pose))
            return 200, {"success": True}
        if method == "POST" and path == "/goals":
            return self._post_goal(request)
        if path.startswith("/goals/") and method in ("GET", "DELETE"):
            goal_id = path[len("/goals/") :]

            def act() -> dict[str, object] | None:
                goal = robot.goals.get(goal_id)
                if goal is None:
                    return None
                if method == "DELETE":
                    robot.cancel(goal_id, "canceled over the JSON API")
                return self._state(goal)

            state = self._on_loop(act)
            return (404, {"error": f"no goal {goal_id!r}"}) if state is None else (200, state)
        return 404, {"error": f"no route {method} {path}"}

    def _post_goal(self, request: BaseHTTPRequestHandler) -> tuple[int, Any]:
        key = (request.headers.get("Idempotency-Key") or "").strip()
        if not key:
            return 400, {"error": "missing Idempotency-Key header"}
        body = self._body(request)
        if not isinstance(body, dict):
            raise MalformedMessage("goal: expected a JSON object")
        if body.get("goal_id", key) != key:
            return 400, {"error": "goal_id differs from the Idempotency-Key"}
        if body.get("frame", "map") != "map":
            return 400, {"error": "goals are taken in the map frame only"}
        pose = parse_pose(body.get("pose"))
        pose_key = pose_body(pose)
        known = self._bodies.get(key)
        if known is not None and known != pose_key:
            return 409, {"error": f"Idempotency-Key {key!r} was used for another goal"}
        self._bodies[key] = pose_key

        def submit() -> tuple[bool, dict[str, object]]:
            existed = key in self.robot.goals
            goal = self.robot.submit(key, Pose2D(pose.x, pose.y, pose.yaw_deg), "http")
            return existed, self._state(goal)

        existed, state = self._on_loop(submit)
        if not existed:
            self.log(f"goal {key[:8]} over HTTP to ({pose.x:.2f}, {pose.y:.2f})")
        return (200 if existed else 201), state
