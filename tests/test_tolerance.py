"""Installation tolerance (`vantage.core.model.margins`,
`vantage.core.objective.simulated_installs`, the CLI flags).

The margins' promise is geometric: a corner the narrowed lens counts, at least `reference_m`
away, stays inside the real image under any installation error within the tolerance. That is
tested directly on random poses, points and errors; the kernels are checked against the
reference model with margins; the simulated installations against a cliff where the nominal
optimum must fail.
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
import scenes
from hypothesis import given, settings
from hypothesis import strategies as st

from vantage.app.cli import main
from vantage.core.io import scene_from_dict, scene_to_dict, validate_against_schema
from vantage.core.kernels.problem import build_problem
from vantage.core.model.margins import (
    ToleranceError,
    narrowed_tangents,
    rotation_error,
    scene_margins,
)
from vantage.core.model.observability import (
    camera_axes,
    scene_objective,
    scene_pair_terms,
    walk_arrays,
)
from vantage.core.model.scene import InstallTolerance
from vantage.core.objective.simulated_installs import installation_check, with_tolerance_report
from vantage.core.optimize.placement import optimize


def _tolerant(scene, position_m: float, angle_deg: float):
    tol = InstallTolerance(position_m, angle_deg)
    return dataclasses.replace(scene, cameras=dataclasses.replace(scene.cameras, tolerance=tol))


def _frame(yaw: float, pitch: float) -> np.ndarray:
    """Rows: the camera's right, up and optical axis in world coordinates."""
    axis, right, up = camera_axes(np.array([yaw]), np.array([pitch]))
    return np.stack([right[0], up[0], axis[0]])


def _in_image(frame, camera, point, tan_h, tan_v) -> bool:
    x, y, z = frame @ (point - camera)
    return z > 0 and abs(x) <= tan_h * z * (1 + 1e-12) and abs(y) <= tan_v * z * (1 + 1e-12)


@settings(max_examples=200, deadline=None)
@given(
    a=st.floats(0.0, 10.0),
    dy=st.floats(-1.0, 1.0),
    dp=st.floats(-1.0, 1.0),
    yaw=st.floats(-math.pi, math.pi),
    pitch=st.floats(-1.3, 1.3),
    d=st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1)),
)
def test_rotation_error_bounds_every_direction_turn(a, dy, dp, yaw, pitch, d):
    v = np.array(d)
    if np.linalg.norm(v) < 1e-3:
        return
    v /= np.linalg.norm(v)
    e = math.radians(a)
    before = _frame(yaw, pitch) @ v
    after = _frame(yaw + dy * e, pitch + dp * e) @ v
    turn = math.atan2(float(np.linalg.norm(np.cross(before, after))), float(before @ after))
    assert turn <= rotation_error(a) + 1e-9


@settings(max_examples=300, deadline=None)
@given(
    focal=st.floats(2.8, 12.0),
    position_m=st.floats(0.0, 0.3),
    angle_deg=st.floats(0.0, 4.0),
    yaw=st.floats(-math.pi, math.pi),
    pitch=st.floats(-1.0, 0.3),
    u=st.floats(-1.0, 1.0),
    v=st.floats(-1.0, 1.0),
    depth=st.floats(1.0, 4.0),
    err=st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1)),
    turn=st.tuples(st.floats(-1, 1), st.floats(-1, 1)),
    body=st.booleans(),
)
def test_a_counted_corner_stays_in_the_image_after_any_installation_error(
    focal, position_m, angle_deg, yaw, pitch, u, v, depth, err, turn, body
):
    base = scenes.mounted_scene([scenes.walk(0, (0, 0), (4, 0))], s=scenes.sensor(f=focal))
    scene = _tolerant(base, position_m, angle_deg)
    scene = dataclasses.replace(scene, view_check="body" if body else "path")
    margins = scene_margins(scene)
    assert margins is not None or (position_m == 0 and angle_deg == 0)
    if margins is None:
        return
    th, tv = narrowed_tangents(scene.sensor, margins, body)
    planned = _frame(yaw, pitch)
    camera = np.zeros(3)
    # A direction inside the narrowed image, at a distance no closer than the margins'
    # reference distance (path check: within the real image's vertical extent, which the
    # narrowed lens keeps; the camera pitched as a mounted path-check camera may be).
    ray = np.array([u * th, v * tv, 1.0])
    point = camera + planned.T @ (ray / np.linalg.norm(ray)) * margins.reference_m * depth
    shift = np.array(err)
    shift *= position_m / max(1.0, float(np.linalg.norm(shift)))  # within the ball
    e = math.radians(angle_deg)
    installed = _frame(yaw + turn[0] * e, pitch + turn[1] * e)
    tan_h = math.tan(scene.sensor.hfov_rad / 2)
    tan_v = math.tan(scene.sensor.vfov_rad / 2) if body else math.inf
    assert _in_image(installed, camera + shift, point, tan_h, tan_v)


