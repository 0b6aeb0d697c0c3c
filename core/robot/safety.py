"""What is checked before anything is sent to a robot, and the limits every goal runs under.

- Endpoints: the URL's scheme picks the protocol; only loopback hosts are allowed unless the
  user lists the host (`--allow-host`, the scene's `robot.allowed_hosts`): a mistyped address
  must not drive somebody else's robot.
- The bearer token (`VANTAGE_ROBOT_TOKEN` by default) is sent only over TLS (`wss://`,
  `https://`) or to loopback, and is held in a `Secret` whose repr never shows it, so it cannot
  reach a log line, a traceback or a saved file by accident.
- Goals: finite numbers, and with a scene known, inside the floor outline and out of the
  obstacles (`vantage.core.floorplan`'s legality test), for both the robot's base and its
  camera.
- Deadlines: a goal must end within `base + distance / speed` seconds (grows with the distance),
  or it is cancelled and reported as timed out.
"""

from __future__ import annotations

import dataclasses
import ipaddress
import math
import os
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from urllib.parse import parse_qsl, urlsplit

from vantage.core.model.scene import Scene
from vantage.core.robot.frames import Pose2D

__all__ = [
    "SCHEMES",
    "TOKEN_ENV",
    "ClientOptions",
    "Endpoint",
    "EndpointError",
    "GoalOutsideFloor",
    "Secret",
    "check_goal_in_scene",
    "goal_deadline_s",
    "is_loopback",
    "parse_endpoint",
    "token_from_env",
]

SCHEMES = ("sim", "ws", "wss", "http", "https")
TOKEN_ENV = "VANTAGE_ROBOT_TOKEN"
DEFAULT_PORTS = {"ws": 9090, "wss": 9090, "http": 80, "https": 443}


class EndpointError(ValueError):
    """An endpoint Vantage will not talk to (bad URL, host not allowed): one line, fit to show."""


class GoalOutsideFloor(ValueError):
    """A goal that would put the robot or its camera outside the floor or in an obstacle."""


class Secret:
    """A credential that prints as `<hidden>` (repr, str, format): never logged or saved."""

    __slots__ = ("_value",)

    def __init__(self, value: str) -> None:
        self._value = value

    def reveal(self) -> str:
        return self._value

    def __repr__(self) -> str:
        return "Secret(<hidden>)"

    __str__ = __repr__

    def __reduce__(self) -> tuple[object, ...]:  # no pickling into files or other processes
        raise TypeError("a Secret cannot be pickled")


def token_from_env(
    variable: str = TOKEN_ENV, environ: Mapping[str, str] | None = None
) -> Secret | None:
    """The bearer token in `variable`, or None when it is unset or empty."""
    value = (os.environ if environ is None else environ).get(variable, "").strip()
    return Secret(value) if value else None


@dataclass(frozen=True)
class Endpoint:
    """A parsed endpoint URL; `query` holds protocol options (`?mode=topic&ros=1`)."""

    url: str
    scheme: str
    host: str
    port: int | None
    path: str
    query: dict[str, str] = field(default_factory=dict)

    @property
    def secure(self) -> bool:
        return self.scheme in ("wss", "https")

    @property
    def display(self) -> str:
        """The URL without credentials or query (what logs and outputs show)."""
        if self.scheme == "sim":
            return "sim://"
        host = f"[{self.host}]" if ":" in self.host else self.host
        port = f":{self.port}" if self.port is not None else ""
        return f"{self.scheme}://{host}{port}{self.path}"


def is_loopback(host: str) -> bool:
    name = host.strip("[]").lower()
    if name in ("localhost", "localhost.localdomain") or name.endswith(".localhost"):
        return True
    try:
        return ipaddress.ip_address(name.split("%")[0]).is_loopback
    except ValueError:
        return False


# How to allow another host, said when one is refused; `{host}` is filled in. The app says its
# own ("Allowed hosts" in the Robot panel), the library its own (the client's options).
ALLOW_HOST_CLI = "pass --allow-host {host}, or list it in the scene's robot.allowed_hosts"
ALLOW_HOST_LIBRARY = "list it in ClientOptions.allowed_hosts or the scene's robot.allowed_hosts"


def parse_endpoint(
    url: str, allowed_hosts: Iterable[str] = (), *, how_to_allow: str = ALLOW_HOST_LIBRARY
) -> Endpoint:
    """Parse and check an endpoint URL (scheme known, host allowed).

    Raises:
        EndpointError: the URL is not one Vantage talks to; the message says how to fix it.
    """
    text = url.strip()
    try:
        parts = urlsplit(text)
        port = parts.port
    except ValueError as exc:
        raise EndpointError(f"endpoint {text!r} is not a valid URL: {exc}") from None
    scheme = parts.scheme.lower()
    if scheme not in SCHEMES:
        raise EndpointError(
            f"endpoint {text!r}: unknown scheme {parts.scheme or '(none)'!r}; use sim://, "
            "ws:// or wss:// (rosbridge), http:// or https:// (JSON API)"
        )
    if parts.username or parts.password:
        raise EndpointError(
            "endpoint URLs must not carry credentials; put a token in the environment "
            f"variable {TOKEN_ENV} instead"
        )
    query = dict(parse_qsl(parts.query, keep_blank_values=True))
    if scheme == "sim":
        return Endpoint(text, scheme, "", None, "", query)
    host = (parts.hostname or "").lower()
    if not host:
        raise EndpointError(f"endpoint {text!r} names no host, e.g. ws://127.0.0.1:9090")
    if port == 0:
        raise EndpointError(
            f"endpoint {text!r}: port 0 is no robot's port (rosbridge listens on 9090, "
            "e.g. ws://127.0.0.1:9090)"
        )
    if port is None and scheme in ("ws", "http"):
        # urllib would take 80 without a word, and the user saw only "connection refused".
        where = (
            f"rosbridge listens on 9090 (ws://{parts.netloc}:9090{parts.path})"
            if scheme == "ws"
            else "give the JSON API's port, as `vantage robot-sim --http-port` prints it"
        )
        raise EndpointError(
            f"endpoint {text!r} names no port: {where}; write :80 if it really is port 80"
        )
    allowed = {h.strip("[]").lower() for h in allowed_hosts}
    if not is_loopback(host) and host not in allowed:
        raise EndpointError(
            f"host {host!r} is not allowed: Vantage drives robots on this machine only unless "
            f"told otherwise ({how_to_allow.format(host=host)})"
        )
    path = parts.path or ("/" if scheme in ("ws", "wss") else "")
    return Endpoint(text, scheme, host, port, path, query)


