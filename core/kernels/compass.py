"""The optimizer's compass search over camera positions, compiled: one call per refinement.

`vantage.core.optimize.placement.refine` describes the search (eight probe directions, each probe
also pushed out of the d0 circles of the walks the camera sees, the orientation solved at every
probe, a step that doubles on success and halves otherwise). Run from Python it made five compiled
calls and a dozen small numpy operations per iteration, ~50 us of overhead each: on the demo scene's
36 walks that was more than the probes themselves. Here the loop runs in machine code, each
iteration's probes spread over both cores (that pays from a handful of walks on: demo scene, 36
walks, 0.34 s serial against 0.25 s for its whole optimisation).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from vantage.core.floorplan.mounting import BOUNDARY_TOLERANCE_M, allowed_one, project_to_lines
from vantage.core.kernels.best_yaw import make_work, pose_scores, push_out_of_circles
from vantage.core.kernels.orientation import best_orientation
from vantage.core.kernels.planar import lens_terms, level_best_yaw, make_level_work
from vantage.core.kernels.planar import tight_bounds as level_tight_bounds

__all__ = ["PARALLEL_WALKS", "compass_search"]

# Probe directions: the axes and the diagonals (the same order as the Python search had).
_R = 1.0 / math.sqrt(2.0)
DIRECTIONS = np.array(
    [[1, 0], [-1, 0], [0, 1], [0, -1], [_R, _R], [_R, -_R], [-_R, _R], [-_R, -_R]],
    dtype=np.float64,
)
PARALLEL_WALKS = 4  # from this many walks an iteration's probes use both cores
ON_LINE_M = 1e-6  # wall mounting: a probe this close to a mount line is on it


@nb.njit(cache=True)
def _probe_one(walks, cols, wv, weight, vis, px, py, h, starts, aim_h, subj_h, tan_h, tan_v,
               body, fit_pitch, level, rounds, pitch_lim, lens, work, level_work):  # fmt: skip
    """(value, yaw, pitch) of the best orientation at one probe: the exact yaw for the level
    camera, else one short ascent from `starts` (the current pitch)."""
    if level:
        ce, se, cos_h, tight = lens
        v, a = level_best_yaw(cols, wv, px, py, aim_h - h, ce, se, cos_h, tight, 0.0, level_work)
        return v, a, 0.0
    return best_orientation(walks, weight, vis, px, py, h, starts, aim_h, subj_h, tan_h, tan_v,
                            body, fit_pitch, rounds, pitch_lim, work, 0)  # fmt: skip


@nb.njit(cache=True)
def _probe_range(lo, hi, walks, cols, wv, weight, vis, probes, ok, h, starts, aim_h, subj_h,
                 tan_h, tan_v, body, fit_pitch, level, rounds, pitch_lim, lens, work, level_work,
                 out):  # fmt: skip
    """Probes lo .. hi-1 into `out` rows (value, yaw, pitch); -inf where not `ok`."""
    for i in range(lo, hi):
        if ok[i]:
            out[i, 0], out[i, 1], out[i, 2] = _probe_one(
                walks, cols, wv, weight, vis, probes[i, 0], probes[i, 1], h, starts, aim_h,
                subj_h, tan_h, tan_v, body, fit_pitch, level, rounds, pitch_lim, lens, work,
                level_work,
            )  # fmt: skip
        else:
            out[i, 0] = -np.inf


@nb.njit(cache=True, parallel=True)
def _probes_parallel(walks, cols, wv, weight, vis, probes, ok, h, starts, aim_h, subj_h, tan_h,
                     tan_v, body, fit_pitch, level, rounds, pitch_lim, lens, out):  # fmt: skip
    m = probes.shape[0]
    n = walks.shape[0]
    for c in nb.prange(2):
        _probe_range(c * m // 2, (c + 1) * m // 2, walks, cols, wv, weight, vis, probes, ok, h,
                     starts, aim_h, subj_h, tan_h, tan_v, body, fit_pitch, level, rounds,
                     pitch_lim, lens, make_work(walks), make_level_work(n), out)  # fmt: skip


@nb.njit(cache=True)
def _seen(walks, weight, x, y, h, yaw, pitch, aim_h, subj_h, tan_h, tan_v, body):
    q = pose_scores(walks, x, y, h, yaw, pitch, aim_h, subj_h, tan_h, tan_v, body)
    return (q > 0.0) & (weight > 0.0)


@nb.njit(cache=True)
def compass_search(walks, weight, vis, x, y, value, yaw, pitch, step, tolerance, max_iterations,
                   centres, radii, outline, obstacles, obstacle_starts, zones, zone_starts,
                   lines, h, pitch_starts, aim_h, subj_h, tan_h, tan_v, body, fit_pitch, level,
                   rounds, pitch_lim, parallel):  # fmt: skip
    """From the pose (x, y, yaw, pitch) scoring `value`, the compass search of
    `vantage.core.optimize.placement.refine`; returns the final (x, y, value, yaw, pitch).

    `lines` (M, 4) are the mount segments when mounting on walls (M = 0: anywhere). With
    `fit_pitch` each probe starts its ascent from the current pitch, else from
    `pitch_starts`. `parallel`: an iteration's probes on both cores.
    """
    n = walks.shape[0]
    cols = np.ascontiguousarray(walks.T)
    wv = weight * vis
    ce, se, cos_h = lens_terms(tan_h)
    lens = (ce, se, cos_h, level_tight_bounds(tan_h))
    work = make_work(walks)
    level_work = make_level_work(n)
    starts = np.empty(1) if fit_pitch else pitch_starts
    on_lines = lines.shape[0] > 0
    raw = np.empty((8, 2))
    out = np.empty((16, 3))
    ok = np.zeros(16, dtype=np.bool_)
    max_step = step
    iterations = 0
    seen = _seen(walks, weight, x, y, h, yaw, pitch, aim_h, subj_h, tan_h, tan_v, body)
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
                probes[i, 0], probes[i, 1], outline, obstacles, obstacle_starts, zones,
                zone_starts, BOUNDARY_TOLERANCE_M,
            )  # fmt: skip
            any_ok = any_ok or ok[i]
        if not any_ok:
            step *= 0.5
            continue
        if fit_pitch:
            starts[0] = pitch
        if parallel:
            _probes_parallel(walks, cols, wv, weight, vis, probes, ok[:m], h, starts, aim_h,
                             subj_h, tan_h, tan_v, body, fit_pitch, level, rounds, pitch_lim,
                             lens, out)  # fmt: skip
        else:
            _probe_range(0, m, walks, cols, wv, weight, vis, probes, ok[:m], h, starts, aim_h,
                         subj_h, tan_h, tan_v, body, fit_pitch, level, rounds, pitch_lim, lens,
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
            seen = _seen(walks, weight, x, y, h, yaw, pitch, aim_h, subj_h, tan_h, tan_v, body)
        else:
            step *= 0.5
    return x, y, value, yaw, pitch
