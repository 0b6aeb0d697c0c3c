"""`ws://` / `wss://`: a robot behind rosbridge_server (rosbridge v2 protocol), e.g. ROS 2 + Nav2.

The goal goes as Nav2's `NavigateToPose` action (`send_action_goal` with `feedback: true`,
answered by `action_feedback` and one `action_result`; `cancel_action_goal` stops it). Where no
action server answers it goes as a `PoseStamped` on `/goal_pose` (ROS 1: `/move_base_simple/goal`),
followed on the navigator's status topic (`/navigate_to_pose/_action/status`, ROS 1
`/move_base/status`) or, lacking that, on the reported pose (`/amcl_pose`, else `/odom`) within
Nav2's default goal tolerances. Which path: `mode=auto` (default) asks rosapi's
`/rosapi/action_servers`; if rosapi does not answer either, the action goal is tried and, with no
feedback or result within `ack_timeout` seconds, cancelled and replaced by the topic goal.

URL query options (all optional): `mode=auto|action|topic`, `ros=2|1` (type spellings and topic
defaults), `action=/navigate_to_pose`, `goal_topic=/goal_pose`, `odom=/odom`,
`localization=/amcl_pose`, `status_topic=...`, `frame=map`, `ack_timeout=3`,
`arrive_xy=0.25`, `arrive_yaw=14.3` (metres, degrees). They are not sent to the server.

Two facts about rosbridge_suite (2.1.0, checked in its source) shape this client:
- its server handles one connection's messages one at a time, and by default
  (`send_action_goals_in_new_thread: false`) a `send_action_goal` occupies that queue until the
  goal ends, so a `cancel_action_goal` on the same connection would wait for the goal to finish.
  Its goal table is shared by all connections, so every cancel is also sent over a second,
  short-lived connection;
- a goal the action server rejects, or an action with no server, is never answered; only the
  goal's deadline ends it here.
"""

from __future__ import annotations

import asyncio
import contextlib
import itertools
import json
import math
import time
from typing import Any

from websockets.asyncio.client import ClientConnection
from websockets.asyncio.client import connect as ws_connect
from websockets.exceptions import ConnectionClosed

from vantage.core.robot import messages as m
from vantage.core.robot.client import NotASimulator, RobotClient
from vantage.core.robot.frames import Pose2D
from vantage.core.robot.goals import GoalHandle, GoalStatus
from vantage.core.robot.safety import ClientOptions, Endpoint, EndpointError

__all__ = ["RosbridgeClient"]

QUERY_KEYS = frozenset(
    {"mode", "ros", "action", "goal_topic", "odom", "localization", "status_topic", "frame",
     "ack_timeout", "arrive_xy", "arrive_yaw"}
)  # fmt: skip
MAX_MESSAGE_BYTES = 16 << 20  # a status array of a busy navigator stays far below
ROSAPI_TIMEOUT_S = 2.0
CANCEL_ALL = {"goal_info": {"goal_id": {"uuid": [0] * 16}, "stamp": {"sec": 0, "nanosec": 0}}}


