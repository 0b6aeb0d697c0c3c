"""Floor tracks (one person's positions over time) and trajectory-file readers.

A `Track` is what both video analysis and trajectory import produce, and what `walks` turns into
straight walks. Readers take the usual research formats:

- ETH (EWAP) `obsmat.txt`: frame, id, x, z, y, vx, vz, vy; metres; x and y span the ground plane.
- UCY / TrajNet: frame, id, x, y (whitespace separated, metres).
- MOT-style `gt.txt` with world columns: frame, id, left, top, width, height, conf, x_m, y_m, z.

Frame numbers become seconds with `fps` (annotation rate) after dividing by the file's frame step
(ETH annotates every 6th video frame at 2.5 Hz: a step of 6 frames is 1/2.5 s).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np

from .errors import TrackFileError, unreadable

__all__ = [
    "TRACK_FORMATS",
    "Track",
    "TrackFormat",
    "load_tracks",
    "tracks_from_rows",
    "tracks_to_dicts",
]

TrackFormat = Literal["eth", "ucy", "mot"]
TRACK_FORMATS: tuple[str, ...] = ("eth", "ucy", "mot")
# Annotation rates when the caller gives none: ETH and UCY/TrajNet are 2.5 Hz; MOT files follow the
# video (PETS 2009 S2L1 is 7 fps).
DEFAULT_FPS: dict[str, float] = {"eth": 2.5, "ucy": 2.5, "mot": 7.0}


@dataclass(frozen=True)
class Track:
    """One person on the floor over time.

    Attributes:
        id: track id (string, as in the source file or assigned by the tracker).
        points: (N, 3) rows of (t seconds, x metres, y metres), t increasing.
        frames: (N,) source frame numbers (video frame index or file frame number).
        measured: (M, 3) rows (t, x, y) of the foot points actually measured (video: the
            detections the tracker assigned, before any filtering), or None (trajectory files,
            whose points are the measurements). Walks are cut and fitted on these: a smoother
            rounds corners, and a corner rounded before the cut moves the walk's ends.
    """

    id: str
    points: np.ndarray
    frames: np.ndarray | None = None
    measured: np.ndarray | None = None

    @property
    def raw_points(self) -> np.ndarray:
        """The measurements where there are any, else `points` (see `measured`)."""
        if self.measured is not None and len(self.measured) >= 2:
            return self.measured
        return self.points

    @property
    def xy(self) -> np.ndarray:
        return self.points[:, 1:3]

    @property
    def duration_s(self) -> float:
        return float(self.points[-1, 0] - self.points[0, 0]) if len(self.points) else 0.0

    @property
    def path_length_m(self) -> float:
        return float(np.linalg.norm(np.diff(self.xy, axis=0), axis=1).sum())


def tracks_to_dicts(tracks: Iterable[Track], *, decimals: int = 3) -> list[dict]:
    """Tracks as the `vantage-paths` file keeps them: {"id", "points": [[t, x, y], ...]}."""
    return [{"id": t.id, "points": np.round(t.points, decimals).tolist()} for t in tracks]


def tracks_from_rows(
    frame: np.ndarray, ids: np.ndarray, xy: np.ndarray, *, fps: float, min_points: int = 2
) -> list[Track]:
    """Group rows (frame, id, x, y) into tracks; time = (frame - first) / step / fps.

    The step is the most common positive frame difference within tracks, so files that number
    video frames (ETH: every 6th) and files that number samples give the same seconds.
    """
    frame = np.asarray(frame, dtype=float)
    ids = np.asarray(ids)
    xy = np.asarray(xy, dtype=float)
    order = np.lexsort((frame, ids))
    frame, ids, xy = frame[order], ids[order], xy[order]
    same = ids[1:] == ids[:-1]
    diffs = np.diff(frame)[same]
    diffs = diffs[diffs > 0]
    if len(diffs):
        vals, counts = np.unique(np.round(diffs, 6), return_counts=True)
        step = float(vals[np.argmax(counts)])
    else:
        step = 1.0
    f0 = float(frame.min()) if len(frame) else 0.0
    t = (frame - f0) / step / fps
    tracks: list[Track] = []
    cuts = np.flatnonzero(~same) + 1
    for seg in np.split(np.arange(len(ids)), cuts):
        if len(seg) < min_points:
            continue
        # Duplicate frames (double annotation) would make a zero time step: keep the first.
        keep = np.concatenate([[True], np.diff(frame[seg]) > 0])
        seg = seg[keep]
        if len(seg) < min_points:
            continue
        raw = ids[seg[0]]
        tid = str(int(raw)) if float(raw).is_integer() else str(raw)
        tracks.append(
            Track(
                id=tid,
                points=np.column_stack([t[seg], xy[seg]]),
                frames=frame[seg].astype(int),
            )
        )
    return tracks


MAX_TRACK_FILE_BYTES = 50 * 1024 * 1024  # as for scene files: far above a real annotation file
MAX_TRACK_VALUE = 1e9  # frames, ids and metres: anything larger is not a trajectory


def _read_table(path: Path, name: str, min_cols: int) -> np.ndarray:
    try:
        with open(path, "rb") as handle:
            raw = handle.read(MAX_TRACK_FILE_BYTES + 1)  # /dev/zero or a pipe: never unbounded
    except OSError as e:
        raise TrackFileError(unreadable(e), file=name, field="(file)") from None
    if len(raw) > MAX_TRACK_FILE_BYTES:
        raise TrackFileError(
            f"is larger than {MAX_TRACK_FILE_BYTES // (1024 * 1024)} MB", file=name, field="(file)"
        )
    text = raw.decode("utf-8", errors="replace")
    a = _fast_table(text, min_cols)
    if a is None:
        a = _checked_table(text, name, min_cols)  # slow, but says which line is wrong
    if not np.all(np.isfinite(a)):
        bad = int(np.flatnonzero(~np.all(np.isfinite(a), axis=1))[0])
        raise TrackFileError("has a non-finite value", file=name, field=f"data row {bad + 1}")
    if np.any(np.abs(a) > MAX_TRACK_VALUE):
        bad = int(np.flatnonzero(np.any(np.abs(a) > MAX_TRACK_VALUE, axis=1))[0])
        raise TrackFileError(
            f"has a value beyond {MAX_TRACK_VALUE:g} (metres, frames or ids)",
            file=name,
            field=f"data row {bad + 1}",
        )
    return a


def _check_not_another_format(path: Path, name: str, format: str) -> None:
    """A MOT gt.txt read as eth/ucy would give pixels as metres: its rows have 10 columns with
    a constant 1 in the 7th (frame, id, box left/top/width/height, 1, x_m, y_m, 0)."""
    if format == "mot":
        return
    try:
        with open(path, "rb") as handle:
            head = handle.read(65536).decode("utf-8", errors="replace").splitlines()
    except OSError:
        return  # the reader says why
    rows = [line.replace(",", " ").split() for line in head[:-1] if line.strip()]
    rows = [r for r in rows if not r[0].startswith("#")][:50]
    if rows and all(len(r) == 10 and r[6] in ("1", "1.0") for r in rows):
        raise TrackFileError(
            "rows have 10 columns with a 1 in the 7th: this looks like a MOT gt.txt "
            "(box in pixels, then x_m, y_m); use --format mot",
            file=name,
            field="format",
        )


TRACK_LAYOUTS = {
    "mot": "a MOT gt.txt (10 columns, a 1 in the 7th)",
    "eth": "an ETH obsmat.txt (8 columns: frame id x z y vx vz vy)",
    "ucy": "a UCY trajectory file (4 columns: frame id x y)",
}


def guess_track_format(text: str) -> str | None:
    """The trajectory format the first rows of `text` look like ("mot", "eth", "ucy"; see
    `TRACK_LAYOUTS`), or None: all numeric rows with one column count, at least 3 of them."""
    rows = []
    for line in text.splitlines()[:60]:
        s = line.strip()
        if not s or s.startswith("#"):
            continue
        parts = s.replace(",", " ").split()
        try:
            [float(p) for p in parts]
        except ValueError:
            return None
        rows.append(parts)
    if len(rows) < 3 or len({len(r) for r in rows}) != 1:
        return None
    columns = len(rows[0])
    if columns == 10 and all(r[6] in ("1", "1.0") for r in rows):
        return "mot"
    return {8: "eth", 4: "ucy"}.get(columns)


def _fast_table(text: str, min_cols: int) -> np.ndarray | None:
    """The first `min_cols` columns by numpy's C parser (a 13 MB file: seconds, not a minute),
    or None when any line needs the checked reader's message (too few columns, not numbers)."""
    import io
    import warnings

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # "empty input" and friends: let the checker say it
            a = np.loadtxt(
                io.StringIO(text.replace(",", " ")),
                comments="#",
                usecols=range(min_cols),
                ndmin=2,
                dtype=float,
            )
    except (ValueError, UserWarning):
        return None
    return a if a.shape[0] > 0 and a.shape[1] == min_cols else None


