"""Property tests of `pair_terms` (DESIGN.md section 3): bounds, symmetries, and an independent
plain-Python transcription of the model (3D, and the paper's 2D formula in its planar case)."""

from __future__ import annotations

import math

import numpy as np
import scenes
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from vantage.core.model.observability import pair_terms, walk_arrays
from vantage.core.model.scene import Scene, Walk

SETTINGS = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
MARGIN = 1e-7  # keep random draws off the model's discontinuities when comparing two computations

coord = st.floats(-12.0, 12.0, allow_nan=False)
angle = st.floats(-math.pi, math.pi, allow_nan=False)
pitch_st = st.floats(-1.3, 0.6, allow_nan=False)
height_st = st.floats(0.2, 4.5, allow_nan=False)
lens = st.builds(
    scenes.sensor,
    f=st.floats(2.0, 12.0),
    w=st.sampled_from([4.5, 6.0, 6.46, 8.0, 11.0]),
    ra=st.sampled_from([4 / 3, 16 / 9, 5 / 4, 3 / 2]),
)


@st.composite
def walks_st(draw, max_walks=4):
    n = draw(st.integers(1, max_walks))
    out = []
    for i in range(n):
        sx, sy = draw(coord), draw(coord)
        length = draw(st.floats(0.3, 8.0))
        a = draw(angle)
        out.append(
            Walk(
                f"p{i}",
                (sx, sy),
                (sx + length * math.cos(a), sy + length * math.sin(a)),
                draw(st.floats(0.1, 3.0)),
            )
        )
    return out


@st.composite
def cameras_st(draw, max_cams=3, planar=False):
    k = draw(st.integers(1, max_cams))
    pos = [(draw(coord), draw(coord), scenes.AIM if planar else draw(height_st)) for _ in range(k)]
    yaw = [draw(angle) for _ in range(k)]
    pitch = [0.0 if planar else draw(pitch_st) for _ in range(k)]
    return np.array(pos), np.array(yaw), np.array(pitch)


def terms_for(walks, s, cams, view_check, aim=scenes.AIM, subject=scenes.SUBJECT):
    scene = Scene(sensor=s, walks=tuple(walks), view_check=view_check)
    pos, yaw, pitch = cams
    return pair_terms(
        pos,
        yaw,
        pitch,
        walk_arrays(scene),
        s,
        subject_height=subject,
        aim_height=aim,
        view_check=view_check,
    )


# --- an independent transcription of DESIGN.md section 3 ---------------------------------------


def reference_pair(walk, s, cam, yaw, pitch, view_check, aim=scenes.AIM, subject=scenes.SUBJECT):
    """(q, in_view margin, d - d0) for one camera and one walk, straight from the text.

    The margin is the smallest of (tan(fov/2) z - |x|) / (1 + z) over the corners (and of z):
    negative means out of view. Written with plain floats, no numpy.
    """
    ax = (math.cos(pitch) * math.cos(yaw), math.cos(pitch) * math.sin(yaw), math.sin(pitch))
    rt = (math.sin(yaw), -math.cos(yaw), 0.0)
    up = (  # r x a
        rt[1] * ax[2] - rt[2] * ax[1],
        rt[2] * ax[0] - rt[0] * ax[2],
        rt[0] * ax[1] - rt[1] * ax[0],
    )

    def dot(a, b):
        return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]

    (sx, sy), (ex, ey) = walk.start, walk.end
    length = math.hypot(ex - sx, ey - sy)
    nx, ny = -(ey - sy) / length, (ex - sx) / length
    c = ((sx + ex) / 2, (sy + ey) / 2, aim)
    v = (c[0] - cam[0], c[1] - cam[1], c[2] - cam[2])
    d = math.sqrt(dot(v, v))
    if d < 1e-9:
        return 0.0, 0.0, 0.0  # camera at the aim point: undefined, skipped by callers
    cos_theta = abs(nx * v[0] + ny * v[1]) / d
    cos_phi = dot(ax, v) / d
    d0 = s.aspect_ratio * length * s.focal_length_mm / s.sensor_diagonal_mm
    tan_h = math.tan(s.hfov_rad / 2)
    tan_v = math.tan(s.vfov_rad / 2)
    heights = (aim,) if view_check == "path" else (0.0, subject)
    margin = math.inf
    for px, py in (walk.start, walk.end):
        for pz in heights:
            u = (px - cam[0], py - cam[1], pz - cam[2])
            z, x, y = dot(ax, u), dot(rt, u), dot(up, u)
            margin = min(margin, z / (1 + abs(z)), (tan_h * z - abs(x)) / (1 + abs(z)))
            if view_check == "body":
                margin = min(margin, (tan_v * z - abs(y)) / (1 + abs(z)))
    q = (d0 / d) ** 2 * cos_theta * cos_phi if (margin >= 0 and d >= d0) else 0.0
    return q, margin, d - d0