@dataclass(frozen=True)
class ClientOptions:
    """Timeouts, retries and credentials shared by every endpoint (seconds, metres)."""

    connect_timeout_s: float = 5.0
    connect_attempts: int = 3  # connecting only: a goal is never sent twice
    backoff_s: float = 0.5  # before the second attempt; doubles after each
    goal_timeout_s: float | None = None  # a fixed deadline; None: grows with the distance
    deadline_base_s: float = 30.0
    deadline_speed_m_s: float = 0.1  # the deadline allows this slow an average speed
    cancel_timeout_s: float = 5.0  # how long a cancel may take to be confirmed
    token: Secret | None = field(default=None, repr=False)
    allowed_hosts: tuple[str, ...] = ()
    log: Callable[[str], None] | None = field(default=None, repr=False, compare=False)

    def note(self, text: str) -> None:
        """A one-line remark for the user (fallbacks, skipped token), when a log is set."""
        if self.log is not None:
            self.log(text)

    def with_changes(self, **changes: object) -> ClientOptions:
        return dataclasses.replace(self, **changes)  # type: ignore[arg-type]

    def token_for(self, endpoint: Endpoint) -> Secret | None:
        """The token if this endpoint may receive it (TLS or loopback), else None."""
        if self.token is None:
            return None
        if endpoint.secure or is_loopback(endpoint.host):
            return self.token
        return None


def goal_deadline_s(options: ClientOptions, distance_m: float | None) -> float:
    """Seconds a goal may take: fixed if set, else `base + distance / speed`.

    An unknown distance (no pose reported yet) counts as 20 m."""
    if options.goal_timeout_s is not None:
        return options.goal_timeout_s
    distance = 20.0 if distance_m is None or not math.isfinite(distance_m) else distance_m
    return options.deadline_base_s + distance / options.deadline_speed_m_s


def _robot_floor(scene: Scene) -> Scene:
    # Camera mount rules (zones, "walls") say where a fixed camera may hang, not where a robot
    # may drive: a robot needs the floor itself.
    cameras = dataclasses.replace(scene.cameras, zones=(), mount="anywhere")
    return dataclasses.replace(scene, cameras=cameras)


def base_clearance_m(scene: Scene, base: Pose2D) -> float:
    """How far the robot base's goal is from the nearest wall, obstacle or floor edge (m);
    infinite on a floor without any."""
    import shapely
    from shapely.geometry import LineString, Point, Polygon

    floor = scene.floor
    edges = [Polygon(floor.outline).exterior] if floor.outline is not None else []
    edges += [Polygon(o.polygon).exterior for o in floor.obstacles]
    edges += [LineString([w.a, w.b]) for w in floor.walls]
    if not edges:
        return math.inf
    return float(shapely.distance(Point(base.x, base.y), shapely.union_all(edges)))


def clearance_warning(scene: Scene, base: Pose2D, radius_m: float) -> str | None:
    """A warning when the base's goal is closer to a wall or the floor's edge than the robot's
    radius: the optimizer puts cameras on walls (where a mounted camera belongs), but a robot
    carrying one stops short of it, or its planner refuses the goal. None when it fits."""
    clearance = base_clearance_m(scene, base)
    if clearance >= radius_m:
        return None
    return (
        f"the robot base's goal ({base.x:.2f}, {base.y:.2f}) is {clearance:.2f} m from a wall "
        f"or the floor's edge, closer than the robot's radius {radius_m:.2f} m "
        "(robot.radius_m): the robot cannot get all the way there, so the camera will end "
        "short of the plan, or the robot's planner will refuse the goal"
    )


def check_goal_in_scene(scene: Scene, base: Pose2D, camera: Pose2D) -> None:
    """Raise `GoalOutsideFloor` unless the base and the camera (both in the scene frame) are
    inside the floor outline and out of every obstacle."""
    import numpy as np

    from vantage.core.floorplan import allowed_positions

    for what, pose in (("robot base", base), ("camera", camera)):
        if not pose.is_finite():
            raise GoalOutsideFloor(f"the {what}'s goal is not a finite pose: {pose}")
    points = np.array([[base.x, base.y], [camera.x, camera.y]], dtype=np.float64)
    ok = allowed_positions(_robot_floor(scene), points)
    for what, pose, inside in (("robot base", base, ok[0]), ("camera", camera, ok[1])):
        if not inside:
            raise GoalOutsideFloor(
                f"the {what} would be at ({pose.x:.3f}, {pose.y:.3f}) in the scene, outside the "
                "floor outline or inside an obstacle"
            )
