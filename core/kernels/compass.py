"""The optimizer's compass search over camera positions, compiled: one call per refinement.

`vantage.core.optimize.placement.refine` describes the search (eight probe directions, each probe
also pushed out of the d0 circles of the walks the camera sees, the orientation solved at every
probe, a step that doubles on success and halves otherwise). Run from Python it made five compiled
calls and a dozen small numpy operations per iteration, ~50 us of overhead each: on the demo
scene's 36 walks that was more than the probes themselves. Here the loop runs in machine code,
each iteration's probes spread over both cores (that pays from a handful of walks on: demo scene,
36 walks, 0.34 s serial against 0.25 s for its whole optimisation).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from vantage.core.floorplan.mounting import BOUNDARY_TOLERANCE_M, allowed_one, project_to_lines
from vantage.core.kernels.best_yaw import make_work, pose_scores, push_out_of_circles
from vantage.core.kernels.orientation import best_orientation
from vantage.core.kernels.pair_factor import pair_factor, pair_work
from vantage.core.kernels.planar import level_best_yaw, level_lens, make_level_work

_R = 1.0 / math.sqrt(2.0)
DIRECTIONS = np.array(
    [[1, 0], [-1, 0], [0, 1], [0, -1], [_R, _R], [_R, -_R], [-_R, _R], [-_R, -_R]],
    dtype=np.float64,
)
PARALLEL_WALKS = 4  # from this many walks an iteration's probes use both cores
ON_LINE_M = 1e-6  # wall mounting: a probe this close to a mount line is on it


@nb.njit(cache=True)
def _probe_one(walks, base, sight, px, py, starts, cm, plan, level, lens, work, level_work,
               factor):  # fmt: skip
    """(value, yaw, pitch) of the best orientation at one probe: the exact yaw for the level
    camera, else one short ascent from `starts` (the current pitch)."""
    wv = pair_factor(base, sight, work[2], px, py, cm, factor)
    if level:
        v, a = level_best_yaw(work[2], wv, px, py, cm.aim_h - cm.h, lens, 0.0, level_work)
        return v, a, 0.0
    return best_orientation(walks, wv, px, py, starts, cm, plan, work)


@nb.njit(cache=True)
def _probe_range(lo, hi, walks, base, sight, probes, ok, starts, cm, plan, level, lens, work,
                 level_work, out):  # fmt: skip
    """Probes lo .. hi-1 into `out` rows (value, yaw, pitch); -inf where not `ok`."""
    factor = pair_work(sight, walks.shape[0])
    for i in range(lo, hi):
        if ok[i]:
            out[i, 0], out[i, 1], out[i, 2] = _probe_one(
                walks, base, sight, probes[i, 0], probes[i, 1], starts, cm, plan, level, lens,
                work, level_work, factor,
            )  # fmt: skip
        else:
            out[i, 0] = -np.inf


@nb.njit(cache=True, parallel=True)
def _probes_parallel(walks, base, sight, probes, ok, starts, cm, plan, level, lens, out):
    m = probes.shape[0]
    n = walks.shape[0]
    for c in nb.prange(2):
        _probe_range(c * m // 2, (c + 1) * m // 2, walks, base, sight, probes, ok, starts, cm,
                     plan, level, lens, make_work(walks), make_level_work(n), out)  # fmt: skip


@nb.njit(cache=True)
def _seen(walks, base, sight, x, y, yaw, pitch, cm, factor):
    """The walks the pose (x, y, yaw, pitch) scores: the d0 circles probes are pushed out of."""
    q = pose_scores(walks, x, y, yaw, pitch, cm)
    wv = pair_factor(base, sight, np.ascontiguousarray(walks.T), x, y, cm, factor)
    return (q > 0.0) & (wv > 0.0)


@nb.njit(cache=True)
def compass_search(walks, base, sight, start, step, tolerance, max_iterations, circles, mount,
                   pitch_starts, cm, plan, level, parallel):  # fmt: skip
    """From the pose `start` = (x, y, value, yaw, pitch), the compass search of
    `vantage.core.optimize.placement.refine`; returns the final (x, y, value, yaw, pitch).

    `circles` = (centres, radii): the walks' d0 circles at mount height. `mount`: the legal
    region (`vantage.core.floorplan.MountArrays`; its `lines` M > 0: mount on walls). With
    `plan.fit_pitch` each probe starts its ascent from the current pitch, else from
    `pitch_starts`. `parallel`: an iteration's probes on both cores.
    """
    x, y, value, yaw, pitch = start
    centres, radii = circles
    n = walks.shape[0]
    lens = level_lens(cm.tan_h)
    work = make_work(walks)
    level_work = make_level_work(n)
    factor = pair_work(sight, n)
    starts = np.empty(1) if plan.fit_pitch else pitch_starts
    lines = mount.lines
    on_lines = lines.shape[0] > 0
    raw = np.empty((8, 2))
    out = np.empty((16, 3))
    ok = np.zeros(16, dtype=np.bool_)
    max_step = step
    iterations = 0
    seen = _seen(walks, base, sight, x, y, yaw, pitch, cm, factor)
    while step >= tolerance and iterations < max_iterations:
        iterations += 1
        for k in range(8):
            raw[k, 0] = x + step * DIRECTIONS[k, 0]
            raw[k, 1] = y + step * DIRECTIONS[k, 1]
        if seen.any():
            probes = np.empty((16, 2))
            probes[:8] = raw
            probes[8:] = push_out_of_circles(raw, centres[seen], radii[seen])
        else:
            probes = raw.copy()
        m = probes.shape[0]
        off_line = np.zeros(m)
        if on_lines:
            probes = project_to_lines(probes, lines)[0]
            off_line = project_to_lines(probes, lines)[1]  # ~0: rounding of the projection
        any_ok = False
        for i in range(m):
            ok[i] = off_line[i] <= ON_LINE_M and allowed_one(
                probes[i, 0], probes[i, 1], mount, BOUNDARY_TOLERANCE_M
            )
            any_ok = any_ok or ok[i]
        if not any_ok:
            step *= 0.5
            continue
        if plan.fit_pitch:
            starts[0] = pitch
        if parallel:
            _probes_parallel(walks, base, sight, probes, ok[:m], starts, cm, plan, level, lens,
                             out)  # fmt: skip
        else:
            _probe_range(0, m, walks, base, sight, probes, ok[:m], starts, cm, plan, level, lens,
                         work, level_work, out)  # fmt: skip
        best = 0
        for i in range(1, m):
            if out[i, 0] > out[best, 0]:
                best = i
        if out[best, 0] > value * (1.0 + 1e-12) + 1e-15:
            x = probes[best, 0]
            y = probes[best, 1]
            value = out[best, 0]
            yaw = out[best, 1]
            pitch = out[best, 2]
            step = min(step * 2.0, max_step)  # a successful move: stride out again
            seen = _seen(walks, base, sight, x, y, yaw, pitch, cm, factor)
        else:
            step *= 0.5
    return x, y, value, yaw, pitch
