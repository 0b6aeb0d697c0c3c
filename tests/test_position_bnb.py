"""The certified single-camera search (`vantage.core.optimize.certify`) against brute force.

Its claims: a node's bound is above every pose in the node (positions in the box, pitches in the
interval; a bound too low would let the search discard the optimum), the search's result is
within its tolerance of an exhaustive search, and it finds optima that the map-and-refine search
misses on a busy floor. Plus the conservative region test the search prunes boxes with.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import scenes
from hypothesis import given, settings
from hypothesis import strategies as st
from scenes import GridSearch

from vantage.core.floorplan.mounting import boxes_may_be_allowed, mount_region
from vantage.core.io import placements_to_dict
from vantage.core.io.schema import validate_against_schema
from vantage.core.kernels.orientation import CERTIFY_TOL
from vantage.core.kernels.problem import PITCH_LIMIT_RAD, build_problem
from vantage.core.model.observability import scene_pair_terms
from vantage.core.optimize.certify import certify_single_camera, node_bounds
from vantage.core.optimize.placement import best_single_camera, optimize

ROOM = scenes.box(0.0, 0.0, 12.0, 12.0)


def _scene(seed: int, planar: bool, height: float = 2.7):
    rng = np.random.default_rng(seed)
    walks = scenes.random_walks(rng, int(rng.integers(3, 8)))
    if planar:
        return scenes.planar_scene(walks, outline=ROOM), rng
    return scenes.mounted_scene(walks, outline=ROOM, height=height), rng


def _bound(pb, x, y, half, tc=0.0, dt=0.0):
    ub, _ = node_bounds(
        pb.walks, pb.base(), pb.sight, np.array([x]), np.array([y]),
        np.array([half * math.sqrt(2.0)]), np.array([tc]), np.array([dt]), pb.camera, pb.level,
    )  # fmt: skip
    return float(ub[0])


def _poses_in_box(rng, x, y, half, count):
    # Corners and edge midpoints (the bound's worst cases are at the box's rim) plus random.
    rim = [(x + sx * half, y + sy * half) for sx in (-1, 0, 1) for sy in (-1, 0, 1)]
    inner = [tuple(p) for p in rng.uniform([x - half, y - half], [x + half, y + half], (count, 2))]
    return rim + inner


@settings(max_examples=30, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    half=st.sampled_from([0.01, 0.1, 0.5, 2.0]),
    near_d0=st.booleans(),
)
def test_planar_box_bound_is_above_every_position_in_the_box(seed, half, near_d0):
    scene, rng = _scene(seed, planar=True)
    pb = build_problem(scene)
    xs, ys = scenes.random_positions(rng, scene, 4)  # the first half uniform, then near d0
    k = -1 if near_d0 else 0
    x, y = float(xs[k]), float(ys[k])
    bound = _bound(pb, x, y, half)
    pts = _poses_in_box(rng, x, y, half, 16)
    values, yaws, _ = pb.best_at(np.array([p[0] for p in pts]), np.array([p[1] for p in pts]))
    worst = int(np.argmax(values))
    assert bound >= values[worst] * (1.0 - 1e-9) - 1e-12, (
        f"seed {seed}, box ({x:.4f}, {y:.4f}) +- {half}: bound {bound!r} below the pose at "
        f"{pts[worst]} (yaw {math.degrees(yaws[worst]):.3f}) scoring {values[worst]!r}"
    )


@settings(max_examples=20, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    height=st.sampled_from([2.2, 2.7, 4.0]),
    half=st.sampled_from([0.01, 0.1, 0.5, 1.5]),
    centre_deg=st.floats(-70.0, 30.0),
    dt_deg=st.sampled_from([0.5, 3.0, 9.0]),
)
def test_mounted_node_bound_is_above_every_pose_in_the_node(seed, height, half, centre_deg, dt_deg):
    scene, rng = _mounted_with_rng(seed, height)
    pb = build_problem(scene)
    xs, ys = scenes.random_positions(rng, scene, 2)
    x, y = float(xs[-1]), float(ys[-1])  # near a walk's d0 circle
    bound = _bound(pb, x, y, half, math.radians(centre_deg), math.radians(dt_deg))
    grid = GridSearch(scene, 1.0, np.linspace(centre_deg - dt_deg, centre_deg + dt_deg, 7))
    for px, py in _poses_in_box(rng, x, y, half, 3):
        brute, yaw, pitch = grid.best(px, py)
        assert bound >= brute * (1.0 - 1e-9) - 1e-12, (
            f"seed {seed}, box ({x:.4f}, {y:.4f}) +- {half}, pitch {centre_deg:.2f} +- "
            f"{dt_deg}: bound {bound!r} below the pose at ({px:.4f}, {py:.4f}), yaw "
            f"{math.degrees(yaw):.1f}, pitch {math.degrees(pitch):.2f} scoring {brute!r}"
        )


def _mounted_with_rng(seed, height):
    return _scene(seed, planar=False, height=height)


def _certify(scene):
    pb = build_problem(scene)
    return certify_single_camera(
        pb, mount_region(scene), pb.weight, (0.0, 0.0, 0.0, 0.0, 0.0), tol=CERTIFY_TOL,
        pitch_lim=PITCH_LIMIT_RAD,
    )  # fmt: skip


def _reference(scene, c):
    terms = scene_pair_terms(
        scene, np.array([[c.x, c.y, scene.cameras.mount_height_m]]), np.array([c.yaw]),
        np.array([c.pitch]),
    )  # fmt: skip
    return float(terms.q[0] @ np.array([w.weight for w in scene.walks]))


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("planar", [True, False])
def test_certified_search_is_within_its_gap_of_exhaustive_search(seed, planar):
    scene, _ = _scene(100 + seed, planar)
    cert = _certify(scene)
    assert cert.gap <= CERTIFY_TOL
    # Its pose really scores what it says (the reference model, not the kernels).
    assert _reference(scene, cert) == pytest.approx(cert.value, rel=1e-9)
    grid_value, gx, gy, gyaw, gpitch = scenes.exhaustive_single(scene, step=0.25)
    assert grid_value <= cert.value * (1.0 + cert.gap) + 1e-12, (
        f"grid pose ({gx}, {gy}, yaw {math.degrees(gyaw):.1f}, pitch "
        f"{math.degrees(gpitch):.1f}) scores {grid_value!r} above the proven "
        f"{cert.value * (1 + cert.gap)!r}"
    )


def _sparse_floor(seed: int = 2, n: int = 60):
    """n walks of 1-6 m over a 120 x 110 m floor, as the benchmark's scenes."""
    rng = np.random.default_rng(seed)
    walks = []
    for i in range(n):
        c = rng.uniform([5, 5], [115, 105])
        a = rng.uniform(0, math.pi)
        half = rng.uniform(1.0, 6.0) / 2
        d = np.array([math.cos(a), math.sin(a)]) * half
        walks.append(scenes.walk(i, tuple(c - d), tuple(c + d)))
    return scenes.planar_scene(walks, outline=scenes.box(0.0, 0.0, 120.0, 110.0))


