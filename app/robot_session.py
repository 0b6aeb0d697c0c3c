"""The Robot panel's work without viser: send a planned camera to a robot and follow it there.

`RobotSession` is shared by every browser on the server (one robot, one goal at a time, seen by
all). It checks a request before anything goes out — the endpoint's host (loopback, or listed in
the scene's `robot.allowed_hosts` or the panel's allowed hosts), the camera, the goal on the
floor (`vantage.core.robot.check_goal_in_scene`) — then hands the goal to the robot client of
`vantage.core.robot`, which does every network step on its own thread: `send` returns at once,
and no GUI callback ever waits on the network.

Following the goal: the client's listeners run on its thread and must return at once, so they
only wake the session's *pump* thread. The pump polls the goal's state and the robot's reported
pose (`RobotClient.current_pose`, ~10 Hz while a goal runs), turns the pose into the camera's pose
in the scene (`RobotFrames.camera_for_base`; height and pitch as planned, since only x, y and yaw
are the robot's to reach), scores the team with that camera where the robot has it
(`vantage.core.objective.evaluate`, at most every `EVALUATE_INTERVAL_S` and once more at the end)
and hands a `RobotView` to the listeners (the panel and the 3D view) at most every
`PUBLISH_INTERVAL_S`. Every fault the client knows (refused, dropped, rejected, timed out) ends
the goal in a terminal status with a message, which the view's `status_line` shows.

**Where it stopped.** A robot reports success when its *odometry* says it arrived, so the pose it
navigated by sits at the goal almost by construction ("0.00 m from plan") while the true pose is
5-25 cm off (the paper's experiment). Once a goal has ended with the robot possibly moved, the
pump asks the robot's localiser for a fresh fix (`RobotClient.localize`: AMCL's `/amcl_pose`,
the JSON API's `localization`, the simulator's localiser) and, when one comes, shows the robot,
its distance from the plan and the observability there from that fix (`RobotView.localized`).
A robot without a localiser keeps its last reported pose. Only then is the view `settled`.

The plan the robot is compared with is the one at the moment of sending (scene, poses, figures):
re-optimising the design meanwhile does not move the goal, so "0.12 m from plan" means from the
goal that was sent.
"""

from __future__ import annotations

import logging
import math
import threading
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, replace
from typing import Protocol

from vantage.app.state import DesignState
from vantage.core.io import VantageInputError, robot_settings
from vantage.core.model.margins import with_tolerance
from vantage.core.model.placements import Placements
from vantage.core.model.scene import CameraPose, Scene, Sensor
from vantage.core.robot import (
    ClientOptions,
    EndpointError,
    GoalHandle,
    GoalOutsideFloor,
    GoalState,
    GoalStatus,
    Pose2D,
    RobotClient,
    RobotFrames,
    check_goal_in_scene,
    clearance_warning,
    connect,
    parse_endpoint,
    token_from_env,
)

# Said in the panel when a host is refused: the panel's own field, not the CLI's flag.
ALLOW_HOST_PANEL = (
    'add {host} to "Allowed hosts" in this panel, or list it in the scene\'s robot.allowed_hosts'
)

log = logging.getLogger(__name__)

DEFAULT_ENDPOINT = "sim://"
POLL_INTERVAL_S = 0.1  # the robot's pose is read this often while a goal runs
PUBLISH_INTERVAL_S = 0.1  # at most ten updates a second reach the browsers
EVALUATE_INTERVAL_S = 0.25  # the observability at the robot's pose, at most four times a second
MOVED_M, TURNED_DEG = 1e-3, 0.05  # a pose closer than this to the last scored one is not re-scored
LOCALIZE_TIMEOUT_S = 3.0  # how long the final fix may take (AMCL publishes at ~2 Hz or faster)
# Statuses after which the robot may have moved: the localiser is asked where it stopped.
MOVED_STATUSES = frozenset(
    {GoalStatus.SUCCEEDED, GoalStatus.ABORTED, GoalStatus.CANCELED, GoalStatus.TIMED_OUT}
)

Evaluate = Callable[[Scene, Sequence[CameraPose]], Placements]
ViewListener = Callable[["RobotView"], None]


