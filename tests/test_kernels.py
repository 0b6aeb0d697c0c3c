"""The numba orientation kernels (`Problem.best_at`) against the numpy reference model.

Two claims per position: the value the kernel reports is true (the reference scores the returned
pose the same), and it is the best orientation (no yaw, or yaw x pitch, on a fine brute-force grid
does better).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scenes
from scenes import GridSearch, reference_value

from vantage.core.kernels.orientation import CERTIFY_TOL
from vantage.core.kernels.problem import build_problem

ROOM = scenes.box(0.0, 0.0, 12.0, 12.0)


def planar_case(seed):
    rng = np.random.default_rng(seed)
    return scenes.planar_scene(scenes.random_walks(rng, int(rng.integers(3, 7))), outline=ROOM), rng


def mounted_case(seed, view_check="body", height=scenes.MOUNT):
    rng = np.random.default_rng(seed)
    walks = scenes.random_walks(rng, int(rng.integers(3, 7)))
    return (
        scenes.mounted_scene(walks, outline=ROOM, view_check=view_check, height=height),
        rng,
    )


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_planar_best_yaw_is_true_and_optimal(seed):
    scene, rng = planar_case(seed)
    problem = build_problem(scene)
    assert not problem.fit_pitch
    xs, ys = scenes.random_positions(rng, scene, 80)
    value, yaw, pitch = problem.best_at(xs, ys)
    np.testing.assert_array_equal(pitch, 0.0)
    ref = reference_value(scene, xs, ys, yaw, pitch)
    np.testing.assert_allclose(value, ref, rtol=1e-9, atol=1e-12)
    grid = GridSearch(scene, 0.25, [0.0])
    brute = np.array([grid.best(x, y)[0] for x, y in zip(xs, ys, strict=True)])
    short = brute - value
    worst = int(np.argmax(short))
    assert np.all(value >= brute - 1e-9 * np.maximum(1.0, brute)), (
        f"kernel below a 0.25 deg yaw grid at ({xs[worst]}, {ys[worst]}): "
        f"kernel {value[worst]!r}, grid {brute[worst]!r}"
    )
    assert np.count_nonzero(value > 0) >= 20  # the test looked at positions that see walks


@pytest.mark.parametrize("seed", [4, 5])
def test_planar_best_yaw_with_weights(seed):
    scene, rng = planar_case(seed)
    problem = build_problem(scene)
    weight = rng.uniform(0.0, 2.0, size=len(scene.walks))
    weight[0] = 0.0
    xs, ys = scenes.random_positions(rng, scene, 40)
    value, yaw, pitch = problem.best_at(xs, ys, weight)
    np.testing.assert_allclose(
        value, reference_value(scene, xs, ys, yaw, pitch, weight), rtol=1e-9, atol=1e-12
    )
    grid = GridSearch(scene, 0.25, [0.0])
    brute = np.array([grid.best(x, y, weight)[0] for x, y in zip(xs, ys, strict=True)])
    assert np.all(value >= brute - 1e-9 * np.maximum(1.0, brute))


def test_nothing_in_view_scores_zero():
    # Every position closer than d0 to the only walk's aim point scores 0.
    s = scenes.sensor()
    w = scenes.walk(1, (4.0, 6.0), (8.0, 6.0))
    scene = scenes.planar_scene([w], s, outline=ROOM)
    d0 = scenes.d0_of(s, 4.0)
    a = np.linspace(-math.pi, math.pi, 24, endpoint=False)
    xs, ys = 6.0 + 0.9 * d0 * np.cos(a), 6.0 + 0.9 * d0 * np.sin(a)
    value, _, _ = build_problem(scene).best_at(xs, ys)
    np.testing.assert_array_equal(value, 0.0)


MOUNTED_CASES = [(6, "body", 2.7), (7, "body", 2.7), (8, "body", 4.0), (9, "path", 2.7)]


@pytest.fixture(scope="module")
def mounted_results():
    """Kernel vs 1 deg x 1 deg brute force at random positions of several mounted scenes."""
    rows = []
    for seed, view_check, height in MOUNTED_CASES:
        scene, rng = mounted_case(seed, view_check, height)
        problem = build_problem(scene)
        assert problem.fit_pitch
        xs, ys = scenes.random_positions(rng, scene, 50)
        value, yaw, pitch = problem.best_at(xs, ys)
        ref = reference_value(scene, xs, ys, yaw, pitch)
        grid = GridSearch(scene, 1.0, np.arange(-89.0, 90.0, 1.0))
        for k in range(len(xs)):
            b, by, bp = grid.best(xs[k], ys[k])
            rows.append(
                dict(
                    case=(seed, view_check, height),
                    x=float(xs[k]),
                    y=float(ys[k]),
                    value=float(value[k]),
                    ref=float(ref[k]),
                    yaw=float(yaw[k]),
                    pitch=float(pitch[k]),
                    brute=b,
                    brute_yaw=by,
                    brute_pitch=bp,
                )
            )
    return rows


def _describe(r):
    return (
        f"case {r['case']} at ({r['x']:.6f}, {r['y']:.6f}) yaw {math.degrees(r['yaw']):.4f} "
        f"pitch {math.degrees(r['pitch']):.4f}: kernel {r['value']!r} reference {r['ref']!r}"
    )


def test_mounted_value_claims_are_true(mounted_results):
    bad = [
        r
        for r in mounted_results
        if not math.isclose(r["value"], r["ref"], rel_tol=1e-9, abs_tol=1e-12)
    ]
    assert not bad, f"{len(bad)} positions where the kernel's value differs: " + "; ".join(
        _describe(r) for r in bad[:5]
    )


def test_mounted_best_orientation_beats_a_1deg_grid(mounted_results):
    seen = [r for r in mounted_results if r["brute"] > 0]
    assert len(seen) >= 100
    shortfall = np.array([(r["brute"] - r["value"]) / r["brute"] for r in seen])
    pct = np.percentile(shortfall, [0, 50, 90, 97, 99, 100])
    ok = np.mean(shortfall <= 1e-3)
    worst = seen[int(np.argmax(shortfall))]
    report = (
        f"relative shortfall vs 1x1 deg grid over {len(seen)} positions: "
        f"min/50/90/97/99/max % = {', '.join(f'{100 * p:.4f}' for p in pct)}; "
        f"within 0.1%: {100 * ok:.1f}%; worst case {worst['case']} at "
        f"({worst['x']:.6f}, {worst['y']:.6f}): kernel {worst['value']:.6f} "
        f"(yaw {math.degrees(worst['yaw']):.3f}, pitch {math.degrees(worst['pitch']):.3f}) vs grid "
        f"{worst['brute']:.6f} (yaw {math.degrees(worst['brute_yaw']):.1f}, "
        f"pitch {math.degrees(worst['brute_pitch']):.1f})"
    )
    print(report)
    assert ok >= 0.97, report
    # The body check's full search is certified (vantage.core.kernels.pitch_search): no grid pose
    # may beat it by more than its tolerance, anywhere.
    body = [r for r in seen if r["case"][1] == "body"]
    assert len(body) >= 75
    over = [r for r in body if r["brute"] - r["value"] > CERTIFY_TOL * r["brute"] + 1e-12]
    assert not over, f"{len(over)} body-check positions beaten by the grid: " + "; ".join(
        _describe(r) + f" grid {r['brute']!r}" for r in over[:5]
    )
