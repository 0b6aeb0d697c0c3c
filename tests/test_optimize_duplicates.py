"""No duplicate cameras, and a camera that adds nothing is said to (issue 14).

An 8-camera quick result had cam4 and cam7 at one pose: the quick path filled the cameras it
had no pose for with copies of poses already in use. Both searches now place every camera at a
pose of its own; a camera that still adds nothing (every walk it sees, another sees as well) is
reported as such by `evaluate` (`adds_nothing`, written to the placements file).
"""

from __future__ import annotations

import math
from dataclasses import replace
from itertools import combinations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vantage.core.io import placements_to_dict, validate_against_schema
from vantage.core.io.demo import demo_scene
from vantage.core.model.scene import CameraPose, Walk
from vantage.core.objective.evaluate import evaluate
from vantage.core.optimize.placement import optimize

pytestmark = pytest.mark.slow


def _same_pose(a: CameraPose, b: CameraPose) -> bool:
    turn = (a.yaw_deg - b.yaw_deg + 180.0) % 360.0 - 180.0
    return math.dist(a.position, b.position) < 0.05 and abs(turn) < 1.0


def _duplicates(poses) -> list[tuple[str, str]]:
    return [(a.id, b.id) for a, b in combinations(poses, 2) if _same_pose(a, b)]


def _with_count(scene, n):
    return replace(scene, cameras=replace(scene.cameras, count=n))


def test_the_quick_path_never_copies_a_pose_when_cameras_are_added():
    scene = demo_scene()
    spots = [(4.0, 3.0, 45.0), (32.0, 3.0, 135.0), (32.0, 19.0, -135.0), (4.0, 19.0, -45.0),
             (18.0, 2.0, 90.0)]  # fmt: skip
    five = optimize(
        _with_count(scene, 5),
        initial=[CameraPose(f"cam{k + 1}", (x, y, 3.0), yaw, -30.0)
                 for k, (x, y, yaw) in enumerate(spots)],
        quick=True,
    )  # fmt: skip
    assert not _duplicates(five.poses)
    eight = optimize(_with_count(scene, 8), initial=five.poses, quick=True, seed=0)
    assert len(eight.cameras) == 8
    assert not _duplicates(eight.poses), _duplicates(eight.poses)
    # The five cameras on screen are refined, not thrown away; the three new ones add walks.
    assert eight.objective_value >= five.objective_value


def test_a_duplicate_on_screen_is_moved_by_the_quick_path():
    scene = _with_count(demo_scene(), 3)
    shown = optimize(scene, seed=0).poses
    twin = replace(shown[0], id=shown[2].id)  # cam3 on top of cam1, as the page once showed
    quick = optimize(scene, initial=(shown[0], shown[1], twin), quick=True, seed=0)
    assert not _duplicates(quick.poses)


def test_the_global_search_returns_no_duplicates_and_reports_idle_cameras():
    # Two short walks and six cameras: at most a few cameras can add anything.
    base = demo_scene()
    walks = (Walk("a", (8.0, 8.0), (11.0, 8.0)), Walk("b", (25.0, 14.0), (25.0, 17.0)))
    scene = replace(base, walks=walks, cameras=replace(base.cameras, count=6))
    result = optimize(scene, seed=0)
    assert len(result.cameras) == 6
    assert not _duplicates(result.poses)
    idle = [c for c in result.cameras if c.adds_nothing]
    assert idle, "six cameras on two walks: some add nothing"
    for c in idle:
        assert c.observability == 0.0 and c.walk_ids == ()
    data = placements_to_dict(result)
    validate_against_schema(data, "vantage-placements")
    assert sum(1 for c in data["cameras"] if c.get("adds_nothing")) == len(idle)
    # Removing an idle camera changes no figure: it really adds nothing.
    kept = [c.pose for c in result.cameras if not c.adds_nothing]
    assert evaluate(scene, kept).objective_value == pytest.approx(result.objective_value)


def test_evaluate_flags_a_twin_camera_and_locked_cameras():
    scene = demo_scene()
    pose = CameraPose("a", (18.0, 2.0, 3.0), 90.0, -20.0)
    fixed = CameraPose("f", (30.0, 20.0, 3.0), -120.0, -20.0)
    scene = replace(scene, cameras=replace(scene.cameras, fixed=(fixed,)))
    result = evaluate(scene, [fixed, pose, replace(pose, id="b")])
    by_id = {c.pose.id: c for c in result.cameras}
    assert not by_id["a"].adds_nothing and by_id["b"].adds_nothing  # ties go to the first
    assert by_id["f"].locked and not by_id["a"].locked
    data = placements_to_dict(result)
    cams = {c["id"]: c for c in data["cameras"]}
    assert cams["f"]["locked"] is True and "locked" not in cams["a"]
    assert cams["b"]["adds_nothing"] is True and "adds_nothing" not in cams["a"]


def test_twelve_cameras_on_the_demo_beat_twelve_placed_partly_by_hand():
    """A review set the demo to 16 cameras: 4 were credited with nothing (3 stacked on one
    spot) and the team scored 0.573, while its 11 useful cameras plus one placed by hand at
    (17, 15.5, 3) m, yaw 0°, pitch -10° scored 0.621. The residual weighting the search moves
    cameras with overstates what a camera adds; idle and weak cameras are now also offered the
    walks seen least (`_idle_weights`, `_weak_replaced`). Twelve cameras scored 0.567 then."""
    result = optimize(_with_count(demo_scene(), 12), seed=0)
    assert result.normalized > 0.6208
    assert not any(c.adds_nothing for c in result.cameras)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.floats(0.0, 5.0), st.floats(0.0, 1.0)), min_size=1, max_size=30))
def test_an_idle_camera_is_offered_the_residual_and_its_focused_parts(pairs):
    from vantage.core.optimize.placement import IDLE_FOCUS, _idle_weights

    weight = np.array([w for w, _ in pairs])
    seen = np.array([s for _, s in pairs])
    residual = weight * (1.0 - seen)
    out = _idle_weights(weight, seen)
    if residual.sum() > 0:
        np.testing.assert_array_equal(out[0], residual)
    supports = [tuple(w > 0) for w in out]
    assert len(set(supports)) == len(supports)  # no weighting tried twice
    for w in out:
        assert w.sum() > 0
        assert np.all((w == residual) | (w == 0.0))  # a part of the residual, walk by walk
    for w in out[1:]:
        assert np.all(seen[w > 0] < max(IDLE_FOCUS))  # only walks seen less than a threshold
