"""The paper's active-vision experiment (Bodor et al., Section VI, Table I), on a robot endpoint.

A subject walks back and forth between two screens: a family of near-parallel walks. A camera on
a mobile robot starts at a random pose that sees every walk; the walks are estimated from a
tracker's noisy positions by least-squares line fits; the optimum for the estimated walks is
computed and the robot is sent there. Once it has arrived, the observability is measured from the
robot's *true* pose (the simulator's, for evaluation only) against the *true* walks, in the
paper's normalisation: each trial's theoretical maximum (the certified optimum for its true walks)
is 1.0.

The model is the paper's planar one (camera at the subject's aim height, yaw only, the walk's
endpoints inside the horizontal field of view: `view_check` "path"): the paper optimises
(X, Y, yaw) with eqs. (5)-(9), and its mast camera looks roughly level at a walking person.
Camera: a camcorder's wide end (1/4" sensor, 4.5 mm diagonal, f = 3.6 mm, 4:3, 720 x 480), so
d0 = 1.07 x the walk's length, about 4 m for these walks. The camera may be planned anywhere at
least `ROBOT_CLEARANCE_M` inside the room's walls (a camera zone), so that the robot fits.

Two methods per trial, from the same start and the same walk estimates:
- **paper**: the open loop of the paper: the nominal optimum, one goal.
- **ours**: the optimum with an installation tolerance (`InstallTolerance`: a walk counts from
  d0 + S on and with margins from the image edges, so the plan keeps off the cliffs), then a
  closed loop: after arrival, take a fix from the robot's localiser (σ 2 cm, 0.5°: AMCL on a mapped
  floor — never the simulator's true pose), and while it is off the plan by more than 2 cm or
  0.5°, send a correction goal in the frame the robot navigates in, at most `rounds` times.

The correction: the robot believes it is at b (its odometry), the fix says m, so its frame is off
by m ∘ b⁻¹ and the goal that brings it truly to the plan g is b ∘ m⁻¹ ∘ g.
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from vantage.core.model.placements import Placements
from vantage.core.model.scene import (
    CameraPose,
    CameraRules,
    Floor,
    InstallTolerance,
    Scene,
    Sensor,
    Subject,
    Walk,
)
from vantage.core.objective import evaluate
from vantage.core.optimize import Cancelled, optimize
from vantage.core.robot import GoalStatus, Pose2D, RobotClient, RobotFrames, check_goal_in_scene
from vantage.core.video.walks import fit_piece

__all__ = [
    "METHODS",
    "ExperimentInterrupted",
    "ExperimentResult",
    "ExperimentSetup",
    "MethodResult",
    "Trial",
    "make_trial",
    "run_experiment",
    "table",
]

METHODS = ("paper", "ours")
AIM_HEIGHT_M = 1.0
# The camera may be planned only this far inside the walls: the robot's base (0.25 m behind the
# camera, about 0.3 m in radius) must fit between the camera and the wall.
ROBOT_CLEARANCE_M = 0.6
PAPER_FINAL = (0.69, 0.95)  # Table I's range of final observability
TITLES = {
    "paper": "paper (open loop, nominal optimum)",
    "ours": "ours (installation tolerance + closed-loop correction)",
}


@dataclass(frozen=True)
class ExperimentSetup:
    """Everything a run depends on besides the robot (metres, degrees, seconds)."""

    trials: int = 6
    seed: int = 0
    walks: int = 6  # traversals per trial (three each way)
    room: tuple[float, float] = (10.0, 10.0)
    sensor: Sensor = field(
        default_factory=lambda: Sensor(
            focal_length_mm=3.6,
            sensor_diagonal_mm=4.5,
            aspect_ratio=4 / 3,
            resolution_px=(720, 480),
        )  # fmt: skip
    )
    walk_length_m: tuple[float, float] = (3.5, 4.5)  # between the screens
    walk_spread_m: float = 0.15  # sd of a traversal's sideways offset
    walk_angle_deg: float = 3.0  # sd of a traversal's direction
    tracker_sigma_m: float = 0.02  # a calibrated tracker's position noise on the floor
    tracker_hz: float = 15.0
    walking_speed_m_s: float = 1.3
    camera_offset: Pose2D = Pose2D(0.25, 0.0, 0.0)  # the camera on the robot's mast
    tolerance: InstallTolerance = InstallTolerance(position_m=0.08, angle_deg=0.3)
    rounds: int = 3  # correction goals at most (ours)
    settle_xy_m: float = 0.02  # no correction when the fix is this close to the plan...
    settle_yaw_deg: float = 0.5  # ...and this well aligned
    goal_timeout_s: float = 300.0

    def as_dict(self) -> dict[str, object]:
        s = self.sensor
        return {
            "trials": self.trials, "seed": self.seed, "walks": self.walks,
            "room_m": list(self.room),
            "sensor": {"focal_length_mm": s.focal_length_mm,
                       "sensor_diagonal_mm": s.sensor_diagonal_mm,
                       "aspect_ratio": s.aspect_ratio, "resolution_px": list(s.resolution_px)},
            "walk_length_m": list(self.walk_length_m), "walk_spread_m": self.walk_spread_m,
            "walk_angle_deg": self.walk_angle_deg, "tracker_sigma_m": self.tracker_sigma_m,
            "tracker_hz": self.tracker_hz, "camera_offset": self.camera_offset.to_list(),
            "tolerance": {"position_m": self.tolerance.position_m,
                          "angle_deg": self.tolerance.angle_deg},
            "rounds": self.rounds, "model": "planar (view_check path, camera at aim height)",
        }  # fmt: skip


@dataclass(frozen=True)
class Trial:
    index: int
    true_walks: tuple[Walk, ...]
    estimated_walks: tuple[Walk, ...]
    start: Pose2D  # the camera's initial pose (scene frame)


@dataclass(frozen=True)
class MethodResult:
    """One method on one trial; `initial`/`final` are fractions of the trial's maximum."""

    initial: float
    final: float
    maximum: float  # 1.0: the paper's normalisation
    initial_raw: float  # the normalized objective before dividing by the maximum
    final_raw: float
    maximum_raw: float
    planned: Pose2D  # the camera pose aimed at (scene frame)
    reached: Pose2D  # the camera's true pose at the end (scene frame)
    position_error_m: float  # true camera vs planned
    yaw_error_deg: float
    goals: int  # goals sent (1 + corrections)
    status: str  # the last goal's status

    @property
    def improvement(self) -> float:
        return (self.final - self.initial) / self.initial if self.initial > 0 else math.nan

    @property
    def difference(self) -> float:
        return self.maximum - self.final

    def as_dict(self) -> dict[str, object]:
        return {
            "initial": self.initial, "final": self.final, "maximum": self.maximum,
            "improvement": self.improvement, "difference": self.difference,
            "raw": {"initial": self.initial_raw, "final": self.final_raw,
                    "maximum": self.maximum_raw},
            "planned": self.planned.as_dict(), "reached": self.reached.as_dict(),
            "position_error_m": self.position_error_m, "yaw_error_deg": self.yaw_error_deg,
            "goals": self.goals, "status": self.status,
        }  # fmt: skip


