"""Walls and obstacles block the view (issue 16): the exact visible share against dense sampling,
its properties, and the occluded score everywhere it is used (evaluate, kernels, optimizer)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
import scenes
from hypothesis import example, given, settings
from hypothesis import strategies as st
from occlusion_reference import sampled_share, sampled_share_with_error

from vantage.core.floorplan.line_of_sight import sight_of
from vantage.core.floorplan.visibility import scene_visible_shares
from vantage.core.kernels.problem import build_problem
from vantage.core.model.observability import scene_objective, scene_pair_terms
from vantage.core.model.scene import CameraPose, Floor, Obstacle, Walk, Wall
from vantage.core.objective import evaluate

ROOM = 20.0


def walled_scene(seed: int, *, walls: int = 12, obstacles: int = 3, walks: int = 10,
                 transparent: float = 0.2, height: float = 2.7):  # fmt: skip
    """Random walls of random heights (some full height, some glazing), box obstacles and walks
    in a 20 x 20 m room."""
    rng = np.random.default_rng(seed)
    wall_list = []
    for _ in range(walls):
        a = rng.uniform(0.0, ROOM, 2)
        b = a + rng.uniform(-8.0, 8.0, 2)
        top = None if rng.random() < 0.4 else float(rng.uniform(0.5, 4.0))
        wall_list.append(Wall(tuple(a), tuple(np.clip(b, 0, ROOM)), height_m=top,
                              transparent=bool(rng.random() < transparent)))  # fmt: skip
    obstacle_list = []
    for _ in range(obstacles):
        x, y = rng.uniform(1.0, ROOM - 3.0, 2)
        w, d = rng.uniform(0.3, 2.0, 2)
        top = None if rng.random() < 0.3 else float(rng.uniform(0.5, 3.0))
        obstacle_list.append(Obstacle(scenes.box(x, y, x + w, y + d), height_m=top,
                                      transparent=bool(rng.random() < transparent)))  # fmt: skip
    walk_list = scenes.random_walks(rng, walks, room=ROOM, lo=1.0, hi=6.0)
    sc = scenes.mounted_scene(walk_list, outline=scenes.box(0.0, 0.0, ROOM, ROOM), height=height)
    floor = Floor(outline=sc.floor.outline, walls=tuple(wall_list),
                  obstacles=tuple(obstacle_list))  # fmt: skip
    return replace(sc, floor=floor), rng


def cameras(rng, count: int, heights=(0.5, 1.0, 2.2, 2.7, 3.5, 6.0)):
    xy = rng.uniform(0.0, ROOM, (count, 2))
    z = rng.choice(heights, count)
    return np.column_stack([xy, z])


def test_a_full_height_wall_hides_its_shadow_exactly():
    # Camera at the origin, a wall from (2, -1) to (2, 1), a walk along x = 4 from y = -3 to 3:
    # the wall's shadow covers y in [-2, 2], two thirds of the walk.
    walk = Walk("w", (4.0, -3.0), (4.0, 3.0))
    sc = scenes.mounted_scene([walk], outline=scenes.box(-5, -5, 10, 10))
    sc = replace(sc, floor=replace(sc.floor, walls=(Wall((2.0, -1.0), (2.0, 1.0)),)))
    share = scene_visible_shares(sc, np.array([[0.0, 0.0, 2.7]]))[0, 0]
    assert share == pytest.approx(1.0 / 3.0, abs=1e-12)


def test_a_low_wall_hides_only_what_is_close_behind_it():
    # A 1.2 m wall 2 m from a camera at 2.7 m: the aim line (1.0 m) of a walk 0.1 m behind it
    # crosses the wall below its top; 6 m behind it the line passes over the wall.
    near = Walk("near", (2.1, -0.5), (2.1, 0.5))
    far = Walk("far", (8.0, -0.5), (8.0, 0.5))
    sc = scenes.mounted_scene([near, far], outline=scenes.box(-5, -5, 10, 10))
    sc = replace(sc, floor=replace(sc.floor, walls=(Wall((2.0, -2.0), (2.0, 2.0), 1.2),)))
    shares = scene_visible_shares(sc, np.array([[0.0, 0.0, 2.7]]))[0]
    assert shares[0] == 0.0 and shares[1] == 1.0
    # From a camera below the aim height the same wall hides the far walk, not the near one:
    # the line rises from 0.5 m and crosses the wall 2 m out, low when the walk is far.
    low = scene_visible_shares(sc, np.array([[0.0, 0.0, 0.5]]))[0]
    assert low[1] == 0.0 and low[0] == pytest.approx(sampled_share(sc, (0, 0, 0.5), near), abs=1e-3)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 100_000))
def test_share_equals_dense_sampling(seed):
    sc, rng = walled_scene(seed)
    cams = cameras(rng, 4)
    got = scene_visible_shares(sc, cams)
    partial = 0
    for i, cam in enumerate(cams):
        for j, walk in enumerate(sc.walks):
            ref = sampled_share(sc, cam, walk)
            assert got[i, j] == pytest.approx(ref, abs=1e-3), (seed, i, j)
            partial += 0.01 < ref < 0.99
    assert np.all((got >= 0.0) & (got <= 1.0))
    assert partial or seed % 7  # most draws have walks crossing shadows partly


def test_random_floors_cross_shadows_partly():
    # The property test above is not vacuous: over a few floors, many pairs are partly hidden.
    partial = 0
    for seed in range(5):
        sc, rng = walled_scene(seed)
        shares = scene_visible_shares(sc, cameras(rng, 6))
        partial += int(np.count_nonzero((shares > 0.02) & (shares < 0.98)))
    assert partial >= 20


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 100_000))
def test_adding_a_blocker_never_raises_a_share(seed):
    sc, rng = walled_scene(seed, transparent=0.0)
    cams = cameras(rng, 3)
    before = scene_visible_shares(sc, cams)
    a = rng.uniform(0.0, ROOM, 2)
    extra = Wall(tuple(a), tuple(a + rng.uniform(-6, 6, 2)),
                 height_m=None if rng.random() < 0.5 else float(rng.uniform(0.5, 3.0)))  # fmt: skip
    more = replace(sc, floor=replace(sc.floor, walls=(*sc.floor.walls, extra)))
    after = scene_visible_shares(more, cams)
    assert np.all(after <= before + 1e-12)


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 100_000))
def test_transparent_blockers_change_nothing(seed):
    sc, rng = walled_scene(seed, transparent=0.0)
    cams = cameras(rng, 3)
    before = scene_visible_shares(sc, cams)
    glass = [Wall(tuple(rng.uniform(0, ROOM, 2)), tuple(rng.uniform(0, ROOM, 2)), transparent=True)
             for _ in range(4)]  # fmt: skip
    pane = Obstacle(scenes.box(8.0, 8.0, 10.0, 9.0), transparent=True)
    glazed = replace(sc, floor=replace(sc.floor, walls=(*sc.floor.walls, *glass),
                                       obstacles=(*sc.floor.obstacles, pane)))  # fmt: skip
    np.testing.assert_array_equal(scene_visible_shares(glazed, cams), before)


def _moved(p, angle, shift):
    c, s = math.cos(angle), math.sin(angle)
    return (c * p[0] - s * p[1] + shift[0], s * p[0] + c * p[1] + shift[1])


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 100_000), angle=st.floats(-math.pi, math.pi),
       shift=st.tuples(st.floats(-50, 50), st.floats(-50, 50)))  # fmt: skip
def test_moving_the_whole_scene_changes_nothing(seed, angle, shift):
    sc, rng = walled_scene(seed)
    cams = cameras(rng, 3)
    m = lambda p: _moved(p, angle, shift)  # noqa: E731
    floor = Floor(
        outline=tuple(m(p) for p in sc.floor.outline),
        walls=tuple(replace(w, a=m(w.a), b=m(w.b)) for w in sc.floor.walls),
        obstacles=tuple(replace(o, polygon=tuple(m(p) for p in o.polygon))
                        for o in sc.floor.obstacles),
    )  # fmt: skip
    moved = replace(sc, floor=floor, walks=tuple(replace(w, start=m(w.start), end=m(w.end))
                                                 for w in sc.walks))  # fmt: skip
    moved_cams = np.array([[*m(c[:2]), c[2]] for c in cams])
    np.testing.assert_allclose(
        scene_visible_shares(moved, moved_cams), scene_visible_shares(sc, cams), atol=1e-9
    )


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 100_000))
@example(seed=119)  # a sliver in view: the reference's sampling error is larger than 1e-3
def test_evaluate_matches_the_sampled_reference(seed):
    sc, rng = walled_scene(seed)
    cams = cameras(rng, 3)
    yaw = rng.uniform(-math.pi, math.pi, 3)
    pitch = rng.uniform(-0.6, 0.1, 3)
    poses = [CameraPose(f"c{i}", tuple(cams[i]), math.degrees(yaw[i]), math.degrees(pitch[i]))
             for i in range(3)]  # fmt: skip
    got = evaluate(sc, poses)
    q = scene_pair_terms(sc, cams, yaw, pitch).q  # the paper's score, walls aside
    sampled = [[sampled_share_with_error(sc, c, w) for w in sc.walks] for c in cams]
    share = np.array([[v for v, _ in row] for row in sampled])
    error = np.array([[e for _, e in row] for row in sampled])
    weight = np.array([w.weight for w in sc.walks])
    want, _ = scene_objective(q * share, weight, "best")
    # To 1e-3, or to the reference's own precision where that is coarser: a walk with a sliver
    # in view has a share known only to (changes + 2) / samples (hypothesis found seed 119:
    # objective 0.0038, 1.5e-3 apart). The best camera's score moves at most as much as the
    # largest of its terms does.
    sampling = float(weight @ (q * error).max(axis=0))
    assert abs(got.objective_value - want) <= max(1e-3 * want, sampling) + 1e-6
    for report, walk in zip(got.walks, sc.walks, strict=True):
        assert 0.0 <= report.visible_share <= 1.0
        if report.camera_id is not None:
            i = [p.id for p in poses].index(report.camera_id)
            assert report.visible_share == pytest.approx(sampled_share(sc, cams[i], walk), abs=1e-3)


@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 100_000), planar=st.booleans())
def test_kernels_score_what_evaluate_scores(seed, planar):
    # The compiled search's value at the pose it returns is the reference score of that pose.
    sc, rng = walled_scene(seed, height=1.0 if planar else 2.7)
    if planar:
        sc = replace(sc, view_check="path")
    pb = build_problem(sc)
    xy = rng.uniform(0.0, ROOM, (12, 2))
    value, yaw, pitch = pb.best_at(xy[:, 0], xy[:, 1])
    for k in range(len(xy)):
        pose = CameraPose("c", (xy[k, 0], xy[k, 1], pb.height), math.degrees(yaw[k]),
                          math.degrees(pitch[k]))  # fmt: skip
        assert evaluate(sc, [pose]).objective_value == pytest.approx(value[k], rel=1e-9, abs=1e-12)


def test_glazing_only_scene_scores_exactly_as_the_empty_floor():
    # Glazing keeps cameras out but blocks no view: the kernels' scores are the empty floor's,
    # to the last bit (nothing opaque: the pair factor is the weights themselves).
    sc, rng = walled_scene(3, transparent=1.0)
    assert not sight_of(sc).walls.size
    empty = replace(sc, floor=Floor(outline=sc.floor.outline))
    xy = rng.uniform(0.0, ROOM, (40, 2))
    for a, b in zip(build_problem(sc).best_at(*xy.T), build_problem(empty).best_at(*xy.T),
                    strict=True):  # fmt: skip
        np.testing.assert_array_equal(a, b)


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 100_000))
def test_visibility_polygon_shares_equal_the_wall_by_wall_reference(seed):
    # Past FEW_WALLS walls the kernels take shares from the visibility polygon (walls merged
    # from a grid of bins, ring by ring); it must give the reference's intervals.
    from vantage.core.floorplan.line_of_sight import visible_share
    from vantage.core.kernels.pair_factor import FEW_WALLS, pair_factor, pair_work

    sc, rng = walled_scene(seed, walls=40, obstacles=4, walks=20)
    pb = build_problem(sc)
    assert pb.sight.walls.shape[0] > FEW_WALLS
    cols = np.ascontiguousarray(pb.walks.T)
    work = pair_work(pb.sight, pb.count)
    buf = np.empty((pb.sight.walls.shape[0] + pb.sight.inside.shape[0] + 1, 2))
    base = rng.uniform(0.1, 2.0, pb.count)
    for cam in cameras(rng, 6):
        cm = pb.camera._replace(h=float(cam[2]))
        got = pair_factor(base, pb.sight, cols, cam[0], cam[1], cm, work)
        for j, walk in enumerate(sc.walks):
            ref = visible_share(pb.sight, *walk.start, *walk.end, j, cam[0], cam[1], cam[2],
                                pb.aim_height, buf)  # fmt: skip
            # abs 1e-9: where a sight line grazes a wall's end the two may disagree on a sliver
            # (seed 496: a share of 8e-11 against 0, i.e. 1e-10 m of a 2 m walk).
            assert got[j] == pytest.approx(base[j] * ref, rel=1e-9, abs=1e-9), (seed, cam, j)


def _reference_weights(scene, x, y, h):
    """Walk weights times their sampled shares from (x, y, h): the reference's pair factor."""
    return np.array([w.weight * sampled_share(scene, (x, y, h), w, samples=801)
                     for w in scene.walks])  # fmt: skip


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 100_000), planar=st.booleans(),
       half=st.sampled_from([0.05, 0.3, 1.0, 3.0]), many=st.booleans())  # fmt: skip
