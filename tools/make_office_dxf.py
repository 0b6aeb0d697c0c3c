"""Regenerate assets/office.dxf and assets/office_scene.json: a 42 x 24 m office floor.

The drawing is made the way an architect's CAD exports look, so that the DXF import is shown
on something that is not of our own making: millimetres ($INSUNITS 4); AIA/NCS layer names
(A-WALL, A-GLAZ, A-DOOR, A-FURN, S-COLS, A-AREA-BNDY, A-ANNO-TEXT, A-ANNO-DIMS); double-line
walls whose faces stop at the faces of the walls they meet (T-junctions) and are closed by jambs
at openings; windows as double glazing lines across the opening; columns and doors as blocks
drawn on layer 0, nested (a column pair of two column inserts, a door of a leaf insert and its
swing), inserted rotated and mirrored; desks, room names and dimensions that the import must
skip.

The scene is the DXF imported by `vantage.core.exchange.read_dxf` plus walks drawn here in
scene coordinates (metres): along the corridor's two lanes, in through the entrance and the
lobby, through each door into its room, and along the open-plan office's aisles.
Deterministic.
"""

from __future__ import annotations

import math
from pathlib import Path

import ezdxf

ASSETS = Path(__file__).resolve().parents[1] / "assets"
MM = 1000.0
W, H = 42.0, 24.0  # outer faces, metres
T_EXT, T_COR, T_PART, T_GLASS = 0.3, 0.15, 0.12, 0.05
COR_S, COR_N = 10.8, 13.2  # corridor walls' centre lines
SOUTH_ROOMS = [0.3, 3.3, 6.3, 9.3, 12.3, 15.1, 17.9, 24.1, 27.2, 30.3, 33.3, 36.3, 39.0, 41.7]
SOUTH_PARTS = SOUTH_ROOMS[1:-1]
OFFICES = [(a, b) for a, b in zip(SOUTH_ROOMS[:-1], SOUTH_ROOMS[1:], strict=True) if a != 17.9]
NORTH_PARTS = [6.3, 12.3, 30.3, 36.3]


class Drawing:
    def __init__(self) -> None:
        self.doc = ezdxf.new("R2010", setup=True)
        self.doc.header["$INSUNITS"] = 4
        self.doc.header["$MEASUREMENT"] = 1
        layers = {
            "A-WALL": 7,
            "A-GLAZ": 4,
            "A-DOOR": 3,
            "A-FURN": 8,
            "S-COLS": 1,
            "A-AREA-BNDY": 6,
            "A-ANNO-TEXT": 2,
            "A-ANNO-DIMS": 2,
        }
        for name, colour in layers.items():
            self.doc.layers.add(name, color=colour)
        self.msp = self.doc.modelspace()
        self._blocks()

    def line(self, p: tuple[float, float], q: tuple[float, float], layer: str) -> None:
        if math.dist(p, q) > 1e-6:
            self.msp.add_line(
                (p[0] * MM, p[1] * MM), (q[0] * MM, q[1] * MM), dxfattribs={"layer": layer}
            )

    def _blocks(self) -> None:
        blocks = self.doc.blocks
        col = blocks.new("COL400")
        col.add_lwpolyline([(-200, -200), (200, -200), (200, 200), (-200, 200)], close=True)
        pair = blocks.new("COLPAIR")  # nested: two column inserts 4 m apart
        pair.add_blockref("COL400", (0, 0))
        pair.add_blockref("COL400", (0, 4000))
        rnd = blocks.new("COL_R250")
        rnd.add_circle((0, 0), 250, dxfattribs={"layer": "S-COLS"})
        leaf = blocks.new("DOOR_LEAF")
        leaf.add_lwpolyline([(0, 0), (40, 0), (40, 900), (0, 900)], close=True)
        door = blocks.new("DOOR900")  # hinge at the origin, opening along +x, swing into +y
        door.add_blockref("DOOR_LEAF", (0, 0))
        door.add_arc((0, 0), 900, 0, 90)
        desk = blocks.new("DESK1600")
        desk.add_lwpolyline([(0, 0), (1600, 0), (1600, 800), (0, 800)], close=True)
        desk.add_circle((800, 1150), 250)

    def door(self, hinge: tuple[float, float], angle: float, mirror: bool = False) -> None:
        self.msp.add_blockref(
            "DOOR900",
            (hinge[0] * MM, hinge[1] * MM),
            dxfattribs={"layer": "A-DOOR", "rotation": angle, "xscale": -1.0 if mirror else 1.0},
        )

    def text(self, label: str, at: tuple[float, float]) -> None:
        self.msp.add_text(label, height=250, dxfattribs={"layer": "A-ANNO-TEXT"}).set_placement(
            (at[0] * MM, at[1] * MM)
        )


