"""Score given camera poses and explain the result per camera and per walk."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from vantage.core.model.observability import dori_class, scene_objective, walk_arrays
from vantage.core.model.placements import CameraReport, Placements, WalkReport
from vantage.core.model.scene import CameraPose, Scene
from vantage.core.objective.scores import scene_scores


def evaluate(
    scene: Scene, poses: Sequence[CameraPose], *, objective: str | None = None
) -> Placements:
    """The exact figures of DESIGN.md section 3 for `poses` (the single reference for reports)."""
    kind = objective or scene.objective
    poses = tuple(poses)
    walks = walk_arrays(scene)
    lens = [p.sensor or scene.sensor for p in poses]
    if not poses:
        reports = tuple(
            WalkReport(
                w.id, None, 0.0, math.nan, math.nan, math.nan, False, math.nan, "none", math.nan
            )
            for w in scene.walks
        )
        return Placements(scene.name, kind, 0.0, 0.0, (), reports)
    positions = np.array([p.position for p in poses], dtype=np.float64)
    yaw = np.radians([p.yaw_deg for p in poses])
    pitch = np.radians([p.pitch_deg for p in poses])
    terms = scene_scores(scene, positions, yaw, pitch, sensors=[p.sensor for p in poses])
    assert terms.visible_share is not None
    value, normalized = scene_objective(terms.q, walks.weight, kind)
    total_weight = float(walks.weight.sum())

    # Each walk is credited to the camera that sees it best (ties: the first camera).
    best_cam = np.argmax(terms.q, axis=0) if walks.count else np.zeros(0, dtype=int)
    walk_reports = []
    for j, walk in enumerate(scene.walks):
        i = int(best_cam[j])
        seen = terms.q[i, j] > 0.0
        # A walk no camera scores is reported against the nearest camera, marked unseen.
        if not seen:
            i = int(np.argmin(terms.distance[:, j]))
        walk_reports.append(
            WalkReport(
                walk_id=walk.id,
                camera_id=poses[i].id if seen else None,
                observability=float(terms.q[i, j]),
                distance_m=float(terms.distance[i, j]),
                theta_deg=math.degrees(math.acos(min(1.0, float(terms.cos_theta[i, j])))),
                phi_deg=math.degrees(math.acos(max(-1.0, min(1.0, float(terms.cos_phi[i, j]))))),
                in_view=bool(terms.in_view[i, j]),
                pixels_per_m=float(terms.pixels_per_m[i, j]),
                dori=dori_class(float(terms.pixels_per_m[i, j])) if seen else "none",
                visible_share=float(terms.visible_share[i, j]),
            )
        )

    fixed_ids = {p.id for p in scene.cameras.fixed}
    camera_reports = []
    for i, pose in enumerate(poses):
        if kind == "best":
            credited = [j for j in range(walks.count) if terms.q[i, j] > 0 and best_cam[j] == i]
        else:
            credited = [j for j in range(walks.count) if terms.q[i, j] > 0]
        share = float(sum(walks.weight[j] * terms.q[i, j] for j in credited))
        camera_reports.append(
            CameraReport(
                pose=pose,
                sensor=lens[i],
                hfov_deg=math.degrees(lens[i].hfov_rad),
                vfov_deg=math.degrees(lens[i].vfov_rad),
                observability=share / total_weight if total_weight > 0 else 0.0,
                walk_ids=tuple(scene.walks[j].id for j in credited),
                locked=pose.id in fixed_ids,
                adds_nothing=total_weight > 0 and not share > 0,
            )
        )
    return Placements(
        scene.name, kind, value, normalized, tuple(camera_reports), tuple(walk_reports)
    )
