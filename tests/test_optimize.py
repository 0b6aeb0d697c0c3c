"""The optimizer: the paper's planar optimum exactly, exhaustive-search parity, and the contracts of
multi-camera placement (fixed cameras, mount rule, determinism, the sum objective's pile-up)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import scenes

from vantage.core.io import placements_to_dict
from vantage.core.model.scene import CameraPose
from vantage.core.objective.evaluate import evaluate
from vantage.core.optimize.placement import optimize

ROOM = scenes.box(0.0, 0.0, 12.0, 12.0)

# Several random single walks (orientation, length, centre), drawn once from a fixed seed.
_rng = np.random.default_rng(2024)
SINGLE_WALKS = [
    (float(_rng.uniform(-math.pi, math.pi)), float(_rng.uniform(1.5, 5.0)),
     tuple(_rng.uniform(-20, 20, size=2)))
    for _ in range(8)
]  # fmt: skip


@pytest.mark.parametrize(("angle", "length", "centre"), SINGLE_WALKS)
def test_planar_single_walk_optimum_is_on_the_perpendicular_at_d0(angle, length, centre):
    s = scenes.sensor()
    w = scenes.rotated_walk(1, centre, length, angle)
    scene = scenes.planar_scene([w], s)  # default outline: both optima inside
    result = optimize(scene, cameras=1)
    (cam,) = result.cameras
    x, y, z = cam.pose.position
    assert z == scenes.AIM and cam.pose.pitch_deg == 0.0
    nx, ny = scenes.unit_normal(w)
    vx, vy = x - w.centre[0], y - w.centre[1]
    along = (vx * (-ny) + vy * nx) / 1.0  # offset along the walk from the perpendicular
    across = abs(vx * nx + vy * ny)
    d0 = scenes.d0_of(s, length)
    assert abs(along) <= 1e-4, f"{abs(along):.3g} m off the perpendicular"
    assert abs(across - d0) <= 1e-4, f"distance {across!r}, d0 {d0!r}"
    assert result.normalized == pytest.approx(1.0, abs=1e-6)
    # The camera faces the walk's centre.
    bearing = math.degrees(math.atan2(-vy, -vx))
    assert (cam.pose.yaw_deg - bearing + 180) % 360 - 180 == pytest.approx(0.0, abs=1e-3)
    # The mirror pose, on the other side, is an optimum too.
    side = 1 if vx * nx + vy * ny > 0 else -1
    mirror = scenes.planar_optimum(w, s, -side)
    assert evaluate(scene, [mirror]).normalized == pytest.approx(1.0, abs=1e-9)
    # ... and so is the exact pose on the optimizer's side.
    exact = scenes.planar_optimum(w, s, side)
    assert evaluate(scene, [exact]).normalized == pytest.approx(1.0, abs=1e-9)


def _random_scene(seed, planar):
    rng = np.random.default_rng(seed)
    walks = scenes.random_walks(rng, int(rng.integers(3, 7)))
    return (scenes.planar_scene if planar else scenes.mounted_scene)(walks, outline=ROOM)


@pytest.mark.parametrize(
    ("seed", "planar"),
    [(100, True), (101, True), (104, True), (102, False), (103, False), (105, False)],
)
def test_single_camera_at_least_exhaustive_search(seed, planar):
    """0.25 m x 1 deg (x 2 deg pitch when mounted) exhaustive search: optimizer >= 99.9% of it."""
    scene = _random_scene(seed, planar)
    best, x, y, yaw, pitch = scenes.exhaustive_single(scene)
    assert best > 0
    result = optimize(scene, cameras=1)
    assert result.objective_value >= 0.999 * best, (
        f"optimizer {result.objective_value!r} at {result.poses[0]} < exhaustive {best!r} at "
        f"({x}, {y}) yaw {math.degrees(yaw):.1f} pitch {math.degrees(pitch):.1f}"
    )
    # Its figures are the reference's for its poses.
    again = evaluate(scene, result.poses)
    assert again.objective_value == result.objective_value


@pytest.fixture(scope="module")
def five_walks():
    rng = np.random.default_rng(7)
    return scenes.mounted_scene(scenes.random_walks(rng, 5), outline=ROOM)


@pytest.fixture(scope="module")
def two_cameras(five_walks):
    return optimize(five_walks, cameras=2, seed=0)


def test_multi_camera_never_worse_than_one(five_walks, two_cameras):
    one = optimize(five_walks, cameras=1)
    assert len(two_cameras.cameras) == 2
    assert len({c.pose.id for c in two_cameras.cameras}) == 2
    assert two_cameras.objective_value >= one.objective_value - 1e-9
    for cam in two_cameras.cameras:
        alone = evaluate(five_walks, [cam.pose]).objective_value
        assert two_cameras.objective_value >= alone - 1e-12
    assert two_cameras.objective_value == evaluate(five_walks, two_cameras.poses).objective_value


def test_deterministic_for_a_seed(five_walks, two_cameras):
    again = optimize(five_walks, cameras=2, seed=0)
    assert placements_to_dict(again) == placements_to_dict(two_cameras)


def test_cameras_inside_outline_and_out_of_obstacles():
    s = scenes.sensor()
    w1 = scenes.walk(1, (3.0, 4.0), (7.0, 4.0))
    w2 = scenes.rotated_walk(2, (8.0, 8.0), 2.0, math.radians(70.0))
    free = scenes.planar_scene([w1, w2], s, outline=ROOM)
    # Block both of walk 1's optima (and around them) with obstacles.
    d0 = scenes.d0_of(s, 4.0)
    blocks = [
        scenes.obstacle(scenes.box(4.0, 4.0 + d0 - 1.0, 6.0, 4.0 + d0 + 1.5)),
        scenes.obstacle(scenes.box(4.0, 0.0, 6.0, max(0.5, 4.0 - d0 + 1.0))),
    ]
    blocked = free.with_changes(floor=free.floor.__class__(outline=ROOM, obstacles=tuple(blocks)))
    results = {cams: optimize(blocked, cameras=cams) for cams in (1, 2)}
    for cams, result in results.items():
        assert len(result.cameras) == cams
        for cam in result.cameras:
            x, y, z = cam.pose.position
            assert z == blocked.cameras.mount_height_m
            assert scenes.in_polygon_closed(x, y, ROOM)
            for b in blocks:
                assert not scenes.in_polygon_strict(x, y, b.polygon, tol=1e-7), (x, y)
    # Blocking the best spots can only cost.
    one_free = optimize(free, cameras=1).objective_value
    assert results[1].objective_value <= one_free + 1e-9


def test_fixed_cameras_are_kept_and_counted():
    rng = np.random.default_rng(8)
    walks = scenes.random_walks(rng, 4)
    fixed = CameraPose("door", (1.0, 1.0, 3.1), 45.0, -25.0)
    scene = scenes.mounted_scene(walks, outline=ROOM, fixed=[fixed], count=2)
    result = optimize(scene)  # count from the scene: 2 including the fixed one
    assert len(result.cameras) == 2
    assert result.cameras[0].pose == fixed
    assert result.cameras[0].pose.position == (1.0, 1.0, 3.1)  # not moved to the mount height
    assert len({c.pose.id for c in result.cameras}) == 2
    fixed_alone = evaluate(scene, [fixed]).objective_value
    assert result.objective_value >= fixed_alone
    q_row = evaluate(scene, result.poses)
    assert q_row.objective_value == result.objective_value
    only_fixed = optimize(scene, cameras=1)
    assert only_fixed.poses == (fixed,)


def test_sum_objective_piles_all_cameras_onto_one_spot():
    """The paper's eq. 5 separates per camera: K copies of the single-camera optimum."""
    rng = np.random.default_rng(9)
    scene = scenes.planar_scene(scenes.random_walks(rng, 4), outline=ROOM)
    result = optimize(scene, cameras=3, objective="sum")
    one = optimize(scene, cameras=1, objective="sum")
    assert result.objective_kind == "sum"
    positions = {c.pose.position for c in result.cameras}
    yaws = {c.pose.yaw_deg for c in result.cameras}
    assert len(positions) == 1 and len(yaws) == 1
    assert result.objective_value == pytest.approx(3 * one.objective_value, rel=1e-9)
    assert result.normalized == pytest.approx(one.normalized, rel=1e-9)
    # Spreading out does not pay under the sum objective: cameras on each walk's own optimum
    # score no more than the pile.
    spread = [
        dataclasses.replace(scenes.planar_optimum(w, scene.sensor), id=f"s{i}")
        for i, w in enumerate(scene.walks[:3])
    ]
    assert evaluate(scene, spread, objective="sum").objective_value <= result.objective_value