@dataclass(frozen=True)
class ExperimentResult:
    setup: ExperimentSetup
    endpoint: str
    results: dict[str, tuple[MethodResult, ...]]

    def as_dict(self) -> dict[str, object]:
        out: dict[str, object] = {m: [r.as_dict() for r in self.results[m]] for m in METHODS}
        out["summary"] = {m: summary(self.results[m]) for m in METHODS}
        out["setup"] = self.setup.as_dict()
        out["endpoint"] = self.endpoint
        return out


def summary(results: tuple[MethodResult, ...]) -> dict[str, float]:
    finals = [r.final for r in results]
    errors = [r.position_error_m for r in results]
    return {
        "mean_final": statistics.fmean(finals),
        "min_final": min(finals),
        "max_final": max(finals),
        "mean_initial": statistics.fmean(r.initial for r in results),
        "mean_position_error_m": statistics.fmean(errors),
        "max_position_error_m": max(errors),
        "mean_yaw_error_deg": statistics.fmean(abs(r.yaw_error_deg) for r in results),
        "goals": float(sum(r.goals for r in results)),
    }


# --- the scene ------------------------------------------------------------------------------


def room_scene(setup: ExperimentSetup, walks: tuple[Walk, ...], name: str) -> Scene:
    """The room with `walks`, planar; cameras only where the robot can carry them."""
    w, h = setup.room
    c = ROBOT_CLEARANCE_M
    reach = ((c, c), (w - c, c), (w - c, h - c), (c, h - c))
    return Scene(
        sensor=setup.sensor,
        walks=walks,
        name=name,
        floor=Floor(outline=((0.0, 0.0), (w, 0.0), (w, h), (0.0, h))),
        cameras=CameraRules(count=1, mount_height_m=AIM_HEIGHT_M, zones=(reach,)),
        subject=Subject(aim_height_m=AIM_HEIGHT_M),
        view_check="path",
        objective="sum",  # one camera: the same as "best"
    )


