"""Camera placement: one camera exactly, several cameras sharing the walks.

Single camera: sample the objective surface, then refine the best distinct peaks by a pattern
(compass) search over position with the orientation solved exactly at every probe. The optimum
sits on discontinuities (the d = d0 circle, field-of-view edges); a compass search only ever
accepts probes that score, so it walks up to a cliff from the side that counts and halves its step
down to `POSITION_TOLERANCE_M` there instead of falling off.

Several cameras, best-camera objective: greedy seeding (each camera placed for what the others
leave to gain), then alternating improvement — every walk is credited to its best camera, each
camera is re-placed for its walks plus the ones no camera sees well — accepting a move only when
the exact objective rises, with restarts from other surface peaks. Fixed cameras count but never
move. The paper's sum objective separates per camera, so its optimum puts every camera on the
single-camera optimum: all cameras pile onto one spot (kept for fidelity and comparison).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from vantage.core.floorplan.mounting import (
    MountRegion,
    NoMountPosition,
    legal_points,
    mount_region,
    no_mount_position_message,
)
from vantage.core.kernels import compass
from vantage.core.kernels.camera_model import ASCENT
from vantage.core.kernels.orientation import CERTIFY_TOL
from vantage.core.kernels.problem import PITCH_LIMIT_RAD, PROBE_ROUNDS, Problem, build_problem
from vantage.core.kernels.walk_layout import CX, CY, D0
from vantage.core.model.placements import Placements
from vantage.core.model.scene import CameraPose, Scene
from vantage.core.objective.evaluate import evaluate
from vantage.core.objective.scores import pose_scores
from vantage.core.objective.surface import Surface, objective_surface
from vantage.core.optimize.certify import certify_single_camera

POSITION_TOLERANCE_M = 1e-5
SURFACE_RESOLUTION = 64
PEAKS_TO_REFINE = 4
FINE_REFINES = 2  # coarse-refined peaks that are then refined to POSITION_TOLERANCE_M
RESTARTS = 3
REPLACE_ROUNDS = 1  # rounds of global re-placement of each camera (see _replace_globally)
MAX_ROUNDS = 6


class Cancelled(Exception):
    """Raised inside the search when the caller's `should_cancel` says so."""


@dataclass(frozen=True)
class Candidate:
    x: float
    y: float
    yaw: float  # radians
    pitch: float  # radians
    value: float  # single-camera objective under the weights it was found for
    gap: float | None = None  # proven: no pose scores more than value * (1 + gap)


def refine(
    scene: Scene,
    problem: Problem,
    start: tuple[float, float],
    weight: np.ndarray,
    *,
    step: float,
    tolerance: float = POSITION_TOLERANCE_M,
    max_iterations: int = 400,
    region: MountRegion | None = None,
) -> Candidate:
    """Compass search from `start`; every probe solves the orientation exactly.

    Each probe is tried twice: as is, and pushed back out of the d0 circles of the walks the
    camera sees now. The second kind slides along a d = d0 cliff: the optimum often lies on
    one, where every plain probe either falls off (inside d0) or loses resolution (outward).
    """
    region = region or mount_region(scene)
    x, y = (float(v) for v in region.project(np.array([start]))[0])
    value, yaw, pitch = (
        float(v[0]) for v in problem.best_at(np.array([x]), np.array([y]), weight, polish=True)
    )
    circles = _d0_circles(problem)
    plan = problem.plan(ASCENT, PROBE_ROUNDS)
    x, y, value, yaw, pitch = compass.compass_search(
        problem.walks, problem.base(weight), problem.sight, (x, y, value, yaw, pitch),
        float(step), float(tolerance), int(max_iterations), circles, region.arrays,
        problem.pitch_starts, problem.camera, plan, problem.level,
        problem.count >= compass.PARALLEL_WALKS,
    )  # fmt: skip
    if problem.fit_pitch:
        # Probes start their pitch search near the current one; a last dense search makes sure
        # the final pose's pitch is the best one there, not just a local one.
        pv, pyaw, ppitch = problem.best_at(np.array([x]), np.array([y]), weight, polish=True)
        if pv[0] > value:
            value, yaw, pitch = float(pv[0]), float(pyaw[0]), float(ppitch[0])
    return Candidate(x, y, yaw, pitch, value)


def _d0_circles(problem: Problem) -> tuple[np.ndarray, np.ndarray]:
    """Walk centres and the floor radius of each walk's d = d0 sphere at mount height."""
    centres = np.ascontiguousarray(problem.walks[:, CX : CY + 1])
    dz = problem.aim_height - problem.height
    d0 = problem.walks[:, D0] * (1.0 + 1e-10)
    return centres, np.ascontiguousarray(np.sqrt(np.maximum(d0 * d0 - dz * dz, 0.0)))