def reference_2d(walk, s, cam_xy, yaw):
    """The paper's planar formula: (d0/d)^2 cos(theta) cos(phi), endpoints within +-hfov/2."""
    (sx, sy), (ex, ey) = walk.start, walk.end
    length = math.hypot(ex - sx, ey - sy)
    d0 = s.aspect_ratio * length * s.focal_length_mm / s.sensor_diagonal_mm
    cx, cy = (sx + ex) / 2, (sy + ey) / 2
    vx, vy = cx - cam_xy[0], cy - cam_xy[1]
    d = math.hypot(vx, vy)
    if d < 1e-9:
        return 0.0, 0.0
    # theta: angle between the line of sight and the walk's normal, i.e. 90 deg minus the angle
    # between the line of sight and the walk's direction.
    sin_to_dir = abs((ex - sx) * vy - (ey - sy) * vx) / (length * d)
    cos_theta = sin_to_dir
    phi = math.atan2(vy, vx) - yaw
    phi = math.atan2(math.sin(phi), math.cos(phi))

    def off_axis(px, py):
        b = math.atan2(py - cam_xy[1], px - cam_xy[0]) - yaw
        return abs(math.atan2(math.sin(b), math.cos(b)))

    worst = max(off_axis(sx, sy), off_axis(ex, ey))
    in_view = worst <= s.hfov_rad / 2
    q = (d0 / d) ** 2 * cos_theta * math.cos(phi) if (in_view and d >= d0) else 0.0
    margin = min(s.hfov_rad / 2 - worst, (d - d0) / d0)
    return q, margin


# --- properties ----------------------------------------------------------------------------------


@SETTINGS
@given(walks_st(), lens, cameras_st(), st.sampled_from(["body", "path"]))
def test_q_bounded_and_matches_independent_transcription(walks, s, cams, view_check):
    t = terms_for(walks, s, cams, view_check)
    assert np.all(t.q >= 0.0) and np.all(t.q <= 1.0 + 1e-12)
    assert np.all(np.isfinite(t.q))
    pos, yaw, pitch = cams
    for i in range(len(pos)):
        for j, w in enumerate(walks):
            q, margin, gap = reference_pair(w, s, pos[i], yaw[i], pitch[i], view_check)
            if abs(margin) < MARGIN or abs(gap) < MARGIN:
                continue  # on a discontinuity: either answer is right to rounding
            assert bool(t.in_view[i, j]) is bool(margin > 0)
            assert bool(t.beyond_d0[i, j]) is bool(gap > 0)
            assert math.isclose(t.q[i, j], q, rel_tol=1e-9, abs_tol=1e-12), (i, j, t.q[i, j], q)


@SETTINGS
@given(walks_st(), lens, cameras_st(planar=True))
def test_planar_case_equals_the_papers_2d_formula(walks, s, cams):
    """h = aim height, pitch 0, view_check "path": the 3D code is the paper's planar model."""
    t = terms_for(walks, s, cams, "path")
    pos, yaw, _ = cams
    for i in range(len(pos)):
        for j, w in enumerate(walks):
            q, margin = reference_2d(w, s, pos[i][:2], yaw[i])
            if abs(margin) < MARGIN:
                continue
            assert math.isclose(t.q[i, j], q, rel_tol=1e-9, abs_tol=1e-12), (i, j, t.q[i, j], q)


def _margins_ok(walks, s, cams, view_check):
    pos, yaw, pitch = cams
    for i in range(len(pos)):
        for w in walks:
            _, margin, gap = reference_pair(w, s, pos[i], yaw[i], pitch[i], view_check)
            if abs(margin) < MARGIN or abs(gap) < MARGIN:
                return False
    return True


