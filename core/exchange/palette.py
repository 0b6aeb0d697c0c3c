"""The cameras' colours, one palette for the app, the printed plan and the DXF.

Okabe and Ito's eight colours, then eight of Paul Tol's: told apart by colour-blind readers too.
A camera's colour is its index in the design's camera list, so "cam2" is the same orange in the
browser, on paper and in CAD (a review found cam1 blue in the app and red on the plan).
"""

from __future__ import annotations

__all__ = ["CAMERA_COLORS", "camera_color", "camera_hex"]

CAMERA_COLORS: tuple[tuple[int, int, int], ...] = (
    (0, 114, 178),
    (213, 94, 0),
    (0, 158, 115),
    (204, 121, 167),
    (230, 159, 0),
    (86, 180, 233),
    (120, 94, 240),
    (90, 90, 90),
    (51, 34, 136),
    (68, 170, 153),
    (136, 34, 85),
    (17, 119, 51),
    (153, 153, 51),
    (102, 51, 0),
    (221, 204, 119),
    (170, 68, 153),
)


def camera_color(index: int) -> tuple[int, int, int]:
    """The colour (0-255 RGB) of the design's `index`-th camera."""
    return CAMERA_COLORS[index % len(CAMERA_COLORS)]


def camera_hex(index: int) -> str:
    """The same colour as "#rrggbb" (matplotlib)."""
    r, g, b = camera_color(index)
    return f"#{r:02x}{g:02x}{b:02x}"
