"""The lens choices the Design panel offers, and which of them a design's own lens matches.

A scene file may hold any sensor; the dropdowns show the nearest preset (or "Custom" for a
diagonal that is no standard format), while the design keeps its exact values.
"""

from __future__ import annotations

# Sensor formats and their diagonals in mm (DESIGN.md section 3).
SENSOR_FORMATS: dict[str, float] = {
    '1/4" (4.5 mm)': 4.5,
    '1/3" (6.0 mm)': 6.0,
    '1/2.9" (6.2 mm)': 6.2,
    '1/2.8" (6.46 mm)': 6.46,
    '1/2.7" (6.59 mm)': 6.59,
    '1/2.5" (7.18 mm)': 7.18,
    '1/2" (8.0 mm)': 8.0,
    '1/1.8" (8.93 mm)': 8.93,
    '2/3" (11.0 mm)': 11.0,
}
CUSTOM_SENSOR = "Custom"
ASPECT_RATIOS: dict[str, float] = {"4:3": 4 / 3, "16:9": 16 / 9}
# Resolution presets: image height in lines per aspect ratio; width = height x aspect.
RESOLUTIONS: dict[str, dict[str, tuple[int, int]]] = {
    "720p": {"4:3": (960, 720), "16:9": (1280, 720)},
    "1080p": {"4:3": (1440, 1080), "16:9": (1920, 1080)},
    "4 MP": {"4:3": (2304, 1728), "16:9": (2560, 1440)},
    "4K": {"4:3": (3840, 2880), "16:9": (3840, 2160)},
}


def aspect_label(aspect_ratio: float) -> str:
    """The preset aspect ratio nearest to `aspect_ratio` (width / height)."""
    return min(ASPECT_RATIOS, key=lambda k: abs(ASPECT_RATIOS[k] - aspect_ratio))


def sensor_label(diagonal_mm: float) -> str:
    """The sensor format with this diagonal, or `CUSTOM_SENSOR`."""
    for label, d in SENSOR_FORMATS.items():
        if abs(d - diagonal_mm) < 1e-6:
            return label
    return CUSTOM_SENSOR


def resolution_label(resolution_px: tuple[int, int]) -> str:
    """The resolution preset with the nearest number of lines (image height)."""
    height = resolution_px[1]
    return min(RESOLUTIONS, key=lambda k: abs(RESOLUTIONS[k]["16:9"][1] - height))


__all__ = [
    "ASPECT_RATIOS",
    "CUSTOM_SENSOR",
    "RESOLUTIONS",
    "SENSOR_FORMATS",
    "aspect_label",
    "resolution_label",
    "sensor_label",
]