def test_box_bounds_stay_above_every_position_on_walled_floors(seed, planar, half, many):
    # The proofs' bound over a box of positions, walls and all (both share paths: few walls,
    # wall by wall; many, the visibility polygon's candidate walls).
    from vantage.core.optimize.certify import node_bounds

    sc, rng = walled_scene(seed, walls=30 if many else 6, walks=8, height=1.0 if planar else 2.7)
    if planar:
        sc = replace(sc, view_check="path")
    pb = build_problem(sc)
    x, y = rng.uniform(half, ROOM - half, 2)
    ub, _ = node_bounds(pb.walks, pb.base(), pb.sight, np.array([x]), np.array([y]),
                        np.array([half * math.sqrt(2.0)]), np.zeros(1),
                        np.array([math.radians(89.0)]), pb.camera, pb.level)  # fmt: skip
    pts = rng.uniform([x - half, y - half], [x + half, y + half], (24, 2))
    rim = np.array([(x + sx * half, y + sy * half) for sx in (-1, 0, 1) for sy in (-1, 0, 1)])
    pts = np.vstack([pts, rim])
    values, _, _ = pb.best_at(pts[:, 0], pts[:, 1])
    assert ub[0] >= values.max() * (1.0 - 1e-9) - 1e-12, (seed, x, y, half)