class Connect(Protocol):
    """How a client is made: `vantage.core.robot.connect`, or a test's stand-in."""

    def __call__(self, url: str, options: ClientOptions | None = None) -> RobotClient: ...


class RobotRequestError(ValueError):
    """A request refused before anything was sent (host not allowed, goal off the floor, busy):
    one line, fit to show."""


@dataclass(frozen=True)
class RobotView:
    """What the Robot panel and the 3D view show at one moment (all poses in the scene frame).

    Attributes:
        camera_id: The camera the last goal was for (None before the first).
        endpoint: Where it was sent (the URL without credentials or query).
        goal_id: The goal's id (a UUID; the robot's logs name it too).
        status: The goal's status (None before the first goal).
        message: The robot's or the client's words on it (why it failed, ...).
        distance_remaining_m: What the robot reports it still has to go.
        planned: The camera's pose when the goal was sent.
        planned_observability: That camera's observability in the planned team.
        sensor: The camera's lens (for its frustum).
        base: The robot's base as last reported.
        camera: The camera on the robot: x, y and yaw from the robot, height and pitch planned.
        observability: The camera's observability where the robot has it (the rest of the team
            as planned); None until the first report has been scored.
        refused: Why the last request was refused before sending (None: it was not).
        note: The client's last remark (a fallback taken, a token left out).
        localized: `base` and `camera` are the localiser's fix after the goal ended, not the
            pose the robot navigated by.
        settled: The goal has ended and the final fix was asked for: nothing more will change.
        outline: The floor outline of the design the goal was planned on (its map coordinates
            mean nothing on another floor plan).
    """

    camera_id: str | None = None
    endpoint: str = ""
    goal_id: str | None = None
    status: GoalStatus | None = None
    message: str = ""
    distance_remaining_m: float | None = None
    planned: CameraPose | None = None
    planned_observability: float | None = None
    sensor: Sensor | None = None
    base: Pose2D | None = None
    camera: CameraPose | None = None
    observability: float | None = None
    refused: str | None = None
    note: str = ""
    localized: bool = False
    settled: bool = False
    caution: str | None = None  # sent, but the goal is closer to a wall than the robot's radius
    outline: tuple[tuple[float, float], ...] | None = None

    @property
    def running(self) -> bool:
        return self.status is not None and not self.status.terminal

    @property
    def off_plan_m(self) -> float | None:
        """How far the robot's camera is from the planned position (metres), if reported."""
        if self.camera is None or self.planned is None:
            return None
        return math.dist(self.camera.position[:2], self.planned.position[:2])

    @property
    def off_plan_deg(self) -> float | None:
        """The robot's camera's yaw error against the plan (degrees, signed), if reported."""
        if self.camera is None or self.planned is None:
            return None
        return math.remainder(self.camera.yaw_deg - self.planned.yaw_deg, 360.0)

    def status_line(self) -> str:
        """The goal in one line: "cam2: active, 3.4 m to go", "cam2: succeeded, 0.12 m from
        plan", ... (a refused request is `refused_line`, so a running goal stays in view)."""
        if self.status is None or self.camera_id is None:
            return "No goal sent yet."
        text = f"{self.camera_id}: {self.status.value.replace('_', ' ')}"
        if self.status is GoalStatus.PENDING:
            text += f" (connecting to {self.endpoint})"
        elif self.running:
            left = self.distance_remaining_m
            if left is not None and math.isfinite(left):
                text += f", {left:.1f} m to go"
        else:
            off, turn = self.off_plan_m, self.off_plan_deg
            if not self.settled and self.status in MOVED_STATUSES:
                text += ", asking the localiser where it stopped"
            elif off is not None and turn is not None:
                source = "localised" if self.localized else "as reported"
                text += f", {off:.2f} m from plan ({abs(turn):.1f}° in yaw, {source})"
        if self.message and self.status is not GoalStatus.SUCCEEDED:
            text += f": {self.message}"
        return text

    def refused_line(self) -> str:
        """Why the last request was not sent ("" if it was)."""
        return "" if self.refused is None else f"Not sent: {self.refused}"

    def lines(self) -> tuple[str, ...]:
        """What the panel shows: the refusal if any, the goal's status, the observability, where
        the goal went, the client's last note."""
        lines = [self.refused_line(), self.status_line(), self.observability_line()]
        if self.caution:
            lines.append(f"caution: {self.caution}")
        if self.goal_id is not None:
            lines.append(f"Sent to {self.endpoint} (goal {self.goal_id[:8]})")
        if self.note:
            lines.append(f"note: {self.note}")
        return tuple(line for line in lines if line)

    def observability_line(self) -> str:
        """The camera's observability at the robot's pose beside the planned one."""
        if self.observability is None or self.planned_observability is None:
            return ""
        where = "where the localiser puts the robot" if self.localized else "at the robot"
        return (
            f"Observability {where}: {self.observability:.3f} "
            f"(planned {self.planned_observability:.3f})"
        )


