"""Raster plans (image_import) and building meshes (mesh_import) in: plans drawn here with OpenCV,
buildings made here of trimesh boxes and written as STL, OBJ, PLY and a Y-up GLB."""

from __future__ import annotations

import base64
import math

import cv2
import numpy as np
import pytest
import trimesh

from vantage.core.exchange.image_import import (
    EMBED_LIMIT_BYTES,
    read_image,
    underlay_corners,
)
from vantage.core.exchange.mesh_import import read_mesh, up_rotation
from vantage.core.io import VantageInputError, scene_from_dict, scene_to_dict
from vantage.core.model.scene import Scene, Sensor

# --- images -------------------------------------------------------------------------------------


def _plan_png(path, *, noise: bool = False) -> None:
    """An 800 x 500 px plan: outer walls 8 px thick (a door gap at the bottom), an interior
    wall 4 px thick, a room name and a thin door swing. At 25 mm per pixel: 18 x 10.5 m."""
    img = np.full((500, 800, 3), 255, np.uint8)
    walls = [((40, 40), (760, 48)), ((40, 452), (300, 460)), ((340, 452), (760, 460)),
             ((40, 40), (48, 460)), ((752, 40), (760, 460)), ((400, 48), (404, 452))]  # fmt: skip
    for p, q in walls:
        cv2.rectangle(img, p, q, (0, 0, 0), -1)
    cv2.putText(img, "OFFICE", (100, 200), cv2.FONT_HERSHEY_SIMPLEX, 1.0, (0, 0, 0), 2)
    cv2.ellipse(img, (300, 452), (40, 40), 0, 180, 270, (0, 0, 0), 1)
    if noise:
        rng = np.random.default_rng(0)
        img = np.clip(img.astype(int) + rng.integers(-30, 30, img.shape), 0, 255).astype(np.uint8)
    cv2.imwrite(str(path), img)


SCALE = {"scale_points": (40, 460, 760, 460), "distance_m": 18.0}


def test_image_is_a_scaled_underlay_linked_relative_to_the_scene(tmp_path):
    (tmp_path / "plans").mkdir()
    _plan_png(tmp_path / "plans" / "plan.png")
    floor, report = read_image(tmp_path / "plans" / "plan.png", **SCALE, scene_dir=tmp_path)
    underlay = floor.extra["underlay"]
    assert underlay["image"] == "plans/plan.png"
    assert underlay["m_per_px"] == pytest.approx(0.025)
    assert underlay["size_px"] == [800, 500]
    # The first scale point is the origin; image down is floor -y.
    corners = underlay_corners(underlay)
    np.testing.assert_allclose(corners[0], (-1.0, 11.5))  # the top-left pixel corner
    np.testing.assert_allclose(corners[2], (19.0, -1.0))
    assert floor.walls == () and report.outline == "the image's extent"
    assert sorted(floor.outline) == sorted(map(tuple, corners.tolist()))
    # The underlay survives a scene's round trip as an extra key of the floor.
    scene = Scene(sensor=Sensor(), walks=(), floor=floor)
    again = scene_from_dict(scene_to_dict(scene))
    assert again.floor.extra["underlay"] == underlay


def test_rotation_and_origin_place_the_image(tmp_path):
    _plan_png(tmp_path / "plan.png")
    floor, _ = read_image(tmp_path / "plan.png", **SCALE, origin_m=(5.0, 2.0), rotation_deg=90.0)
    corners = underlay_corners(floor.extra["underlay"])
    # Scale point 1 (40, 460) lands on (5, 2); image x now runs along floor +y.
    m = np.array([[40, 460, 1.0]])
    from vantage.core.exchange.image_import import image_to_floor

    np.testing.assert_allclose(m @ image_to_floor(floor.extra["underlay"]).T, [[5.0, 2.0]])
    np.testing.assert_allclose(corners[1] - corners[0], (0.0, 20.0), atol=1e-9)


def test_traced_walls_follow_the_dark_lines(tmp_path):
    _plan_png(tmp_path / "plan.png", noise=True)
    floor, report = read_image(tmp_path / "plan.png", **SCALE, extract_walls=True)
    walls = [(np.asarray(w.a), np.asarray(w.b)) for w in floor.walls]

    def covered(p, tol=0.1):
        p = np.asarray(p, dtype=float)
        for a, b in walls:
            d = b - a
            t = np.clip((p - a) @ d / (d @ d), 0, 1)
            if np.linalg.norm(a + t * d - p) <= tol:
                return True
        return False

    # Centre lines: left wall at x = 0.1 m, bottom wall at y = 0.1 m, interior wall at x = 9.05.
    assert covered((0.1, 5.0)) and covered((3.0, 0.1)) and covered((12.0, 0.1))
    assert covered((9.05, 5.0)) and covered((17.9, 5.0)) and covered((9.0, 10.4))
    assert not covered((7.0, 0.1), tol=0.3)  # the door stays open
    assert not covered((3.0, 6.5), tol=0.5)  # the room name is no wall
    assert report.layer("dark lines").skipped
    assert report.outline.endswith("(traced)")


