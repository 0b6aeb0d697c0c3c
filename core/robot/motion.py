"""The simulated robot's body: a differential drive, its odometry and how that odometry errs.

The robot navigates on its odometry, as the paper's ATRV-JR did: the controller drives the pose
it *believes* (dead reckoning from its wheel encoders) to the goal, and reports success when
that pose arrives. The *true* pose moves with the real wheels, which differ from the nominal ones
the odometry assumes (Borenstein & Feng's systematic errors, UMBmark 1996):

- `scale`: both wheels' effective diameter off by this fraction (tyre wear, load): distances
  come out wrong by the same fraction;
- `diameter_ratio`: right wheel larger than the left by this fraction of the nominal diameter:
  the robot curves while the odometry believes it drives straight (dθ/ds = ratio / wheelbase);
- `wheelbase`: the effective wheelbase (contact points of a skid-steered body) off by this
  fraction: every turn is off by the same fraction of its angle;

plus non-systematic slip: along-track and heading noise whose variance grows linearly with the
distance travelled and angle turned (random walk). Systematic errors are drawn once per robot
(`OdometryErrorModel.draw`). The defaults put 70 % of the final errors of the experiment's moves
(1-10 m, median 4 m, two turns) within 5-25 cm, median 13 cm (tested; the paper's robot
"consistently demonstrated positioning errors of 5 to 25 cm"), with heading errors of 1 deg
(median) to 3 deg (90th percentile).

The controller turns on the spot to face the goal, drives to it with heading correction and
speed ramps, then turns to the goal's yaw (Nav2's rotation shim plus a pure-pursuit style
follower, reduced to a straight line: an empty floor needs no planner). Short moves whose goal is
behind the robot are driven backwards instead of turning around, as Nav2's regulated pure
pursuit does with `allow_reversing`. Pure Python, fixed time step: deterministic for a seed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vantage.core.robot.frames import Pose2D

__all__ = [
    "DiffDriveRobot",
    "DriveLimits",
    "MotionPhase",
    "OdometryErrorModel",
    "OdometryErrors",
]

WHEEL_RADIUS_M = 0.125
WHEELBASE_M = 0.5  # the ATRV-JR is about 0.55 m wide between its wheels
TWO_PI = 2.0 * math.pi


def _wrap(angle: float) -> float:
    return math.remainder(angle, TWO_PI)


@dataclass(frozen=True)
class DriveLimits:
    """Speeds and tolerances of the controller (indoor speeds of a mid-size research robot)."""

    max_speed_m_s: float = 0.4
    max_turn_rate_deg_s: float = 45.0
    accel_m_s2: float = 0.4
    turn_accel_deg_s2: float = 90.0
    xy_tolerance_m: float = 0.02  # the odometry must put the robot this close to the goal...
    yaw_tolerance_deg: float = 0.5  # ...and its heading this close
    reverse_within_m: float = 0.6  # a goal behind the robot and nearer than this: reverse


@dataclass(frozen=True)
class OdometryErrors:
    """One robot's odometry errors (fractions; slip in units per square root of metre)."""

    scale: float = 0.0
    diameter_ratio: float = 0.0
    wheelbase: float = 0.0
    slip_per_sqrt_m: float = 0.0  # along-track slip: sd of metres per sqrt(metre travelled)
    heading_slip_per_sqrt_m: float = 0.0  # sd of radians per sqrt(metre of wheel travel)


@dataclass(frozen=True)
class OdometryErrorModel:
    """The distribution robots' systematic errors are drawn from (typical sizes)."""

    scale_sd: float = 0.025
    diameter_ratio_sd: float = 0.0018
    wheelbase_sd: float = 0.007
    slip_per_sqrt_m: float = 0.012
    heading_slip_per_sqrt_m: float = 0.004

    def draw(self, rng: np.random.Generator) -> OdometryErrors:
        """One robot's errors: each systematic error has a random sign and a size between half
        and one and a half of its typical value (a real robot is never exactly calibrated)."""

        def systematic(typical: float) -> float:
            return float(rng.choice((-1.0, 1.0)) * rng.uniform(0.5, 1.5) * typical)

        return OdometryErrors(
            scale=systematic(self.scale_sd),
            diameter_ratio=systematic(self.diameter_ratio_sd),
            wheelbase=systematic(self.wheelbase_sd),
            slip_per_sqrt_m=self.slip_per_sqrt_m,
            heading_slip_per_sqrt_m=self.heading_slip_per_sqrt_m,
        )