def test_wall_mounting_puts_cameras_on_the_outline_or_a_wall():
    """cameras.mount = "walls": every optimised position sits WALL_CLEARANCE_M off an outline
    edge or a wall (so that its own wall hides what is behind it)."""
    from vantage.core.floorplan.mounting import WALL_CLEARANCE_M, mount_region
    from vantage.core.io.demo import demo_scene

    demo = demo_scene()
    scene = dataclasses.replace(demo, cameras=dataclasses.replace(demo.cameras, mount="walls"))
    result = optimize(scene, cameras=2)
    region = mount_region(scene)
    outline = scene.outline()
    ring = zip(outline, outline[1:] + outline[:1], strict=True)
    segments = np.array([(*a, *b) for a, b in ring] + [(*w.a, *w.b) for w in scene.floor.walls])
    for cam in result.cameras:
        p = np.array(cam.pose.position[:2])
        a, b = segments[:, :2], segments[:, 2:]
        t = np.clip(((p - a) * (b - a)).sum(1) / ((b - a) ** 2).sum(1), 0, 1)
        gap = np.linalg.norm(a + t[:, None] * (b - a) - p, axis=1).min()
        assert gap == pytest.approx(WALL_CLEARANCE_M, abs=1e-6), f"{cam.pose.id}: {gap:.3g} m"
        assert region.contains(p[None])[0]
    assert result.normalized > 0.2  # the walls of the concourse see its walks well


def test_wall_mounted_design_is_no_better_than_anywhere():
    """Wall positions are a subset of 'anywhere': the unrestricted search must not do worse."""
    from vantage.core.io.demo import demo_scene

    demo = demo_scene()
    walls = dataclasses.replace(demo, cameras=dataclasses.replace(demo.cameras, mount="walls"))
    anywhere = optimize(demo, cameras=3).objective_value
    on_walls = optimize(walls, cameras=3).objective_value
    assert anywhere >= on_walls * 0.99
