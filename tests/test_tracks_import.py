"""Trajectory files (ETH, UCY, MOT) -> floor tracks."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from vantage.core.video.errors import TrackFileError
from vantage.core.video.tracks import load_tracks, tracks_to_dicts
from vantage.core.video.walks import pieces_from_tracks, walks_from_tracks


def require(rel: str) -> Path:
    """A file of the shared real data (outside the repo), or skip."""
    env = os.environ.get("VANTAGE_SHARED_DATA")
    root = Path(env) if env else Path(__file__).resolve().parents[1].parent / "shared" / "data"
    if not (root / rel).exists():
        pytest.skip(f"shared data {root / rel} not present (set VANTAGE_SHARED_DATA)")
    return root / rel


def test_eth_uses_x_and_y_not_z(tmp_path) -> None:
    p = tmp_path / "obsmat.txt"
    # frame id x z y vx vz vy; z is a decoy: must not be read as y.
    rows = [(780 + 6 * k, 1, 1.0 + 0.5 * k, 99.0, 2.0, 1.25, 0.0, 0.0) for k in range(10)]
    rows += [(800 + 6 * k, 2, 5.0, 0.0, 1.0 - 0.4 * k, 0.0, 0.0, -1.0) for k in range(5)]
    p.write_text("\n".join("  ".join(f"{v:.7e}" for v in r) for r in rows))
    tracks = {t.id: t for t in load_tracks(p, "eth")}
    assert set(tracks) == {"1", "2"}
    t1 = tracks["1"]
    assert np.allclose(t1.xy[:, 1], 2.0)
    # 6 frames per sample at 2.5 Hz: 0.4 s apart, so 0.5 m per step is 1.25 m/s.
    assert np.allclose(np.diff(t1.points[:, 0]), 0.4)
    speed = np.linalg.norm(np.diff(t1.xy, axis=0), axis=1) / np.diff(t1.points[:, 0])
    assert np.allclose(speed, 1.25)


def test_ucy_and_mot_columns(tmp_path) -> None:
    u = tmp_path / "u.txt"
    u.write_text("0\t1\t0.0\t0.0\n10\t1\t1.0\t0.0\n20\t1\t2.0\t0.5\n0\t2\t3\t3\n")
    tr = load_tracks(u, "ucy", min_points=2)
    assert [t.id for t in tr] == ["1"]  # track 2 has one point
    assert np.allclose(tr[0].points[:, 0], [0.0, 0.4, 0.8])
    m = tmp_path / "gt.txt"
    m.write_text("1,9,499,158,31,75,1,-4.5,-7.25,0\n2,9,497,158,31,75,1,-4.0,-7.0,0\n")
    tm = load_tracks(m, "mot", fps=10)
    assert np.allclose(tm[0].xy, [[-4.5, -7.25], [-4.0, -7.0]])
    assert np.allclose(tm[0].points[:, 0], [0.0, 0.1])
    d = tracks_to_dicts(tm)
    assert d[0]["id"] == "9" and d[0]["points"][1] == [0.1, -4.0, -7.0]


@pytest.mark.parametrize(
    ("text", "fmt", "field"),
    [
        ("1 2 3\n", "ucy", "line 1"),
        ("1 2 x 4\n", "ucy", "line 1"),
        ("0 1 2 3\n\n5 1 2 nan\n", "ucy", "data row 2"),
        ("", "eth", "(file)"),
        ("1,1,0,0,1,1,1,-1,-1,0\n2,1,0,0,1,1,1,-1,-1,0\n", "mot", "x_m"),
    ],
)
def test_bad_track_files_name_file_and_field(tmp_path, text: str, fmt: str, field: str) -> None:
    p = tmp_path / "t.txt"
    p.write_text(text)
    with pytest.raises(TrackFileError) as ei:
        load_tracks(p, fmt)
    msg = str(ei.value)
    assert str(p) in msg and field in msg and "\n" not in msg


def test_missing_file_and_unknown_format(tmp_path) -> None:
    with pytest.raises(TrackFileError, match=r"nope\.txt: \(file\): file not found$"):
        load_tracks(tmp_path / "nope.txt", "ucy")  # in the words of the other readers
    with pytest.raises(TrackFileError, match=r"cannot read \("):
        load_tracks(tmp_path, "ucy")  # a folder: read, but not readable
    with pytest.raises(TrackFileError, match="format"):
        load_tracks(tmp_path / "nope.txt", "csv")  # type: ignore[arg-type]


def test_real_eth_walking_speed_and_walks() -> None:
    p = require("trajectories/eth-univ/obsmat.txt")
    tracks = load_tracks(p, "eth")
    assert len(tracks) > 300
    sp = np.concatenate(
        [np.linalg.norm(np.diff(t.xy, axis=0), axis=1) / np.diff(t.points[:, 0]) for t in tracks]
    )
    assert 1.0 < float(np.median(sp)) < 1.8  # people walk ~1.3 m/s: the 2.5 Hz rule holds
    pieces = pieces_from_tracks(tracks)
    walks = walks_from_tracks(tracks)
    assert 20 < len(walks) < len(pieces)
    assert all(w.length >= 2.0 and w.source == "video" for w in walks)
    assert sum(w.weight for w in walks) == len(pieces)  # every piece is in one walk
    assert max(w.extra.get("spread_m", 0.0) for w in walks) <= 0.3  # repeats, not routes
    # A coarser merge (the CLI's --merge-spread-m) gives the crowd's main routes, heavier.
    coarse = walks_from_tracks(tracks, max_spread_m=1.0)
    assert len(coarse) < len(walks) and max(w.weight for w in coarse) >= 5


def test_real_mot_pets_ground_truth() -> None:
    p = require("pets09-s2l1/gt.txt")
    tracks = load_tracks(p, "mot")
    assert len(tracks) == 19
    assert all(np.all(np.diff(t.points[:, 0]) > 0) for t in tracks)


def test_the_fast_table_reader_agrees_with_the_checked_one(tmp_path):
    """Trajectory files are parsed by numpy's C reader, with the line-by-line reader as the
    fallback that names a bad line: both must give the same table."""
    import numpy as np

    from vantage.core.video.tracks import _checked_table, _fast_table

    rng = np.random.default_rng(1)
    rows = rng.uniform(-50, 50, (500, 4))
    text = "# header\n" + "\n".join(
        (", " if i % 3 == 0 else " ").join(f"{v:.6f}" for v in r) + ("  9 9" if i % 5 == 0 else "")
        for i, r in enumerate(rows)
    )
    fast = _fast_table(text, 4)
    assert fast is not None
    np.testing.assert_array_equal(fast, _checked_table(text, "t.txt", 4))
    assert _fast_table(text + "\n1 2 3\n", 4) is None  # a short line: the checked reader says


def test_a_file_of_another_format_is_named_not_misread(tmp_path):
    """Pixels read as metres, or an ETH height column read as y, would make walks silently."""
    mot = tmp_path / "gt.txt"
    mot.write_text(
        "".join(
            f"{f},{i},{100 + f},{50 + i},30,80,1,{0.1 * f},{0.2 * i},0\n"
            for f in range(1, 6)
            for i in (1, 2)
        ),  # fmt: skip
        encoding="utf-8",
    )
    for wrong in ("ucy", "eth"):
        with pytest.raises(TrackFileError, match="use --format mot"):
            load_tracks(mot, wrong)
    assert load_tracks(mot, "mot")  # and read as what it is
    eth = tmp_path / "obsmat.txt"
    eth.write_text(
        "".join(
            f"{f} {i} {0.5 * f} 0 {0.3 * i} 0.1 0 0.1\n" for f in range(0, 60, 6) for i in (1, 2)
        ),  # fmt: skip
        encoding="utf-8",
    )
    with pytest.raises(TrackFileError, match="use --format eth"):
        load_tracks(eth, "ucy")
    assert load_tracks(eth, "eth")