def test_uploaded_images_are_embedded_and_big_ones_shrunk(tmp_path):
    _plan_png(tmp_path / "plan.png")
    data = (tmp_path / "plan.png").read_bytes()
    floor, _ = read_image(data, name="upload.png", **SCALE)
    assert base64.b64decode(floor.extra["underlay"]["data"]) == data
    rng = np.random.default_rng(1)
    big = rng.integers(0, 255, (1500, 1500, 3), dtype=np.uint8)  # noise: PNG cannot shrink it
    ok, encoded = cv2.imencode(".png", big)
    assert ok and len(encoded) > EMBED_LIMIT_BYTES
    floor, report = read_image(encoded.tobytes(), scale_points=(0, 0, 1000, 0), distance_m=10.0)
    underlay = floor.extra["underlay"]
    assert len(base64.b64decode(underlay["data"])) <= EMBED_LIMIT_BYTES
    w, _ = underlay["size_px"]
    assert underlay["m_per_px"] * w == pytest.approx(0.01 * 1500)  # same extent on the floor
    assert any("downscaled" in n for n in report.notes)


def test_bad_images_are_one_line_errors(tmp_path):
    _plan_png(tmp_path / "plan.png")
    with pytest.raises(VantageInputError, match="needs a scale"):
        read_image(tmp_path / "plan.png", scale_points=None, distance_m=None)
    with pytest.raises(VantageInputError, match="0 pixels apart"):
        read_image(tmp_path / "plan.png", scale_points=(5, 5, 5, 5), distance_m=1.0)
    # A point off the image cannot have been picked on it (a review: a 3.6 m floor, no word).
    with pytest.raises(VantageInputError, match=r"\(5000, 50\) lies outside the \d+ x \d+ px"):
        read_image(tmp_path / "plan.png", scale_points=(50, 50, 5000, 50), distance_m=10.0)
    dxf = tmp_path / "plan2.png"
    dxf.write_text("  0\nSECTION\n  2\nHEADER\n  0\nENDSEC\n  0\nEOF\n")
    with pytest.raises(VantageInputError, match="is a DXF drawing, not a PNG or JPG image"):
        read_image(dxf, **SCALE)
    cut = tmp_path / "cut.png"
    cut.write_bytes((tmp_path / "plan.png").read_bytes()[:60])
    with pytest.raises(VantageInputError) as err:
        read_image(cut, **SCALE, extract_walls=True)
    assert "\n" not in str(err.value)


def test_image_pixel_cap(tmp_path, monkeypatch):
    import vantage.core.exchange.image_import as image_import

    _plan_png(tmp_path / "plan.png")
    monkeypatch.setattr(image_import, "MAX_PIXELS", 1000)
    with pytest.raises(VantageInputError, match="megapixel limit"):
        read_image(tmp_path / "plan.png", **SCALE)


# --- meshes -------------------------------------------------------------------------------------


def _box(x0, y0, x1, y1, z0, z1):
    m = trimesh.creation.box(extents=(x1 - x0, y1 - y0, z1 - z0))
    m.apply_translation(((x0 + x1) / 2, (y0 + y1) / 2, (z0 + z1) / 2))
    return m


def _building() -> trimesh.Trimesh:
    """A 10 x 8 m room on a 20 cm slab: 20 cm walls 3 m tall (a door with a lintel in the south
    wall), an interior wall with a window (sill 1.0 m, head 2.0 m) from x 6 to 7.5, a column
    and a 1.1 m counter. One box per part, overlapping at the corners, as modellers export."""
    t, h = 0.2, 3.0
    parts = [
        _box(-0.5, -0.5, 10.5, 8.5, -0.2, 0.0),
        _box(0, 0, 4, t, 0, h), _box(5, 0, 10, t, 0, h), _box(4, 0, 5, t, 2.1, h),
        _box(0, 8 - t, 10, 8, 0, h), _box(0, 0, t, 8, 0, h), _box(10 - t, 0, 10, 8, 0, h),
        _box(t, 4.0, 6.0, 4.1, 0, h), _box(6.0, 4.0, 7.5, 4.1, 0, 1.0),
        _box(6.0, 4.0, 7.5, 4.1, 2.0, h), _box(7.5, 4.0, 10 - t, 4.1, 0, h),
        _box(2.0, 6.0, 2.4, 6.4, 0, h),
        _box(6.5, 1.5, 8.5, 2.1, 0, 1.1),
    ]  # fmt: skip
    return trimesh.util.concatenate(parts)


