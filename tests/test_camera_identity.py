"""Camera names kept across results (issue 14): the Hungarian match of `keep_camera_ids` against
a brute-force search over every naming, and what happens to fixed, new and vanished cameras."""

from __future__ import annotations

import itertools

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from vantage.core.model.camera_identity import keep_camera_ids, pose_distance
from vantage.core.model.placements import CameraReport, Placements, WalkReport
from vantage.core.model.scene import CameraPose, Sensor

SENSOR = Sensor(focal_length_mm=4.0, sensor_diagonal_mm=6.0, aspect_ratio=4 / 3, resolution_px=1920)


def _placements(poses: list[CameraPose]) -> Placements:
    cameras = tuple(CameraReport(p, SENSOR, 60.0, 45.0, 0.1, (f"w-{p.id}",)) for p in poses)
    walks = tuple(
        WalkReport(f"w-{p.id}", p.id, 0.1, 5.0, 10.0, 10.0, True, 100.0, "observe") for p in poses
    )
    return Placements("s", "best", 0.5, 0.5, cameras, walks)


def _brute_force_cost(new: list[CameraPose], old: list[CameraPose]) -> float:
    """The least total matching cost over every way of naming the new cameras after old ones."""
    best = float("inf")
    k = min(len(new), len(old))
    for chosen_new in itertools.permutations(range(len(new)), k):
        for chosen_old in itertools.combinations(range(len(old)), k):
            cost = sum(
                pose_distance(new[i], old[j]) for i, j in zip(chosen_new, chosen_old, strict=True)
            )
            best = min(best, cost)
    return best


poses = st.builds(
    lambda x, y, z, yaw, pitch: (x, y, z, yaw, pitch),
    st.floats(0, 30),
    st.floats(0, 20),
    st.floats(2, 5),
    st.floats(-180, 180),
    st.floats(-60, 0),
)


@settings(max_examples=60, deadline=None)
@given(st.lists(poses, min_size=1, max_size=5), st.lists(poses, min_size=1, max_size=5))
def test_the_names_given_move_the_cameras_least_in_total(old_spots, new_spots):
    old = [CameraPose(f"cam{k + 1}", s[:3], s[3], s[4]) for k, s in enumerate(old_spots)]
    # The optimizer names its cameras in its own order: here the reverse of the old names.
    new = [
        CameraPose(f"cam{len(new_spots) - k}", s[:3], s[3], s[4]) for k, s in enumerate(new_spots)
    ]
    kept = keep_camera_ids(old, _placements(new))
    by_name = {c.pose.id: c.pose for c in kept.cameras}
    assert len(by_name) == len(new)  # names stay unique
    old_by_name = {p.id: p for p in old}
    matched = [(by_name[n], old_by_name[n]) for n in by_name if n in old_by_name]
    assert len(matched) == min(len(old), len(new))
    total = sum(pose_distance(a, b) for a, b in matched)
    assert total <= _brute_force_cost(new, old) + 1e-9
    # Every walk follows its camera's new name.
    for camera in kept.cameras:
        (walk_id,) = camera.walk_ids
        assert next(w for w in kept.walks if w.walk_id == walk_id).camera_id == camera.pose.id


def test_a_camera_that_barely_moved_keeps_its_name_when_the_optimizer_renames_it():
    old = [
        CameraPose("cam1", (1.0, 1.0, 3.0), 0.0, -20.0),
        CameraPose("cam2", (20.0, 4.0, 3.0), 170.0, -35.0),
        CameraPose("cam3", (10.0, 15.0, 3.0), -90.0, -30.0),
    ]
    new = [
        CameraPose("cam1", (20.2, 4.1, 3.0), 168.0, -38.0),  # was cam2
        CameraPose("cam2", (10.0, 14.7, 3.0), -85.0, -30.0),  # was cam3
        CameraPose("cam3", (1.1, 0.9, 3.0), 2.0, -20.0),  # was cam1
    ]
    kept = keep_camera_ids(old, _placements(new))
    assert [c.pose.id for c in kept.cameras] == ["cam1", "cam2", "cam3"]  # the old order
    assert [c.pose.position[0] for c in kept.cameras] == [1.1, 20.2, 10.0]


def test_fixed_cameras_keep_their_names_and_new_ones_take_free_names():
    old = [CameraPose("lobby", (5.0, 5.0, 3.0), 0.0, -30.0), CameraPose("cam1", (1, 1, 3), 0, -20)]
    new = [
        CameraPose("lobby", (5.0, 5.0, 3.0), 0.0, -30.0),
        CameraPose("cam1", (15.0, 9.0, 3.0), 90.0, -20.0),  # a new camera, far from all
        CameraPose("cam2", (1.2, 1.0, 3.0), 0.0, -20.0),  # the old cam1
    ]
    kept = keep_camera_ids(old, _placements(new), fixed_ids={"lobby"})
    names = {c.pose.position[:2]: c.pose.id for c in kept.cameras}
    assert names[(5.0, 5.0)] == "lobby"
    assert names[(1.2, 1.0)] == "cam1"
    assert names[(15.0, 9.0)] not in {"lobby", "cam1"}
    assert len(set(names.values())) == 3


def test_fewer_cameras_keep_the_names_of_the_nearest():
    old = [CameraPose(f"cam{k}", (4.0 * k, 0.0, 3.0), 0.0, -20.0) for k in range(1, 5)]
    new = [CameraPose("cam1", (12.1, 0.0, 3.0), 0.0, -20.0)]
    kept = keep_camera_ids(old, _placements(new))
    assert [c.pose.id for c in kept.cameras] == ["cam3"]


def test_yaw_is_compared_the_short_way_round():
    a = CameraPose("a", (0.0, 0.0, 3.0), 179.0, 0.0)
    b = CameraPose("b", (0.0, 0.0, 3.0), -179.0, 0.0)
    assert np.isclose(pose_distance(a, b), np.radians(2.0) ** 2)