def camera_pose(pose: Pose2D, cam_id: str = "robot") -> CameraPose:
    return CameraPose(cam_id, (pose.x, pose.y, AIM_HEIGHT_M), pose.yaw_deg)


def observability(scene: Scene, pose: Pose2D) -> float:
    return float(evaluate(scene, [camera_pose(pose)]).normalized)


# --- a trial ----------------------------------------------------------------------------------


def _walks(setup: ExperimentSetup, rng: np.random.Generator) -> tuple[Walk, ...]:
    w, h = setup.room
    centre = np.array([w / 2.0 + rng.uniform(-0.5, 0.5), 0.65 * h + rng.uniform(-0.3, 0.3)])
    heading = math.radians(rng.uniform(-15.0, 15.0))
    length = rng.uniform(*setup.walk_length_m)
    along = np.array([math.cos(heading), math.sin(heading)])
    side = np.array([-along[1], along[0]])
    walks = []
    for k in range(setup.walks):
        turn = math.radians(rng.normal(0.0, setup.walk_angle_deg))
        d = np.array([math.cos(heading + turn), math.sin(heading + turn)])
        c = centre + side * rng.normal(0.0, setup.walk_spread_m) + along * rng.normal(0.0, 0.05)
        half = (length + rng.normal(0.0, 0.1)) / 2.0
        a, b = c - d * half, c + d * half
        if k % 2:  # back and forth
            a, b = b, a
        walks.append(Walk(f"w{k + 1}", (float(a[0]), float(a[1])), (float(b[0]), float(b[1]))))
    return tuple(walks)


def _estimate(setup: ExperimentSetup, walk: Walk, rng: np.random.Generator) -> Walk:
    """The walk as a tracker sees it (noisy positions at its rate) and a line fit recovers it."""
    samples = max(3, int(walk.length / setup.walking_speed_m_s * setup.tracker_hz) + 1)
    t = np.linspace(0.0, 1.0, samples)
    start, end = np.array(walk.start), np.array(walk.end)
    xy = start + t[:, None] * (end - start) + rng.normal(0.0, setup.tracker_sigma_m, (samples, 2))
    piece = fit_piece(np.column_stack([t * walk.length / setup.walking_speed_m_s, xy]), walk.id)
    return replace(walk, start=piece.start, end=piece.end, source="video")


def _start_pose(
    setup: ExperimentSetup, scene: Scene, frames: RobotFrames, rng: np.random.Generator
) -> Pose2D:
    """A random camera pose from which every walk is in view and scores (the paper's start)."""
    w, h = setup.room
    centre = np.mean([wk.centre for wk in scene.walks], axis=0)
    for _ in range(10_000):
        x, y = rng.uniform(0.5, w - 0.5), rng.uniform(0.5, centre[1] - 1.0)
        yaw = math.degrees(math.atan2(centre[1] - y, centre[0] - x)) + rng.uniform(-10.0, 10.0)
        pose = Pose2D(float(x), float(y), yaw)
        base = frames.base_for_camera(pose)  # the robot's body must fit in the room too
        if not (0.3 < base.x < w - 0.3 and 0.3 < base.y < h - 0.3):
            continue
        report = evaluate(scene, [camera_pose(pose)])
        if all(r.in_view and r.observability > 0.0 for r in report.walks):
            return pose
    raise RuntimeError("no start pose sees every walk (room too small for the lens?)")


