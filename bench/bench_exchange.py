"""Floor plans in, drawings out: how long an import and an export take (issue 17).

Targets: importing a 20 000-entity DXF <= 2 s; exporting the PDF <= 2 s.

The big DXF is the bundled office drawing (assets/office.dxf) tiled into a grid until it holds
20 000 model-space entities: walls, glazing, door and column inserts (nested blocks), desks,
room names and dimensions, as a real plan of a large building would. The PDF is the office
scene with four cameras: the plan page with the heatmap of one more camera (computed, kernels
warm), footprints and walks, and the schedule pages. Medians of repeated runs, wall time and
the process's CPU time (the CPU figure holds when other work shares the two cores).

    python bench/bench_exchange.py [--runs 5]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import ezdxf

from vantage.core.exchange.dxf_export import placements_dxf
from vantage.core.exchange.dxf_import import read_dxf
from vantage.core.exchange.plan_drawing import plan_drawing
from vantage.core.io import load_scene
from vantage.core.model.scene import CameraPose
from vantage.core.objective import evaluate

REPO = Path(__file__).resolve().parents[1]
TARGET_ENTITIES = 20_000
POSES = (
    CameraPose("cam1", (5.0, 12.0, 2.8), 0.0, -12.0),
    CameraPose("cam2", (21.0, 9.0, 2.8), -90.0, -25.0),
    CameraPose("cam3", (26.0, 22.5, 2.8), -120.0, -20.0),
    CameraPose("cam4", (37.0, 12.0, 2.8), 180.0, -12.0),
)


def tiled_office(path: Path) -> int:
    """The office drawing repeated on a grid (45 x 27 m apart) up to TARGET_ENTITIES."""
    doc = ezdxf.readfile(REPO / "assets" / "office.dxf")
    msp = doc.modelspace()
    originals = list(msp)
    per_tile = len(originals)
    tiles = -(-TARGET_ENTITIES // per_tile)
    columns = 10
    for k in range(1, tiles):
        dx, dy = (k % columns) * 45_000.0, (k // columns) * 27_000.0
        for entity in originals:
            if entity.dxftype() == "DIMENSION":
                continue  # a copied dimension needs its own block; the plan's two are enough
            clone = entity.copy()
            clone.translate(dx, dy, 0.0)
            msp.add_entity(clone)
    doc.saveas(path)
    return len(msp)


def timed(fn, runs: int) -> tuple[float, float]:
    wall, cpu = [], []
    for _ in range(runs):
        w0, c0 = time.perf_counter(), time.process_time()
        fn()
        wall.append(time.perf_counter() - w0)
        cpu.append(time.process_time() - c0)
    return statistics.median(wall), statistics.median(cpu)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        big = Path(tmp) / "tiled.dxf"
        count = tiled_office(big)
        size = big.stat().st_size / 1e6
        floor, report = read_dxf(big)
        wall, cpu = timed(lambda: read_dxf(big), args.runs)
        print(
            f"import DXF   {count} entities ({size:.1f} MB) -> {len(floor.walls)} walls, "
            f"{len(floor.obstacles)} obstacles: median {wall:.2f} s wall, {cpu:.2f} s CPU "
            f"(target <= 2 s)"
        )
    office = REPO / "assets" / "office.dxf"
    wall, cpu = timed(lambda: read_dxf(office), args.runs)
    print(f"import DXF   office.dxf (the bundled plan): median {wall * 1e3:.0f} ms wall")

    scene = load_scene(REPO / "assets" / "office_scene.json")
    plan_drawing(scene, evaluate(scene, POSES), "png", dpi=40)  # compiles / loads the kernels

    def pdf() -> bytes:
        return plan_drawing(scene, evaluate(scene, POSES), "pdf")

    wall, cpu = timed(pdf, args.runs)
    print(
        f"export PDF   office, 4 cameras, {len(scene.walks)} walks, heatmap: median {wall:.2f} s "
        f"wall, {cpu:.2f} s CPU (target <= 2 s), {len(pdf()) / 1e3:.0f} kB"
    )
    wall, cpu = timed(lambda: plan_drawing(scene, evaluate(scene, POSES), "png"), args.runs)
    print(f"export PNG   same, 150 dpi: median {wall:.2f} s wall, {cpu:.2f} s CPU")
    wall, cpu = timed(lambda: placements_dxf(scene, evaluate(scene, POSES)), args.runs)
    print(f"export DXF   same: median {wall * 1e3:.0f} ms wall, {cpu * 1e3:.0f} ms CPU")


if __name__ == "__main__":
    main()
