"""Regenerate assets/demo_scene.json: a 36 x 22 m station concourse with its main flows.

Routes run between the doors (south entrance, east and west side doors, two platform stairs in
the north) and bend around the central kiosk, so each route becomes two or three straight walks.
Lanes are offset a little per direction, the way people keep right. Deterministic.
"""

from __future__ import annotations

import json
from pathlib import Path

DOORS = {
    "south": (18.0, 0.5),
    "east": (35.5, 11.0),
    "west": (0.5, 11.0),
    "stair_nw": (8.0, 21.5),
    "stair_ne": (28.0, 21.5),
    "tickets": (33.0, 3.0),
}
# (from, to, via points, weight: walks per minute at peak)
ROUTES = [
    ("south", "stair_nw", [(13.0, 8.0)], 6.0),
    ("south", "stair_ne", [(23.0, 8.0)], 6.0),
    ("west", "east", [(13.0, 15.5), (23.0, 15.5)], 3.0),
    ("west", "stair_ne", [(14.0, 17.0)], 2.0),
    ("east", "stair_nw", [(22.0, 17.0)], 2.0),
    ("south", "tickets", [], 2.5),
    ("tickets", "stair_ne", [(30.0, 12.0)], 2.5),
    ("west", "south", [(9.0, 4.0)], 1.5),
    ("east", "south", [(27.0, 4.0)], 1.5),
]


def _lane(points, offset):
    """Shift a polyline sideways by `offset` metres (right of the direction of travel)."""
    out = []
    for k, (x, y) in enumerate(points):
        a = points[max(0, k - 1)]
        b = points[min(len(points) - 1, k + 1)]
        dx, dy = b[0] - a[0], b[1] - a[1]
        n = (dx * dx + dy * dy) ** 0.5 or 1.0
        out.append((round(x + offset * dy / n, 3), round(y - offset * dx / n, 3)))
    return out


def build() -> dict:
    paths = []
    for src, dst, via, weight in ROUTES:
        for direction, (a, b) in enumerate(((src, dst), (dst, src))):
            pts = [DOORS[a], *(via if direction == 0 else via[::-1]), DOORS[b]]
            pts = _lane(pts, 0.6)
            for k in range(len(pts) - 1):
                paths.append(
                    {
                        "id": f"{a}-{b}-{k + 1}",
                        "start": list(pts[k]),
                        "end": list(pts[k + 1]),
                        "weight": weight / 2.0,
                    }
                )
    pillars = [(9.0, 7.0), (27.0, 7.0), (9.0, 15.0), (27.0, 15.0)]
    obstacles = [
        {"polygon": [[16.0, 9.0], [20.0, 9.0], [20.0, 13.0], [16.0, 13.0]], "height_m": 2.4},
    ] + [
        {
            "polygon": [
                [x - 0.4, y - 0.4],
                [x + 0.4, y - 0.4],
                [x + 0.4, y + 0.4],
                [x - 0.4, y + 0.4],
            ],
            "height_m": 4.5,
        }
        for x, y in pillars
    ]
    return {
        "format": "vantage-scene",
        "version": 1,
        "name": "Station concourse (demo)",
        "floor": {
            "outline": [[0, 0], [36, 0], [36, 22], [0, 22]],
            "walls": [
                {"a": [30.0, 0.0], "b": [30.0, 1.5], "height_m": 3.0},
                {"a": [30.0, 5.0], "b": [36.0, 5.0], "height_m": 3.0},
            ],
            "obstacles": obstacles,
        },
        "sensor": {
            "focal_length_mm": 4.0,
            "sensor_diagonal_mm": 6.0,
            "aspect_ratio": 1.7778,
            "resolution_px": [1920, 1080],
        },
        "cameras": {
            "count": 3,
            "mount_height_m": 3.0,
            "mount": "anywhere",
            "zones": [],
            "fixed": [],
        },
        "subject": {"height_m": 1.8, "aim_height_m": 1.0},
        "view_check": "body",
        "objective": "best",
        "paths": paths,
    }


if __name__ == "__main__":
    out = Path(__file__).resolve().parents[1] / "assets" / "demo_scene.json"
    out.write_text(json.dumps(build(), indent=1) + "\n")
    print(f"wrote {out} ({len(build()['paths'])} walks)")