def surface_peaks(
    surface: Surface, count: int, fallback: np.ndarray | None = None
) -> list[tuple[float, float]]:
    """The `count` highest local maxima of the surface (3x3 neighbourhood), best first.

    A surface with no legal cell (a zone smaller than a cell) gives the `fallback` points."""
    v = np.where(surface.mask, surface.value, -np.inf)
    padded = np.pad(v, 1, constant_values=-np.inf)
    neighbourhood = np.stack(
        [
            padded[1 + dy : 1 + dy + v.shape[0], 1 + dx : 1 + dx + v.shape[1]]
            for dy in (-1, 0, 1)
            for dx in (-1, 0, 1)
        ]
    )
    is_peak = (v >= neighbourhood.max(axis=0)) & np.isfinite(v) & (v > 0)
    iy, ix = np.nonzero(is_peak)
    order = np.argsort(-v[iy, ix], kind="stable")[:count]
    peaks = [(float(surface.xs[ix[k]]), float(surface.ys[iy[k]])) for k in order]
    if not peaks:
        if surface.mask.any() or fallback is None or len(fallback) == 0:
            by, bx = surface.best_cell()
            peaks = [(float(surface.xs[bx]), float(surface.ys[by]))]
        else:
            peaks = [(float(x), float(y)) for x, y in fallback[:count]]
    return peaks


def best_single_camera(
    scene: Scene,
    problem: Problem,
    weight: np.ndarray,
    *,
    resolution: int = SURFACE_RESOLUTION,
    peaks: int = PEAKS_TO_REFINE,
    check: Callable[[], None] = lambda: None,
    certify: bool = False,
) -> tuple[Candidate, list[tuple[float, float]]]:
    """The single-camera optimum for `weight`; also returns the seeds it tried.

    With `certify` (planar model or body check) a branch and bound over positions finds the
    optimum and proves it within `CERTIFY_TOL` (`vantage.core.optimize.certify`), then a compass
    search polishes it onto its cliff; the result's `gap` is the proof. Otherwise (or if the
    proof runs out of nodes) the map-and-refine search below, which proves nothing.
    """
    if certify and certifiable(problem):
        region = mount_region(scene)
        cert = certify_single_camera(
            problem, region, weight, (0.0, 0.0, 0.0, 0.0, 0.0), tol=CERTIFY_TOL,
            pitch_lim=PITCH_LIMIT_RAD, peaks=peaks, check=check,
        )  # fmt: skip
        polished = refine(scene, problem, (cert.x, cert.y), weight, step=0.05, region=region)
        if cert.value > polished.value:  # the polish re-solves the orientation: never worse
            polished = Candidate(cert.x, cert.y, cert.yaw, cert.pitch, cert.value)
        top = cert.value * (1.0 + cert.gap)
        if cert.gap <= CERTIFY_TOL:
            gap = max(0.0, top / polished.value - 1.0) if polished.value > 0 else 0.0
            return dataclasses.replace(polished, gap=gap), list(cert.peaks)
        fallback, seeds = best_single_camera(
            scene, problem, weight, resolution=resolution, peaks=peaks, check=check
        )
        polished = fallback if fallback.value > polished.value else polished
        gap = max(0.0, top / polished.value - 1.0) if polished.value > 0 else math.inf
        return dataclasses.replace(polished, gap=gap), seeds
    # Seeds only: the map's extra look (mounted) changes no result here and costs 25-50 %.
    surface = objective_surface(
        scene, resolution=resolution, problem=problem, weight=weight, look=False
    )
    seeds = surface_peaks(surface, peaks, None if surface.mask.any() else _best_legal(
        scene, problem, weight, peaks))  # fmt: skip
    coarse: list[Candidate] = []
    for seed in seeds:
        check()
        coarse.append(refine(scene, problem, seed, weight, step=surface.cell_m, tolerance=3e-2))
    coarse.sort(key=lambda c: -c.value)
    best: Candidate | None = None
    for cand in coarse[:FINE_REFINES]:
        check()
        fine = refine(scene, problem, (cand.x, cand.y), weight, step=0.05)
        if best is None or fine.value > best.value:
            best = fine
    assert best is not None
    return best, seeds


def certifiable(problem: Problem) -> bool:
    """The position branch and bound applies: the planar model or the body check."""
    return bool(problem.level or problem.body)


def _pose(cam_id: str, cand: Candidate, height: float) -> CameraPose:
    yaw_deg = math.degrees(math.atan2(math.sin(cand.yaw), math.cos(cand.yaw)))
    return CameraPose(cam_id, (cand.x, cand.y, height), yaw_deg, math.degrees(cand.pitch))


