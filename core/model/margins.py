"""Installation tolerance: placements that keep their walks when the installer is a little off.

The paper's optimum sits on cliffs (a walk counts from d = d0 on, and only while its corners are
inside the image), so a camera mounted 5 cm or 1 degree away from the plan can lose a walk
outright. With a tolerance (position within `position_m` in any direction, yaw and pitch each
within `angle_deg`) the optimizer counts a walk only with margins on both cliffs:

- distance: d >= d0 + position_m (the installed camera is then still at least d0 away);
- image edges: every corner at least `edge_margin` inside the image, measured as the angle to
  the image's side planes. The orientation error turns every direction by at most
  `rotation_error(angle_deg)` (a yaw and a pitch error compose into one rotation), and the
  position error turns the direction to a point r away by at most asin(position_m / r), taken at
  the typical cut-off distance `reference_m` (the walks' median d0 + position_m).

So a counted walk whose corners are at least `reference_m` away stays counted under any installation
error within the tolerance (path check: corners within the real image's vertical extent). Its score
is no lower bound: it drifts with the change of distance and angles;
`vantage.core.objective.simulated_installs` measures what survives by simulating installations. The
margins act as a narrower lens (`narrowed_tangents`) and a farther cut-off, so every kernel runs
unchanged on them.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, replace

import numpy as np

from vantage.core.model.scene import CameraPose, InstallTolerance, Scene, Sensor

__all__ = [
    "Margins",
    "check_tolerance",
    "ToleranceError",
    "narrowed_tangents",
    "rotation_error",
    "scene_margins",
    "with_tolerance",
]


class ToleranceError(ValueError):
    """A tolerance this scene's lens or walks cannot honour (the message says which and why)."""


@dataclass(frozen=True)
class Margins:
    """The cliffs' margins for one scene and tolerance (radians and metres)."""

    tolerance: InstallTolerance
    cutoff_m: float  # added to every walk's d0
    edge_margin: float  # radians kept between every counted corner and the image's sides
    reference_m: float  # distance the position error's angle is taken at

    @property
    def edge_margin_deg(self) -> float:
        return math.degrees(self.edge_margin)


def with_tolerance(scene: Scene, tolerance: InstallTolerance | None = None) -> Scene:
    """`scene` with `tolerance` (default: none, the nominal model) as its cameras' tolerance."""
    return replace(scene, cameras=replace(scene.cameras, tolerance=tolerance or InstallTolerance()))


def rotation_error(angle_deg: float) -> float:
    """Largest turn (radians) of any direction when yaw and pitch are each off by `angle_deg`.

    Yaw turns about the vertical and pitch about the camera's horizontal right axis, which are
    perpendicular: the composed rotation's angle t has cos(t / 2) = cos(a / 2) cos(b / 2),
    largest at |a| = |b| = angle_deg. Written with sin(t / 2) = sin(h) sqrt(1 + cos(h)^2),
    h = angle / 2, which stays exact for tiny angles (acos near 1 would round them to 0).
    """
    half = math.radians(angle_deg) / 2.0
    return 2.0 * math.asin(min(1.0, math.sin(half) * math.sqrt(1.0 + math.cos(half) ** 2)))


def scene_margins(scene: Scene) -> Margins | None:
    """The margins of the scene's tolerance, or None when it has none (the nominal model)."""
    tol = scene.cameras.tolerance
    if not tol.active:
        return None
    lengths = np.array([w.length for w in scene.walks if w.weight > 0], dtype=np.float64)
    if lengths.size == 0:
        lengths = np.array([w.length for w in scene.walks] or [1.0], dtype=np.float64)
    reference = float(np.median([scene.sensor.d0(x) for x in lengths])) + tol.position_m
    margin = rotation_error(tol.angle_deg) + math.asin(min(1.0, tol.position_m / reference))
    return Margins(tol, tol.position_m, margin, reference)


def narrowed_tangents(sensor: Sensor, margins: Margins, body: bool) -> tuple[float, float]:
    """(tan_h, tan_v) of the narrower lens whose image keeps `margins.edge_margin` from the
    sensor's image sides.

    Body check: both half-angles shrink by the same amount, found by bisection so that the
    narrowed image's corner direction (the point of it nearest the sides) keeps the margin from
    both side planes. Path check: only the horizontal half-angle shrinks (the test has no
    vertical limit), so that directions up to the real image's top and bottom edges keep the
    margin from the left and right planes (a pitched camera sees the walks off its horizontal
    midline; a direction beyond the real image's vertical extent is not covered).
    """
    alpha = sensor.hfov_rad / 2.0
    beta = sensor.vfov_rad / 2.0
    m = margins.edge_margin
    hint = (
        f"the tolerance's margin is {math.degrees(m):.2f} deg but the lens's half field of view "
        f"is {math.degrees(alpha):.1f} x {math.degrees(beta):.1f} deg: use a smaller tolerance "
        "or a wider lens"
    )
    sin_m = math.sin(m)

    def slack(a: float) -> float:
        th = math.tan(alpha - a)
        tv = math.tan(beta - a) if body else math.tan(beta)
        norm = math.sqrt(1.0 + th * th + tv * tv)
        side_h = (math.sin(alpha) - th * math.cos(alpha)) / norm
        side_v = (math.sin(beta) - tv * math.cos(beta)) / norm if body else math.inf
        return min(side_h, side_v) - sin_m

    top = min(alpha, beta) if body else alpha
    if slack(top * (1.0 - 1e-9)) < 0.0:
        raise ToleranceError(hint)
    lo, hi = 0.0, top * (1.0 - 1e-9)
    for _ in range(60):  # slack grows with the shrink a; 60 halvings reach double precision
        mid = 0.5 * (lo + hi)
        if slack(mid) >= 0.0:
            hi = mid
        else:
            lo = mid
    return math.tan(alpha - hi), math.tan(beta - hi) if body else math.tan(beta)


def check_tolerance(
    scene: Scene,
    tolerance: InstallTolerance | None = None,
    poses: Iterable[CameraPose] | None = None,
) -> None:
    """Raise `ToleranceError` when `tolerance` (default: the scene's) leaves no image for a
    lens it applies to; the message says why and what to change.

    The lenses: those of `poses` (each its own or the scene's), or without poses the scene's
    (the cameras to be placed) and its fixed cameras'."""
    if tolerance is not None:
        scene = with_tolerance(scene, tolerance)
    margins = scene_margins(scene)
    if margins is None:
        return
    body = scene.view_check == "body"
    cameras = tuple(scene.cameras.fixed) if poses is None else tuple(poses)
    lenses = {p.sensor or scene.sensor for p in cameras}
    if poses is None:
        lenses.add(scene.sensor)
    for lens in lenses:
        narrowed_tangents(lens, margins, body)