class MotionPhase:
    IDLE = "idle"
    TURN = "turn"  # turning on the spot to face the goal
    DRIVE = "drive"
    FINAL_TURN = "final_turn"  # turning to the goal's yaw
    ARRIVED = "arrived"
    STALLED = "stalled"  # a fault: wheels stopped, goal not reached


class DiffDriveRobot:
    """True pose, odometry pose and the controller of one differential-drive robot.

    Poses inside are (x, y, θ) in metres and radians; the odometry frame coincides with the
    map frame at the start (a robot with no localisation of its own).
    """

    def __init__(
        self,
        start: Pose2D,
        errors: OdometryErrors,
        rng: np.random.Generator,
        limits: DriveLimits | None = None,
    ) -> None:
        self.errors = errors
        self.limits = limits or DriveLimits()
        self.rng = rng
        self.true = [start.x, start.y, start.yaw]
        self.odom = [start.x, start.y, start.yaw]
        self.speed = 0.0  # commanded linear speed (m/s), after the ramps
        self.turn_rate = 0.0  # rad/s
        self.phase = MotionPhase.IDLE
        self.goal: tuple[float, float, float] | None = None  # odometry frame
        self.direction = 1.0  # +1 forward, -1 reversing
        self.travelled_m = 0.0
        self.attempts = 0

    # --- poses -----------------------------------------------------------------------------

    def true_pose(self) -> Pose2D:
        return Pose2D.from_radians(*self.true)

    def odom_pose(self) -> Pose2D:
        return Pose2D.from_radians(*self.odom)

    def teleport(self, pose: Pose2D) -> None:
        """Put the robot at `pose` (true and believed), at rest, with no goal."""
        self.true = [pose.x, pose.y, pose.yaw]
        self.odom = [pose.x, pose.y, pose.yaw]
        self.stop()

    # --- goals -----------------------------------------------------------------------------

    def set_goal(self, pose: Pose2D) -> None:
        """Drive to `pose` (given in the odometry frame, the frame the robot navigates in)."""
        self.goal = (pose.x, pose.y, pose.yaw)
        self.attempts = 0
        self._plan()

    def stop(self) -> None:
        self.goal = None
        self.phase = MotionPhase.IDLE
        self.speed = self.turn_rate = 0.0

    def stall(self) -> None:
        """A fault: the wheels stop turning but the goal stays (the robot never finishes)."""
        self.phase = MotionPhase.STALLED
        self.speed = self.turn_rate = 0.0

    def distance_remaining(self) -> float:
        if self.goal is None:
            return 0.0
        return math.hypot(self.goal[0] - self.odom[0], self.goal[1] - self.odom[1])

    def _plan(self) -> None:
        assert self.goal is not None
        gx, gy, _ = self.goal
        x, y, th = self.odom
        d = math.hypot(gx - x, gy - y)
        if d <= self.limits.xy_tolerance_m / 2.0:
            self.phase = MotionPhase.FINAL_TURN
            return
        bearing = math.atan2(gy - y, gx - x)
        behind = abs(_wrap(bearing - th)) > math.pi / 2.0
        self.direction = -1.0 if behind and d < self.limits.reverse_within_m else 1.0
        self.phase = MotionPhase.TURN

    def _heading_target(self) -> float:
        assert self.goal is not None
        bearing = math.atan2(self.goal[1] - self.odom[1], self.goal[0] - self.odom[0])
        return bearing if self.direction > 0 else _wrap(bearing + math.pi)

    # --- the control loop -------------------------------------------------------------------

    def _turn_command(self, error: float) -> float:
        lim = self.limits
        w_max = math.radians(lim.max_turn_rate_deg_s)
        alpha = math.radians(lim.turn_accel_deg_s2)
        # The fastest rate that can still stop at the target, and a linear tail near it.
        w = min(w_max, math.sqrt(2.0 * alpha * abs(error)), 4.0 * abs(error))
        return math.copysign(w, error)

    def _command(self) -> tuple[float, float]:
        """(speed, turn rate) the controller asks for, from the believed pose."""
        lim = self.limits
        if self.goal is None or self.phase in (MotionPhase.IDLE, MotionPhase.ARRIVED):
            return 0.0, 0.0
        if self.phase == MotionPhase.STALLED:
            return 0.0, 0.0
        gx, gy, gth = self.goal
        x, y, th = self.odom
        yaw_tol = math.radians(lim.yaw_tolerance_deg)
        if self.phase == MotionPhase.TURN:
            error = _wrap(self._heading_target() - th)
            if abs(error) < yaw_tol / 2.0 and abs(self.turn_rate) < 0.05:
                self.phase = MotionPhase.DRIVE
            else:
                return 0.0, self._turn_command(error)
        if self.phase == MotionPhase.DRIVE:
            heading = th if self.direction > 0 else _wrap(th + math.pi)
            along = (gx - x) * math.cos(heading) + (gy - y) * math.sin(heading)
            if along <= lim.xy_tolerance_m / 4.0:
                self.phase = MotionPhase.FINAL_TURN
            else:
                v = min(lim.max_speed_m_s, math.sqrt(2.0 * lim.accel_m_s2 * along), 2.0 * along)
                w = 0.0
                if along > 0.1:  # steer only while the bearing is well defined
                    w = 1.5 * _wrap(self._heading_target() - th)
                    w_cap = math.radians(lim.max_turn_rate_deg_s) / 2.0
                    w = max(-w_cap, min(w_cap, w))
                return self.direction * v, w
        if self.phase == MotionPhase.FINAL_TURN:
            error = _wrap(gth - th)
            if abs(error) < yaw_tol and abs(self.turn_rate) < 0.05:
                d = math.hypot(gx - x, gy - y)
                if d <= lim.xy_tolerance_m or self.attempts >= 3:
                    self.phase = MotionPhase.ARRIVED
                else:  # drifted off while turning: go again (bounded)
                    self.attempts += 1
                    self._plan()
                return 0.0, 0.0
            return 0.0, self._turn_command(error)
        return 0.0, 0.0

    def arrived_within_tolerance(self) -> bool:
        """True when the odometry puts the robot at the goal (what the robot reports)."""
        if self.goal is None:
            return False
        lim = self.limits
        gx, gy, gth = self.goal
        d = math.hypot(gx - self.odom[0], gy - self.odom[1])
        return (
            d <= lim.xy_tolerance_m
            and abs(_wrap(gth - self.odom[2])) <= math.radians(lim.yaw_tolerance_deg) * 1.01
        )

    def step(self, dt: float) -> None:
        """Advance `dt` seconds: controller on the odometry, wheels move the true pose."""
        v_cmd, w_cmd = self._command()
        lim = self.limits
        dv = lim.accel_m_s2 * dt * 2.0  # braking may be harder than speeding up
        dw = math.radians(lim.turn_accel_deg_s2) * dt * 2.0
        self.speed += max(-dv, min(dv, v_cmd - self.speed))
        self.turn_rate += max(-dw, min(dw, w_cmd - self.turn_rate))
        if self.phase in (MotionPhase.IDLE, MotionPhase.ARRIVED, MotionPhase.STALLED):
            self.speed = self.turn_rate = 0.0
            return
        self._integrate(self.speed, self.turn_rate, dt)

    def _integrate(self, v: float, w: float, dt: float) -> None:
        e = self.errors
        r, b = WHEEL_RADIUS_M, WHEELBASE_M
        # Wheel angular speeds the motor controller holds for (v, w) on the nominal geometry;
        # the encoders count exactly these.
        omega_r = (v + w * b / 2.0) / r
        omega_l = (v - w * b / 2.0) / r
        ds_odom = r * (omega_r + omega_l) / 2.0 * dt
        dth_odom = r * (omega_r - omega_l) / b * dt
        # The real wheels' radii and the real wheelbase move the body.
        r_right = r * (1.0 + e.scale + e.diameter_ratio / 2.0)
        r_left = r * (1.0 + e.scale - e.diameter_ratio / 2.0)
        b_true = b * (1.0 + e.wheelbase)
        ds_true = (r_right * omega_r + r_left * omega_l) / 2.0 * dt
        dth_true = (r_right * omega_r - r_left * omega_l) / b_true * dt
        wheel_travel = (abs(r * omega_r) + abs(r * omega_l)) / 2.0 * dt
        if wheel_travel > 0.0:
            root = math.sqrt(wheel_travel)
            ds_true += e.slip_per_sqrt_m * root * float(self.rng.standard_normal())
            dth_true += e.heading_slip_per_sqrt_m * root * float(self.rng.standard_normal())
        self.travelled_m += abs(ds_odom)
        for pose, ds, dth in ((self.odom, ds_odom, dth_odom), (self.true, ds_true, dth_true)):
            mid = pose[2] + dth / 2.0
            pose[0] += ds * math.cos(mid)
            pose[1] += ds * math.sin(mid)
            pose[2] = _wrap(pose[2] + dth)