def test_single_camera_on_a_sparse_floor_beats_a_dense_grid():
    # A 0.25 m grid of exact per-position optima. The old map-and-refine search ends 11 % below
    # it here (its 64-cell seed map misses the narrow optimum); the certified search may not.
    scene = _sparse_floor()
    pb = build_problem(scene)
    gx, gy = np.meshgrid(np.arange(0.125, 120.0, 0.25), np.arange(0.125, 110.0, 0.25))
    grid, _, _ = pb.best_at(gx.ravel(), gy.ravel())
    best, _ = best_single_camera(scene, pb, pb.weight, certify=True)
    assert best.gap is not None and best.gap <= CERTIFY_TOL
    assert grid.max() <= best.value * (1.0 + best.gap)
    one = optimize(scene, cameras=1)
    assert one.objective_value >= grid.max() * (1.0 - 1e-9)
    assert one.objective_value >= best.value * (1.0 - 1e-9)


def test_region_test_only_drops_discs_with_no_legal_point():
    outline = scenes.box(0.0, 0.0, 10.0, 10.0)
    pillar = scenes.obstacle(scenes.box(4.0, 4.0, 6.0, 6.0))
    walks = [scenes.walk(1, (1.0, 1.0), (2.0, 1.0))]
    scene = scenes.planar_scene(walks, outline=outline, obstacles=[pillar])
    region = mount_region(scene)
    cases = [
        ((-1.0, 5.0), 0.9, False),  # outside, 1 m from the outline
        ((-1.0, 5.0), 1.1, True),  # ... reaching inside
        ((5.0, 5.0), 0.9, False),  # inside the pillar, 1 m from its edges
        ((5.0, 5.0), 1.1, True),  # ... reaching its edge (a legal mount)
        ((2.0, 2.0), 0.01, True),
    ]
    for (x, y), r, expected in cases:
        got = boxes_may_be_allowed(region, np.array([x]), np.array([y]), np.array([r]))[0]
        assert got == expected, f"disc ({x}, {y}) r {r}: {got}"