def _q_rows(scene: Scene, poses: Sequence[CameraPose]) -> np.ndarray:
    if not poses:
        return np.zeros((0, len(scene.walks)))
    return pose_scores(scene, poses)


def _best_value(q: np.ndarray, weight: np.ndarray) -> float:
    return float(weight @ q.max(axis=0)) if q.shape[0] else 0.0


def _free_ids(scene: Scene, count: int) -> list[str]:
    taken = {p.id for p in scene.cameras.fixed}
    ids: list[str] = []
    k = 1
    while len(ids) < count:
        if f"cam{k}" not in taken:
            ids.append(f"cam{k}")
        k += 1
    return ids


def optimize(
    scene: Scene,
    *,
    cameras: int | None = None,
    objective: str | None = None,
    seed: int = 0,
    initial: Sequence[CameraPose] | None = None,
    quick: bool = False,
    should_cancel: Callable[[], bool] | None = None,
    resolution: int = SURFACE_RESOLUTION,
    progress: Callable[[str], None] | None = None,
) -> Placements:
    """Place `cameras` cameras (default `scene.cameras.count`, fixed ones included).

    Args:
        objective: "best" (default from the scene) or "sum" (the paper's eq. 5).
        seed: restarts draw their starting peaks from this seed; same seed, same result.
        initial: poses to start from; with `quick` only a local refinement from them is done
            (the UI's fast first answer), without it they join the candidates of the search.
        should_cancel: polled between refinements; raises `Cancelled` when it returns True.
        progress: called with a short phase description as the search moves on (a big floor
            takes seconds; the CLI shows these).
    Returns:
        Placements whose figures come from `evaluate` (fixed cameras first).
    """
    kind = objective or scene.objective
    total = scene.cameras.count if cameras is None else int(cameras)
    fixed = tuple(scene.cameras.fixed)
    free = max(0, total - len(fixed))
    height = scene.cameras.mount_height_m

    def check() -> None:
        if should_cancel is not None and should_cancel():
            raise Cancelled()

    def phase(text: str, value: float | None = None) -> None:
        if progress is not None:
            total_w = float(problem.total_weight)
            best = f" (best so far {value / total_w:.4f})" if value and total_w > 0 else ""
            progress(text + best)

    problem = build_problem(scene)
    weight = problem.weight
    ids = _free_ids(scene, free)
    if free == 0 or problem.count == 0 or problem.total_weight <= 0:
        poses = list(fixed) + _idle_poses(scene, ids, initial)
        return evaluate(scene, poses, objective=kind)

    starts = [p for p in (initial or ()) if p.id not in {f.id for f in fixed}]
    if quick and starts:
        poses = _quick(scene, problem, fixed, starts, ids, height, kind, check)
        return evaluate(scene, list(fixed) + poses, objective=kind)
    # After the quick path (the app's ~15 ms first answer, refined from legal poses on screen).
    if len(legal_points(scene)) == 0:
        raise NoMountPosition(no_mount_position_message(scene))

    if kind == "sum":
        best, _ = best_single_camera(
            scene, problem, weight, resolution=resolution, check=check, certify=True
        )
        poses = _legalised(
            scene, problem, _q_rows(scene, fixed), [_pose(i, best, height) for i in ids], height
        )
        return _with_proof(evaluate(scene, list(fixed) + poses, objective=kind), best, fixed)

    rng = np.random.default_rng(seed)
    q_fixed = _q_rows(scene, fixed)
    # The first camera is certified for a single free camera (the answer), and in the planar
    # model for any number (there the proof is cheap, ~30 ms at 200 walks, and a better first
    # camera makes a better team: +5 % on the four-camera benchmark).
    greedy, seeds, first = _greedy(
        scene, problem, q_fixed, ids, height, resolution, check,
        certify_first=free == 1 or problem.level, phase=phase,
    )  # fmt: skip
    if free > 1:
        phase("trading walks between the cameras")
    best_poses = _alternate(scene, problem, q_fixed, greedy, height, check)
    best_value = _best_value(np.vstack([q_fixed, _q_rows(scene, best_poses)]), weight)
    if free > 1 and scene.cameras.mount == "anywhere" and not scene.cameras.zones:
        # A second start from the perimeter: cameras on the walls looking in are a strong
        # configuration that greedy seeding from the open floor often misses.
        phase("a second start from the perimeter", best_value)
        walls = dataclasses.replace(
            scene, cameras=dataclasses.replace(scene.cameras, mount="walls")
        )
        perimeter, _, _ = _greedy(
            walls, problem, q_fixed, ids, height, resolution, check, certify_first=False
        )
        perimeter = _alternate(scene, problem, q_fixed, perimeter, height, check)
        v = _best_value(np.vstack([q_fixed, _q_rows(scene, perimeter)]), weight)
        if v > best_value:
            best_poses, best_value = perimeter, v
    if starts:
        warm = _alternate(scene, problem, q_fixed, _fill(starts, greedy, ids), height, check)
        v = _best_value(np.vstack([q_fixed, _q_rows(scene, warm)]), weight)
        if v > best_value:
            best_poses, best_value = warm, v
    if free > 1:
        for _ in range(REPLACE_ROUNDS):
            phase("re-placing each camera over the whole floor", best_value)
            trial = _replace_globally(
                scene, problem, q_fixed, best_poses, height, resolution, check
            )
            v = _best_value(np.vstack([q_fixed, _q_rows(scene, trial)]), weight)
            if v <= best_value * (1.0 + 1e-9):
                break
            best_poses = _alternate(scene, problem, q_fixed, trial, height, check)
            best_value = _best_value(np.vstack([q_fixed, _q_rows(scene, best_poses)]), weight)
        for k in range(RESTARTS):
            check()
            phase(f"restart {k + 1} of {RESTARTS}", best_value)
            trial = _restart(scene, problem, best_poses, seeds, rng, height)
            trial = _alternate(scene, problem, q_fixed, trial, height, check)
            v = _best_value(np.vstack([q_fixed, _q_rows(scene, trial)]), weight)
            if v > best_value * (1.0 + 1e-12):
                best_poses, best_value = trial, v
    phase("final polish", best_value)
    best_poses = _polish(scene, problem, q_fixed, best_poses, height, check)
    if free > 1:
        phase("checking the team against the best single camera")
        best_poses = _at_least_one_camera(
            scene, problem, q_fixed, best_poses, height, resolution, check
        )
    best_poses = _legalised(scene, problem, q_fixed, best_poses, height)
    if free > 1:
        best_poses = _without_idle(scene, problem, q_fixed, best_poses, height, resolution, check)
        phase("re-placing the weakest cameras")
        best_poses = _weak_replaced(scene, problem, q_fixed, best_poses, height, resolution, check)
    result = evaluate(scene, list(fixed) + list(best_poses), objective=kind)
    return _with_proof(result, first, fixed) if free == 1 else result