@settings(max_examples=200, deadline=None)
@given(
    focal=st.floats(2.8, 12.0),
    position_m=st.floats(0.0, 0.3),
    angle_deg=st.floats(0.01, 4.0),
    u=st.one_of(st.sampled_from([-1.0, 1.0]), st.floats(-1.0, 1.0)),
    v=st.one_of(st.sampled_from([-1.0, 1.0]), st.floats(-1.0, 1.0)),
    body=st.booleans(),
)
def test_every_narrowed_direction_keeps_the_margin_from_the_real_image_sides(
    focal, position_m, angle_deg, u, v, body
):
    """The invariant behind the promise, at the narrowed image's corners and inside it: the
    angle to each real side plane is at least the margin (path check: up to the real image's
    top and bottom, where a pitched camera sees its walks)."""
    base = scenes.mounted_scene([scenes.walk(0, (0, 0), (4, 0))], s=scenes.sensor(f=focal))
    scene = dataclasses.replace(_tolerant(base, position_m, angle_deg),
                                view_check="body" if body else "path")  # fmt: skip
    margins = scene_margins(scene)
    th, tv = narrowed_tangents(scene.sensor, margins, body)
    alpha, beta = scene.sensor.hfov_rad / 2, scene.sensor.vfov_rad / 2
    x, y = u * th, v * tv
    norm = math.sqrt(1 + x * x + y * y)
    sides = [(math.sin(alpha) - abs(x) * math.cos(alpha)) / norm]
    if body:
        sides.append((math.sin(beta) - abs(y) * math.cos(beta)) / norm)
    for side in sides:
        assert math.asin(min(1.0, side)) >= margins.edge_margin * (1 - 1e-9)


def test_too_wide_a_margin_for_the_lens_says_so():
    base = scenes.mounted_scene([scenes.walk(0, (0, 0), (4, 0))], s=scenes.sensor(f=50.0))
    scene = _tolerant(base, 0.0, 5.0)
    with pytest.raises(ToleranceError, match="wider lens"):
        narrowed_tangents(scene.sensor, scene_margins(scene), True)


def test_the_cut_off_moves_out_by_the_position_tolerance_and_scores_keep_d0():
    s = scenes.sensor()
    scene = scenes.planar_scene([scenes.walk(0, (-1, 0), (1, 0))], s=s)
    d0 = scenes.d0_of(s, 2.0)
    tolerant = _tolerant(scene, 0.2, 0.0)
    for d, counted in ((d0 + 0.1, False), (d0 + 0.25, True)):
        pos = np.array([[0.0, -d, scenes.AIM]])
        yaw = np.array([math.pi / 2])
        nominal = scene_pair_terms(scene, pos, yaw, np.zeros(1)).q[0, 0]
        margin = scene_pair_terms(tolerant, pos, yaw, np.zeros(1)).q[0, 0]
        assert nominal == pytest.approx((d0 / d) ** 2)
        assert margin == (pytest.approx(nominal) if counted else 0.0)


@pytest.mark.parametrize("planar", [True, False])
def test_kernels_score_the_margins_as_the_reference_does(planar):
    rng = np.random.default_rng(3)
    walks = []
    for i in range(25):
        c = rng.uniform(2, 18, 2)
        a = rng.uniform(0, math.pi)
        walks.append(scenes.rotated_walk(i, c, rng.uniform(1, 4), a))
    base = scenes.planar_scene(walks) if planar else scenes.mounted_scene(walks)
    scene = _tolerant(base, 0.15, 2.0)
    problem = build_problem(scene)
    xs = rng.uniform(0, 20, 30)
    ys = rng.uniform(0, 20, 30)
    value, yaw, pitch = problem.best_at(xs, ys)
    weight = walk_arrays(scene).weight
    h = scene.cameras.mount_height_m
    for i in range(xs.size):
        pos = np.array([[xs[i], ys[i], h]])
        q = scene_pair_terms(scene, pos, yaw[i : i + 1], pitch[i : i + 1]).q
        ref = scene_objective(q, weight, "best")[0]
        assert ref == pytest.approx(value[i], rel=1e-9, abs=1e-12)
    # The margins only take: no pose scores more with them than without.
    nominal = build_problem(base).best_at(xs, ys)[0]
    assert np.all(value <= nominal * (1 + 1e-9) + 1e-12)


