"""The certified orientation search (`vantage.core.kernels.pitch_search`) against brute force.

Its two claims: a relaxed sweep's value bounds every pose whose pitch lies in the interval (a
bound that is too low would let the search discard the optimum), and the search's result is
within its tolerance of the best pose on a fine yaw x pitch grid.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scenes
from hypothesis import given, settings
from hypothesis import strategies as st
from scenes import GridSearch

from vantage.core.kernels import best_yaw as kernels
from vantage.core.kernels.pitch_search import certified_orientation, relaxed_bound, relaxed_lens
from vantage.core.kernels.problem import PITCH_LIMIT_RAD, build_problem

ROOM = scenes.box(0.0, 0.0, 12.0, 12.0)


def _mounted(seed: int, height: float):
    rng = np.random.default_rng(seed)
    walks = scenes.random_walks(rng, int(rng.integers(3, 8)))
    return scenes.mounted_scene(walks, outline=ROOM, height=height), rng


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    height=st.sampled_from([2.2, 2.7, 4.0]),
    centre_deg=st.floats(-80.0, 40.0),
    half_deg=st.sampled_from([0.5, 2.0, 6.0, 12.0]),
)
def test_relaxed_bound_is_above_every_pose_of_its_interval(seed, height, centre_deg, half_deg):
    scene, rng = _mounted(seed, height)
    pb = build_problem(scene)
    work = kernels.make_work(pb.walks)
    tc, half = math.radians(centre_deg), math.radians(half_deg)
    pitches = np.linspace(centre_deg - half_deg, centre_deg + half_deg, 13)
    grid = GridSearch(scene, 0.5, pitches)
    xs, ys = scenes.random_positions(rng, scene, 6)
    for x, y in zip(xs, ys, strict=True):
        bound, _ = relaxed_bound(pb.walks, pb.base(), x, y, tc, half, pb.camera, work)
        brute, yaw, pitch = grid.best(x, y)
        assert bound >= brute * (1.0 - 1e-9) - 1e-12, (
            f"seed {seed} at ({x:.4f}, {y:.4f}), pitch {centre_deg:.3f} +- {half_deg}: bound "
            f"{bound!r} below the pose (yaw {math.degrees(yaw):.2f}, pitch "
            f"{math.degrees(pitch):.2f}) scoring {brute!r}"
        )


def test_relaxed_lens_contains_the_interval():
    # Worked example: a 40-degree-tall lens relaxed by 5 degrees is 50 degrees tall, and the
    # depth factor is cos 5 + tan 25 sin 5.
    tan_v = math.tan(math.radians(20.0))
    th, tv, k = relaxed_lens(0.5, tan_v, math.radians(5.0))
    assert math.isclose(math.degrees(math.atan(tv)), 25.0)
    expected = math.cos(math.radians(5.0)) + math.tan(math.radians(25.0)) * math.sin(
        math.radians(5.0)
    )
    assert math.isclose(k, expected) and math.isclose(th, 0.5 * expected)


def test_certified_search_is_within_its_tolerance_of_a_fine_grid():
    tol = 1e-3
    worst = 0.0
    checked = 0
    for seed in range(3):
        scene, rng = _mounted(100 + seed, 2.7)
        pb = build_problem(scene)
        work = kernels.make_work(pb.walks)
        grid = GridSearch(scene, 0.5, np.arange(-89.0, 89.5, 0.5))
        xs, ys = scenes.random_positions(rng, scene, 12)
        for x, y in zip(xs, ys, strict=True):
            value, yaw, pitch, gap = certified_orientation(
                pb.walks, pb.base(), x, y, 0.0, 0.0, 0.0, pb.camera, PITCH_LIMIT_RAD, tol, work
            )
            assert gap <= tol
            claimed = scenes.reference_value(scene, x, y, yaw, pitch)[0]
            assert math.isclose(value, claimed, rel_tol=1e-9, abs_tol=1e-12)
            brute, _, _ = grid.best(x, y)
            if brute > 0:
                checked += 1
                worst = max(worst, (brute - value) / brute)
    assert checked >= 20
    assert worst <= tol, f"a grid pose beats the certified one by {100 * worst:.4f}%"


@pytest.mark.parametrize(
    "seed, pitch_deg, near",
    [
        (1, -64.0, (6.4782, 3.4119)),  # looking down between two head corners
        (982, -69.5, (4.6260, 7.2663)),  # a walk's end almost under the camera (wide corner)
    ],
)
def test_steep_views_keep_corners_seen_only_past_their_side(seed, pitch_deg, near):
    # Found by the bound's property test: the yaw arcs dropped these walks (0 instead of the
    # grid's value), because corners seen only when looking past them were intersected per
    # side, and such a corner with an over-90-degree half-width was treated as unseen.
    scene, rng = _mounted(seed, 4.0)
    pb = build_problem(scene)
    xs, ys = scenes.random_positions(rng, scene, 6)
    k = int(np.argmin(np.hypot(xs - near[0], ys - near[1])))
    x, y = xs[k], ys[k]
    assert pb.body
    value, yaw = kernels.best_yaw(
        pb.walks, pb.base(), x, y, math.radians(pitch_deg), pb.camera, kernels.make_work(pb.walks)
    )
    brute, _, _ = GridSearch(scene, 0.5, [pitch_deg]).best(x, y)
    assert brute > 0.0
    assert value >= brute * (1.0 - 1e-9)
    claimed = scenes.reference_value(scene, x, y, yaw, math.radians(pitch_deg))[0]
    assert math.isclose(value, claimed, rel_tol=1e-9)
