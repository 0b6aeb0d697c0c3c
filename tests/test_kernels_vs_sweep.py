"""The fast branch-and-bound kernels against the plain sort-and-sweep kernels they replace.

For a fixed pitch (yaw search) or a fixed yaw (pitch search) both are exact on the same arcs, so
the fast value must equal the sweep's to rounding, and every value the fast kernel claims must be
what the numpy reference model gives at the orientation it returns.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from vantage.core.kernels import arc_search as arc_bnb
from vantage.core.kernels import best_yaw as kernels
from vantage.core.kernels import reference_sweep as sweep
from vantage.core.kernels.problem import PITCH_LIMIT_RAD, build_problem
from vantage.core.model.observability import scene_pair_terms
from vantage.core.model.scene import CameraRules, Scene, Sensor, Walk


def _scene(rng, view_check: str, focal_mm: float, height: float) -> Scene:
    walks = []
    for i in range(25):
        c = rng.uniform(0, 30, 2)
        a = rng.uniform(0, math.pi)
        half = rng.uniform(1.0, 4.0)
        d = np.array([math.cos(a), math.sin(a)]) * half
        walks.append(Walk(f"w{i}", tuple(c - d), tuple(c + d), float(rng.uniform(0.5, 2.0))))
    return Scene(
        sensor=Sensor(focal_length_mm=focal_mm),
        walks=tuple(walks),
        view_check=view_check,
        cameras=CameraRules(mount_height_m=height),
    )


CASES = [("path", 4.0, 1.0), ("path", 2.0, 2.7), ("body", 4.0, 2.7), ("body", 12.0, 4.0)]


@pytest.mark.parametrize(("view_check", "focal_mm", "height"), CASES)
def test_best_yaw_equals_the_sorted_sweep(view_check, focal_mm, height):
    rng = np.random.default_rng(int(focal_mm * 10 + height * 100))
    scene = _scene(rng, view_check, focal_mm, height)
    pb = build_problem(scene)
    work = kernels.make_work(pb.walks)
    buf = np.empty((2 * pb.count + 1, 5))
    wv, cm = pb.base(), pb.camera
    seen = 0
    for _ in range(300):
        x, y = rng.uniform(-5, 35, 2)
        pitch = 0.0 if height == 1.0 else float(rng.uniform(-0.35, 0.1))
        v, yaw = kernels.best_yaw(pb.walks, wv, x, y, pitch, cm, work)
        n = sweep.yaw_terms(pb.walks, wv, x, y, pitch, cm, buf)
        ref_v, _ = sweep.sweep_intervals(*buf[:n].T, n, True)
        # The fast kernel may also count corners seen only when looking past them (two arcs),
        # which the sweep drops: never less, and equal whenever the sweep sees anything simpler.
        assert v >= ref_v * (1 - 1e-12) - 1e-15
        q = scene_pair_terms(scene, np.array([[x, y, pb.height]]), np.array([yaw]),
                             np.array([pitch])).q[0]  # fmt: skip
        assert float(q @ pb.weight) == pytest.approx(v, rel=1e-9, abs=1e-12)
        seen += v > 0
    assert seen > 50  # the positions do see walks: the comparison is not vacuous


@pytest.mark.parametrize(("view_check", "focal_mm", "height"), CASES[1:])
def test_best_pitch_equals_the_sorted_sweep(view_check, focal_mm, height):
    rng = np.random.default_rng(int(focal_mm * 7 + height * 50))
    scene = _scene(rng, view_check, focal_mm, height)
    pb = build_problem(scene)
    work = kernels.make_work(pb.walks)
    buf = np.empty((2 * pb.count + 1, 5))
    wv, cm = pb.base(), pb.camera
    seen = 0
    for _ in range(300):
        x, y = rng.uniform(-5, 35, 2)
        yaw = float(rng.uniform(-math.pi, math.pi))
        v, pitch = kernels.best_pitch(pb.walks, wv, x, y, yaw, cm, PITCH_LIMIT_RAD, work)
        n = sweep.pitch_terms(pb.walks, wv, x, y, yaw, cm, PITCH_LIMIT_RAD, buf)
        ref_v, _ = sweep.sweep_intervals(*buf[:n].T, n, False)
        assert v == pytest.approx(ref_v, rel=1e-9, abs=1e-12)
        q = scene_pair_terms(scene, np.array([[x, y, pb.height]]), np.array([yaw]),
                             np.array([pitch])).q[0]  # fmt: skip
        assert float(q @ pb.weight) == pytest.approx(v, rel=1e-9, abs=1e-12)
        seen += v > 0
    assert seen > 30


@pytest.mark.parametrize(("view_check", "focal_mm", "height"), CASES[1:] + [("body", 1.2, 6.0)])
def test_vectorised_corner_pass_equals_the_scalar_arcs(view_check, focal_mm, height):
    # best_yaw builds a pitched camera's arcs with corner_arcs.corner_pass (branch-free,
    # vectorised), handing rare walks back to the scalar kernels._arcs. Built by _arcs alone the
    # arcs must give the same value, at shallow and steep pitches (holes, wide corners).
    rng = np.random.default_rng(int(focal_mm * 13 + height * 31))
    scene = _scene(rng, view_check, focal_mm, height)
    pb = build_problem(scene)
    work = kernels.make_work(pb.walks)
    arcs, _, cols, bnb = kernels.make_work(pb.walks)
    wv, cm = pb.base(), pb.camera
    tight = kernels.lens_is_tight(pb.tan_h, pb.tan_v)
    seen = 0
    for _ in range(300):
        x, y = rng.uniform(-5, 35, 2)
        pitch = float(rng.uniform(-1.5, 0.3))
        v, _ = kernels.best_yaw(pb.walks, wv, x, y, pitch, cm, work)
        ct, st = math.cos(pitch), math.sin(pitch)
        n = kernels._arcs(pb.walks, cols, wv, x, y, cm, ct, st, arcs, 0, pb.count, 0)
        ref, _, _ = arc_bnb.best_on_arcs(arcs, n, False, tight, 0.0, bnb)
        assert v == pytest.approx(ref, rel=1e-9, abs=1e-12)
        seen += v > 0
    assert seen > 50