def _cut(lo: float, hi: float, gaps: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """[lo, hi] without the gaps."""
    pieces, start = [], lo
    for g0, g1 in sorted(gaps):
        if g1 <= lo or g0 >= hi:
            continue
        if g0 > start:
            pieces.append((start, g0))
        start = max(start, g1)
    if start < hi:
        pieces.append((start, hi))
    return pieces


def wall(
    d: Drawing,
    axis: str,
    at: float,
    lo: float,
    hi: float,
    t: float,
    *,
    doors: list[tuple[float, float]] = (),  # type: ignore[assignment]
    joints: dict[int, list[tuple[float, float]]] | None = None,
    layer: str = "A-WALL",
) -> None:
    """A double-line wall along x ("h", at y = at) or y ("v"), faces from lo to hi, broken at
    openings (closed by jambs) and, per face (-1 / +1), where another wall joins it."""
    joints = joints or {}

    def pt(s: float, off: float) -> tuple[float, float]:
        return (s, at + off) if axis == "h" else (at + off, s)

    for side in (-1, 1):
        off = side * t / 2.0
        for s0, s1 in _cut(lo, hi, list(doors) + joints.get(side, [])):
            d.line(pt(s0, off), pt(s1, off), layer)
    for g0, g1 in doors:
        for s in (g0, g1):
            d.line(pt(s, -t / 2.0), pt(s, t / 2.0), layer)
    for s in (lo, hi):  # closed ends, unless the end runs into another wall's face
        if not any(abs(s - e) < 1e-9 for e in _open_ends):
            d.line(pt(s, -t / 2.0), pt(s, t / 2.0), layer)


_open_ends: list[float] = []


def exterior(d: Drawing) -> None:
    """Outer and inner face rings broken at windows and doors; windows glazed."""
    t = T_EXT
    # side: (openings along it as (from, to, kind)), coordinates along the side's axis
    south = [(a + 0.9, b - 0.9, "w") for a, b in OFFICES]
    south += [(19.0, 20.1, "w"), (20.1, 21.9, "d"), (21.9, 23.0, "w")]
    north = [
        (2.0, 4.4, "w"),
        (8.0, 10.4, "w"),
        (15.5, 17.9, "w"),
        (20.0, 22.4, "w"),
        (25.0, 27.4, "w"),
        (32.0, 34.4, "w"),
        (38.5, 40.0, "w"),
    ]
    west = [
        (2.0, 4.0, "w"),
        (6.0, 8.0, "w"),
        (11.5, 12.5, "d"),
        (15.5, 17.0, "w"),
        (19.5, 21.5, "w"),
    ]
    east = [
        (2.0, 4.0, "w"),
        (6.0, 8.0, "w"),
        (11.5, 12.5, "d"),
        (15.0, 16.5, "w"),
        (20.0, 22.0, "w"),
    ]
    sides = [
        ("h", 0.0, 0.0, W, south, 1),
        ("h", H, 0.0, W, north, -1),
        ("v", 0.0, 0.0, H, west, 1),
        ("v", W, 0.0, H, east, -1),
    ]
    for axis, base, lo, hi, openings, inward in sides:
        inner = base + inward * t

        def pt(s: float, v: float, axis: str = axis) -> tuple[float, float]:
            return (s, v) if axis == "h" else (v, s)

        gaps = [(o0, o1) for o0, o1, _ in openings]
        for s0, s1 in _cut(lo, hi, gaps):
            d.line(pt(s0, base), pt(s1, base), "A-WALL")
        joints = _inner_joints(axis, base)
        for s0, s1 in _cut(lo + t, hi - t, gaps + joints):
            d.line(pt(s0, inner), pt(s1, inner), "A-WALL")
        for o0, o1, kind in openings:
            for s in (o0, o1):
                d.line(pt(s, base), pt(s, inner), "A-WALL")
            if kind == "w":
                mid = base + inward * t / 2.0
                for off in (-T_GLASS / 2.0, T_GLASS / 2.0):
                    d.line(pt(o0, mid + off), pt(o1, mid + off), "A-GLAZ")
            else:
                width = o1 - o0
                hinge = pt(o0, inner)
                angle = {"h": 0.0 if inward > 0 else 180.0, "v": 90.0 if inward < 0 else 270.0}
                if width > 1.2:  # a double door: two leaves, one mirrored
                    d.door(hinge, angle[axis])
                    d.door(pt(o1, inner), angle[axis], mirror=True)
                else:
                    d.door(hinge, angle[axis])


def _inner_joints(axis: str, base: float) -> list[tuple[float, float]]:
    """Where interior walls meet the exterior wall's inner face (its face is broken there)."""
    out = []
    if axis == "h" and base == 0.0:
        out += [(x - T_PART / 2.0, x + T_PART / 2.0) for x in SOUTH_PARTS]
    if axis == "h" and base == H:
        out += [(x - T_PART / 2.0, x + T_PART / 2.0) for x in NORTH_PARTS]
    if axis == "v":
        out += [
            (COR_S - T_COR / 2.0, COR_S + T_COR / 2.0),
            (COR_N - T_COR / 2.0, COR_N + T_COR / 2.0),
        ]
    if axis == "v" and base == W:
        out += [(18.5 - T_PART / 2.0, 18.5 + T_PART / 2.0)]
    return out


def interior(d: Drawing) -> None:
    t_in = T_EXT
    s_face, n_face = COR_S - T_COR / 2.0, COR_N + T_COR / 2.0
    _open_ends.extend([t_in, H - t_in, s_face, n_face, W - t_in, 18.5 + T_PART / 2.0])
    # South rooms: partitions from the exterior's inner face to the corridor's south face.
    for x in SOUTH_PARTS:
        wall(d, "v", x, t_in, s_face, T_PART)
    # Corridor south wall: open to the lobby (17.9 .. 24.1); doors into each office.
    south_doors = [(a + 0.5, a + 1.4) for a, _ in OFFICES]
    joints_s = {-1: [(x - T_PART / 2.0, x + T_PART / 2.0) for x in SOUTH_PARTS]}
    _open_ends.extend([17.9 - T_PART / 2.0, 24.1 + T_PART / 2.0])
    wall(d, "h", COR_S, t_in, 17.9 - T_PART / 2.0, T_COR, doors=south_doors[:6], joints=joints_s)
    wall(
        d, "h", COR_S, 24.1 + T_PART / 2.0, W - t_in, T_COR, doors=south_doors[6:], joints=joints_s
    )
    for x0, _ in south_doors:
        d.door((x0, s_face), 180.0, mirror=True)
    # Corridor north wall: glass to the two meeting rooms, a wide opening into the open plan.
    joints_n = {1: [(x - T_PART / 2.0, x + T_PART / 2.0) for x in NORTH_PARTS]}
    _open_ends.extend([0.3, 12.3 - T_PART / 2.0, 12.3 + T_PART / 2.0])
    wall(
        d,
        "h",
        COR_N,
        t_in,
        12.3 - T_PART / 2.0,
        T_GLASS,
        layer="A-GLAZ",
        doors=[(1.0, 1.9), (7.0, 7.9)],
        joints={1: [(6.3 - T_PART / 2, 6.3 + T_PART / 2)]},
    )
    wall(
        d,
        "h",
        COR_N,
        12.3 + T_PART / 2.0,
        W - t_in,
        T_COR,
        doors=[(20.1, 22.5), (31.0, 31.9), (37.0, 37.9)],
        joints=joints_n,
    )
    for x0 in (1.0, 7.0, 31.0, 37.0):
        d.door((x0, n_face), 0.0)
    # North rooms.
    glass_face = COR_N + T_GLASS / 2.0
    _open_ends.append(glass_face)
    for x in NORTH_PARTS:
        wall(d, "v", x, glass_face if x <= 12.3 else n_face, H - t_in, T_PART)
    # WC block: a lobby and two cubicles.
    _open_ends.extend([36.3 + T_PART / 2.0])
    wall(
        d,
        "h",
        18.5,
        36.3 + T_PART / 2.0,
        W - t_in,
        T_PART,
        doors=[(37.5, 38.3), (40.0, 40.8)],
        joints={1: [(39.0 - T_PART / 2.0, 39.0 + T_PART / 2.0)]},
    )
    wall(d, "v", 39.0, 18.5 + T_PART / 2.0, H - t_in, T_PART)
    d.door((37.5, 18.5 + T_PART / 2.0), 0.0)
    d.door((40.0, 18.5 + T_PART / 2.0), 0.0)
    # A service shaft in the open plan's corner, and a print-room niche.
    _open_ends.extend([12.3 + T_PART / 2.0, 20.7 - T_PART / 2.0])
    wall(d, "h", 20.7, 12.3 + T_PART / 2.0, 15.3 + T_PART / 2.0, T_PART)
    wall(d, "v", 15.3, 20.7 + T_PART / 2.0, H - t_in, T_PART)
    wall(d, "v", 28.0, 20.0, H - t_in, T_PART)
    wall(d, "h", 20.0, 28.0 + T_PART / 2.0, 30.3 - T_PART / 2.0, T_PART, doors=[(28.8, 29.7)])


def furniture_and_annotation(d: Drawing) -> None:
    msp = d.msp
    for x0, _ in OFFICES:
        msp.add_blockref("DESK1600", ((x0 + 0.7) * MM, 4500), dxfattribs={"layer": "A-FURN"})
    for row in range(3):
        for col in range(6):
            msp.add_blockref(
                "DESK1600",
                ((13.5 + 2.6 * col) * MM, (14.5 + 3.0 * row) * MM),
                dxfattribs={"layer": "A-FURN", "rotation": 0 if row % 2 else 180},
            )
    rooms = {f"OFFICE {k}": (a + 0.4, 8.0) for k, (a, _) in enumerate(OFFICES, start=1)}
    rooms |= {
        "LOBBY": (20.2, 8.0),
        "MEETING A": (2.0, 19.0),
        "MEETING B": (8.0, 19.0),
        "OPEN PLAN": (20.0, 23.0),
        "KITCHEN": (32.0, 19.0),
        "WC": (38.0, 21.0),
        "CORRIDOR": (3.0, 11.7),
    }
    for label, at in rooms.items():
        d.text(label, at)
    dim = msp.add_linear_dim(
        base=(0, -1500), p1=(0, 0), p2=(W * MM, 0), dxfattribs={"layer": "A-ANNO-DIMS"}
    )
    dim.render()
    dim = msp.add_linear_dim(
        base=(-1500, 0), p1=(0, 0), p2=(0, H * MM), angle=90, dxfattribs={"layer": "A-ANNO-DIMS"}
    )
    dim.render()


def columns(d: Drawing) -> None:
    for x in (18.3, 24.3):  # open plan: two pairs (nested inserts), at y 16.5 and 20.5
        d.msp.add_blockref("COLPAIR", (x * MM, 16.5 * MM), dxfattribs={"layer": "S-COLS"})
    d.msp.add_blockref(  # a pair turned 90 degrees: columns at (27.3, 16.5) and (23.3, 16.5)
        "COLPAIR", (27.3 * MM, 18.5 * MM), dxfattribs={"layer": "S-COLS", "rotation": 90.0}
    )
    for x in (19.0, 23.0):  # lobby: round columns (the circle is on S-COLS inside the block)
        d.msp.add_blockref("COL_R250", (x * MM, 5.5 * MM), dxfattribs={"layer": "0"})


def outline(d: Drawing) -> None:
    d.msp.add_lwpolyline(
        [(0, 0), (W * MM, 0), (W * MM, H * MM), (0, H * MM)],
        close=True,
        dxfattribs={"layer": "A-AREA-BNDY"},
    )


def build_dxf(path: Path) -> None:
    d = Drawing()
    _open_ends.clear()
    exterior(d)
    interior(d)
    columns(d)
    furniture_and_annotation(d)
    outline(d)
    d.doc.saveas(path)
    _fix_metadata(path)


def _fix_metadata(path: Path) -> None:
    """Fixed dates and ids in place of the moment of writing, so that the file only changes
    when the drawing does."""
    lines = path.read_text(encoding="utf-8").split("\n")
    day = "2461391.5"  # 2026-12-16 as a Julian date
    fixed = {
        "$TDCREATE": day,
        "$TDUPDATE": day,
        "$TDUCREATE": day,
        "$TDUUPDATE": day,
        "$FINGERPRINTGUID": "{5A1E0000-0000-4000-8000-000000000017}",
        "$VERSIONGUID": "{5A1E0000-0000-4000-8000-000000000018}",
    }
    for k, line in enumerate(lines):
        if line.strip() in fixed and k + 2 < len(lines):
            lines[k + 2] = fixed[line.strip()]
        elif line.startswith("1.4") and " @ 20" in line:  # ezdxf's own "version @ time" note
            lines[k] = line.split(" @ ")[0]
    path.write_text("\n".join(lines), encoding="utf-8")


# --- walks ----------------------------------------------------------------------------------


def walks() -> list[dict]:
    out: list[dict] = []

    def route(name: str, points: list[tuple[float, float]], weight: float) -> None:
        for k in range(len(points) - 1):
            out.append(
                {
                    "id": f"{name}-{k + 1}" if len(points) > 2 else name,
                    "start": [round(points[k][0], 3), round(points[k][1], 3)],
                    "end": [round(points[k + 1][0], 3), round(points[k + 1][1], 3)],
                    "weight": weight,
                }
            )

    # The corridor's two lanes (people keep right), broken at the lobby and the open plan.
    stops = [1.2, 7.0, 12.8, 19.0, 23.0, 27.0, 31.5, 37.5, 40.8]
    route("corridor-east", [(x, 11.6) for x in stops], 3.0)
    route("corridor-west", [(x, 12.4) for x in stops[::-1]], 3.0)
    # Entrance, lobby, corridor.
    route("entrance-in", [(20.6, 0.6), (20.6, 5.0), (20.2, 11.4)], 4.0)
    route("entrance-out", [(21.8, 11.4), (21.4, 5.0), (21.4, 0.6)], 4.0)
    # Through each office door into the room.
    for k, (x0, x1) in enumerate(OFFICES, start=1):
        door = x0 + 0.95
        route(f"office{k}-in", [(door, 11.4), (door, 9.6), ((x0 + x1) / 2.0 + 0.4, 6.2)], 1.0)
    # Meeting rooms, kitchen and WC through their doors.
    for name, door, inside in (
        ("meeting-a", 1.45, (3.5, 17.5)),
        ("meeting-b", 7.45, (9.5, 17.5)),
        ("kitchen", 31.45, (33.0, 18.0)),
        ("wc", 37.45, (38.0, 16.0)),
    ):
        route(f"{name}-in", [(door, 12.6), (door, 14.2), inside], 1.5)
    # The open plan: in through its opening, along the aisle between the column rows.
    route("openplan-in", [(21.3, 12.6), (21.3, 18.5)], 2.5)
    route("openplan-aisle-w", [(21.3, 18.5), (13.0, 18.5)], 1.5)
    route("openplan-aisle-e", [(21.3, 18.5), (29.5, 18.5)], 1.5)
    route("openplan-north", [(21.3, 18.5), (21.3, 23.2)], 1.0)
    route("print-room", [(29.5, 18.5), (29.25, 19.5), (29.25, 22.5)], 0.5)
    # Side doors at the corridor's ends.
    route("east-door", [(40.8, 12.0), (41.6, 12.0)], 1.0)
    route("west-door", [(1.2, 12.0), (0.4, 12.0)], 1.0)
    return out


def build_scene(dxf: Path) -> dict:
    from vantage.core.exchange.dxf_import import read_dxf
    from vantage.core.io import scene_to_dict
    from vantage.core.model.scene import CameraRules, Scene, Sensor, Walk

    floor, _ = read_dxf(dxf, name=dxf.name)
    scene = Scene(
        sensor=Sensor(4.0, 6.0, 1.7778, (1920, 1080)),
        walks=tuple(
            Walk(w["id"], tuple(w["start"]), tuple(w["end"]), w["weight"]) for w in walks()
        ),
        name="Office floor (DXF import)",
        floor=floor,
        cameras=CameraRules(count=4, mount_height_m=2.8),
    )
    return scene_to_dict(scene)


if __name__ == "__main__":
    dxf = ASSETS / "office.dxf"
    build_dxf(dxf)
    from vantage.core.io import write_json_atomic

    doc = build_scene(dxf)
    write_json_atomic(doc, ASSETS / "office_scene.json")
    print(
        f"wrote {dxf} and office_scene.json ({len(doc['floor']['walls'])} walls, "
        f"{len(doc['floor']['obstacles'])} obstacles, {len(doc['paths'])} walks)"
    )