def make_trial(setup: ExperimentSetup, index: int) -> Trial:
    rng = np.random.default_rng([setup.seed, index])
    true_walks = _walks(setup, rng)
    estimated = tuple(_estimate(setup, wk, rng) for wk in true_walks)
    frames = RobotFrames(camera_offset=setup.camera_offset)
    start = _start_pose(setup, room_scene(setup, true_walks, "true"), frames, rng)
    return Trial(index, true_walks, estimated, start)


class ExperimentInterrupted(Exception):
    """The caller's `should_cancel` said stop: the robot's goal (if one ran) was canceled."""


CancelPoll = Callable[[], bool]
POLL_S = 0.1  # how often a running goal looks at `should_cancel`
CANCEL_WAIT_S = 1.0  # for the robot to confirm an interrupted goal's cancel (then we go anyway)


def _never() -> bool:
    return False


def _optimize(scene: Scene, should_cancel: CancelPoll) -> Placements:
    try:
        return optimize(scene, cameras=1, should_cancel=should_cancel)
    except Cancelled:
        raise ExperimentInterrupted("interrupted while planning") from None


def _plan(scene: Scene, should_cancel: CancelPoll = _never) -> Pose2D:
    best = _optimize(scene, should_cancel).cameras[0].pose
    return Pose2D(best.position[0], best.position[1], best.yaw_deg)


def _drive(
    client: RobotClient,
    goal: Pose2D,
    setup: ExperimentSetup,
    should_cancel: CancelPoll = _never,
) -> tuple[str, Pose2D]:
    """Send one goal and wait; (status, the pose the robot believes it ended at). Interrupted,
    the goal is canceled on the robot before `ExperimentInterrupted` is raised: a robot must not
    drive on after the operator pressed Ctrl-C."""
    handle = client.send_goal(goal, timeout_s=setup.goal_timeout_s)
    waited, limit = 0.0, setup.goal_timeout_s + 30.0
    state = handle.state()
    while not state.status.terminal and waited < limit:
        if should_cancel():
            handle.cancel()
            state = handle.wait(CANCEL_WAIT_S)
            said = (
                f"goal {handle.goal.goal_id} {state.status.value} on the robot"
                if state.status.terminal
                else f"a cancel of goal {handle.goal.goal_id} was sent, not yet confirmed"
            )
            raise ExperimentInterrupted(f"interrupted: {said}")
        state = handle.wait(POLL_S)
        waited += POLL_S
    if not state.status.terminal:
        handle.cancel()
        state = handle.wait(10.0)
    believed = state.pose or client.current_pose() or goal
    return state.status.value, believed


def _run_method(
    client: RobotClient,
    method: str,
    trial: Trial,
    setup: ExperimentSetup,
    frames: RobotFrames,
    true_scene: Scene,
    estimated_scene: Scene,
    maximum: float,
    should_cancel: CancelPoll = _never,
) -> MethodResult:
    client.sim_reset(frames.base_for_camera(trial.start))
    initial = observability(true_scene, trial.start)
    plan_scene = estimated_scene
    if method == "ours":
        cameras = replace(estimated_scene.cameras, tolerance=setup.tolerance)
        plan_scene = replace(estimated_scene, cameras=cameras)
    planned = _plan(plan_scene, should_cancel)
    goal = frames.base_for_camera(planned)  # map frame
    # As `vantage send` does: the base and the camera on the floor (raises otherwise).
    check_goal_in_scene(true_scene, frames.base_in_scene(goal), planned)
    status, believed = _drive(client, goal, setup, should_cancel)
    goals = 1
    if method == "ours":
        for _ in range(setup.rounds):
            if status != GoalStatus.SUCCEEDED.value:
                break
            fix = client.localize()
            if fix is None:
                break
            off = fix.distance_to(goal)
            if off <= setup.settle_xy_m and abs(fix.yaw_error_deg(goal)) <= setup.settle_yaw_deg:
                break
            correction = believed.compose(fix.inverse()).compose(goal)
            status, believed = _drive(client, correction, setup, should_cancel)
            goals += 1
    reached = frames.camera_for_base(client.sim_true_pose())
    final = observability(true_scene, reached)
    return MethodResult(
        initial=initial / maximum,
        final=final / maximum,
        maximum=1.0,
        initial_raw=initial,
        final_raw=final,
        maximum_raw=maximum,
        planned=planned,
        reached=reached,
        position_error_m=planned.distance_to(reached),
        yaw_error_deg=planned.yaw_error_deg(reached),
        goals=goals,
        status=status,
    )