class RosbridgeClient(RobotClient):
    """A `RobotClient` speaking rosbridge v2 over one WebSocket (see the module docstring)."""

    def __init__(self, endpoint: Endpoint, options: ClientOptions) -> None:
        q = endpoint.query
        unknown = sorted(set(q) - QUERY_KEYS)
        if unknown:
            raise EndpointError(
                f"unknown rosbridge option(s) {', '.join(unknown)} in {endpoint.display}; known: "
                + ", ".join(sorted(QUERY_KEYS))
            )
        self.ros1 = q.get("ros", "2") == "1"
        self.types = m.Types(ros1=self.ros1)
        self.mode = q.get("mode", "topic" if self.ros1 else "auto")
        if self.mode not in ("auto", "action", "topic"):
            raise EndpointError(f"mode must be auto, action or topic, got {self.mode!r}")
        self.action = q.get("action", "/navigate_to_pose")
        self.goal_topic = q.get(
            "goal_topic", "/move_base_simple/goal" if self.ros1 else "/goal_pose"
        )
        self.odom_topic = q.get("odom", "/odom")
        self.localization_topic = q.get("localization", "/amcl_pose")
        self.status_topic = q.get(
            "status_topic", "/move_base/status" if self.ros1 else f"{self.action}/_action/status"
        )
        self.frame = q.get("frame", "map")
        try:
            self.ack_timeout_s = float(q.get("ack_timeout", 3.0))
            # Nav2's default goal checker: xy_goal_tolerance 0.25 m, yaw_goal_tolerance 0.25 rad.
            self.arrive_xy_m = float(q.get("arrive_xy", 0.25))
            self.arrive_yaw_deg = float(q.get("arrive_yaw", math.degrees(0.25)))
        except ValueError as exc:
            raise EndpointError(f"{endpoint.display}: {exc}") from None
        super().__init__(endpoint, options)
        self._ws: ClientConnection | None = None
        self._reader: asyncio.Task[None] | None = None
        self._ids = itertools.count(1)
        self._pending: dict[str, asyncio.Future[tuple[bool, Any]]] = {}
        self._resolved_mode: str | None = None if self.mode == "auto" else self.mode
        self._goal_modes: dict[str, str] = {}
        self._acked: set[str] = set()
        self._feedback_at = 0.0
        self._subscribed: set[str] = set()
        self._advertised: set[str] = set()
        self._localization: tuple[float, Pose2D] | None = None
        self._localization_event = asyncio.Event()
        self._pose_by_topic: dict[str, tuple[float, Pose2D]] = {}
        self._topic_goal: GoalHandle | None = None
        self._topic_goal_key: Any = None
        self._topic_published_at = 0.0
        self._status_seen: set[Any] = set()
        self._status_heard = False
        self._status_event = asyncio.Event()
        self._still_since: tuple[float, Pose2D] | None = None

    # --- the connection ---------------------------------------------------------------------

    def _headers(self) -> dict[str, str]:
        token = self.options.token_for(self.endpoint)
        if token is None and self.options.token is not None:
            self.options.note(
                f"not sending the token to {self.endpoint.display}: tokens go only over wss:// "
                "or to this machine"
            )
        return {} if token is None else {"Authorization": f"Bearer {token.reveal()}"}

    async def _dial(self) -> ClientConnection:
        return await ws_connect(
            self.endpoint.display,  # without our query options
            additional_headers=self._headers(),
            open_timeout=self.options.connect_timeout_s,
            close_timeout=2.0,
            ping_interval=5.0,  # a robot that vanishes (Wi-Fi gone) is noticed within ~10 s
            ping_timeout=5.0,
            max_size=MAX_MESSAGE_BYTES,
            compression=None,
            proxy=None,  # robots are on the local network, never behind an HTTP proxy
        )

    async def _open(self) -> None:
        ws = await self._dial()
        self._ws = ws
        self._subscribed.clear()
        self._advertised.clear()
        self._resolved_mode = None if self.mode == "auto" else self.mode
        self._reader = asyncio.get_running_loop().create_task(self._read(ws))
        await self._subscribe(self.odom_topic, self.types.odometry, throttle_ms=100)

    async def _shutdown(self) -> None:
        ws, self._ws = self._ws, None
        if ws is not None:
            await ws.close()
        if self._reader is not None:
            try:
                await asyncio.wait_for(self._reader, 3.0)
            except (TimeoutError, asyncio.CancelledError, Exception):  # noqa: BLE001
                self._reader.cancel()

    async def _send_json(self, message: dict[str, Any]) -> None:
        ws = self._ws
        if ws is None:
            raise ConnectionError("not connected")
        await ws.send(json.dumps(message))

    async def _subscribe(self, topic: str, kind: str, throttle_ms: int = 0) -> None:
        if topic in self._subscribed:
            return
        self._subscribed.add(topic)
        await self._send_json(
            {"op": "subscribe", "id": f"vantage:{topic}", "topic": topic, "type": kind,
             "throttle_rate": throttle_ms}
        )  # fmt: skip

    async def _advertise(self, topic: str, kind: str) -> None:
        if topic in self._advertised:
            return
        self._advertised.add(topic)
        await self._send_json({"op": "advertise", "id": f"vantage:{topic}", "topic": topic,
                               "type": kind})  # fmt: skip

    async def _call(self, service: str, kind: str, args: Any, timeout: float) -> tuple[bool, Any]:
        ident = f"vantage:{service}:{next(self._ids)}"
        future: asyncio.Future[tuple[bool, Any]] = asyncio.get_running_loop().create_future()
        self._pending[ident] = future
        try:
            await self._send_json(
                {"op": "call_service", "id": ident, "service": service, "type": kind,
                 "args": args}
            )  # fmt: skip
            return await asyncio.wait_for(future, timeout)
        finally:
            self._pending.pop(ident, None)

    # --- reading ----------------------------------------------------------------------------

    async def _read(self, ws: ClientConnection) -> None:
        reason = "closed by the robot"
        try:
            async for raw in ws:
                try:
                    message = json.loads(raw)
                    if not isinstance(message, dict):
                        raise m.MalformedMessage("not a JSON object")
                    self._dispatch(message)
                except (ValueError, UnicodeDecodeError) as exc:  # MalformedMessage included
                    what = str(exc) if isinstance(exc, m.MalformedMessage) else "not JSON"
                    self._malformed(what)
        except ConnectionClosed as exc:
            reason = f"closed: {exc}" if exc.rcvd is not None else "the connection dropped"
        except Exception as exc:  # noqa: BLE001 - never let the reader die silently
            reason = f"read error: {exc}"
        finally:
            if self._ws is ws:
                self._ws = None
                self._lost(reason)

    def _lost(self, reason: str) -> None:
        in_flight = [h for h in self._active_handles() if h.goal_id in self._sent]
        for future in self._pending.values():
            if not future.done():
                future.set_exception(ConnectionError(f"connection lost ({reason})"))
        self._connected = False
        if not in_flight or self._closed:
            self._connection_lost(reason)  # ends the goals in flight: "may still be moving"
            return
        # The goals end once the cancel has been tried, saying whether it went.
        self._background(self._cancel_after_drop(in_flight, reason))

    async def _cancel_after_drop(self, handles: list[GoalHandle], reason: str) -> None:
        """Send a cancel over a new connection, then end the goals saying whether it went: the
        result must not promise a cancel that could not be sent (a review found the two lines
        contradicting each other)."""
        outcome = "could not reconnect to send a cancel: the robot may still be moving"
        try:
            ws = await asyncio.wait_for(self._dial(), self.options.connect_timeout_s)
        except Exception:  # noqa: BLE001 - best effort; the goal's message says it
            ws = None
        try:
            if ws is not None:
                try:
                    for handle in handles:
                        for message in self._cancel_messages(handle):
                            await ws.send(json.dumps(message))
                    outcome = "a cancel was sent over a new connection"
                except Exception:  # noqa: BLE001
                    outcome = (
                        "sending a cancel over a new connection failed: the robot may still be "
                        "moving"
                    )
                finally:
                    await ws.close()
        finally:
            self.options.note(outcome)
            for handle in handles:
                handle.finish(GoalStatus.FAILED, f"connection lost mid-goal ({reason}); {outcome}")
            self._connection_lost(reason)

    def _malformed(self, what: str) -> None:
        in_flight = [h for h in self._active_handles() if h.goal_id in self._sent]
        if not in_flight:
            self.options.note(f"ignored a malformed message from the robot: {what}")
            return
        for handle in in_flight:
            handle.finish(
                GoalStatus.FAILED, f"malformed message from the robot ({what}); a cancel was sent"
            )
            self._background(self._cancel_quietly(handle))

    def _dispatch(self, msg: dict[str, Any]) -> None:
        op = msg.get("op")
        if op == "publish":
            self._on_publish(str(msg.get("topic")), msg.get("msg"))
        elif op == "action_feedback":
            self._on_feedback(msg)
        elif op == "action_result":
            self._on_result(msg)
        elif op == "service_response":
            future = self._pending.get(str(msg.get("id")))
            if future is not None and not future.done():
                future.set_result((bool(msg.get("result", True)), msg.get("values")))
        elif op == "status":
            self._on_status(msg)

    def _on_status(self, msg: dict[str, Any]) -> None:
        level, text, ident = msg.get("level"), str(msg.get("msg", "")), msg.get("id")
        future = self._pending.get(str(ident))
        if future is not None and level == "error" and not future.done():
            future.set_result((False, text))
            return
        handle = self._handle(ident)
        if handle is not None and level == "error":
            handle.finish(GoalStatus.FAILED, f"rosbridge: {text}")
            return
        if level in ("error", "warning"):
            self.options.note(f"rosbridge {level}: {text}")

    def _on_publish(self, topic: str, body: Any) -> None:
        now = time.monotonic()
        if topic == self.status_topic:
            self._on_status_array(body)
            return
        if topic not in (self.odom_topic, self.localization_topic):
            return
        pose = m.pose_from_message(body, topic)
        self._pose_by_topic[topic] = (now, pose)
        if topic == self.localization_topic:
            self._localization = (now, pose)
            self._localization_event.set()
        elif now - self._feedback_at > 1.0:  # odometry only when no feedback is coming
            self._set_pose(pose)
        self._check_arrival(now)

    def _on_feedback(self, msg: dict[str, Any]) -> None:
        handle = self._handle(msg.get("id"))
        if handle is None:
            return
        values = msg.get("values")
        pose = None
        if isinstance(values, dict) and "current_pose" in values:
            pose = m.pose_from_message(values["current_pose"], "current_pose")
        distance = None
        if isinstance(values, dict) and "distance_remaining" in values:
            distance = m.number_field(values, "distance_remaining", "values")
        if pose is None and distance is None:
            raise m.MalformedMessage("action_feedback: no current_pose or distance_remaining")
        self._acked.add(handle.goal_id)
        if pose is not None:
            self._feedback_at = time.monotonic()
            self._set_pose(pose)
        handle.report(GoalStatus.ACTIVE, pose=pose, distance_remaining_m=distance)

    def _on_result(self, msg: dict[str, Any]) -> None:
        handle = self._handle(msg.get("id"))
        if handle is None:
            return
        self._acked.add(handle.goal_id)
        ok = msg.get("result")
        values = msg.get("values")
        if not isinstance(ok, bool):
            raise m.MalformedMessage("action_result: 'result' is not a boolean")
        if not ok:
            text = values if isinstance(values, str) else json.dumps(values)
            refused = GoalStatus.REJECTED if "reject" in text.lower() else GoalStatus.FAILED
            handle.finish(refused, f"the robot could not run the goal: {text}")
            return
        code = msg.get("status")
        if code is None and isinstance(values, dict):  # older bridges put it in values
            code = values.get("status")
        if isinstance(code, bool) or not isinstance(code, int):
            raise m.MalformedMessage("action_result: 'status' is not an integer")
        status = m.ACTION_STATUS.get(code)
        if status is None or not status.terminal:
            handle.finish(GoalStatus.FAILED, f"action result with status code {code}")
            return
        detail = ""
        if isinstance(values, dict) and values.get("error_code"):
            detail = f" (error {values.get('error_code')}: {values.get('error_msg', '')})"
        handle.finish(status, f"NavigateToPose {status.value}{detail}")

    # --- the topic path: status array and arrival by pose -------------------------------------

    def _status_entries(self, body: Any) -> list[tuple[Any, int]]:
        if not isinstance(body, dict) or not isinstance(body.get("status_list"), list):
            raise m.MalformedMessage(f"{self.status_topic}: no status_list")
        out = []
        for item in body["status_list"]:
            if not isinstance(item, dict):
                raise m.MalformedMessage(f"{self.status_topic}: a status is not an object")
            if self.ros1:
                key = json.dumps(item.get("goal_id", {}).get("id"))
            else:
                key = json.dumps(item.get("goal_info", {}).get("goal_id", {}).get("uuid"))
            code = item.get("status")
            if isinstance(code, bool) or not isinstance(code, int):
                raise m.MalformedMessage(f"{self.status_topic}: status is not an integer")
            out.append((key, code))
        return out

    def _on_status_array(self, body: Any) -> None:
        entries = self._status_entries(body)
        self._status_heard = True
        self._status_event.set()
        handle = self._topic_goal
        if handle is not None and not handle.done():
            if self._topic_goal_key is None:
                fresh = [k for k, _ in entries if k not in self._status_seen]
                if fresh:
                    self._topic_goal_key = fresh[-1]
            for key, code in entries:
                if key == self._topic_goal_key:
                    table = m.ROS1_ACTION_STATUS if self.ros1 else m.ACTION_STATUS
                    status = table.get(code)
                    if status is not None and status.terminal:
                        pose = self._progress_pose(time.monotonic())
                        handle.finish(status, f"navigator status: {status.value}", pose=pose)
                    elif status is not None:
                        handle.report(status)
        self._status_seen.update(k for k, _ in entries)

    def _progress_pose(self, now: float) -> Pose2D | None:
        """The newest pose of /amcl_pose and /odom (progress shown while driving)."""
        seen = [v for v in self._pose_by_topic.values() if now - v[0] < 5.0]
        return max(seen, key=lambda v: v[0])[1] if seen else None

    def _arrival_pose(self, now: float) -> Pose2D | None:
        """The localiser's pose (map frame) when it is publishing, else odometry."""
        for topic in (self.localization_topic, self.odom_topic):
            seen = self._pose_by_topic.get(topic)
            if seen is not None and now - seen[0] < 5.0:
                return seen[1]
        return None

    def _check_arrival(self, now: float) -> None:
        handle = self._topic_goal
        if handle is None or handle.done():
            return
        shown = self._progress_pose(now)
        pose = self._arrival_pose(now)
        if shown is None or pose is None:
            return
        goal = handle.goal.pose
        handle.report(pose=shown, distance_remaining_m=shown.distance_to(goal))
        if self._status_heard and self._topic_goal_key is not None:
            return  # the navigator's status decides
        if now - self._topic_published_at < 2.0:
            return  # give the status topic a chance first
        still = self._still_since
        if still is None or still[1].distance_to(pose) > 0.01:
            self._still_since = (now, pose)
            return
        near = pose.distance_to(goal) <= self.arrive_xy_m
        aligned = abs(pose.yaw_error_deg(goal)) <= self.arrive_yaw_deg
        if near and aligned and now - still[0] >= 1.0:
            handle.finish(
                GoalStatus.SUCCEEDED,
                f"at the goal by its reported pose (within {self.arrive_xy_m:g} m, "
                f"{self.arrive_yaw_deg:g} deg; no navigator status)",
                pose=pose,
            )

    # --- goals ------------------------------------------------------------------------------

    async def _choose_mode(self) -> str:
        if self._resolved_mode is not None:
            return self._resolved_mode
        try:
            ok, values = await self._call(
                "/rosapi/action_servers", self.types.action_servers, {}, ROSAPI_TIMEOUT_S
            )
        except (TimeoutError, ConnectionError):
            ok, values = False, None
        if ok and isinstance(values, dict) and isinstance(values.get("action_servers"), list):
            names = {str(n).rstrip("/") for n in values["action_servers"]}
            mode = "action" if self.action.rstrip("/") in names else "topic"
            if mode == "topic":
                self.options.note(
                    f"no {self.action} action server listed by rosapi: publishing the goal on "
                    f"{self.goal_topic}"
                )
        else:
            mode = "probe"
        self._resolved_mode = mode
        return mode

    async def _send(self, handle: GoalHandle) -> None:
        mode = await self._choose_mode()
        if mode == "topic":
            await self._send_topic_goal(handle)
            return
        self._goal_modes[handle.goal_id] = "action"
        await self._send_json(
            {
                "op": "send_action_goal",
                "id": handle.goal_id,
                "action": self.action,
                "action_type": self.types.navigate_to_pose,
                "args": m.navigate_to_pose_goal(handle.goal.pose, self.frame),
                "feedback": True,
            }
        )
        if mode == "probe":
            asyncio.get_running_loop().call_later(
                self.ack_timeout_s, lambda: self._background(self._probe_expired(handle))
            )

    async def _probe_expired(self, handle: GoalHandle) -> None:
        if handle.done() or handle.goal_id in self._acked or self._ws is None:
            if handle.goal_id in self._acked:
                self._resolved_mode = "action"
            return
        # No action server answered: withdraw the goal (a late server must not act on it), then
        # send it the other way, once.
        for message in self._cancel_messages(handle):
            await self._send_json(message)
        self._resolved_mode = "topic"
        self.options.note(
            f"no {self.action} action server answered within {self.ack_timeout_s:g} s: "
            f"publishing the goal on {self.goal_topic}"
        )
        await self._send_topic_goal(handle)

    async def _send_topic_goal(self, handle: GoalHandle) -> None:
        self._goal_modes[handle.goal_id] = "topic"
        if self.status_topic not in self._subscribed:
            # Learn the goals the navigator already knows before adding ours, so that the
            # first new entry in its status list is ours.
            self._status_event.clear()
            await self._subscribe(self.status_topic, self.types.goal_status_array)
            # No status topic: arrival is then judged by the reported pose.
            with contextlib.suppress(TimeoutError):
                await asyncio.wait_for(self._status_event.wait(), 1.0)
        await self._subscribe(self.localization_topic, self.types.pose_with_covariance, 200)
        await self._advertise(self.goal_topic, self.types.pose_stamped)
        self._topic_goal = handle
        self._topic_goal_key = None
        self._still_since = None
        self._topic_published_at = time.monotonic()
        msg = m.pose_stamped(handle.goal.pose, self.frame, ros1=self.ros1)
        await self._send_json({"op": "publish", "topic": self.goal_topic, "msg": msg})
        handle.report(GoalStatus.ACCEPTED, message=f"published on {self.goal_topic}")

    def _cancel_messages(self, handle: GoalHandle) -> list[dict[str, Any]]:
        if self._goal_modes.get(handle.goal_id) == "topic":
            return []
        return [{"op": "cancel_action_goal", "id": handle.goal_id, "action": self.action}]

    async def _cancel(self, handle: GoalHandle) -> None:
        if self._goal_modes.get(handle.goal_id) == "topic":
            await self._cancel_topic_goal(handle)
            return
        for message in self._cancel_messages(handle):
            if self._ws is not None:
                await self._send_json(message)
        # The same cancel over a second connection: a default rosbridge_server reads this
        # connection's messages only after the running goal (see the module docstring).
        try:
            ws = await asyncio.wait_for(self._dial(), self.options.connect_timeout_s)
        except Exception:  # noqa: BLE001 - the first cancel may still do it
            return
        try:
            for message in self._cancel_messages(handle):
                await ws.send(json.dumps(message))
        finally:
            await ws.close()

    async def _cancel_topic_goal(self, handle: GoalHandle) -> None:
        if self.ros1:
            await self._advertise("/move_base/cancel", "actionlib_msgs/GoalID")
            await self._send_json({"op": "publish", "topic": "/move_base/cancel", "msg": {}})
            return
        ok, values = await self._call(
            f"{self.action}/_action/cancel_goal", "action_msgs/srv/CancelGoal", CANCEL_ALL,
            self.options.cancel_timeout_s,
        )  # fmt: skip
        if ok and isinstance(values, dict) and values.get("return_code") in (0, 2):
            handle.finish(GoalStatus.CANCELED, "canceled through the action's cancel service")

    # --- localisation and the simulator's extras -----------------------------------------------

    async def _localize(self, timeout_s: float) -> Pose2D | None:
        await self._ensure_connected()
        asked = time.monotonic()
        self._localization_event.clear()
        await self._subscribe(self.localization_topic, self.types.pose_with_covariance, 200)
        deadline = asked + timeout_s
        while True:
            seen = self._localization
            if seen is not None and seen[0] >= asked:
                return seen[1]
            left = deadline - time.monotonic()
            if left <= 0:
                return None
            self._localization_event.clear()
            try:
                await asyncio.wait_for(self._localization_event.wait(), left)
            except TimeoutError:
                return None

    async def _sim_call(self, service: str, args: Any) -> Any:
        await self._ensure_connected()
        try:
            ok, values = await self._call(service, "vantage_sim/srv/Sim", args, 5.0)
        except TimeoutError:
            ok, values = False, "no answer"
        if not ok:
            raise NotASimulator(
                f"{self.endpoint.display} is not a Vantage simulator ({service}: {values})"
            )
        return values

    async def _sim_true_pose(self) -> Pose2D:
        values = await self._sim_call("/sim/true_pose", {})
        return m.pose_from_message(values.get("pose") if isinstance(values, dict) else None)

    async def _sim_reset(self, pose: Pose2D) -> None:
        await self._sim_call("/sim/reset", {"pose": m.pose_stamped(pose, self.frame)})
        self._set_pose(pose)