def _best_legal(scene, problem, weight, count: int) -> np.ndarray:
    """The `count` best legal positions of `legal_points` for `weight` (best first)."""
    points = legal_points(scene)
    if len(points) == 0:
        return points
    value, _, _ = problem.best_at(points[:, 0], points[:, 1], weight, polish=False)
    return points[np.argsort(-value, kind="stable")[:count]]


def _legalised(scene, problem, q_fixed, poses, height):
    """Every pose at a legal position: one the search left outside the mount region (a zone
    narrower than its grid and steps) moves to the best legal candidate for its share of the
    walks, then refines there. A guard; on ordinary floors it changes nothing."""
    region = mount_region(scene)
    poses = list(poses)
    for i, pose in enumerate(poses):
        if region.contains(np.array([pose.position[:2]]))[0]:
            continue
        others = np.vstack([q_fixed, _q_rows(scene, poses[:i] + poses[i + 1 :])])
        seen = others.max(axis=0) if others.shape[0] else np.zeros(problem.count)
        w = problem.weight * np.maximum(0.0, 1.0 - seen)
        spot = _best_legal(scene, problem, w, 1)
        if len(spot) == 0:
            raise NoMountPosition(no_mount_position_message(scene))
        cand = refine(scene, problem, (float(spot[0, 0]), float(spot[0, 1])), w, step=0.05,
                      region=region)  # fmt: skip
        if not region.contains(np.array([[cand.x, cand.y]]))[0]:
            v, a, t = problem.best_at(spot[:, 0], spot[:, 1], w)
            cand = Candidate(float(spot[0, 0]), float(spot[0, 1]), float(a[0]), float(t[0]),
                             float(v[0]))  # fmt: skip
        poses[i] = _pose(pose.id, cand, height)
    return poses


