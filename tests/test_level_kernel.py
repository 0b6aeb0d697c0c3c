"""The planar-model kernel (`vantage.core.kernels.planar`) against the plain sorted sweep.

Both solve the same problem exactly (best yaw of a level camera with the path check), so values
must agree to rounding at any position and any field of view; with a tolerance the value may be
lower by at most that share. Every value claimed must be what the numpy reference model scores at
the yaw returned.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scenes
from hypothesis import given, settings
from hypothesis import strategies as st

from vantage.core.kernels import orientation
from vantage.core.kernels import planar as level_kernel
from vantage.core.kernels import reference_sweep as sweep
from vantage.core.kernels.camera_model import ASCENT, SearchPlan
from vantage.core.kernels.problem import build_problem
from vantage.core.model.observability import scene_pair_terms


def _walks(rng, count, span=30.0, shared=False):
    out = []
    for i in range(count):
        if shared and i > 0 and rng.random() < 0.5:
            start = out[-1].end  # walks that meet: arc ends coincide, ties in the sweep
        else:
            start = tuple(rng.uniform(0.0, span, 2))
        a = rng.uniform(-math.pi, math.pi)
        length = rng.uniform(0.5, 6.0)
        end = (start[0] + length * math.cos(a), start[1] + length * math.sin(a))
        out.append(scenes.walk(i, start, end, float(rng.uniform(0.2, 3.0))))
    return out


def _exact(pb, x, y, buf):
    n = sweep.yaw_terms(pb.walks, pb.base(), x, y, 0.0, pb.camera, buf)
    value, _ = sweep.sweep_intervals(
        buf[:n, 0], buf[:n, 1], buf[:n, 2], buf[:n, 3], buf[:n, 4], n, True
    )
    return value


def _constants(pb):
    return np.ascontiguousarray(pb.walks.T), level_kernel.lens_terms(pb.tan_h)


def _rescored(scene, x, y, yaw, weight):
    q = scene_pair_terms(scene, np.array([[x, y, scenes.AIM]]), np.array([yaw]), np.zeros(1)).q
    return float(q[0] @ weight)


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    focal=st.floats(0.7, 20.0),
    count=st.integers(1, 40),
    shared=st.booleans(),
)
def test_level_kernel_equals_the_sorted_sweep(seed, focal, count, shared):
    rng = np.random.default_rng(seed)
    scene = scenes.planar_scene(_walks(rng, count, shared=shared), s=scenes.sensor(f=focal))
    pb = build_problem(scene)
    assert pb.level
    cols, (ce, se, cos_h) = _constants(pb)
    work = level_kernel.make_level_work(pb.count)
    buf = np.empty((2 * pb.count + 1, 5))
    tight = level_kernel.tight_bounds(pb.tan_h)
    for _ in range(25):
        x, y = rng.uniform(-5.0, 35.0, 2)
        exact = _exact(pb, x, y, buf)
        for use_tight in {tight, False}:
            v, yaw = level_kernel.level_best_yaw(
                cols, pb.weight, x, y, 0.0, (ce, se, cos_h, use_tight), 0.0, work
            )
            assert v == pytest.approx(exact, rel=1e-9, abs=1e-12)
            assert _rescored(scene, x, y, yaw, pb.weight) == pytest.approx(v, rel=1e-9, abs=1e-12)
        v, yaw = level_kernel.level_best_yaw(
            cols, pb.weight, x, y, 0.0, (ce, se, cos_h, tight), 1e-3, work
        )
        assert exact / (1.0 + 1e-3) - 1e-12 <= v <= exact * (1 + 1e-12) + 1e-12
        assert _rescored(scene, x, y, yaw, pb.weight) >= v * (1 - 1e-9) - 1e-12


def test_single_walk_optimum_is_one_at_d0_on_the_perpendicular():
    # A 4 m walk along x: the paper's optimum is at d0 on the perpendicular, looking at it.
    s = scenes.sensor()
    d0 = scenes.d0_of(s, 4.0)
    scene = scenes.planar_scene([scenes.walk(0, (-2.0, 0.0), (2.0, 0.0))], s=s)
    pb = build_problem(scene)
    value, yaw, pitch = pb.best_at(np.array([0.0, 0.0]), np.array([-d0, d0]))
    np.testing.assert_allclose(value, 1.0, rtol=1e-9)
    np.testing.assert_allclose(np.degrees(yaw), [90.0, -90.0], atol=1e-6)
    np.testing.assert_array_equal(pitch, 0.0)
    # A step closer the walk no longer fits (q = 0); a step back it scores less.
    inside, _, _ = pb.best_at(np.array([0.0]), np.array([-0.99 * d0]))
    behind, _, _ = pb.best_at(np.array([0.0]), np.array([-1.1 * d0]))
    assert inside[0] == 0.0
    assert 0.0 < behind[0] < 1.0


def test_surface_equals_the_general_kernel_with_weights_and_visibility():
    rng = np.random.default_rng(7)
    scene = scenes.planar_scene(_walks(rng, 30, shared=True))
    pb = build_problem(scene)
    xs = np.linspace(-3.0, 33.0, 23)
    ys = np.linspace(-3.0, 33.0, 19)
    mask = rng.random((ys.size, xs.size)) > 0.2
    weight = rng.uniform(0.0, 2.0, pb.count)
    value, yaw, pitch = pb.surface(xs, ys, mask, weight)
    plan = SearchPlan(fit_pitch=False, rounds=1, pitch_lim=1.5, mode=ASCENT, looks=0)
    ref, _, _ = orientation.surface_kernel(
        pb.walks, pb.base(weight), pb.sight, xs, ys, mask, pb.pitch_starts, pb.camera, plan
    )
    np.testing.assert_allclose(value, ref, rtol=1e-9, atol=1e-12)
    assert np.all(value[~mask] == 0.0)
    assert np.count_nonzero(value) > 100  # the cells do see walks: not a vacuous comparison
    np.testing.assert_array_equal(pitch, 0.0)
    iy, ix = np.unravel_index(np.argmax(value), value.shape)
    best = _rescored(scene, xs[ix], ys[iy], yaw[iy, ix], weight)
    assert best == pytest.approx(value[iy, ix], rel=1e-9)


def test_nothing_in_view_scores_zero():
    scene = scenes.planar_scene([scenes.walk(0, (0.0, 0.0), (4.0, 0.0))])
    pb = build_problem(scene)
    # On the walk itself (inside d0) and at its end (the walk spans 180 degrees).
    value, _, _ = pb.best_at(np.array([2.0, 4.0]), np.array([0.0, 0.0]))
    np.testing.assert_array_equal(value, 0.0)