def test_optimize_records_the_proof_in_the_placements_file():
    scene, _ = _scene(7, planar=False)
    result = optimize(scene, cameras=1)
    data = placements_to_dict(result)
    validate_against_schema(data, "vantage-placements")
    proof = data["optimality"]
    assert 0.0 <= proof["single_camera_gap"] <= CERTIFY_TOL
    assert proof["bound"] == pytest.approx(
        result.objective_value * (1.0 + proof["single_camera_gap"]), rel=1e-12
    )
    grid_value, *_ = scenes.exhaustive_single(scene, step=0.25)
    assert grid_value <= proof["bound"] * (1.0 + 1e-12)
    # With a fixed camera the first free camera's weights only approximate what is left: no
    # proof is claimed.
    fixed = scenes.mounted_scene(scene.walks, outline=ROOM, fixed=[result.cameras[0].pose], count=2)
    assert "optimality" not in placements_to_dict(optimize(fixed, cameras=2))


def test_a_team_below_the_best_single_camera_is_restarted_from_it():
    from vantage.core.model.scene import CameraPose
    from vantage.core.optimize.placement import _at_least_one_camera, _best_value, _q_rows

    scene = _sparse_floor()
    pb = build_problem(scene)
    single, _ = best_single_camera(scene, pb, pb.weight, certify=True)
    # A team of two looking at nothing: far below the single camera.
    h = scene.cameras.mount_height_m
    idle = [CameraPose(f"cam{i}", (1.0, 1.0 + i, h), 225.0) for i in (1, 2)]
    q0 = np.zeros((0, len(scene.walks)))
    assert _best_value(_q_rows(scene, idle), pb.weight) < 0.5 * single.value
    team = _at_least_one_camera(scene, pb, q0, idle, h, 64, lambda: None)
    assert _best_value(_q_rows(scene, team), pb.weight) >= single.value * (1.0 - 1e-9)
    # A team already above every single camera is left as it is (the cheap question: no).
    good = optimize(scene, cameras=2)
    assert good.objective_value >= single.value * (1.0 - 1e-9)
    kept = _at_least_one_camera(scene, pb, q0, list(good.poses), h, 64, lambda: None)
    assert kept == list(good.poses)


def test_app_summary_shows_the_proof_only_when_there_is_one():
    from vantage.app.panels.results import summary_markdown
    from vantage.app.state import Snapshot

    scene, _ = _scene(3, planar=True)
    one = optimize(scene, cameras=1)
    two = optimize(scene, cameras=2)

    def text(p, stage):
        return summary_markdown(Snapshot(scene, p, None, stage, 1, None))

    gap = one.extra["optimality"]["single_camera_gap"]
    assert f"optimal: proven within {100 * gap:.2f} %" in text(one, "global")
    assert "· 1 camera ·" in text(one, "global") and "· 2 cameras ·" in text(two, "global")
    assert "proven" not in text(two, "global") and "optimised" in text(two, "global")
    assert "proven" not in text(one, "quick")  # a quick result is not the proven one