def _height_at(floor, point, tol=0.08):
    p = np.asarray(point)
    for w in floor.walls:
        a, b = np.asarray(w.a), np.asarray(w.b)
        d = b - a
        t = np.clip((p - a) @ d / (d @ d), 0, 1)
        if np.linalg.norm(a + t * d - p) <= tol:
            return ("wall", w.height_m)
    for o in floor.obstacles:
        poly = np.asarray(o.polygon)
        if poly[:, 0].min() - tol <= p[0] <= poly[:, 0].max() + tol and (
            poly[:, 1].min() - tol <= p[1] <= poly[:, 1].max() + tol
        ):
            return ("obstacle", o.height_m)
    return None


@pytest.mark.parametrize("suffix", ["stl", "obj", "ply", "glb"])
def test_mesh_sections_give_walls_heights_and_obstacles(tmp_path, suffix):
    mesh = _building()
    if suffix == "glb":  # glTF is Y-up: write it so, the import turns it back (--up-axis auto)
        mesh.apply_transform(trimesh.transformations.rotation_matrix(-math.pi / 2, [1, 0, 0]))
    path = tmp_path / f"building.{suffix}"
    mesh.export(path)
    floor, report = read_mesh(path)
    assert report.notes[0] == f"up axis {'y' if suffix == 'glb' else 'z'}"
    assert _height_at(floor, (0.1, 4.0)) == ("wall", None)  # full height
    assert _height_at(floor, (5.0, 7.9)) == ("wall", None)
    assert _height_at(floor, (3.0, 4.05)) == ("wall", None)
    kind, sill = _height_at(floor, (6.75, 4.05))
    assert kind == "wall" and sill == pytest.approx(1.0, abs=0.01)  # below the window
    assert _height_at(floor, (4.5, 0.1)) is None  # the door is an opening
    assert _height_at(floor, (2.2, 6.2)) == ("obstacle", None)  # the column
    kind, counter = _height_at(floor, (7.5, 1.8), tol=0.35)
    assert counter == pytest.approx(1.1, abs=0.01)
    assert report.outline.startswith("outer boundary of the walls")
    xs = [p[0] for p in floor.outline]
    assert min(xs) == pytest.approx(0.1, abs=0.02) and max(xs) == pytest.approx(9.9, abs=0.02)


def test_mesh_units_and_up_axis(tmp_path):
    mesh = _building()
    mesh.apply_scale(1000.0)  # millimetres
    mesh.apply_transform(trimesh.transformations.rotation_matrix(math.pi / 2, [0, 1, 0]))
    mesh.export(tmp_path / "mm.stl")  # up (+z) is now +x
    floor, report = read_mesh(tmp_path / "mm.stl", units="mm", up_axis="x")
    assert report.metres_per_unit == 0.001
    assert _height_at(floor, (2.2, 6.2), tol=0.1) is not None
    _, report = read_mesh(tmp_path / "mm.stl", up_axis="x")
    assert any("--units" in w for w in report.warnings)  # a 10 000 m floor
    for axis in ("x", "y", "z", "-x", "-y", "-z"):
        r = up_rotation(axis)
        assert np.allclose(r @ r.T, np.eye(3)) and np.linalg.det(r) == pytest.approx(1.0)
        v = {"x": [1, 0, 0], "y": [0, 1, 0], "z": [0, 0, 1]}[axis.lstrip("-")]
        v = np.array(v) * (-1 if axis.startswith("-") else 1)
        assert np.allclose(r @ v, [0, 0, 1])


def test_bad_meshes_are_one_line_errors(tmp_path):
    cloud = trimesh.PointCloud(np.random.default_rng(0).random((20, 3)))
    cloud.export(tmp_path / "cloud.ply")
    with pytest.raises(VantageInputError, match="no faces"):
        read_mesh(tmp_path / "cloud.ply")
    png = tmp_path / "b.obj"
    png.write_bytes(b"\x89PNG\r\n\x1a\n" + b"\0" * 64)
    with pytest.raises(VantageInputError, match="is a PNG image, not a mesh"):
        read_mesh(png)
    flat = trimesh.creation.box(extents=(10, 10, 0.05))
    flat.export(tmp_path / "flat.stl")
    with pytest.raises(VantageInputError, match="nothing to slice"):
        read_mesh(tmp_path / "flat.stl")
    broken = tmp_path / "broken.glb"
    broken.write_bytes(b"glTF" + b"\x02\0\0\0" + b"\xff" * 40)
    with pytest.raises(VantageInputError) as err:
        read_mesh(broken)
    assert "\n" not in str(err.value)


def test_a_mesh_read_along_the_wrong_up_axis_is_warned(tmp_path):
    """A review: a room read with --up-axis y gave a 10 m "storey" on a 3 m floor, no word."""
    _building().export(tmp_path / "room.stl")  # z up
    _, right = read_mesh(tmp_path / "room.stl", up_axis="z")
    assert not any("up axis" in w for w in right.warnings)
    _, wrong = read_mesh(tmp_path / "room.stl", up_axis="y")  # the 8 m deep room stands up
    assert any("is the up axis right? Try --up-axis z, x" in w for w in wrong.warnings), (
        wrong.warnings
    )