@pytest.mark.parametrize("seed", [11, 13])
def test_one_camera_on_a_walled_floor_is_within_its_proof_of_an_exhaustive_search(seed):
    # Small walled rooms: the optimizer's single camera against a 0.3 m grid of positions,
    # each scored with the sampled reference shares (planar: exact yaw on a 1-degree grid).
    from vantage.core.optimize import optimize

    sc, rng = walled_scene(seed, walls=8, obstacles=2, walks=5, transparent=0.1, height=1.0)
    sc = replace(sc, view_check="path", floor=replace(
        sc.floor, outline=scenes.box(0.0, 0.0, 12.0, 12.0)))  # fmt: skip
    sc = replace(sc, walks=tuple(
        replace(w, start=tuple(np.clip(w.start, 0.5, 11.5)), end=tuple(np.clip(w.end, 0.5, 11.5)))
        for w in sc.walks))  # fmt: skip
    result = optimize(sc, cameras=1)
    proof = result.extra["optimality"]
    grid = scenes.GridSearch(sc, 1.0, [0.0])
    region_ok = __import__("vantage.core.floorplan", fromlist=["mount_region"]).mount_region(sc)
    best = 0.0
    for gx in np.arange(0.15, 12.0, 0.3):
        for gy in np.arange(0.15, 12.0, 0.3):
            if not region_ok.contains(np.array([[gx, gy]]))[0]:
                continue
            w = _reference_weights(sc, gx, gy, 1.0)
            if w.sum() <= best:
                continue  # even cos = 1 everywhere cannot beat the best so far
            best = max(best, grid.best(gx, gy, w)[0])
    assert best > 0.0
    # The optimizer is at least as good as the grid (to the sampling's accuracy) ...
    assert result.objective_value >= best * (1.0 - 2e-3)
    # ... and its proof holds: no grid pose beats the proven bound.
    assert proof["bound"] >= best * (1.0 - 2e-3)


