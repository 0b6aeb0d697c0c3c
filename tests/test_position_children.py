"""Children bounded together (`vantage.core.kernels.box_children`) and the sweep's floor.

The shared bound relaxes far walks over the parent and near walks over each child: it must be
above every pose in the child (else the search could discard the optimum), reduce to the plain
node bound at either extreme of the reach (every walk near: the child's own bound; every walk
far: the parent's), and equal one sweep of the mixed relaxation (the bins restored per child,
the near walks filed on top). A sweep given a floor must be exact above it (within its coarse
margin, for children) and say "at most the floor" below it.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scenes
from hypothesis import given, settings
from hypothesis import strategies as st

from vantage.core.kernels.arc_search import best_on_arcs, make_bnb_work, tight_bounds
from vantage.core.kernels.box_bounds import level_box_rows, level_delta_cap
from vantage.core.kernels.box_children import COARSE, _nearest2, children_bounds
from vantage.core.kernels.problem import build_problem
from vantage.core.optimize.certify import node_bounds

ROOM_M = 40.0


def _problem(seed: int, count: int = 40):
    rng = np.random.default_rng(seed)
    walks = scenes.random_walks(rng, count, room=ROOM_M)
    scene = scenes.planar_scene(walks, outline=scenes.box(0.0, 0.0, ROOM_M, ROOM_M))
    return build_problem(scene), rng


def _family(x, y, half):
    """A parent box's four children: centres and circumradius."""
    q = half / 2.0
    cx = np.array([x - q, x - q, x + q, x + q])
    cy = np.array([y - q, y + q, y - q, y + q])
    return cx, cy, q * math.sqrt(2.0)


def _children(pb, x, y, half, reach, floor=0.0):
    cx, cy, cr = _family(x, y, half)
    return children_bounds(
        pb.walks, pb.base(), pb.sight, np.array([x]), np.array([y]),
        np.array([half * math.sqrt(2.0)]), np.array([reach]), cx, cy, np.full(4, cr),
        np.array([0, 4], dtype=np.int64), pb.camera, floor,
    )  # fmt: skip


def _plain(pb, xs, ys, r, floor=0.0):
    m = len(xs)
    ub, _ = node_bounds(pb.walks, pb.base(), pb.sight, np.asarray(xs, float),
                        np.asarray(ys, float), np.full(m, r), np.zeros(m), np.zeros(m), pb.camera,
                        pb.level, floor)  # fmt: skip
    return ub


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    half=st.sampled_from([0.05, 0.4, 1.5, 4.0]),
    reach=st.floats(0.0, 30.0),
)
def test_children_bounds_are_above_every_position_in_each_child(seed, half, reach):
    pb, rng = _problem(seed)
    x, y = rng.uniform(half, ROOM_M - half, 2)
    ub = _children(pb, x, y, half, reach)
    cx, cy, cr = _family(x, y, half)
    q = half / 2.0
    for i in range(4):
        rim = [(cx[i] + sx * q, cy[i] + sy * q) for sx in (-1, 0, 1) for sy in (-1, 0, 1)]
        pts = np.array(rim + list(rng.uniform([cx[i] - q, cy[i] - q], [cx[i] + q, cy[i] + q],
                                              (24, 2))))  # fmt: skip
        values, _, _ = pb.best_at(pts[:, 0], pts[:, 1])
        k = int(np.argmax(values))
        assert ub[i] >= values[k] * (1.0 - 1e-9) - 1e-12, (
            f"seed {seed}, child {i} of ({x:.3f}, {y:.3f}) +- {half}, reach {reach:.2f}: bound "
            f"{ub[i]!r} below the pose at {tuple(pts[k])} scoring {values[k]!r}"
        )


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_children_bounds_reduce_to_the_plain_bounds_at_either_reach(seed):
    pb, rng = _problem(seed)
    for half in (0.3, 2.0):
        x, y = rng.uniform(5.0, ROOM_M - 5.0, 2)
        cx, cy, cr = _family(x, y, half)
        every_near = _children(pb, x, y, half, 1e6)
        assert every_near == pytest.approx(_plain(pb, cx, cy, cr), rel=1e-12)
        every_far = _children(pb, x, y, half, 0.0)  # no walk within 0 m of the parent's centre
        parent = _plain(pb, [x], [y], half * math.sqrt(2.0))[0]
        assert every_far == pytest.approx(np.full(4, parent), rel=1e-12)


@pytest.mark.parametrize("seed", [4, 5])
def test_children_bounds_equal_one_sweep_of_the_mixed_relaxation(seed):
    # Reference: far walks' rows at the parent and near walks' rows at the child, side by side
    # in one arcs array, swept from scratch.
    pb, rng = _problem(seed)
    cols = np.ascontiguousarray(pb.walks.T)
    w = pb.base()
    hh = math.atan(pb.tan_h)
    d_cap = level_delta_cap(hh)
    tight = tight_bounds(hh + d_cap)
    vz = pb.aim_height - pb.height
    checked = 0
    for _ in range(6):
        half = float(rng.choice([0.3, 1.0, 3.0]))
        reach = float(rng.uniform(3.0, 15.0))
        x, y = rng.uniform(5.0, ROOM_M - 5.0, 2)
        near = np.array([_nearest2(cols, j, x, y) <= reach * reach for j in range(pb.count)])
        got = _children(pb, x, y, half, reach)
        cx, cy, cr = _family(x, y, half)
        for i in range(4):
            far_rows = np.empty((9, pb.count))
            near_rows = np.empty((9, pb.count))
            c_far = level_box_rows(cols, np.where(near, 0.0, w), pb.count, x, y,
                                   half * math.sqrt(2.0), vz, hh, d_cap, far_rows)  # fmt: skip
            c_near = level_box_rows(cols, np.where(near, w, 0.0), pb.count, cx[i], cy[i], cr, vz,
                                    hh, d_cap, near_rows)  # fmt: skip
            arcs = np.ascontiguousarray(np.concatenate([far_rows, near_rows], axis=1))
            v, _, _ = best_on_arcs(arcs, arcs.shape[1], True, tight, 0.0,
                                   make_bnb_work(arcs.shape[1]))  # fmt: skip
            assert got[i] == pytest.approx(v + c_far + c_near, rel=1e-12)
            checked += near.any() and not near.all()
    assert checked >= 12  # mixed sets, not only the extremes


@pytest.mark.parametrize("seed", [6, 7])
def test_a_floor_keeps_bounds_above_it_exact_and_caps_the_rest(seed):
    pb, rng = _problem(seed)
    xs, ys = rng.uniform(2.0, ROOM_M - 2.0, (2, 60))
    r = 0.5
    exact = _plain(pb, xs, ys, r)
    floor = float(np.median(exact))
    floored = _plain(pb, xs, ys, r, floor)
    above = exact > floor
    assert above.sum() >= 20 and (~above).sum() >= 20
    np.testing.assert_allclose(floored[above], exact[above], rtol=1e-12)
    np.testing.assert_array_equal(floored[~above], floor)
    for k in range(5):  # the children's: above the floor within COARSE of its margin
        x, y = xs[k], ys[k]
        plain = _children(pb, x, y, 2.0, 6.0)
        mid = float(np.median(plain))
        capped = _children(pb, x, y, 2.0, 6.0, mid)
        top = plain > mid
        assert np.all(capped[top] >= plain[top] * (1.0 - 1e-12))
        assert np.all(capped[top] <= plain[top] + COARSE * (plain[top] - mid) + 1e-9)
        assert np.all(capped[~top] == mid)
