"""A rosbridge v2 server in front of the simulated robot (`vantage robot-sim`).

It speaks the wire protocol of rosbridge_suite (ROSBRIDGE_PROTOCOL.md, ROS 2 branch, 2.1.0), so
third-party rosbridge clients (roslibpy, roslibjs) drive it as they would a ROS robot running
`rosbridge_server` and Nav2:

- topics: `subscribe` / `unsubscribe` (with `throttle_rate`), `advertise` / `unadvertise`,
  `publish`. Published here: `/odom` (`nav_msgs/msg/Odometry`, what the robot believes),
  `/amcl_pose` (`geometry_msgs/msg/PoseWithCovarianceStamped`, the localiser's fix),
  `/navigate_to_pose/_action/status` (`action_msgs/msg/GoalStatusArray`), ROS 1's
  `/move_base/status` (`actionlib_msgs/GoalStatusArray`), and, **simulator only**,
  `/sim/true_pose` (`geometry_msgs/msg/PoseStamped`). Goals are taken from `/goal_pose` (ROS 2)
  and `/move_base_simple/goal` (ROS 1), `geometry_msgs/(msg/)PoseStamped` in either spelling;
  `/move_base/cancel` (`actionlib_msgs/GoalID`) cancels.
- services (`call_service` -> `service_response` {`values`, `result`}): `/rosapi/action_servers`
  (`rosapi_msgs/srv/GetActionServers`), `/rosapi/topics`, the action's
  `/navigate_to_pose/_action/cancel_goal` (`action_msgs/srv/CancelGoal`), and, **simulator
  only**, `/sim/true_pose` and `/sim/reset`.
- the action `/navigate_to_pose` (`nav2_msgs/action/NavigateToPose`): `send_action_goal`
  {`id`, `action`, `action_type`, `args`, `feedback`} -> `action_feedback` {`id`, `action`,
  `values`} while it runs -> `action_result` {`id`, `action`, `values`, `status`, `result`};
  `cancel_action_goal` {`id`, `action`}. As in rosbridge_suite, goals are known by the `id` of
  their `send_action_goal` across connections (its goal table is shared), a goal keeps running
  when the connection that sent it drops, and a failed goal is answered the way its failure
  path answers: `result` false, `status` 0, `values` the error text. Without an action server
  (`no_action`) a goal gets no answer at all, as from rosbridge with Nav2 down.
- anything else (an unknown op, a message that is not JSON) gets a `status` message
  {`level`: "error", `msg`, `id`} and is otherwise ignored.

A bearer token, when configured, is checked on the WebSocket handshake (`Authorization: Bearer
...`); rosbridge_server has no such check of its own (a TLS proxy in front of it does that job).
"""

from __future__ import annotations

import asyncio
import hmac
import http
import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from websockets.asyncio.server import Server, ServerConnection, serve
from websockets.datastructures import Headers
from websockets.exceptions import ConnectionClosed
from websockets.http11 import Request, Response

from vantage.core.robot import messages as m
from vantage.core.robot.frames import Pose2D
from vantage.core.robot.goals import GoalStatus
from vantage.core.robot.safety import Secret
from vantage.core.robot.sim_robot import SimGoal, SimulatedRobot

__all__ = ["ACTION_NAME", "RosbridgeSimServer", "TOPICS"]

ACTION_NAME = "/navigate_to_pose"
ACTION_TYPE = "nav2_msgs/action/NavigateToPose"
STATUS_TOPIC = "/navigate_to_pose/_action/status"
ROS1_STATUS_TOPIC = "/move_base/status"
GOAL_TOPICS = ("/goal_pose", "/move_base_simple/goal")
CANCEL_SERVICE = "/navigate_to_pose/_action/cancel_goal"

TOPICS: dict[str, str] = {
    "/odom": "nav_msgs/msg/Odometry",
    "/amcl_pose": "geometry_msgs/msg/PoseWithCovarianceStamped",
    "/sim/true_pose": "geometry_msgs/msg/PoseStamped",
    STATUS_TOPIC: "action_msgs/msg/GoalStatusArray",
    ROS1_STATUS_TOPIC: "actionlib_msgs/GoalStatusArray",
    "/goal_pose": "geometry_msgs/msg/PoseStamped",
    "/move_base_simple/goal": "geometry_msgs/msg/PoseStamped",
    "/move_base/cancel": "actionlib_msgs/GoalID",
}
SERVICES: dict[str, str] = {
    "/rosapi/action_servers": "rosapi_msgs/srv/GetActionServers",
    "/rosapi/topics": "rosapi_msgs/srv/Topics",
    CANCEL_SERVICE: "action_msgs/srv/CancelGoal",
    "/sim/true_pose": "vantage_sim/srv/TruePose",
    "/sim/reset": "vantage_sim/srv/Reset",
}
# Wall rates (Hz) of what is published while someone subscribes.
RATES = {"/odom": 20.0, "/amcl_pose": 2.0, "/sim/true_pose": 10.0, STATUS_TOPIC: 1.0,
         ROS1_STATUS_TOPIC: 1.0}  # fmt: skip