def test_give_up_limit_falls_with_the_budget_spent():
    from vantage.core.optimize.certify import hopeless_gap

    shares = np.linspace(0.001, 1.0, 400)
    limits = np.array([hopeless_gap(s) for s in shares])
    assert np.all(np.diff(limits) < 0), "a search may never get more slack as it spends nodes"
    for share, limit in ((1 / 16, 4.0), (1 / 8, 2.0), (1 / 4, 1.0), (1 / 2, 0.25)):
        assert hopeless_gap(share) == pytest.approx(limit)


def test_a_hopeless_pitched_search_gives_up_early_and_says_how_far_it_got():
    # 200 short walks of equal weight over a 110 x 110 m floor, mounted (like the benchmark's
    # big floor: many near-equal optima far apart): a proof would need ~100k nodes, so the
    # search must stop within its first rounds, report its (large) gap honestly and still
    # return the best pose it scored (the optimizer falls back to map-and-refine from there).
    rng = np.random.default_rng(3)
    walks = [dataclasses.replace(w, weight=1.0)
             for w in scenes.random_walks(rng, 200, room=110.0, lo=1.0, hi=6.0)]  # fmt: skip
    sc = scenes.mounted_scene(walks, outline=scenes.box(0.0, 0.0, 110.0, 110.0))
    pb = build_problem(sc)
    cert = certify_single_camera(pb, mount_region(sc), pb.weight, (0.0,) * 5, tol=CERTIFY_TOL,
                                 pitch_lim=PITCH_LIMIT_RAD)  # fmt: skip
    from vantage.core.optimize.certify import max_nodes_for

    assert cert.nodes < max_nodes_for(pb.count, False) / 16  # no later than its first check
    assert cert.gap > 1.0 and cert.value > 0.0
    x, y = cert.x, cert.y
    terms = scene_pair_terms(sc, np.array([[x, y, sc.cameras.mount_height_m]]),
                             np.array([cert.yaw]), np.array([cert.pitch]))  # fmt: skip
    assert float(pb.weight @ terms.q[0]) == pytest.approx(cert.value, rel=1e-9)


def _sparse_mounted(seed: int, focal: float):
    """Issue 16's sparse mounted floors: 6 walks of 2-5 m on a 32 x 27 m floor, body check, the
    camera at 2.2-3.5 m (typical small rooms). The proof used to give up there."""
    rng = np.random.default_rng(seed)
    walks = []
    for i in range(6):
        length = rng.uniform(2.0, 5.0)
        a = rng.uniform(-math.pi, math.pi)
        c = rng.uniform([length / 2, length / 2], [32 - length / 2, 27 - length / 2])
        d = np.array([math.cos(a), math.sin(a)]) * length / 2
        walks.append(scenes.walk(i, tuple(c - d), tuple(c + d), float(rng.uniform(0.5, 2.0))))
    return scenes.mounted_scene(walks, s=scenes.sensor(f=focal), outline=scenes.box(0, 0, 32, 27),
                                height=float(rng.uniform(2.2, 3.5)))  # fmt: skip


@pytest.mark.parametrize(("seed", "focal"), [(10, 8.0), (14, 8.0), (13, 4.0)])
def test_sparse_mounted_floors_are_proven_and_reach_a_grid_search(seed, focal):
    from vantage.core.optimize import optimize

    scene = _sparse_mounted(seed, focal)
    result = optimize(scene, cameras=1)
    proof = result.extra["optimality"]
    assert proof["single_camera_gap"] <= CERTIFY_TOL  # the proof closes
    # A 0.5 m grid of positions x 2-degree yaws x 4-degree pitches: a subset of all poses, so
    # the optimum reaches it and the proven bound stays above it.
    grid = GridSearch(scene, 2.0, np.arange(-86.0, 40.0, 4.0))
    best = 0.0
    for x in np.arange(0.25, 32.0, 0.5):
        for y in np.arange(0.25, 27.0, 0.5):
            best = max(best, grid.best(x, y)[0])
    assert result.objective_value >= best * (1.0 - 1e-6)
    assert proof["bound"] >= best * (1.0 - 1e-9)