def test_the_optimizer_maximises_the_margin_model():
    scene = scenes.mounted_scene(
        [scenes.walk(0, (2, 3), (7, 3)), scenes.walk(1, (9, 8), (9, 4), 2.0)],
        outline=scenes.box(0, 0, 12, 10),
        count=1,
    )
    tolerant = _tolerant(scene, 0.1, 2.0)
    nominal_plan = optimize(scene, seed=0)
    tolerant_plan = optimize(tolerant, seed=0)
    from vantage.core.objective.evaluate import evaluate

    # Judged by the margins, the tolerant plan is at least as good as the nominal optimum.
    judged = evaluate(tolerant, nominal_plan.poses)
    assert tolerant_plan.objective_value >= judged.objective_value * (1 - 1e-9)
    # And the margin model never credits more than the nominal model of the same poses.
    assert tolerant_plan.objective_value <= evaluate(scene, tolerant_plan.poses).objective_value


def _single_path_cliff():
    """The paper's single path: the optimum sits at d = d0, the walk filling the image."""
    return scenes.planar_scene(
        [scenes.walk(0, (-2, 0), (2, 0))], outline=scenes.box(-12, -12, 12, 12)
    )


def test_installations_of_the_nominal_optimum_fall_off_its_cliffs_and_the_tolerant_do_not():
    scene = _single_path_cliff()
    tol = InstallTolerance(0.05, 1.0)
    nominal_plan = optimize(scene, seed=0)
    assert nominal_plan.normalized == pytest.approx(1.0, rel=1e-6)
    nominal = installation_check(scene, nominal_plan.poses, tol)
    assert nominal.planned == pytest.approx(1.0, rel=1e-6)
    assert nominal.worst == 0.0  # closer than d0, or an end out of the image
    tolerant_plan = optimize(_tolerant(scene, tol.position_m, tol.angle_deg), seed=0)
    tolerant = installation_check(scene, tolerant_plan.poses, tol)
    assert tolerant.planned < 1.0
    assert tolerant.worst >= 0.9 * tolerant.planned  # only the scores' small drift
    assert nominal.mean < 0.7 < 0.9 < tolerant.mean  # about half the installs lose the walk


def test_installation_check_is_exact_without_errors_and_deterministic():
    scene = _single_path_cliff()
    plan = optimize(scene, seed=0)
    still = installation_check(scene, plan.poses, InstallTolerance(0.0, 0.0), trials=20)
    assert still.worst == still.median == still.mean == still.planned
    assert still.planned == pytest.approx(plan.normalized)
    a = installation_check(scene, plan.poses, InstallTolerance(0.1, 2.0), trials=50, seed=7)
    b = installation_check(scene, plan.poses, InstallTolerance(0.1, 2.0), trials=50, seed=7)
    assert a == b


def test_the_report_block_and_the_scene_file_round_trip():
    scene = _tolerant(_single_path_cliff(), 0.1, 2.0)
    doc = scene_to_dict(scene)
    assert doc["cameras"]["tolerance"] == {"position_m": 0.1, "angle_deg": 2.0}
    validate_against_schema(doc, "vantage-scene")
    assert scene_from_dict(doc) == scene
    assert "tolerance" not in scene_to_dict(_single_path_cliff())["cameras"]
    plan = with_tolerance_report(scene, optimize(scene, seed=0))
    block = plan.extra["tolerance"]
    assert block["position_m"] == 0.1 and block["installed"]["trials"] == 200
    assert block["nominal"]["normalized"] >= plan.normalized - 1e-12


# --- the CLI ------------------------------------------------------------------------------------

SCENE = {
    "format": "vantage-scene",
    "version": 1,
    "floor": {"outline": [[0, 0], [12, 0], [12, 10], [0, 10]]},
    "sensor": {"focal_length_mm": 4.0, "sensor_diagonal_mm": 6.0, "aspect_ratio": 1.7778},
    "cameras": {"count": 2, "mount_height_m": 2.7},
    "paths": [
        {"id": "hall", "start": [2, 3], "end": [6, 3], "weight": 2.0},
        {"id": "door", "start": [8, 8], "end": [9.5, 6.5], "weight": 1.0},
    ],
}


def _write(path, doc) -> str:
    path.write_text(json.dumps(doc), encoding="utf-8")
    return str(path)