@dataclass(frozen=True)
class _Plan:
    """What a goal was sent for (captured at sending, see the module docstring)."""

    scene: Scene
    team: tuple[CameraPose, ...]
    index: int  # the camera's place in the team
    sensor: Sensor
    observability: float
    frames: RobotFrames
    endpoint: str
    caution: str | None = None  # `clearance_warning` for the goal

    @property
    def camera(self) -> CameraPose:
        return self.team[self.index]


class RobotSession:
    """One robot and one goal at a time, shared by every browser on the server.

    Args:
        state: The design whose cameras are sent.
        options: The client's timeouts and retries (the allowed hosts and the token are set per
            request: the scene's and the panel's hosts, `VANTAGE_ROBOT_TOKEN`).
        evaluate: Scores poses (default `vantage.core.objective.evaluate`).
        connect_client: Makes a client for a URL (default `vantage.core.robot.connect`).
    """

    def __init__(
        self,
        state: DesignState,
        *,
        options: ClientOptions | None = None,
        evaluate: Evaluate | None = None,
        connect_client: Connect | None = None,
    ) -> None:
        self._state = state
        self._options = options or ClientOptions()
        self._evaluate = evaluate
        self._connect: Connect = connect_client or connect
        self._lock = threading.Lock()
        self._send_lock = threading.Lock()  # one request checked and sent at a time
        self._client: RobotClient | None = None
        self._client_key: tuple[str, tuple[str, ...]] | None = None
        self._handle: GoalHandle | None = None
        self._plan: _Plan | None = None
        self._view = RobotView()
        self._scored: tuple[Pose2D, float] | None = None  # (pose, observability) last scored
        self._scored_at = -math.inf
        self._settled: tuple[GoalHandle, Pose2D | None] | None = None  # the final fix, per goal
        self._note = ""
        self._listeners: list[ViewListener] = []
        self._wake = threading.Event()
        self._closed = False
        self._pump: threading.Thread | None = None

    # --- reading -------------------------------------------------------------------------------

    def view(self) -> RobotView:
        """The last published view (thread-safe)."""
        with self._lock:
            return self._view

    @property
    def running(self) -> bool:
        with self._lock:
            return self._handle is not None and not self._handle.done()

    def on_change(self, listener: ViewListener) -> None:
        """Call `listener(view)` on the session's own thread whenever the view changes."""
        self._listeners.append(listener)

    # --- requests ------------------------------------------------------------------------------

    def send(
        self, endpoint: str, camera_id: str, *, allowed_hosts: Iterable[str] = ()
    ) -> RobotView:
        """Check the request and send the camera's planned pose as the robot's goal.

        Returns at once with the view of the new goal (status pending); the robot client
        connects and drives on its own thread.

        Args:
            endpoint: The robot's URL (`sim://`, `ws://host:9090`, `http://host:port`, ...).
            camera_id: Which of the design's cameras the robot carries.
            allowed_hosts: Hosts besides loopback and the scene's `robot.allowed_hosts`.

        Raises:
            RobotRequestError: the request was refused before anything was sent; the view's
                `refused` says the same.
        """
        # Two browsers clicking at once: the second sees the first's goal running.
        with self._send_lock:
            return self._send(endpoint, camera_id, allowed_hosts)

    def _send(self, endpoint: str, camera_id: str, allowed_hosts: Iterable[str]) -> RobotView:
        try:
            if self._closed:
                raise RobotRequestError("the server is shutting down")
            with self._lock:
                if self._handle is not None and not self._handle.done():
                    raise RobotRequestError(
                        f"a goal for {self._view.camera_id} is still running: cancel it first"
                    )
            plan, goal, hosts = self._checked_plan(endpoint, camera_id, allowed_hosts)
            client = self._client_for(endpoint.strip(), hosts)
            try:
                handle = client.send_goal(goal)
            except (RuntimeError, ValueError) as exc:  # a client closed meanwhile, a bad pose
                raise RobotRequestError(f"{camera_id}: {exc}") from None
        except RobotRequestError as exc:
            self._refuse(str(exc))
            raise
        with self._lock:
            self._handle, self._plan = handle, plan
            self._scored, self._scored_at = None, -math.inf
            self._settled = None
        # Not scored here: the pump does that, off the GUI's thread.
        view = self._compose(handle.state(), client.current_pose(), score=False)
        with self._lock:
            self._view = view
        handle.add_listener(self._on_goal_change)
        self._start_pump()
        self._wake.set()
        return view

    def cancel(self) -> bool:
        """Ask the robot to stop the running goal; False if none runs. The status turns
        `canceled` once the robot confirms (or `failed` if it never does)."""
        with self._lock:
            handle = self._handle
        if handle is None or handle.done():
            return False
        handle.cancel()
        self._wake.set()
        return True

    def wait(self, timeout: float | None = None) -> RobotView:
        """Block until the goal has ended and its end (with the final fix) is published."""
        deadline = None if timeout is None else time.monotonic() + timeout
        with self._lock:
            handle = self._handle
        if handle is not None:
            handle.wait(timeout)
        while True:
            view = self.view()
            ended = handle is None or view.settled
            if ended or (deadline is not None and time.monotonic() > deadline):
                return view
            self._wake.set()
            time.sleep(0.01)

    def close(self) -> None:
        """Cancel a running goal and close the client (on server shutdown). Blocks at most the
        client's cancel timeout: the robot must be told to stop before the app goes."""
        self._closed = True
        with self._lock:
            client, self._client = self._client, None
        if client is not None:
            client.close()  # cancels what still runs and waits for the robot to confirm
        self._wake.set()
        pump = self._pump
        if pump is not None and pump is not threading.current_thread():
            pump.join(2.0)

    # --- checks before sending ------------------------------------------------------------------

    def _checked_plan(
        self, endpoint: str, camera_id: str, allowed_hosts: Iterable[str]
    ) -> tuple[_Plan, Pose2D, tuple[str, ...]]:
        shown = self._state.shown()
        if shown is not None:
            scene, placements = shown.scene, shown.placements
        else:
            scene, placements = self._state.scene, self._state.placements
        try:
            settings = robot_settings(scene)
        except VantageInputError as exc:
            raise RobotRequestError(f"the scene's robot settings: {exc}") from None
        extra = tuple(h.strip().strip("[]").lower() for h in allowed_hosts if h.strip())
        hosts = tuple(dict.fromkeys((*settings.allowed_hosts, *extra)))
        try:
            parsed = parse_endpoint(endpoint, hosts, how_to_allow=ALLOW_HOST_PANEL)
        except EndpointError as exc:
            raise RobotRequestError(str(exc)) from None
        team = tuple(c.pose for c in placements.cameras)
        index = next((i for i, p in enumerate(team) if p.id == camera_id), None)
        if index is None:
            known = ", ".join(p.id for p in team) or "none"
            raise RobotRequestError(f"no camera {camera_id!r} in the design (cameras: {known})")
        report = placements.cameras[index]
        camera = report.pose
        frames = RobotFrames.from_lists(settings.map_from_scene, settings.camera_offset)
        planned = Pose2D.from_list([camera.position[0], camera.position[1], camera.yaw_deg])
        goal = frames.base_for_camera(planned)
        if not goal.is_finite():
            raise RobotRequestError(f"{camera_id}'s goal is not a finite pose: {goal}")
        try:
            check_goal_in_scene(scene, frames.base_in_scene(goal), planned)
        except GoalOutsideFloor as exc:
            raise RobotRequestError(f"{camera_id}: {exc}") from None
        plan = _Plan(
            scene=scene,
            team=team,
            index=index,
            sensor=report.sensor,
            observability=report.observability,
            frames=frames,
            endpoint=parsed.display,
            caution=clearance_warning(scene, frames.base_in_scene(goal), settings.radius_m),
        )
        return plan, goal, hosts

    def _client_for(self, endpoint: str, hosts: tuple[str, ...]) -> RobotClient:
        """The client for this endpoint: the same one again (a simulated robot stays where it
        drove), a new one when the endpoint or the allowed hosts changed."""
        key = (endpoint, hosts)
        with self._lock:
            if self._client is not None and self._client_key == key:
                return self._client
            old, self._client, self._client_key = self._client, None, None
        if old is not None:
            # No goal runs on it (sending waits for the last to end); closing still waits for
            # the link to shut, which is not the GUI's to wait for.
            threading.Thread(target=old.close, name="vantage-robot-retire", daemon=True).start()
        options = self._options.with_changes(
            allowed_hosts=hosts,
            token=self._options.token or token_from_env(),
            log=self._on_note,
        )
        try:
            client = self._connect(endpoint, options)
        except (EndpointError, ValueError, TypeError) as exc:
            raise RobotRequestError(str(exc)) from None
        with self._lock:
            self._client, self._client_key = client, key
        return client

    def _refuse(self, reason: str) -> None:
        with self._lock:
            self._view = replace(self._view, refused=reason)
        self._start_pump()
        self._wake.set()

    def _on_note(self, text: str) -> None:
        with self._lock:
            self._note = text
        self._wake.set()

    # --- following the goal ---------------------------------------------------------------------

    def _on_goal_change(self, _state: GoalState) -> None:
        # On the robot client's thread: only wake the pump (listeners must return at once).
        self._wake.set()

    def _start_pump(self) -> None:
        with self._lock:
            if self._pump is not None and self._pump.is_alive():
                return
            self._pump = threading.Thread(target=self._run_pump, name="vantage-robot-view")
            self._pump.daemon = True
            self._pump.start()

    def _run_pump(self) -> None:
        last = -math.inf
        while not self._closed:
            self._wake.wait(POLL_INTERVAL_S if self.running else None)
            self._wake.clear()
            if self._closed:
                break
            # At most one update per interval reaches the browsers; a burst of reports coalesces.
            pause = PUBLISH_INTERVAL_S - (time.monotonic() - last)
            if pause > 0 and self.running:
                time.sleep(pause)
            last = time.monotonic()
            try:
                self._publish_now()
            except Exception:  # a bug here must not stop the robot from being followed
                log.exception("robot view update failed")
        self._publish_quietly()

    def _publish_now(self) -> None:
        with self._lock:
            handle, client, settled = self._handle, self._client, self._settled
        if handle is not None:
            state = handle.state()
            fix = settled[1] if settled is not None and settled[0] is handle else None
            done = settled is not None and settled[0] is handle
            pose = fix or (client.current_pose() if client is not None else None)
            view = self._compose(state, pose, localized=fix is not None, settled=done)
            self._set_view(handle, view)
            if state.status.terminal and not done:
                # Publish the end at once, then ask where the robot stopped (up to a few
                # seconds; this thread's own time, never a GUI callback's).
                self._call_listeners(self.view())
                fix = self._final_fix(client, state)
                with self._lock:
                    if self._handle is handle:
                        self._settled = (handle, fix)
                pose = fix or (client.current_pose() if client is not None else None)
                view = self._compose(state, pose, localized=fix is not None, settled=True)
                self._set_view(handle, view)
        self._call_listeners(self.view())

    def _set_view(self, handle: GoalHandle, view: RobotView) -> None:
        with self._lock:
            if self._handle is handle:
                self._view = replace(view, refused=self._view.refused)

    def _final_fix(self, client: RobotClient | None, state: GoalState) -> Pose2D | None:
        """The localiser's fix after a goal in which the robot may have moved (None: none)."""
        if client is None or state.status not in MOVED_STATUSES:
            return None
        try:
            fix = client.localize(LOCALIZE_TIMEOUT_S)
        except Exception as exc:  # no localiser, a link gone: the reported pose stands
            log.info("no localiser fix after the goal: %s", exc)
            return None
        return fix if fix is not None and fix.is_finite() else None

    def _call_listeners(self, view: RobotView) -> None:
        for listener in list(self._listeners):
            try:
                listener(view)
            except Exception:
                log.exception("robot view listener failed")

    def _publish_quietly(self) -> None:
        try:
            self._publish_now()
        except Exception:
            log.debug("final robot view update failed", exc_info=True)

    def _compose(
        self,
        state: GoalState,
        reported: Pose2D | None,
        *,
        score: bool = True,
        localized: bool = False,
        settled: bool = False,
    ) -> RobotView:
        """The view of a goal's state; scores the camera at the robot's pose when due.

        Args:
            state: The goal's state.
            reported: The robot's pose (map frame): the last reported, or the final fix.
            score: Score the camera there (not on a GUI callback's thread).
            localized: `reported` is the localiser's final fix.
            settled: Nothing more will change for this goal.
        """
        plan = self._plan
        assert plan is not None
        if localized:
            base_map = reported
        else:
            terminal = state.status.terminal and state.pose is not None
            base_map = (state.pose if terminal else reported) or state.pose
        camera: CameraPose | None = None
        base: Pose2D | None = None
        observability: float | None = None
        if base_map is not None and base_map.is_finite():
            base = plan.frames.base_in_scene(base_map)
            at = plan.frames.camera_for_base(base_map)
            z = plan.camera.position[2]
            camera = replace(plan.camera, position=(at.x, at.y, z), yaw_deg=at.yaw_deg)
            if score:
                observability = self._observability(plan, at, camera, final=state.status.terminal)
        with self._lock:
            note = self._note
        return RobotView(
            camera_id=plan.camera.id,
            endpoint=plan.endpoint,
            goal_id=state.goal_id,
            status=state.status,
            message=state.message,
            distance_remaining_m=state.distance_remaining_m,
            planned=plan.camera,
            planned_observability=plan.observability,
            sensor=plan.sensor,
            base=base,
            camera=camera,
            observability=observability,
            refused=None,
            note=note,
            localized=localized and base is not None,
            settled=settled,
            caution=plan.caution,
            outline=tuple(plan.scene.outline()),
        )

    def _observability(
        self, plan: _Plan, at: Pose2D, camera: CameraPose, *, final: bool
    ) -> float | None:
        scored = self._scored
        if scored is not None:
            moved = scored[0].distance_to(at) > MOVED_M
            turned = abs(scored[0].yaw_error_deg(at)) > TURNED_DEG
            recent = time.monotonic() - self._scored_at < EVALUATE_INTERVAL_S
            if not (moved or turned) or (recent and not final):
                return scored[1]
        team = list(plan.team)
        team[plan.index] = camera
        try:
            value = self._score(plan.scene, team).cameras[plan.index].observability
        except Exception:  # a scene the evaluator cannot take: show the robot without a figure
            log.exception("scoring the camera at the robot's pose failed")
            return scored[1] if scored is not None else None
        self._scored, self._scored_at = (at, value), time.monotonic()
        return value

    def _score(self, scene: Scene, poses: Sequence[CameraPose]) -> Placements:
        evaluate = self._evaluate
        if evaluate is None:
            from vantage.core.objective import evaluate as core_evaluate

            evaluate = self._evaluate = core_evaluate
        try:
            return evaluate(scene, poses)
        except ValueError:
            # As the design's own scores do: the nominal model when a tolerance cannot apply.
            if not scene.cameras.tolerance.active:
                raise
            return evaluate(with_tolerance(scene), poses)


__all__ = [
    "DEFAULT_ENDPOINT",
    "RobotRequestError",
    "RobotSession",
    "RobotView",
]
