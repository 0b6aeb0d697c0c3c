"""The compiled compass search (`vantage.core.kernels.compass`) against the same search in Python.

The Python loop below is the optimizer's search as it was written before it was compiled, built
on the public per-position solver `Problem.best_at`. Both must take the same steps and end on
the same pose: planar and mounted, with obstacles, zones and wall mounting, few walks (probes
on one core) and many (probes on both).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import scenes
from hypothesis import given, settings
from hypothesis import strategies as st

from vantage.core.floorplan.mounting import mount_region
from vantage.core.kernels import best_yaw as kernels
from vantage.core.kernels.compass import PARALLEL_WALKS
from vantage.core.kernels.problem import build_problem
from vantage.core.model.scene import CameraRules
from vantage.core.optimize.placement import _d0_circles, refine

_DIRS = np.array([[1, 0], [-1, 0], [0, 1], [0, -1], [1, 1], [1, -1], [-1, 1], [-1, -1]], float)
_DIRS /= np.linalg.norm(_DIRS, axis=1, keepdims=True)


def python_refine(scene, problem, start, weight, *, step, tolerance, max_iterations=400):
    region = mount_region(scene)
    x, y = (float(v) for v in region.project(np.array([start]))[0])
    value, yaw, pitch = (
        float(v[0]) for v in problem.best_at(np.array([x]), np.array([y]), weight, polish=True)
    )
    centres, radii = _d0_circles(problem)
    max_step = step
    iterations = 0
    while step >= tolerance and iterations < max_iterations:
        iterations += 1
        raw = np.array([x, y]) + step * _DIRS
        q = kernels.pose_scores(problem.walks, x, y, yaw, pitch, problem.camera)
        seen = (q > 0.0) & (weight > 0.0)
        if seen.any():
            pushed = kernels.push_out_of_circles(raw, centres[seen], radii[seen])
            probes = np.vstack([raw, pushed])
        else:
            probes = raw
        probes = region.project(probes)
        ok = region.contains(probes)
        if not ok.any():
            step *= 0.5
            continue
        pv, pyaw, ppitch = problem.best_at(
            probes[:, 0], probes[:, 1], weight, pitch_hint=pitch, hint_only=True, polish=False
        )
        pv = np.where(ok, pv, -np.inf)
        k = int(np.argmax(pv))
        if pv[k] > value * (1.0 + 1e-12) + 1e-15:
            x, y = float(probes[k, 0]), float(probes[k, 1])
            value, yaw, pitch = float(pv[k]), float(pyaw[k]), float(ppitch[k])
            step = min(step * 2.0, max_step)
        else:
            step *= 0.5
    if problem.fit_pitch:
        pv, pyaw, ppitch = problem.best_at(np.array([x]), np.array([y]), weight, polish=True)
        if pv[0] > value:
            value, yaw, pitch = float(pv[0]), float(pyaw[0]), float(ppitch[0])
    return x, y, value, yaw, pitch


def _scene(seed: int, kind: str, many: bool):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(PARALLEL_WALKS, 20)) if many else int(rng.integers(2, PARALLEL_WALKS))
    walks = scenes.random_walks(rng, n)
    room = scenes.box(0.0, 0.0, 12.0, 12.0)
    pillar = scenes.obstacle(scenes.box(5.0, 5.0, 6.5, 6.0))
    if kind == "planar":
        return scenes.planar_scene(walks, outline=room, obstacles=[pillar]), rng
    sc = scenes.mounted_scene(walks, outline=room, obstacles=[pillar])
    if kind == "walls":
        sc = dataclasses.replace(sc, cameras=CameraRules(mount_height_m=2.7, mount="walls"))
    elif kind == "zones":
        zone = scenes.box(0.0, 0.0, 7.0, 12.0)
        sc = dataclasses.replace(sc, cameras=CameraRules(mount_height_m=2.7, zones=(zone,)))
    return sc, rng


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    kind=st.sampled_from(["planar", "mounted", "walls", "zones"]),
    many=st.booleans(),
    step=st.sampled_from([0.05, 0.5, 2.0]),
)
def test_compiled_search_takes_the_python_search_steps(seed, kind, many, step):
    sc, rng = _scene(seed, kind, many)
    pb = build_problem(sc)
    weight = pb.weight * rng.uniform(0.0, 1.0, pb.count)  # residual weights, as in a team
    start = tuple(rng.uniform(0.5, 11.5, 2))
    want = python_refine(sc, pb, start, weight, step=step, tolerance=1e-3)
    got = refine(sc, pb, start, weight, step=step, tolerance=1e-3)
    assert (got.x, got.y) == pytest.approx(want[:2], abs=1e-12)
    assert got.value == pytest.approx(want[2], rel=1e-12, abs=1e-15)
    region = mount_region(sc)
    if region.contains(region.project(np.array([start])))[0]:
        assert region.contains(np.array([[got.x, got.y]]))[0]  # only legal probes are taken