def _at_least_one_camera(scene, problem, q_fixed, poses, height, resolution, check):
    """Make sure the cameras together score at least the best single camera alone.

    A cheap question for the position branch and bound: does any single pose score more than
    the team? Usually no, proven in a few thousand nodes. If one does (the team's greedy
    seeding missed a narrow optimum), the team restarts from it and keeps only improvements.
    """
    if not certifiable(problem):
        return poses
    value = _best_value(np.vstack([q_fixed, _q_rows(scene, poses)]), problem.weight)
    cert = certify_single_camera(
        problem, mount_region(scene), problem.weight, (0.0, 0.0, 0.0, 0.0, 0.0),
        tol=CERTIFY_TOL, pitch_lim=PITCH_LIMIT_RAD, target=value, check=check,
    )  # fmt: skip
    if cert.value <= value:
        return poses
    single, _ = best_single_camera(
        scene, problem, problem.weight, resolution=resolution, check=check, certify=True
    )
    trial = [_pose(poses[0].id, single, height), *poses[1:]]
    trial = _alternate(scene, problem, q_fixed, trial, height, check)
    trial = _polish(scene, problem, q_fixed, trial, height, check)
    v = _best_value(np.vstack([q_fixed, _q_rows(scene, trial)]), problem.weight)
    return trial if v > value else poses


def _with_proof(result: Placements, proven: Candidate, fixed) -> Placements:
    """Record the single-camera proof in the result (`optimality` in the placements file):
    no single pose scores more than `proven.value * (1 + gap)`, so the result's cameras, each
    scoring at least `proven.value`, are within `single_camera_gap` of the optimum. Only
    without fixed cameras (with them the first camera is optimal for weights that merely
    approximate what they leave)."""
    if fixed or proven.gap is None or not math.isfinite(proven.gap) or proven.value <= 0:
        return result
    single = result.objective_value / max(1, len(result.cameras))  # sum: every camera alike
    gap = max(0.0, proven.value * (1.0 + proven.gap) / single - 1.0) if single > 0 else 0.0
    extra = dict(result.extra)
    extra["optimality"] = {"single_camera_gap": gap, "bound": single * (1.0 + gap)}
    return dataclasses.replace(result, extra=extra)


def _idle_poses(scene: Scene, ids: list[str], initial) -> list[CameraPose]:
    """Poses for cameras with nothing to look at: keep given ones, else the floor's centre."""
    given = {p.id: p for p in (initial or ())}
    outline = np.asarray(scene.outline(), dtype=np.float64)
    cx, cy = outline.mean(axis=0)
    return [
        given.get(i, CameraPose(i, (float(cx), float(cy), scene.cameras.mount_height_m), 0.0))
        for i in ids
    ]


def _others_best(q_all: np.ndarray, skip: int) -> np.ndarray:
    rows = np.delete(q_all, skip, axis=0)
    return rows.max(axis=0) if rows.shape[0] else np.zeros(q_all.shape[1])


def _greedy(scene, problem, q_fixed, ids, height, resolution, check, *, certify_first=True,
            phase=None):  # fmt: skip
    """Place cameras one at a time, each for the share of the walks the others leave.

    The first camera is proven optimal (`certify_first`): the cameras together then never score
    less than the best single camera (each later step only keeps improvements). A second
    greedy start (the perimeter) needs no second proof."""
    poses: list[CameraPose] = []
    q_rows = q_fixed
    first_seeds: list[tuple[float, float]] = []
    proven: Candidate | None = None
    for k, cam_id in enumerate(ids):
        check()
        if phase is not None:
            phase(f"placing camera {k + 1} of {len(ids)}")
        seen = q_rows.max(axis=0) if q_rows.shape[0] else np.zeros(problem.count)
        w = problem.weight * np.maximum(0.0, 1.0 - seen)
        if w.sum() <= 0:
            w = problem.weight
        cand, seeds = best_single_camera(
            scene, problem, w, resolution=resolution, check=check,
            certify=certify_first and not poses,
        )  # fmt: skip
        first_seeds = first_seeds or seeds
        proven = proven or cand
        pose = _pose(cam_id, cand, height)
        poses.append(pose)
        q_rows = np.vstack([q_rows, _q_rows(scene, [pose])])
    return poses, first_seeds, proven


def _replace_each(scene, problem, q_fixed, poses, height, check, place, margin=1e-9):
    """Offer each free camera in turn a new pose for what the other cameras leave.

    `place(pose, weight)` proposes a Candidate for the residual weights `w (1 - q_others)`; it
    is kept only when the exact best-camera objective rises by more than `margin` (relative).
    Returns (poses, whether any camera moved).
    """
    poses = list(poses)
    nf = q_fixed.shape[0]
    q_all = np.vstack([q_fixed, _q_rows(scene, poses)])
    value = _best_value(q_all, problem.weight)
    moved = False
    for i in range(len(poses)):
        check()
        w = problem.weight * np.maximum(0.0, 1.0 - _others_best(q_all, nf + i))
        if w.sum() <= 0:
            continue
        pose = _pose(poses[i].id, place(poses[i], w), height)
        trial = q_all.copy()
        trial[nf + i] = _q_rows(scene, [pose])[0]
        v = _best_value(trial, problem.weight)
        if v > value * (1.0 + margin):
            poses[i], q_all, value, moved = pose, trial, v, True
    return poses, moved