def _checked_table(text: str, name: str, min_cols: int) -> np.ndarray:
    rows = []
    for lineno, line in enumerate(text.splitlines(), start=1):
        s = line.strip()
        if not s or s.startswith("#"):
            continue
        parts = s.replace(",", " ").split()
        if len(parts) < min_cols:
            guess = guess_track_format(text)
            hint = ""
            if guess is not None:
                hint = f"; this looks like {TRACK_LAYOUTS[guess]}: use --format {guess}"
            raise TrackFileError(
                f"has {len(parts)} columns, need >= {min_cols}{hint}",
                file=name,
                field=f"line {lineno}",
            )
        try:
            rows.append([float(p) for p in parts[: max(min_cols, 10)]][:min_cols])
        except ValueError:
            raise TrackFileError("is not all numbers", file=name, field=f"line {lineno}") from None
    if not rows:
        raise TrackFileError("has no data rows", file=name, field="(file)")
    return np.array(rows, dtype=float)


def load_tracks(
    path: str | Path, format: TrackFormat, *, fps: float | None = None, min_points: int = 2
) -> list[Track]:
    """Read a trajectory file into floor tracks.

    Args:
        path: the file.
        format: "eth" (obsmat.txt), "ucy" (frame id x y) or "mot" (gt.txt with world columns).
        fps: annotation rate in Hz (default: 2.5 for eth/ucy, 7 for mot).
        min_points: tracks with fewer points are dropped.

    Raises:
        TrackFileError: unreadable file, too few columns, non-numeric values, unknown format.
    """
    name = str(path)
    if format not in TRACK_FORMATS:
        raise TrackFileError(
            f"unknown format {format!r} (use {', '.join(TRACK_FORMATS)})", file=name, field="format"
        )
    rate = DEFAULT_FPS[format] if fps is None else float(fps)
    if not rate > 0:
        raise TrackFileError("must be > 0", file=name, field="fps")
    p = Path(path)
    _check_not_another_format(p, name, format)
    if format == "eth":
        a = _read_table(p, name, 8)
        frame, ids, xy = a[:, 0], a[:, 1], a[:, [2, 4]]
    elif format == "ucy":
        a = _read_table(p, name, 4)
        frame, ids, xy = a[:, 0], a[:, 1], a[:, 2:4]
        if len(a) > 1 and np.all(xy[:, 1] == 0.0):
            # An ETH obsmat row is frame, id, x, z, y, ...: read as UCY its "y" is z, always 0.
            raise TrackFileError(
                "column 4 (y) is 0 on every row: this looks like an ETH obsmat.txt "
                "(frame id x z y ...); use --format eth",
                file=name,
                field="format",
            )
    else:
        a = _read_table(p, name, 9)
        frame, ids, xy = a[:, 0], a[:, 1], a[:, 7:9]
        if np.all(xy == -1) or np.all(xy == 0):
            raise TrackFileError(
                "world columns 8-9 (x_m, y_m) are empty: not a world-coordinate MOT file",
                file=name,
                field="x_m",
            )
    return tracks_from_rows(frame, ids, xy, fps=rate, min_points=min_points)
