"""What a layout still scores once installed: simulated installation errors within a tolerance.

The margins of `vantage.core.model.margins` keep a counted walk counted, but the scores drift and
a walk counted without margins may be lost. This is the check a reader can trust: each trial
moves every camera by a random offset in the ball of radius `position_m` and turns its yaw and
pitch by random amounts within +-`angle_deg` (uniform), and scores the moved layout with the
nominal model (no margins: what the installed cameras really see).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from vantage.core.floorplan.line_of_sight import sight_of
from vantage.core.model.margins import with_tolerance
from vantage.core.model.observability import scene_objective, walk_arrays
from vantage.core.model.placements import Placements
from vantage.core.model.scene import CameraPose, InstallTolerance, Scene
from vantage.core.objective.scores import scene_scores

__all__ = ["INSTALL_TRIALS", "InstallCheck", "installation_check", "with_tolerance_report"]

INSTALL_TRIALS = 200
INSTALL_SEED = 0
CHUNK_PAIRS = 20_000  # camera-walk pairs scored at once (a few MB of reference-model arrays)


@dataclass(frozen=True)
class InstallCheck:
    """Normalized objective (nominal model) of the planned layout and of the installed trials."""

    trials: int
    seed: int
    planned: float  # the planned poses, nominal model
    worst: float
    p05: float
    median: float
    mean: float  # the expected objective once installed


def installation_check(
    scene: Scene,
    poses: Sequence[CameraPose],
    tolerance: InstallTolerance,
    *,
    trials: int = INSTALL_TRIALS,
    seed: int = INSTALL_SEED,
    kind: str | None = None,
) -> InstallCheck:
    """Score `trials` random installations of `poses` within `tolerance` (deterministic in seed)."""
    kind = kind or scene.objective
    nominal = with_tolerance(scene)
    poses = tuple(poses)
    weight = walk_arrays(scene).weight
    if not poses or not scene.walks:
        return InstallCheck(trials, seed, 0.0, 0.0, 0.0, 0.0, 0.0)
    k = len(poses)
    position = np.array([p.position for p in poses], dtype=np.float64)
    yaw = np.radians([p.yaw_deg for p in poses])
    pitch = np.radians([p.pitch_deg for p in poses])
    sensors = [p.sensor for p in poses]
    sight = sight_of(scene)
    planned = scene_objective(
        scene_scores(nominal, position, yaw, pitch, sensors=sensors, sight=sight).q, weight, kind
    )[1]

    rng = np.random.default_rng(seed)
    direction = rng.normal(size=(trials, k, 3))
    direction /= np.maximum(np.linalg.norm(direction, axis=2, keepdims=True), 1e-300)
    radius = tolerance.position_m * rng.random((trials, k, 1)) ** (1.0 / 3.0)  # uniform in ball
    angle = np.radians(tolerance.angle_deg)
    moved = (position[None] + radius * direction).reshape(-1, 3)
    moved_yaw = (yaw[None] + rng.uniform(-angle, angle, (trials, k))).reshape(-1)
    moved_pitch = (pitch[None] + rng.uniform(-angle, angle, (trials, k))).reshape(-1)
    # Scored in chunks of trials: the reference model holds (cameras x walks x corners) arrays.
    per_chunk = max(1, CHUNK_PAIRS // max(1, k * len(scene.walks)))
    values = np.empty(trials)
    for t0 in range(0, trials, per_chunk):
        t1 = min(trials, t0 + per_chunk)
        rows = slice(t0 * k, t1 * k)
        q = scene_scores(
            nominal, moved[rows], moved_yaw[rows], moved_pitch[rows], sensors=sensors * (t1 - t0),
            sight=sight,
        ).q.reshape(t1 - t0, k, -1)  # fmt: skip
        values[t0:t1] = q.max(axis=1) @ weight if kind == "best" else (q @ weight).sum(axis=1)
    total = float(weight.sum())
    scale = total if kind == "best" else k * total
    norm = values / scale if scale > 0 else np.zeros(trials)
    return InstallCheck(
        trials=trials,
        seed=seed,
        planned=float(planned),
        worst=float(norm.min()),
        p05=float(np.percentile(norm, 5)),
        median=float(np.median(norm)),
        mean=float(norm.mean()),
    )


def with_tolerance_report(scene: Scene, placements: Placements) -> Placements:
    """`placements` (scored with the scene's tolerance margins) with a `tolerance` block: the
    margins used, the nominal figures of the same poses, and the simulated installations.

    Unchanged when the scene has no tolerance. `evaluate` of the written file reads the block's
    tolerance back, so it reproduces every figure.
    """
    from vantage.core.model.margins import scene_margins
    from vantage.core.objective.evaluate import evaluate

    margins = scene_margins(scene)
    if margins is None:
        return placements
    nominal_scene = with_tolerance(scene)
    nominal = evaluate(nominal_scene, placements.poses, objective=placements.objective_kind)
    check = installation_check(
        scene, placements.poses, margins.tolerance, kind=placements.objective_kind
    )
    block = {
        "position_m": margins.tolerance.position_m,
        "angle_deg": margins.tolerance.angle_deg,
        "edge_margin_deg": margins.edge_margin_deg,
        "cutoff_margin_m": margins.cutoff_m,
        "margin_reference_m": margins.reference_m,
        "nominal": {"value": nominal.objective_value, "normalized": nominal.normalized},
        "installed": {
            "trials": check.trials,
            "seed": check.seed,
            "worst_normalized": check.worst,
            "p05_normalized": check.p05,
            "median_normalized": check.median,
            "mean_normalized": check.mean,
        },
    }
    return replace(placements, extra={**placements.extra, "tolerance": block})
