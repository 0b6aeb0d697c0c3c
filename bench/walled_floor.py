"""The occlusion benchmark's floor (issue 16): a 40 x 30 m floor of rooms along corridors.

Two 2 m corridors run along the floor; rooms 4 m wide line both sides of each (a row of rooms
between the corridors, back to back), each with a 1 m door onto its corridor. Walls are split
into pieces of at most `piece_m` (as a CAD import delivers them), so that the floor holds about
500 wall segments; corridor-side walls of every third room are glazing, columns stand in the
corridors. Walks: along the corridors, inside rooms, and through doors. Deterministic in `seed`.
"""

from __future__ import annotations

import math

import numpy as np

from vantage.core.model.scene import (
    CameraRules,
    Floor,
    Obstacle,
    Scene,
    Sensor,
    Walk,
    Wall,
)

WIDTH, DEPTH = 40.0, 30.0
ROOM_W = 4.0
DOOR_W = 1.0
CORRIDORS = ((8.0, 10.0), (20.0, 22.0))  # y-ranges of the two corridors


def _pieces(a, b, piece_m: float):
    a, b = np.asarray(a, float), np.asarray(b, float)
    n = max(1, math.ceil(float(np.linalg.norm(b - a)) / piece_m))
    return [(tuple(a + (b - a) * i / n), tuple(a + (b - a) * (i + 1) / n)) for i in range(n)]


def walled_floor(*, walks: int = 200, piece_m: float = 0.87, seed: int = 0, planar: bool = False,
                 sensor: Sensor | None = None) -> Scene:  # fmt: skip
    rng = np.random.default_rng(seed)
    walls: list[Wall] = []

    def wall(a, b, *, glass: bool = False, height: float | None = None) -> None:
        for p, q in _pieces(a, b, piece_m):
            walls.append(Wall(p, q, height_m=height, transparent=glass))

    # Corridor walls with a door per room; the rooms' side walls between corridors and edges.
    bands = [(0.0, CORRIDORS[0][0]), (CORRIDORS[0][1], 15.0), (15.0, CORRIDORS[1][0]),
             (CORRIDORS[1][1], DEPTH)]  # fmt: skip
    doors: list[tuple[float, float]] = []
    for lo, hi in CORRIDORS:
        for y in (lo, hi):
            for k in range(int(WIDTH / ROOM_W)):
                x0 = k * ROOM_W
                door = x0 + 1.5
                glass = k % 3 == 1
                wall((x0, y), (door, y), glass=glass)
                wall((door + DOOR_W, y), (x0 + ROOM_W, y), glass=glass)
                doors.append((door + DOOR_W / 2.0, y))
    wall((0.0, 15.0), (WIDTH, 15.0))  # the rooms back to back between the corridors
    for lo, hi in bands:
        for k in range(1, int(WIDTH / ROOM_W)):
            wall((k * ROOM_W, lo), (k * ROOM_W, hi))
    # Low partitions in a few rooms, and columns in the corridors.
    for k in range(2, 10, 3):
        wall((k * ROOM_W + 0.5, 3.0), (k * ROOM_W + 3.0, 3.0), height=1.2)
    obstacles = []
    for lo, hi in CORRIDORS:
        for x in np.arange(6.0, WIDTH, 8.0):
            y = (lo + hi) / 2.0
            obstacles.append(Obstacle(((x - 0.2, y - 0.2), (x + 0.2, y - 0.2), (x + 0.2, y + 0.2),
                                       (x - 0.2, y + 0.2))))  # fmt: skip
    walk_list: list[Walk] = []
    for i in range(walks):
        kind = i % 3
        if kind == 0:  # along a corridor
            lo, hi = CORRIDORS[int(rng.integers(2))]
            y = float(rng.uniform(lo + 0.4, hi - 0.4))
            x = float(rng.uniform(1.0, WIDTH - 7.0))
            a, b = (x, y), (x + float(rng.uniform(2.0, 6.0)), y + float(rng.uniform(-0.3, 0.3)))
        elif kind == 1:  # inside a room
            k = int(rng.integers(int(WIDTH / ROOM_W)))
            lo, hi = bands[int(rng.integers(4))]
            a = (k * ROOM_W + float(rng.uniform(0.5, 3.5)), float(rng.uniform(lo + 0.5, hi - 0.5)))
            ang = float(rng.uniform(0, math.pi))
            length = float(rng.uniform(1.0, 3.0))
            b = (a[0] + length * math.cos(ang), a[1] + length * math.sin(ang))
            b = (min(max(b[0], k * ROOM_W + 0.3), k * ROOM_W + ROOM_W - 0.3),
                 min(max(b[1], lo + 0.3), hi - 0.3))  # fmt: skip
        else:  # through a door
            dx, dy = doors[int(rng.integers(len(doors)))]
            side = 1.0 if rng.random() < 0.5 else -1.0
            a = (dx + float(rng.uniform(-0.3, 0.3)), dy - side * float(rng.uniform(1.0, 2.5)))
            b = (dx + float(rng.uniform(-0.3, 0.3)), dy + side * 0.8)
        if math.dist(a, b) < 0.8:
            b = (a[0] + 1.0, a[1])
        walk_list.append(Walk(f"w{i}", a, b, float(rng.uniform(0.5, 2.0))))
    return Scene(
        sensor=sensor or Sensor(2.8, 6.0, 16 / 9, (1920, 1080)),
        walks=tuple(walk_list),
        name=f"walled-{len(walls)}-walls-{walks}-walks",
        floor=Floor(
            outline=((0.0, 0.0), (WIDTH, 0.0), (WIDTH, DEPTH), (0.0, DEPTH)),
            walls=tuple(walls),
            obstacles=tuple(obstacles),
        ),  # fmt: skip
        cameras=CameraRules(count=1, mount_height_m=1.0 if planar else 2.7),
        view_check="path" if planar else "body",
    )


if __name__ == "__main__":
    sc = walled_floor()
    print(sc.name, len(sc.floor.walls), "walls,", len(sc.floor.obstacles), "obstacles")
