"""The ranges a design's numbers may take: one set, read by the file reader, the CLI and the app.

Why one place: the app once let a camera count of 12 produce a result and then clamped it to
8, took a mount height of 15 m past its slider's 10, and accepted a focal length of 0 that the
file reader refuses, so that the autosave wrote a project `vantage serve` could not open again
(issue 14). Every bound below is enforced by `vantage.core.io`'s scene reader; the CLI's options
and the app's controls take their ranges from here, and the app checks an edited design by
running the reader's checks on it (`vantage.core.io.check_scene`), so a value one of them takes
the others take too.

The ranges are physical, not the optimizer's comfort: 1-50 mm covers CCTV lenses from fisheye
to telephoto, 0.1-20 m a camera from a desk to a pole, 16 cameras the largest team the search
places in seconds on a big floor.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = [
    "ASPECT_RATIO",
    "CAMERA_COUNT",
    "FOCAL_LENGTH_MM",
    "MOUNT_HEIGHT_M",
    "PITCH_DEG",
    "RESOLUTION_PX",
    "SENSOR_DIAGONAL_MM",
    "TOLERANCE_ANGLE_DEG",
    "TOLERANCE_POSITION_M",
    "WALK_WEIGHT",
    "Range",
]


@dataclass(frozen=True)
class Range:
    """A closed interval of allowed values, with the unit its messages name.

    Attributes:
        low, high: the smallest and largest allowed value (both allowed).
        unit: the unit as users read it ("mm", "m", "°"; "" for counts and ratios).
        whole: only whole numbers (a count).
    """

    low: float
    high: float
    unit: str = ""
    whole: bool = False

    def __contains__(self, value: object) -> bool:
        if isinstance(value, bool) or not isinstance(value, int | float):
            return False
        if self.whole and value != int(value):
            return False
        return self.low <= value <= self.high  # NaN is in no range

    def problem(self, value: float) -> str | None:
        """Why `value` is out of range, in one phrase fit for a message; None when it is in."""
        if value in self:
            return None
        unit = f" {self.unit}" if self.unit and self.unit != "°" else self.unit
        kind = "a whole number" if self.whole else "a number"
        return f"must be {kind} from {self.low:g} to {self.high:g}{unit}, got {value!r}"

    @property
    def bounds(self) -> tuple[float, float]:
        """(low, high) as a slider's range."""
        return (self.low, self.high)


CAMERA_COUNT = Range(1, 16, whole=True)  # cameras in total, fixed (locked) ones included
FOCAL_LENGTH_MM = Range(1.0, 50.0, "mm")
SENSOR_DIAGONAL_MM = Range(1.0, 50.0, "mm")
ASPECT_RATIO = Range(0.25, 4.0)  # width / height
RESOLUTION_PX = Range(1, 100_000, "px", whole=True)  # each of width and height
MOUNT_HEIGHT_M = Range(0.1, 20.0, "m")
PITCH_DEG = Range(-90.0, 90.0, "°")
WALK_WEIGHT = Range(0.0, 1000.0)  # how often a walk is walked, relative to a unit walk
TOLERANCE_POSITION_M = Range(0.0, 2.0, "m")  # an installation tolerance (margins.py)
TOLERANCE_ANGLE_DEG = Range(0.0, 20.0, "°")