def test_the_visible_floor_region_leaves_out_the_walls_shadows():
    from shapely.geometry import Point, Polygon

    from vantage.core.floorplan.visible_region import region_mesh, visible_floor_region

    walk = Walk("w", (6.0, -1.0), (6.0, 1.0))
    sc = scenes.mounted_scene([walk], outline=scenes.box(-2, -6, 12, 6))
    pose = CameraPose("c", (0.0, 0.0, 2.7), 0.0, -20.0)
    open_floor = visible_floor_region(sc, pose)
    walled = replace(sc, floor=replace(sc.floor, walls=(Wall((4.5, -0.5), (4.5, 0.5)),)))
    region = visible_floor_region(walled, pose)
    assert 0 < region.area < open_floor.area
    assert open_floor.contains(Point(8.0, 0.0)) and not region.contains(Point(8.0, 0.0))
    assert region.contains(Point(4.0, 0.0)) and region.contains(Point(8.0, 3.0))
    # Everything drawn is inside the outline, and the mesh covers the region's area.
    assert region.difference(Polygon(sc.outline())).area < 1e-9
    vertices, faces = region_mesh(region)
    tri = vertices[faces][:, :, :2]
    u, v = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    area = 0.5 * np.abs(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]).sum()
    assert area == pytest.approx(region.area, rel=1e-9)