def test_cli_tolerance_flags_report_and_evaluate_reproduces_them(tmp_path, capsys):
    scene = _write(tmp_path / "scene.json", SCENE)
    out = tmp_path / "out.json"
    argv = ["optimize", scene, "--tolerance-m", "0.1", "--tolerance-deg", "2", "-o", str(out)]
    assert main(argv) == 0
    err = capsys.readouterr().err
    assert "simulated installations" in err
    doc = json.loads(out.read_text(encoding="utf-8"))
    validate_against_schema(doc, "vantage-placements")
    assert doc["tolerance"]["position_m"] == 0.1 and doc["tolerance"]["angle_deg"] == 2.0
    again = tmp_path / "again.json"
    assert main(["evaluate", scene, str(out), "-o", str(again)]) == 0  # reads the block back
    assert json.loads(again.read_text(encoding="utf-8")) == doc
    # Flags override the file's tolerance: zero is the nominal model, with no block.
    nominal = tmp_path / "nominal.json"
    argv = ["evaluate", scene, str(out), "--tolerance-m", "0", "--tolerance-deg", "0"]
    assert main([*argv, "-o", str(nominal)]) == 0
    plain = json.loads(nominal.read_text(encoding="utf-8"))
    assert "tolerance" not in plain
    assert plain["objective"]["value"] == pytest.approx(doc["tolerance"]["nominal"]["value"])


@pytest.mark.parametrize(
    ("flag", "value", "says"),
    [
        ("--tolerance-m", "-0.1", "between 0 and 2"),
        ("--tolerance-m", "nan", "between 0 and 2"),
        ("--tolerance-deg", "45", "between 0 and 20"),
        ("--tolerance-deg", "two", "expected a number"),
    ],
)
def test_cli_bad_tolerance_values_exit_2(tmp_path, capsys, flag, value, says):
    scene = _write(tmp_path / "scene.json", SCENE)
    with pytest.raises(SystemExit) as exc:
        main(["optimize", scene, flag, value])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert says in err and flag in err and "Traceback" not in err


def test_cli_margin_wider_than_the_lens_exits_2_naming_the_flags(tmp_path, capsys):
    doc = json.loads(json.dumps(SCENE))
    doc["sensor"]["focal_length_mm"] = 50.0
    scene = _write(tmp_path / "scene.json", doc)
    assert main(["optimize", scene, "--tolerance-deg", "6"]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and "--tolerance-deg 6" in lines[0] and "wider lens" in lines[0]


@pytest.mark.parametrize(
    ("tolerance", "field"),
    [({"position_m": -1}, "position_m"), ({"angle_deg": 30}, "angle_deg"), ("x", "tolerance")],
)
def test_bad_scene_tolerance_exits_2_naming_the_field(tmp_path, capsys, tolerance, field):
    doc = json.loads(json.dumps(SCENE))
    doc["cameras"]["tolerance"] = tolerance
    scene = _write(tmp_path / "scene.json", doc)
    assert main(["optimize", scene]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and "cameras.tolerance" in lines[0] and field in lines[0]


def test_installations_are_scored_in_chunks_with_the_same_result(monkeypatch):
    import vantage.core.objective.simulated_installs as installation

    scene = scenes.mounted_scene([scenes.walk(i, (i, 0), (i + 2, 1)) for i in range(6)], count=2)
    poses = optimize(scene, seed=0).poses
    tol = InstallTolerance(0.1, 2.0)
    whole = installation_check(scene, poses, tol, trials=30)
    monkeypatch.setattr(installation, "CHUNK_PAIRS", 7)  # a few trials per chunk
    assert installation_check(scene, poses, tol, trials=30) == whole


def test_a_scene_file_whose_tolerance_leaves_its_lens_no_image_exits_2(tmp_path, capsys):
    doc = json.loads(json.dumps(SCENE))
    doc["sensor"]["focal_length_mm"] = 50.0
    doc["cameras"]["tolerance"] = {"angle_deg": 6}
    scene = _write(tmp_path / "scene.json", doc)
    assert main(["optimize", scene]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and "cameras.tolerance" in lines[0] and "wider lens" in lines[0]


def test_evaluate_checks_the_tolerance_against_the_lenses_its_cameras_use(tmp_path, capsys):
    """Placements record each camera's lens: a narrow scene lens none of them uses is no error,
    while a camera that does use it is reported."""
    doc = json.loads(json.dumps(SCENE))
    scene = _write(tmp_path / "scene.json", doc)
    out = tmp_path / "out.json"
    assert main(["optimize", scene, "--tolerance-deg", "6", "-o", str(out)]) == 0
    doc["sensor"]["focal_length_mm"] = 50.0
    narrow = _write(tmp_path / "narrow.json", doc)
    assert main(["evaluate", narrow, str(out)]) == 0  # cameras carry their 4 mm lenses
    bare = json.loads(out.read_text(encoding="utf-8"))
    for cam in bare["cameras"]:
        del cam["focal_length_mm"]  # this camera now uses the scene's 50 mm lens
    placements = _write(tmp_path / "bare.json", bare)
    capsys.readouterr()
    assert main(["evaluate", narrow, placements]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and "bare.json: tolerance" in lines[0] and "wider lens" in lines[0]