def run_experiment(
    client: RobotClient,
    setup: ExperimentSetup | None = None,
    *,
    progress: Callable[[str], None] | None = None,
    should_cancel: CancelPoll | None = None,
) -> ExperimentResult:
    """Run every trial with both methods on `client` (a simulator: it needs `sim_reset` and
    `sim_true_pose`). The scene frame is the robot's map frame here; the camera sits at
    `setup.camera_offset` on the robot. `should_cancel` (Ctrl-C) is polled while planning and
    every `POLL_S` while a goal runs; then the goal is canceled and `ExperimentInterrupted`
    raised."""
    poll = should_cancel or _never
    setup = setup or ExperimentSetup()
    frames = RobotFrames(camera_offset=setup.camera_offset)
    results: dict[str, list[MethodResult]] = {m: [] for m in METHODS}
    for index in range(setup.trials):
        trial = make_trial(setup, index)
        true_scene = room_scene(setup, trial.true_walks, f"trial {index + 1} (true walks)")
        estimated_scene = room_scene(setup, trial.estimated_walks, f"trial {index + 1} (estimated)")
        maximum = float(_optimize(true_scene, poll).normalized)
        for method in METHODS:
            if poll():
                raise ExperimentInterrupted("interrupted between trials")
            result = _run_method(
                client, method, trial, setup, frames, true_scene, estimated_scene, maximum, poll
            )
            results[method].append(result)
            if progress is not None:
                progress(
                    f"trial {index + 1} {method}: initial {result.initial:.2f} -> final "
                    f"{result.final:.2f} (camera {100 * result.position_error_m:.1f} cm, "
                    f"{result.yaw_error_deg:+.1f} deg off the plan; {result.goals} goal(s))"
                )
    return ExperimentResult(
        setup, client.endpoint.display, {m: tuple(r) for m, r in results.items()}
    )


def table(result: ExperimentResult) -> str:
    """The paper's Table I, one block per method, with the mean and the range of each row."""
    lines = []
    n = result.setup.trials
    for method in METHODS:
        rows = result.results[method]
        lines.append(TITLES[method])
        header = "  Observability           " + "".join(f"{i + 1:>7}" for i in range(n))
        lines.append(header + "     mean")
        cells = (
            ("Initial Position", [r.initial for r in rows], "{:7.2f}"),
            ("Final Position", [r.final for r in rows], "{:7.2f}"),
            ("Percent Improvement", [100 * r.improvement for r in rows], "{:6.0f}%"),
            ("Theoretical Maximum", [r.maximum for r in rows], "{:7.2f}"),
            ("Diff. from Theoretical", [r.difference for r in rows], "{:7.2f}"),
            ("Camera error (cm)", [100 * r.position_error_m for r in rows], "{:7.1f}"),
        )
        for name, values, fmt in cells:
            mean = statistics.fmean(values)
            lines.append(f"  {name:<24}" + "".join(fmt.format(v) for v in values)
                         + "  " + fmt.format(mean).strip().rjust(7))  # fmt: skip
        lines.append("")
    return "\n".join(lines).rstrip() + "\n"