MAX_MESSAGE_BYTES = 1 << 20


@dataclass
class _Subscription:
    topic: str
    sub_id: str | None
    throttle_s: float
    last_sent: float = 0.0


@dataclass
class _Client:
    ws: ServerConnection
    subscriptions: list[_Subscription] = field(default_factory=list)
    advertised: dict[str, str] = field(default_factory=dict)
    goals: dict[str, bool] = field(default_factory=dict)  # goal id -> feedback wanted
    closed: bool = False
    outbox: asyncio.Queue[str] = field(default_factory=asyncio.Queue)  # sent in order


def _status_msg(msg: str, level: str = "error", ident: Any = None) -> dict[str, Any]:
    out: dict[str, Any] = {"op": "status", "level": level, "msg": msg}
    if ident is not None:
        out["id"] = ident
    return out


class RosbridgeSimServer:
    """The WebSocket server; `start()` binds, `stop()` closes every connection.

    Args:
        robot: the simulated robot (it is started and stopped with the server).
        host, port: where to listen (port 0: a free port, see `port` after `start`).
        token: when given, the handshake must carry `Authorization: Bearer <token>`.
        log: called with one-line events (connections, goals), e.g. to print to stderr.
    """

    def __init__(
        self,
        robot: SimulatedRobot,
        *,
        host: str = "127.0.0.1",
        port: int = 9090,
        token: Secret | None = None,
        log: Callable[[str], None] | None = None,
    ) -> None:
        self.robot = robot
        self.host = host
        self.port = port
        self.token = token
        self.log = log or (lambda text: None)
        self.clients: list[_Client] = []
        self._server: Server | None = None
        self._topic_goals = 0
        self._last_publish: dict[str, float] = {}
        self._status_dirty = False

    # --- lifecycle ----------------------------------------------------------------------------

    async def start(self) -> int:
        self.robot.tick_listeners.append(self._on_tick)
        self.robot.start()
        self._server = await serve(
            self._serve,
            self.host,
            self.port,
            process_request=self._check_token,
            max_size=MAX_MESSAGE_BYTES,
            compression=None,
            close_timeout=2.0,
        )
        sockets = list(self._server.sockets)
        self.port = int(sockets[0].getsockname()[1])
        return self.port

    async def stop(self) -> None:
        if self._server is not None:
            self._server.close()
            await self._server.wait_closed()
            self._server = None
        await self.robot.stop()

    def _check_token(self, connection: ServerConnection, request: Request) -> Response | None:
        if self.token is None:
            return None
        given = request.headers.get("Authorization", "")
        expected = f"Bearer {self.token.reveal()}"
        if hmac.compare_digest(given.encode(), expected.encode()):
            return None
        self.log("refused a connection without the right bearer token")
        return Response(
            http.HTTPStatus.UNAUTHORIZED.value,
            "Unauthorized",
            Headers([("WWW-Authenticate", "Bearer"), ("Content-Length", "13")]),
            b"unauthorized\n",
        )

    # --- one connection -----------------------------------------------------------------------

    async def _serve(self, ws: ServerConnection) -> None:
        client = _Client(ws)
        self.clients.append(client)
        self.log(f"client connected from {ws.remote_address[0]}")
        writer = asyncio.get_running_loop().create_task(self._write(client))
        try:
            async for raw in ws:
                await self._on_message(client, raw)
        except ConnectionClosed:
            pass
        finally:
            client.closed = True
            writer.cancel()
            self.clients.remove(client)
            self.log("client disconnected")

    async def _write(self, client: _Client) -> None:
        # One writer per connection: messages leave in the order they were queued (a last
        # feedback before its result, a service response after the messages before it).
        try:
            while not client.closed:
                text = await client.outbox.get()
                await client.ws.send(text)
        except ConnectionClosed:
            client.closed = True

    async def _send(self, client: _Client, message: dict[str, Any]) -> None:
        self._send_soon(client, message)

    def _send_soon(self, client: _Client, message: dict[str, Any] | str) -> None:
        if not client.closed:
            client.outbox.put_nowait(message if isinstance(message, str) else json.dumps(message))

    async def _on_message(self, client: _Client, raw: str | bytes) -> None:
        try:
            msg = json.loads(raw)
        except (ValueError, UnicodeDecodeError):
            await self._send(client, _status_msg("Could not parse message: not JSON"))
            return
        if not isinstance(msg, dict) or "op" not in msg:
            await self._send(client, _status_msg("Received a message without an op"))
            return
        op, ident = msg["op"], msg.get("id")
        handler = {
            "subscribe": self._subscribe,
            "unsubscribe": self._unsubscribe,
            "advertise": self._advertise,
            "unadvertise": self._unadvertise,
            "publish": self._publish,
            "call_service": self._call_service,
            "send_action_goal": self._send_action_goal,
            "cancel_action_goal": self._cancel_action_goal,
            "set_level": self._ignore,
        }.get(op)
        if handler is None:
            await self._send(client, _status_msg(f"Unknown operation: {op}", ident=ident))
            return
        try:
            await handler(client, msg)
        except (KeyError, TypeError, ValueError) as exc:
            await self._send(client, _status_msg(f"{op}: {exc}", ident=ident))

    async def _ignore(self, client: _Client, msg: dict[str, Any]) -> None:
        return None

    # --- topics -------------------------------------------------------------------------------

    async def _subscribe(self, client: _Client, msg: dict[str, Any]) -> None:
        topic = str(msg["topic"])
        wanted = msg.get("type")
        known = TOPICS.get(topic)
        if known is None and not wanted:
            raise ValueError(
                f"Cannot infer topic type for topic {topic} as it is not yet advertised"
            )
        if known is not None and wanted and not m.same_type(str(wanted), known):
            raise ValueError(f"{topic} already established with type {known}, not {wanted}")
        throttle = float(msg.get("throttle_rate") or 0) / 1000.0
        client.subscriptions.append(_Subscription(topic, msg.get("id"), throttle))
        # Latched-like: a new subscriber gets the current state at once.
        message = self._topic_message(topic)
        if message is not None:
            await self._send(client, {"op": "publish", "topic": topic, "msg": message})

    async def _unsubscribe(self, client: _Client, msg: dict[str, Any]) -> None:
        topic, sub_id = str(msg["topic"]), msg.get("id")
        client.subscriptions = [
            s
            for s in client.subscriptions
            if not (s.topic == topic and (sub_id is None or s.sub_id == sub_id))
        ]

    async def _advertise(self, client: _Client, msg: dict[str, Any]) -> None:
        topic, kind = str(msg["topic"]), str(msg["type"])
        known = TOPICS.get(topic)
        if known is not None and not m.same_type(kind, known):
            raise ValueError(f"{topic} already established with type {known}, not {kind}")
        client.advertised[topic] = kind

    async def _unadvertise(self, client: _Client, msg: dict[str, Any]) -> None:
        client.advertised.pop(str(msg["topic"]), None)

    async def _publish(self, client: _Client, msg: dict[str, Any]) -> None:
        topic = str(msg["topic"])
        body = msg["msg"]
        if topic in GOAL_TOPICS:
            pose = m.pose_from_message(body)
            self._topic_goals += 1
            goal_id = f"{topic.strip('/').replace('/', '-')}-{self._topic_goals}"
            self.robot.submit(goal_id, pose, "topic", self._on_goal_event)
            self.log(f"goal {goal_id} from {topic}: {_fmt(pose)}")
            self._status_dirty = True
        elif topic == "/move_base/cancel":
            self.robot.cancel_all("canceled on /move_base/cancel")
            self._status_dirty = True
        for other in self.clients:  # echo to subscribers, as a ROS topic would
            if other is not client and any(s.topic == topic for s in other.subscriptions):
                self._send_soon(other, {"op": "publish", "topic": topic, "msg": body})

    def _topic_message(self, topic: str) -> dict[str, Any] | None:
        robot = self.robot
        t = robot.t
        if topic == "/odom":
            r = robot.robot
            return m.odometry(robot.odom_pose(), r.speed, r.turn_rate, t)
        if topic == "/amcl_pose":
            o = robot.options
            return m.pose_with_covariance(
                robot.localization(), o.localization_sigma_m,
                math.radians(o.localization_sigma_deg), t,
            )  # fmt: skip
        if topic == "/sim/true_pose":
            return m.pose_stamped(robot.true_pose(), "map", t)
        if topic in (STATUS_TOPIC, ROS1_STATUS_TOPIC):
            return self._status_array(ros1=topic == ROS1_STATUS_TOPIC)
        return None

    def _status_array(self, *, ros1: bool) -> dict[str, Any]:
        items = []
        for goal in self.robot.status_list():
            if ros1:
                code = {
                    GoalStatus.ACCEPTED: 0, GoalStatus.ACTIVE: 1, GoalStatus.SUCCEEDED: 3,
                    GoalStatus.ABORTED: 4, GoalStatus.REJECTED: 5, GoalStatus.CANCELED: 2,
                }.get(goal.status, 9)  # fmt: skip
                items.append(
                    {
                        "goal_id": {"stamp": m.stamp(goal.accepted_at, ros1=True),
                                    "id": goal.goal_id},
                        "status": code,
                        "text": goal.message,
                    }
                )  # fmt: skip
            else:
                items.append(
                    {
                        "goal_info": {
                            "goal_id": {"uuid": list(goal.uuid)},
                            "stamp": m.stamp(goal.accepted_at),
                        },
                        "status": m.STATUS_CODE.get(goal.status, 0),
                    }
                )
        header = {"stamp": m.stamp(self.robot.t, ros1=ros1), "frame_id": ""}
        return {"header": header, "status_list": items} if ros1 else {"status_list": items}

    def _on_tick(self) -> None:
        now = time.monotonic()
        topics = {s.topic for c in self.clients for s in c.subscriptions}
        for topic in topics & set(RATES):
            due = now - self._last_publish.get(topic, 0.0) >= 1.0 / RATES[topic]
            if topic in (STATUS_TOPIC, ROS1_STATUS_TOPIC) and self._status_dirty:
                due = True
            if not due:
                continue
            self._last_publish[topic] = now
            message = self._topic_message(topic)
            if message is None:
                continue
            for client in self.clients:
                for sub in client.subscriptions:
                    if sub.topic == topic and now - sub.last_sent >= sub.throttle_s:
                        sub.last_sent = now
                        self._send_soon(client, {"op": "publish", "topic": topic, "msg": message})
                        break
        self._status_dirty = False

    # --- services -----------------------------------------------------------------------------

    async def _call_service(self, client: _Client, msg: dict[str, Any]) -> None:
        service = str(msg["service"])
        args = msg.get("args") or {}
        reply: dict[str, Any] = {"op": "service_response", "service": service}
        if msg.get("id") is not None:
            reply["id"] = msg["id"]
        try:
            values = self._service_values(service, args)
        except (KeyError, TypeError, ValueError) as exc:
            reply.update(values=str(exc), result=False)
        else:
            reply.update(values=values, result=True)
        await self._send(client, reply)

    def _service_values(self, service: str, args: Any) -> dict[str, Any]:
        robot = self.robot
        if service.startswith("/rosapi/") and not robot.options.rosapi:
            raise ValueError(f"Service {service} does not exist")
        if service == "/rosapi/action_servers":
            return {"action_servers": [ACTION_NAME] if robot.options.action_server else []}
        if service == "/rosapi/topics":
            topics = sorted(TOPICS)
            return {"topics": topics, "types": [TOPICS[t] for t in topics]}
        if service == CANCEL_SERVICE and robot.options.action_server:
            # action_msgs/srv/CancelGoal: a zero goal id and zero stamp cancel every goal.
            canceled = robot.cancel_all("canceled through the action's cancel service")
            self._status_dirty = True
            return {
                "return_code": 0 if canceled else 2,
                "goals_canceling": [
                    {"goal_id": {"uuid": list(g.uuid)}, "stamp": m.stamp(g.accepted_at)}
                    for g in canceled
                ],
            }
        if service == "/sim/true_pose":
            return {"pose": m.pose_stamped(robot.true_pose(), "map", robot.t)}
        if service == "/sim/reset":
            pose = m.pose_from_message(args.get("pose", args) if isinstance(args, dict) else args)
            robot.reset(pose)
            self.log(f"reset to {_fmt(pose)}")
            self._status_dirty = True
            return {"success": True}
        raise ValueError(f"Service {service} does not exist")

    # --- the action ---------------------------------------------------------------------------

    async def _send_action_goal(self, client: _Client, msg: dict[str, Any]) -> None:
        goal_id = msg.get("id")
        action = str(msg["action"])
        action_type = str(msg["action_type"])
        if goal_id is None:
            raise ValueError("send_action_goal needs an id here (the simulator names goals by it)")
        goal_id = str(goal_id)
        if not self.robot.options.action_server:
            self.log(f"goal {goal_id} for {action}: no action server (no answer, as rosbridge)")
            return
        if action.rstrip("/") != ACTION_NAME or not m.same_type(action_type, ACTION_TYPE):
            # rosbridge waits for an action server of that name that never comes; the
            # simulator answers at once through the failure path instead.
            await self._send(
                client, self._failure(goal_id, action, f"Action {action} does not exist")
            )
            return
        args = msg.get("args") or {}
        try:
            if not isinstance(args, dict):
                raise m.MalformedMessage("args: expected an object")
            pose = m.pose_from_message(args.get("pose"), "args.pose")
        except m.MalformedMessage as exc:
            await self._send(client, self._failure(goal_id, action, str(exc)))
            return
        client.goals[goal_id] = bool(msg.get("feedback", False))
        self.log(f"goal {goal_id[:8]} to {_fmt(pose)}")
        goal = self.robot.submit(goal_id, pose, "action", self._on_goal_event)
        self._status_dirty = True
        if goal.status.terminal:
            self._on_goal_event(goal, "status")

    async def _cancel_action_goal(self, client: _Client, msg: dict[str, Any]) -> None:
        goal_id = str(msg["id"])
        str(msg["action"])  # required by the protocol
        if self.robot.cancel(goal_id):
            self.log(f"goal {goal_id[:8]} canceled")
            self._status_dirty = True

    def _failure(self, goal_id: str, action: str, text: str) -> dict[str, Any]:
        return {"op": "action_result", "id": goal_id, "action": action, "values": text,
                "status": 0, "result": False}  # fmt: skip

    def _owner(self, goal_id: str) -> _Client | None:
        for client in self.clients:
            if goal_id in client.goals:
                return client
        return None

    def _on_goal_event_feedback(self, client: _Client, goal: SimGoal) -> None:
        robot = self.robot
        values = m.navigate_to_pose_feedback(
            robot.odom_pose(), robot.distance_remaining(goal), robot.t - goal.accepted_at,
            robot.time_remaining(goal), robot.t,
        )  # fmt: skip
        self._send_soon(client, {"op": "action_feedback", "id": goal.goal_id,
                                 "action": ACTION_NAME, "values": values})  # fmt: skip

    def _on_goal_event(self, goal: SimGoal, kind: str) -> None:
        self._status_dirty = self._status_dirty or kind == "status"
        if goal.source != "action":
            return
        client = self._owner(goal.goal_id)
        if client is None:  # its connection is gone: the robot goes on, nobody hears
            return
        robot = self.robot
        if kind == "fault":
            fault = robot.options.fault
            self.log(f"fault {fault!r} on goal {goal.goal_id[:8]}")
            if fault == "drop":
                client.closed = True
                client.ws.transport.abort()  # a cut link: no close frame
            elif fault == "malformed":
                self._send_soon(client, '{"op": "action_feedback", ')  # cut short: not JSON
            return
        if kind == "feedback" and client.goals.get(goal.goal_id):
            self._on_goal_event_feedback(client, goal)
            return
        if kind == "status" and goal.status.terminal:
            wants_feedback = client.goals.pop(goal.goal_id, False)
            if wants_feedback and goal.status != GoalStatus.REJECTED:
                # A last feedback with the pose it ended at (Nav2's result carries no pose).
                self._on_goal_event_feedback(client, goal)
            if goal.status == GoalStatus.REJECTED:
                self._send_soon(client, self._failure(goal.goal_id, ACTION_NAME,
                                                      "Action goal was rejected"))  # fmt: skip
                return
            values = {"error_code": goal.error_code, "error_msg": goal.message}
            self._send_soon(
                client,
                {"op": "action_result", "id": goal.goal_id, "action": ACTION_NAME,
                 "values": values, "status": m.STATUS_CODE[goal.status], "result": True},
            )  # fmt: skip
            self.log(f"goal {goal.goal_id[:8]} {goal.status.value}: {goal.message}")


def _fmt(pose: Pose2D) -> str:
    return f"({pose.x:.2f}, {pose.y:.2f}, {pose.yaw_deg:.1f} deg)"
