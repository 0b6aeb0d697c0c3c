"""The pair score as every report and check uses it: the paper's q_ij times the walk's visible
share past the walls (docs/occlusion.md).

`vantage.core.model.observability` keeps the paper's score, walls aside; the share comes from the
floor plan (`vantage.core.floorplan.line_of_sight`). Their product is formed here, once, for the
numpy side (evaluate, simulated installations, fixed cameras' residual weights); the compiled
side forms it in `vantage.core.kernels.pair_factor`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from vantage.core.floorplan.line_of_sight import Sight
from vantage.core.floorplan.visibility import scene_visible_shares
from vantage.core.model.observability import PairTerms, scene_pair_terms
from vantage.core.model.scene import CameraPose, Scene, Sensor


def scene_scores(
    scene: Scene,
    positions: np.ndarray,
    yaw_rad: np.ndarray,
    pitch_rad: np.ndarray,
    sensors: Sequence[Sensor | None] | None = None,
    sight: Sight | None = None,
) -> PairTerms:
    """Every term of the pair score of K cameras and the scene's N walks, walls included:
    `q` is the paper's score times `visible_share` (all ones on a floor nothing blocks)."""
    terms = scene_pair_terms(scene, positions, yaw_rad, pitch_rad, sensors=sensors)
    share = scene_visible_shares(scene, positions, sight)
    return replace(terms, q=terms.q * share, visible_share=share)


def pose_scores(
    scene: Scene, poses: Sequence[CameraPose], sight: Sight | None = None
) -> np.ndarray:
    """(K, N) pair scores of camera poses, walls included."""
    if not poses:
        return np.zeros((0, len(scene.walks)))
    return scene_scores(
        scene,
        np.array([p.position for p in poses], dtype=np.float64),
        np.radians([p.yaw_deg for p in poses]),
        np.radians([p.pitch_deg for p in poses]),
        sensors=[p.sensor for p in poses],
        sight=sight,
    ).q
