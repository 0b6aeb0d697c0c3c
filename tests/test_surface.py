"""The objective surface (heatmap): consistent with the point kernel and the reference model,
and the paper's Fig. 5 facts about parallel walks."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scenes

from vantage.core.floorplan.mounting import PARALLEL_POINTS, allowed_positions, mount_region
from vantage.core.kernels.orientation import CERTIFY_TOL
from vantage.core.kernels.problem import build_problem
from vantage.core.model.observability import walk_arrays
from vantage.core.model.scene import CameraPose
from vantage.core.objective.scores import scene_scores
from vantage.core.objective.surface import objective_surface

ROOM = scenes.box(0.0, 0.0, 16.0, 16.0)
ANGLE = math.radians(30.0)
LENGTH = 3.0


def make(planar, walks, **kw):
    return (scenes.planar_scene if planar else scenes.mounted_scene)(walks, outline=ROOM, **kw)


def reflect(p, a, b):
    """Mirror point p across the line through a and b."""
    ax, ay = a
    dx, dy = b[0] - ax, b[1] - ay
    n = math.hypot(dx, dy)
    dx, dy = dx / n, dy / n
    px, py = p[0] - ax, p[1] - ay
    t = px * dx + py * dy
    fx, fy = ax + t * dx, ay + t * dy
    return (2 * fx - p[0], 2 * fy - p[1])


def argmax_xy(surface):
    iy, ix = surface.best_cell()
    return float(surface.xs[ix]), float(surface.ys[iy])


@pytest.mark.parametrize("planar", [True, False])
def test_surface_matches_point_kernel_and_reference(planar):
    rng = np.random.default_rng(11)
    obstacle = scenes.obstacle(scenes.box(5.0, 5.0, 7.0, 8.0))
    scene = make(planar, scenes.random_walks(rng, 4, room=16.0), obstacles=[obstacle])
    surf = objective_surface(scene, resolution=40)
    assert len(surf.xs) == 40 and len(surf.ys) == 40
    assert surf.cell_m == pytest.approx(16.0 / 40)
    np.testing.assert_allclose(np.diff(surf.xs), surf.cell_m)
    assert surf.xs[0] == pytest.approx(surf.cell_m / 2)
    gx, gy = np.meshgrid(surf.xs, surf.ys)
    expected_mask = allowed_positions(scene, np.stack([gx.ravel(), gy.ravel()], 1))
    np.testing.assert_array_equal(surf.mask.ravel(), expected_mask)
    assert not surf.mask[int(6.5 / surf.cell_m), int(6.0 / surf.cell_m)]  # inside the obstacle
    np.testing.assert_array_equal(surf.value[~surf.mask], 0.0)

    value, yaw, pitch = build_problem(scene).best_at(gx.ravel(), gy.ravel())
    m = surf.mask.ravel()
    if planar:  # exact yaw sweep at pitch 0: the same number either way
        np.testing.assert_allclose(surf.value.ravel()[m], value[m], rtol=1e-12, atol=1e-15)
    else:
        # Mounted: pitch is searched heuristically by both (docs/benchmarks.md); the full
        # surface search agrees with the per-point full search to 0.1% on nearly every cell.
        full = objective_surface(scene, resolution=40, full=True).value.ravel()[m]
        within = np.mean(full >= value[m] * (1 - 1e-3) - 1e-15)
        assert within >= 0.95, f"only {within:.1%} of cells within 0.1% of best_at"
    # Every cell's value is what the reference model gives at the cell's own orientation (the
    # obstacle, 1.2 m, hides walks behind it from the planar camera at 1.0 m).
    pos = np.stack([gx.ravel(), gy.ravel(), np.full(gx.size, scene.cameras.mount_height_m)], 1)
    q = scene_scores(scene, pos[m], np.radians(surf.yaw_deg.ravel()[m]),
                     np.radians(surf.pitch_deg.ravel()[m])).q  # fmt: skip
    ref = q @ walk_arrays(scene).weight
    np.testing.assert_allclose(surf.value.ravel()[m], ref, rtol=1e-9, atol=1e-12)
    total = sum(w.weight for w in scene.walks)
    np.testing.assert_allclose(surf.normalized, surf.value / total, rtol=1e-14)
    assert np.count_nonzero(surf.value > 0) > 100


def test_single_walk_surface_peaks_at_the_planar_optimum():
    s = scenes.sensor()
    w = scenes.rotated_walk(1, (8.0, 8.0), LENGTH, ANGLE)
    surf = objective_surface(make(True, [w]), resolution=96)
    d0, h = scenes.d0_of(s, LENGTH), surf.cell_m
    # Some cell centre lies within h/sqrt2 of c + n (d0 + h/sqrt2): beyond d0, at most sqrt2 h
    # past it and at most h/(sqrt2 d0) off the perpendicular, so the peak scores at least
    bound = (d0 / (d0 + math.sqrt(2) * h)) ** 2 * math.cos(h / (math.sqrt(2) * d0))
    peak = surf.normalized.max()
    assert bound <= peak <= 1.0
    # ... and any cell scoring that much has (d0/d)^2 >= bound and cos(theta) >= bound.
    bx, by = argmax_xy(surf)
    vx, vy = bx - w.centre[0], by - w.centre[1]
    d = math.hypot(vx, vy)
    nx, ny = scenes.unit_normal(w)
    assert d0 <= d <= d0 / math.sqrt(bound)
    assert abs(nx * vx + ny * vy) / d >= bound
    # Both sides of the walk score the same (mirror symmetry): compare the two halves' maxima.
    gx, gy = np.meshgrid(surf.xs - w.centre[0], surf.ys - w.centre[1])
    side = gx * nx + gy * ny > 0
    assert surf.value[side].max() == pytest.approx(surf.value[~side].max(), rel=0.02)


@pytest.mark.parametrize("planar", [True, False])
def test_three_identical_copies_triple_the_surface(planar):
    w = scenes.rotated_walk(1, (8.0, 8.0), LENGTH, ANGLE)
    copies = [scenes.rotated_walk(i, (8.0, 8.0), LENGTH, ANGLE) for i in (1, 2, 3)]
    single = objective_surface(make(planar, [w]), resolution=64)
    triple = objective_surface(make(planar, copies), resolution=64)
    np.testing.assert_allclose(triple.value, 3.0 * single.value, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(triple.normalized, single.normalized, rtol=1e-12, atol=1e-15)
    assert single.value.max() > 0.5


@pytest.mark.parametrize("planar", [True, False])
@pytest.mark.parametrize("offset", [0.1, 0.25])
def test_parallel_walks_same_shape_taller(planar, offset):
    """Paper Fig. 5: parallel walks give the single walk's surface, taller."""
    w = scenes.rotated_walk(1, (8.0, 8.0), LENGTH, ANGLE)
    nx, ny = scenes.unit_normal(w)
    parallel = [
        scenes.rotated_walk(i, (8.0 + k * offset * nx, 8.0 + k * offset * ny), LENGTH, ANGLE)
        for i, k in enumerate((-1, 0, 1))
    ]
    # The shape is the model's: the mounted model's full pitch search, not the fast map.
    single = objective_surface(make(planar, [w]), resolution=96, full=True)
    par = objective_surface(make(planar, parallel), resolution=96, full=True)
    # Taller: from beside the outer walk's d0 circle all three score nearly as much as one.
    d0 = scenes.d0_of(scenes.sensor(), LENGTH)
    assert par.value.max() > single.value.max() * (1 + 2 * 0.95 * (d0 / (d0 + 2 * offset)) ** 2)
    # Same shape.
    assert np.corrcoef(single.value.ravel(), par.value.ravel())[0, 1] > 0.95
    # Peak near one of the single walk's symmetric peaks (mirror images across the walk's line
    # and across its perpendicular bisector), moved out by at most the offset.
    p = argmax_xy(single)
    c = w.centre
    bis = (c, (c[0] + nx, c[1] + ny))
    peaks = [p, reflect(p, w.start, w.end)]
    peaks += [reflect(q, *bis) for q in peaks]
    dist = min(math.dist(argmax_xy(par), q) for q in peaks)
    assert dist <= offset + 2.5 * par.cell_m, (argmax_xy(par), peaks)