def _alternate(scene, problem, q_fixed, poses, height, check):
    """Local re-placement of each camera, round after round, while the objective rises."""

    def place(pose, w):
        return refine(scene, problem, pose.position[:2], w, step=1.0, tolerance=1e-3)

    for _ in range(MAX_ROUNDS):
        poses, moved = _replace_each(scene, problem, q_fixed, poses, height, check, place)
        if not moved:
            break
    return list(poses)


def _replace_globally(scene, problem, q_fixed, poses, height, resolution, check):
    """Move each camera in turn to the global single-camera optimum of what the others leave.

    Local refinement keeps a camera in its basin; this step lets it jump to another part of the
    floor when that pays (accepted only when the exact objective rises).
    """

    def place(pose, w):
        res = max(24, resolution * 3 // 4)
        return best_single_camera(scene, problem, w, resolution=res, peaks=2, check=check)[0]

    return _replace_each(scene, problem, q_fixed, poses, height, check, place)[0]


def _polish(scene, problem, q_fixed, poses, height, check):
    """Refine each camera to the full position tolerance (the search above stops at 1 mm)."""

    def place(pose, w):
        return refine(scene, problem, pose.position[:2], w, step=0.01)

    return _replace_each(scene, problem, q_fixed, poses, height, check, place, margin=0.0)[0]


def _restart(scene, problem, poses, seeds, rng, height):
    """Move the weakest camera to a random other surface peak (one restart's perturbation)."""
    poses = list(poses)
    q = _q_rows(scene, poses)
    credit = (q * (q >= q.max(axis=0, keepdims=True))) @ problem.weight
    weakest = int(np.argmin(credit))
    x, y = seeds[int(rng.integers(len(seeds)))] if seeds else poses[weakest].position[:2]
    cand_v, cand_yaw, cand_pitch = problem.best_at(np.array([x]), np.array([y]))
    poses[weakest] = _pose(
        poses[weakest].id,
        Candidate(x, y, float(cand_yaw[0]), float(cand_pitch[0]), float(cand_v[0])),
        height,
    )
    return poses


def _fill(starts, greedy, ids):
    """Initial poses, topped up from the greedy ones when the user asks for more cameras.

    A start whose id is not one of `ids` (renamed cameras) fills a gap; a start already used
    under its own id is never used twice: two cameras would begin, and usually end, at one
    pose (the duplicates of issue 14)."""
    by_id = {p.id: p for p in starts}
    out = []
    pool = iter([p for p in starts if p.id not in set(ids)])
    for i, g in zip(ids, greedy, strict=True):
        if i in by_id:
            out.append(by_id[i])
            continue
        nxt = next(pool, None)
        out.append(CameraPose(i, nxt.position, nxt.yaw_deg, nxt.pitch_deg) if nxt else g)
    return out


def _quick(scene, problem, fixed, starts, ids, height, kind, check):
    """Local refinement from the current poses only: the fast first answer while editing.

    Cameras beyond the poses on screen (the user asked for more) start at the legal point that
    scores best for what the others leave; a camera the refinement leaves credited with
    nothing is moved to such a point and refined once more, so that the quick answer has no
    duplicates either (issue 14)."""
    poses = _fill(starts[: len(ids)], [None] * len(ids), ids)
    for k, pose in enumerate(poses):
        if pose is None:  # a camera with no pose on screen
            if kind == "best":
                others = [p for p in poses if p is not None]
                poses[k] = _open_spot(scene, problem, fixed, others, ids[k], height)
            else:
                poses[k] = _centre_pose(scene, ids[k])
    if kind == "sum":
        return [
            _pose(
                p.id,
                refine(scene, problem, p.position[:2], problem.weight, step=0.5, tolerance=1e-3),
                height,
            )
            for p in poses
        ]
    q_fixed = _q_rows(scene, fixed)
    q_all = np.vstack([q_fixed, _q_rows(scene, poses)])
    nf = q_fixed.shape[0]
    for i in range(len(poses)):
        check()
        others = _others_best(q_all, nf + i)
        w = problem.weight * np.maximum(0.0, 1.0 - others)
        cand = refine(scene, problem, poses[i].position[:2], w, step=0.5, tolerance=1e-3)
        poses[i] = _pose(poses[i].id, cand, height)
        q_all[nf + i] = _q_rows(scene, [poses[i]])[0]
    for i in _idle(q_all, problem.weight, nf):
        check()
        others = poses[:i] + poses[i + 1 :]
        spot = _open_spot(scene, problem, fixed, others, poses[i].id, height)
        w = problem.weight * np.maximum(0.0, 1.0 - _others_best(q_all, nf + i))
        cand = refine(scene, problem, spot.position[:2], w, step=0.5, tolerance=1e-3)
        trial = q_all.copy()
        trial[nf + i] = _q_rows(scene, [_pose(poses[i].id, cand, height)])[0]
        # Moving a camera that adds nothing can only add: the others keep what they see.
        if _best_value(trial, problem.weight) >= _best_value(q_all, problem.weight):
            poses[i], q_all = _pose(poses[i].id, cand, height), trial
    return poses


# --- cameras that add nothing ------------------------------------------------------------------

SPREAD_M = 1.0  # a camera moved off a duplicate keeps at least this far from the others
DUPLICATE_M = 0.05  # two cameras this close (and turned alike) are one camera twice
DUPLICATE_DEG = 1.0


def _credits(q_all: np.ndarray, weight: np.ndarray) -> np.ndarray:
    """Each camera's credited objective: the walks it sees best (ties: the first camera), as
    `evaluate` credits them."""
    if q_all.shape[0] == 0:
        return np.zeros(0)
    best = np.argmax(q_all, axis=0)
    top = q_all[best, np.arange(q_all.shape[1])]
    mask = (np.arange(q_all.shape[0])[:, None] == best[None, :]) & (top[None, :] > 0)
    return (mask * q_all) @ weight


def _idle(q_all: np.ndarray, weight: np.ndarray, nf: int) -> list[int]:
    """Free cameras (indices after the `nf` fixed rows) credited with nothing."""
    if not weight.sum() > 0:
        return []
    credit = _credits(q_all, weight)
    return [int(k) for k in np.nonzero(credit[nf:] <= 0)[0]]


def _duplicates(pose: CameraPose, others: Sequence[CameraPose]) -> bool:
    for o in others:
        if math.dist(pose.position, o.position) > DUPLICATE_M:
            continue
        turn = (pose.yaw_deg - o.yaw_deg + 180.0) % 360.0 - 180.0
        if abs(turn) <= DUPLICATE_DEG and abs(pose.pitch_deg - o.pitch_deg) <= DUPLICATE_DEG:
            return True
    return False


def _open_spot(scene, problem, fixed, others, cam_id, height) -> CameraPose:
    """The legal point (`legal_points`) that scores best for the walks `fixed` and `others`
    leave, at least `SPREAD_M` from every one of them, posed there; the best legal point at
    all if every one is that close. Cheap (one orientation solve per legal point), so the
    quick path can afford it."""
    placed = [*fixed, *others]
    points = legal_points(scene)
    if len(points) == 0:
        return _centre_pose(scene, cam_id)
    q = _q_rows(scene, placed)
    seen = q.max(axis=0) if q.shape[0] else np.zeros(problem.count)
    w = problem.weight * np.maximum(0.0, 1.0 - seen)
    if not w.sum() > 0:
        w = problem.weight
    value, yaw, pitch = problem.best_at(points[:, 0], points[:, 1], w, polish=False)
    if placed:
        xy = np.array([p.position[:2] for p in placed], dtype=np.float64)
        near = np.linalg.norm(points[:, None, :] - xy[None, :, :], axis=2).min(axis=1)
        if (near >= SPREAD_M).any():
            value = np.where(near >= SPREAD_M, value, -np.inf)
    k = int(np.argmax(value))
    cand = Candidate(float(points[k, 0]), float(points[k, 1]), float(yaw[k]), float(pitch[k]), 0.0)
    return _pose(cam_id, cand, height)


IDLE_FOCUS = (0.5, 0.25, 0.1)  # a camera that adds nothing also tries the walks seen below these


def _idle_weights(weight: np.ndarray, seen: np.ndarray) -> list[np.ndarray]:
    """The walk weightings a camera that adds nothing is placed for, each tried exactly.

    The residual `w (1 - seen)` is what the team search uses, but it is only an upper bound of
    what a camera adds under the best-camera objective ((1 - b) q >= max(0, q - b)): it draws
    the camera to busy walks it cannot see better than their camera does (a review found 4 of
    16 cameras credited with nothing on the demo, 3 stacked on one spot). The same residual
    restricted to the walks seen less than 0.5, 0.25, 0.1 aims it at walks it can win."""
    residual = weight * np.maximum(0.0, 1.0 - seen)
    out: list[np.ndarray] = []
    tried: set[bytes] = set()
    for w in (residual, *(residual * (seen < t) for t in IDLE_FOCUS)):
        support = (w > 0).tobytes()
        if w.sum() > 0 and support not in tried:  # the same walks: the same proposal
            tried.add(support)
            out.append(w)
    return out


def _without_idle(scene, problem, q_fixed, poses, height, resolution, check):
    """No camera is left credited with nothing where another spot could use it, and none
    stays on another camera's pose.

    A camera that adds nothing can move anywhere without losing a walk (the others keep what
    they see), so each is offered the single-camera optimum of what the rest leave, kept when
    the objective rises. One that still adds nothing there, and sits on another camera's pose,
    moves to the best open legal spot (`_open_spot`): a duplicate is hardware for nothing and
    two labels on top of each other. `evaluate` then reports what is left as `adds_nothing`.
    On layouts where every camera is credited with some walk this changes nothing.
    """
    nf = q_fixed.shape[0]
    poses = list(poses)
    for i in range(len(poses)):
        q_all = np.vstack([q_fixed, _q_rows(scene, poses)])
        if i not in _idle(q_all, problem.weight, nf):
            continue
        check()
        move = _focused_move(scene, problem, q_all, nf + i, poses[i].id, height, resolution,
                             check, margin=1e-12)  # fmt: skip
        if move is not None:
            poses[i] = move[0]
            continue
        others = poses[:i] + poses[i + 1 :]
        if _duplicates(poses[i], [*scene.cameras.fixed, *others]):
            poses[i] = _open_spot(scene, problem, scene.cameras.fixed, others, poses[i].id, height)
    return poses


def _focused_move(scene, problem, q_all, row, cam_id, height, resolution, check, *, margin):
    """The best of `_idle_weights`' proposals for the camera in row `row` of `q_all` that
    raises the exact objective by more than `margin` (relative): (pose, the rows with it), or
    None when none does."""
    value = _best_value(q_all, problem.weight)
    res = max(24, resolution * 3 // 4)
    best: tuple[float, CameraPose, np.ndarray] | None = None
    for w in _idle_weights(problem.weight, _others_best(q_all, row)):
        cand, _ = best_single_camera(scene, problem, w, resolution=res, peaks=2, check=check)
        pose = _pose(cam_id, cand, height)
        trial = q_all.copy()
        trial[row] = _q_rows(scene, [pose])[0]
        v = _best_value(trial, problem.weight)
        if v > value * (1.0 + margin) and (best is None or v > best[0]):
            best = (v, pose, trial)
    return None if best is None else (best[1], best[2])


WEAK_SHARE = 0.5  # a camera credited with less than this share of the mean is offered a move


def _weak_replaced(scene, problem, q_fixed, poses, height, resolution, check):
    """Cameras credited with little (under `WEAK_SHARE` of the mean) are offered the same
    proposals as an idle one (`_idle_weights`), weakest first, each kept when the exact
    objective rises; the team is then re-balanced (`_alternate`) and legalised.

    The search's moves all use the residual weighting, whose overstatement keeps a weak camera
    near walks it can hardly win. On the demo this raised 10 to 16 cameras by 6-11 % (12
    cameras: 0.581 -> 0.644), at 0.01 s where no camera is that weak (the benchmark floors;
    a share of 1.0 also gained 1-2 % at 4-6 cameras, for 2 s more on the mounted benchmark).
    """
    nf = q_fixed.shape[0]
    before = list(poses)
    poses = list(poses)
    q_all = np.vstack([q_fixed, _q_rows(scene, poses)])
    start = _best_value(q_all, problem.weight)
    credit = _credits(q_all, problem.weight)[nf:]
    if not len(credit) or not credit.mean() > 0:
        return poses
    weak = [int(k) for k in np.argsort(credit) if 0 < credit[k] < WEAK_SHARE * credit.mean()]
    moved = False
    for i in weak:
        check()
        move = _focused_move(scene, problem, q_all, nf + i, poses[i].id, height, resolution,
                             check, margin=1e-9)  # fmt: skip
        if move is not None:
            (poses[i], q_all), moved = move, True
    if not moved:
        return poses
    poses = _alternate(scene, problem, q_fixed, poses, height, check)
    poses = _legalised(scene, problem, q_fixed, poses, height)
    poses = _without_idle(scene, problem, q_fixed, poses, height, resolution, check)
    # Never worse than the team it was given (the legal-position guard may move a camera).
    end = _best_value(np.vstack([q_fixed, _q_rows(scene, poses)]), problem.weight)
    return poses if end >= start else before


def _centre_pose(scene: Scene, cam_id: str) -> CameraPose:
    outline = np.asarray(scene.outline(), dtype=np.float64)
    cx, cy = outline.mean(axis=0)
    return CameraPose(cam_id, (float(cx), float(cy), scene.cameras.mount_height_m), 0.0)
