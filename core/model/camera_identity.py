"""Keeping a camera's name when a new result moves it: "cam2" stays the camera it was.

Why: the optimizer names its cameras cam1..camK in the order it places them, so two results a
second apart can call the same camera by different names, and a view that colours and labels
cameras by name shows them jumping and swapping (issue 14). A new result's free cameras are
therefore matched to the ones shown before by pose, with the assignment that moves them least
in total (the Hungarian method, `scipy.optimize.linear_sum_assignment`), and take their names.
Fixed (locked) cameras keep theirs: they do not move.

The cost of calling new camera i by old camera j's name is the squared distance between them
plus the squared yaw and pitch turns in radians (a metre weighs as much as a radian, 57°): a
camera that stayed put and only turned keeps its name before one that moved across the floor.
"""

from __future__ import annotations

import math
from collections.abc import Collection, Sequence
from dataclasses import replace

import numpy as np

from vantage.core.model.placements import Placements
from vantage.core.model.scene import CameraPose

__all__ = ["keep_camera_ids", "pose_distance"]


def pose_distance(a: CameraPose, b: CameraPose) -> float:
    """The matching cost of two poses: squared metres plus squared radians of yaw and pitch."""
    d2 = sum((p - q) ** 2 for p, q in zip(a.position, b.position, strict=True))
    yaw = math.radians(a.yaw_deg - b.yaw_deg)
    turn = math.atan2(math.sin(yaw), math.cos(yaw))  # the short way round
    tilt = math.radians(a.pitch_deg - b.pitch_deg)
    return d2 + turn * turn + tilt * tilt


def keep_camera_ids(
    previous: Sequence[CameraPose], placements: Placements, *, fixed_ids: Collection[str] = ()
) -> Placements:
    """`placements` with its free cameras renamed after the nearest of `previous`.

    Args:
        previous: the cameras shown before (their names are the ones to keep).
        placements: the new result.
        fixed_ids: cameras that are fixed in the design; they keep their names as they are.

    Returns:
        The same result with cameras renamed (walk reports follow) and ordered as before: fixed
        cameras first in the result's order, then the matched cameras in the order `previous`
        listed them, then new ones (more cameras than before) under names not taken.
    """
    fixed = set(fixed_ids)
    new_free = [i for i, c in enumerate(placements.cameras) if c.pose.id not in fixed]
    old_free = [p for p in previous if p.id not in fixed]
    if not new_free or not old_free:
        return placements
    cost = np.array(
        [[pose_distance(placements.cameras[i].pose, old) for old in old_free] for i in new_free]
    )
    from scipy.optimize import linear_sum_assignment

    rows, cols = linear_sum_assignment(cost)
    names: dict[int, str] = {new_free[r]: old_free[c].id for r, c in zip(rows, cols, strict=True)}
    taken = fixed | {p.id for p in previous} | set(names.values())
    for i in new_free:
        if i in names:
            continue
        own = placements.cameras[i].pose.id
        if own not in taken:
            names[i] = own
        else:
            k = 1
            while f"cam{k}" in taken:
                k += 1
            names[i] = f"cam{k}"
        taken.add(names[i])
    if all(placements.cameras[i].pose.id == name for i, name in names.items()):
        return placements  # nothing renamed (and the order is the optimizer's own)
    rank = {p.id: k for k, p in enumerate(old_free)}
    renamed = {placements.cameras[i].pose.id: name for i, name in names.items()}
    cameras = [
        replace(c, pose=replace(c.pose, id=names[i])) if i in names else c
        for i, c in enumerate(placements.cameras)
    ]
    order = sorted(
        range(len(cameras)),
        key=lambda i: (
            0 if i not in names else 1,
            rank.get(cameras[i].pose.id, len(rank)),
            i,
        ),
    )
    walks = tuple(
        replace(w, camera_id=renamed.get(w.camera_id, w.camera_id))
        if w.camera_id is not None
        else w
        for w in placements.walks
    )
    return replace(placements, cameras=tuple(cameras[i] for i in order), walks=walks)