def test_fixed_camera_removes_the_walk_it_sees_perfectly():
    s = scenes.sensor()
    w1 = scenes.rotated_walk(1, (5.0, 5.0), LENGTH, ANGLE)
    w2 = scenes.rotated_walk(2, (11.0, 11.0), 2.0, -ANGLE, weight=2.0)
    both = make(True, [w1, w2])
    only2 = make(True, [w2])
    pose = scenes.planar_optimum(w1, s, 1)
    fixed = CameraPose("f", pose.position, pose.yaw_deg)
    with_fixed = objective_surface(both, resolution=48, fixed=[fixed])
    np.testing.assert_allclose(
        with_fixed.value, objective_surface(only2, resolution=48).value, rtol=1e-9, atol=1e-12
    )
    # Without the fixed camera walk 1 still counts.
    assert (objective_surface(both, resolution=48).value - with_fixed.value).max() > 0.8


def test_fast_mounted_map_is_close_to_the_certified_search():
    # The map (default, fast) against the certified full search per cell, on busy floors (80
    # walks in 40 x 40 m). Measured: 95th-percentile shortfall 4.1 / 3.9 / 1.5 %, 85 % of cells
    # within 0.1 %; without the map's look at the strongest walk 13.0 / 7.7 / 2.0 % and 80 %.
    p95 = []
    within = []
    for seed in range(3):
        rng = np.random.default_rng(seed)
        walks = scenes.random_walks(rng, 80, room=40.0, lo=1.0, hi=6.0)
        scene = scenes.mounted_scene(walks, outline=scenes.box(0.0, 0.0, 40.0, 40.0))
        problem = build_problem(scene)
        surf = objective_surface(scene, resolution=48, problem=problem)
        iy, ix = np.nonzero(surf.mask)
        pick = np.random.default_rng(1).choice(len(iy), 300, replace=False)
        iy, ix = iy[pick], ix[pick]
        full, _, _ = problem.best_at(surf.xs[ix], surf.ys[iy])
        seen = full > 0
        assert seen.sum() >= 200
        short = (full[seen] - surf.value[iy, ix][seen]) / full[seen]
        assert np.all(short >= -CERTIFY_TOL)  # the full search is within 0.1 % of the best
        p95.append(float(np.percentile(short, 95)))
        within.append(float(np.mean(short <= 1e-3)))
    report = f"95th-percentile shortfall {np.round(100 * np.array(p95), 2)} %; within: {within}"
    assert np.mean(p95) <= 0.05, report
    assert np.mean(within) >= 0.82, report


def test_big_point_sets_are_tested_on_both_cores_with_the_same_answer():
    # A surface's cells (>= PARALLEL_POINTS) take the parallel region test; it must agree with
    # the serial one point by point, obstacles and the boundary tolerance included.
    hole = scenes.obstacle(((5.0, 5.0), (9.0, 5.0), (9.0, 8.0), (5.0, 8.0)))
    scene = make(True, [scenes.walk(1, (2.0, 3.0), (6.0, 3.0))], obstacles=[hole])
    region = mount_region(scene)
    rng = np.random.default_rng(3)
    pts = rng.uniform(-1.0, 17.0, (PARALLEL_POINTS + 500, 2))
    pts[:40, 0] = 5.0  # on an obstacle's edge
    pts[40:80, 1] = 0.0  # on the outline
    many = region.contains(pts)
    one_by_one = np.concatenate(
        [region.contains(pts[k : k + 1000]) for k in range(0, len(pts), 1000)]
    )
    assert many.dtype == bool and 0 < many.sum() < len(pts)
    np.testing.assert_array_equal(many, one_by_one)