@SETTINGS
@given(
    walks_st(),
    lens,
    cameras_st(),
    st.sampled_from(["body", "path"]),
    angle,
    st.floats(-50.0, 50.0),
    st.floats(-50.0, 50.0),
)
def test_invariant_under_horizontal_rotation_and_translation(
    walks, s, cams, view_check, alpha, tx, ty
):
    assume(_margins_ok(walks, s, cams, view_check))
    ca, sa = math.cos(alpha), math.sin(alpha)

    def move(p):
        return (ca * p[0] - sa * p[1] + tx, sa * p[0] + ca * p[1] + ty)

    moved_walks = [Walk(w.id, move(w.start), move(w.end), w.weight) for w in walks]
    pos, yaw, pitch = cams
    moved_pos = np.array([(*move(p[:2]), p[2]) for p in pos])
    base = terms_for(walks, s, cams, view_check)
    moved = terms_for(moved_walks, s, (moved_pos, yaw + alpha, pitch), view_check)
    np.testing.assert_array_equal(base.in_view, moved.in_view)
    np.testing.assert_array_equal(base.beyond_d0, moved.beyond_d0)
    np.testing.assert_allclose(moved.q, base.q, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(moved.distance, base.distance, rtol=1e-9)


@SETTINGS
@given(walks_st(), lens, cameras_st(), st.sampled_from(["body", "path"]))
def test_reversing_a_walk_changes_nothing(walks, s, cams, view_check):
    reversed_walks = [Walk(w.id, w.end, w.start, w.weight) for w in walks]
    base = terms_for(walks, s, cams, view_check)
    rev = terms_for(reversed_walks, s, cams, view_check)
    np.testing.assert_allclose(rev.q, base.q, rtol=1e-12, atol=1e-15)
    np.testing.assert_array_equal(rev.in_view, base.in_view)
    np.testing.assert_allclose(rev.cos_theta, base.cos_theta, rtol=1e-12, atol=1e-15)


@SETTINGS
@given(
    walks_st(max_walks=1),
    lens,
    angle,
    st.floats(0.0, 0.999),
    height_st,
    angle,
    pitch_st,
    st.sampled_from(["body", "path"]),
)
def test_q_is_zero_closer_than_d0(walks, s, bearing, frac, h, yaw, pitch, view_check):
    w = walks[0]
    d0 = scenes.d0_of(s, w.length)
    vz = scenes.AIM - h
    assume(abs(vz) < frac * d0)
    rho = math.sqrt((frac * d0) ** 2 - vz**2)  # horizontal offset giving 3D distance frac * d0
    cam = (w.centre[0] + rho * math.cos(bearing), w.centre[1] + rho * math.sin(bearing), h)
    t = terms_for([w], s, (np.array([cam]), np.array([yaw]), np.array([pitch])), view_check)
    assert not t.beyond_d0[0, 0]
    assert t.q[0, 0] == 0.0
    # Aimed straight at the walk's centre it is still 0 (d0 decides, not the view).
    aim_yaw = math.atan2(w.centre[1] - cam[1], w.centre[0] - cam[0])
    aim_pitch = math.atan2(-vz, rho)
    t = terms_for([w], s, (np.array([cam]), np.array([aim_yaw]), np.array([aim_pitch])), "path")
    assert t.q[0, 0] == 0.0


@SETTINGS
@given(walks_st(), lens, cameras_st(), st.sampled_from(["body", "path"]))
def test_q_is_zero_when_looking_away(walks, s, cams, view_check):
    """Facing directly away from a walk's centre puts it behind the camera: never in view."""
    pos, _, pitch = cams
    for j, w in enumerate(walks):
        yaw = np.array(
            [math.atan2(p[1] - w.centre[1], p[0] - w.centre[0]) for p in pos]
        )  # from the walk towards the camera, i.e. pointing away
        t = terms_for(walks, s, (pos, yaw, np.zeros_like(pitch)), view_check)
        farther_than_walk = [
            math.hypot(p[0] - w.centre[0], p[1] - w.centre[1]) > w.length for p in pos
        ]
        for i in range(len(pos)):
            if farther_than_walk[i]:  # the whole walk is then behind the image plane
                assert not t.in_view[i, j]
                assert t.q[i, j] == 0.0
