"""Byte-for-byte comparison of the CLI's outputs before and after a change (issue 13).

`run OUTDIR` writes, for every case below, the command's stdout, stderr, exit code and output
file into OUTDIR; `diff A B` compares two such folders and exits 1 when anything differs. Run
`run` on the old commit and on the new one (each from its own checkout and install), then `diff`.

The scenes are written here as plain JSON (no vantage import), so the script runs unchanged on
both sides of a refactor that moves modules: the demo scene, the engine benchmark's floors (200
random walks, planar and mounted; a busy mounted floor), each also with fixed cameras and with an
installation tolerance. `vantage paths` runs on the PETS clip and on ETH/UCY trajectory files
when ../shared/data is present (skipped, and said so, when it is not).

Lines of stderr that report elapsed time are masked before comparing (`--progress` phases are
printed only once a run passes one second, so their presence depends on the machine's load).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
SENSOR = {"focal_length_mm": 4.0, "sensor_diagonal_mm": 6.0, "aspect_ratio": 16 / 9,
          "resolution_px": [1920, 1080]}  # fmt: skip


def _walk(i: int, a, b, weight: float = 1.0) -> dict:
    return {"id": f"w{i}", "start": [float(a[0]), float(a[1])],
            "end": [float(b[0]), float(b[1])], "weight": float(weight)}  # fmt: skip


def random_scene(n: int, planar: bool, seed: int = 0) -> dict:
    """bench_engine.random_scene as a file: n walks of 1-6 m on a 120 x 110 m floor."""
    rng = np.random.default_rng(seed)
    walks = []
    for i in range(n):
        c = rng.uniform([5, 5], [115, 105])
        a = rng.uniform(0, math.pi)
        half = rng.uniform(1.0, 6.0) / 2
        d = np.array([math.cos(a), math.sin(a)]) * half
        walks.append(_walk(i, c - d, c + d))
    return {
        "format": "vantage-scene", "version": 1, "name": f"random-{n}",
        "floor": {"outline": [[0, 0], [120, 0], [120, 110], [0, 110]]},
        "sensor": SENSOR,
        "cameras": {"count": 1, "mount_height_m": 1.0 if planar else 2.7},
        "view_check": "path" if planar else "body",
        "paths": walks,
    }  # fmt: skip


def dense_scene(seed: int) -> dict:
    """bench_engine.dense_scene as a file: 80 walks, weights 0.5-2, a 40 x 40 m room."""
    rng = np.random.default_rng(seed)
    walks = []
    for i in range(80):
        length = rng.uniform(1.0, 6.0)
        a = rng.uniform(-math.pi, math.pi)
        c = rng.uniform(1.0 + length / 2, 39.0 - length / 2, size=2)
        d = np.array([math.cos(a), math.sin(a)]) * length / 2
        walks.append(_walk(i, c - d, c + d, rng.uniform(0.5, 2.0)))
    return {
        "format": "vantage-scene", "version": 1, "name": f"dense-{seed}",
        "floor": {"outline": [[0, 0], [40, 0], [40, 40], [0, 40]]},
        "sensor": SENSOR, "cameras": {"count": 1, "mount_height_m": 2.7},
        "view_check": "body", "paths": walks,
    }  # fmt: skip


def _with_fixed(scene: dict, pose: dict) -> dict:
    out = json.loads(json.dumps(scene))
    out["name"] += "-fixed"
    out.setdefault("cameras", {})["fixed"] = [pose]
    return out


def _with_tolerance(scene: dict) -> dict:
    out = json.loads(json.dumps(scene))
    out["name"] += "-tolerance"
    out.setdefault("cameras", {})["tolerance"] = {"position_m": 0.1, "angle_deg": 2.0}
    return out


def scenes(folder: Path) -> dict[str, Path]:
    demo = json.loads((REPO / "assets" / "demo_scene.json").read_text())
    made = {
        "demo": demo,
        "planar200": random_scene(200, True),
        "mounted200": random_scene(200, False),
        "dense0": dense_scene(0),
    }
    fixed = {"id": "fix1", "position": [12.0, 8.0, 3.0], "yaw_deg": 30.0, "pitch_deg": -20.0}
    made["demo-fixed"] = _with_fixed(demo, fixed)
    made["demo-tolerance"] = _with_tolerance(demo)
    made["dense0-fixed"] = _with_fixed(made["dense0"], {**fixed, "position": [20, 20, 2.7]})
    made["planar200-tolerance"] = _with_tolerance(made["planar200"])
    paths = {}
    for name, doc in made.items():
        paths[name] = folder / f"{name}.json"
        paths[name].write_text(json.dumps(doc))
    return paths


def shared_data() -> Path | None:
    env = os.environ.get("VANTAGE_SHARED_DATA")
    root = Path(env) if env else REPO.parent / "shared" / "data"
    return root if root.is_dir() else None


def pets_calibration(data: Path, folder: Path) -> Path:
    """Correspondences from the ground truth's foot points (as tests/test_video_pets.py does)."""
    gt = np.loadtxt(data / "pets09-s2l1" / "gt.txt", delimiter=",")
    pick = gt[:: max(1, len(gt) // 200)]
    corr = [
        {"image": [float(r[2] + r[4] / 2), float(r[3] + r[5])], "floor": [float(r[7]), float(r[8])]}
        for r in pick
    ]
    doc = {"format": "vantage-calibration", "version": 1, "image_size": [768, 576],
           "correspondences": corr}  # fmt: skip
    path = folder / "pets-calibration.json"
    path.write_text(json.dumps(doc))
    return path


def cases(folder: Path) -> dict[str, list[str]]:
    sc = scenes(folder)
    out: dict[str, list[str]] = {}
    for name, path in sc.items():
        out[f"optimize-{name}"] = ["optimize", str(path)]
    out["optimize-demo-k1"] = ["optimize", str(sc["demo"]), "--cameras", "1"]
    out["optimize-demo-k5"] = ["optimize", str(sc["demo"]), "--cameras", "5", "--seed", "3"]
    out["optimize-demo-sum"] = ["optimize", str(sc["demo"]), "--objective", "sum"]
    out["optimize-demo-flags"] = ["optimize", str(sc["demo"]), "--tolerance-m", "0.05",
                                  "--tolerance-deg", "1"]  # fmt: skip
    out["optimize-mounted200-k4"] = ["optimize", str(sc["mounted200"]), "--cameras", "4"]
    out["optimize-planar200-k4"] = ["optimize", str(sc["planar200"]), "--cameras", "4"]
    out["optimize-bad-cameras"] = ["optimize", str(sc["demo"]), "--cameras", "99"]
    out["optimize-missing"] = ["optimize", str(folder / "nope.json")]
    data = shared_data()
    if data is not None:
        cal = pets_calibration(data, folder)
        out["paths-pets"] = ["paths", str(data / "pets09-s2l1" / "vtest.avi"),
                             "--calibration", str(cal)]  # fmt: skip
        out["paths-eth"] = ["paths", str(data / "trajectories" / "eth-univ" / "obsmat.txt"),
                            "--format", "eth"]  # fmt: skip
        out["paths-ucy"] = ["paths", str(data / "trajectories" / "ucy" / "crowds_zara01.txt"),
                            "--format", "ucy"]  # fmt: skip
    else:
        print("no ../shared/data: the paths cases are skipped", file=sys.stderr)
    return out


def _run(args: list[str], out_file: Path | None) -> tuple[int, bytes, bytes]:
    cmd = [sys.executable, "-m", "vantage.app.cli", *args]
    if out_file is not None:
        cmd += ["-o", str(out_file)]
    proc = subprocess.run(cmd, capture_output=True, check=False)
    return proc.returncode, proc.stdout, proc.stderr


def run(outdir: Path) -> None:
    outdir = outdir.resolve()
    outdir.mkdir(parents=True, exist_ok=True)
    work = outdir / "inputs"
    work.mkdir(exist_ok=True)
    all_cases = cases(work)
    for name, args in all_cases.items():
        code, stdout, stderr = _run(args, None)
        (outdir / f"{name}.stdout").write_bytes(stdout)
        (outdir / f"{name}.stderr").write_bytes(stderr)
        (outdir / f"{name}.code").write_text(f"{code}\n")
        print(f"{name}: exit {code}, {len(stdout)} bytes", file=sys.stderr)
        if name.startswith("optimize-") and code == 0:
            # evaluate on optimize's own output must reproduce it; with -o as well
            placed = work / f"{name}.placements.json"
            placed.write_bytes(stdout)
            scene = args[1]
            code_e, out_e, err_e = _run(["evaluate", scene, str(placed)], None)
            (outdir / f"evaluate-{name[9:]}.stdout").write_bytes(out_e)
            (outdir / f"evaluate-{name[9:]}.stderr").write_bytes(err_e)
            (outdir / f"evaluate-{name[9:]}.code").write_text(f"{code_e}\n")


_TIMING = re.compile(rb"\d+(\.\d+)? ?(s|ms|/s)\b")


def _mask(name: str, data: bytes) -> bytes:
    if not name.endswith(".stderr"):
        return data
    lines = []
    for line in data.splitlines():
        if line.startswith(b"... "):  # progress phases (shown only past 1 s: timing dependent)
            continue
        lines.append(_TIMING.sub(b"<time>", line))
    return b"\n".join(lines)


def diff(a: Path, b: Path) -> int:
    names = sorted({p.name for p in a.iterdir() if p.is_file()} |
                   {p.name for p in b.iterdir() if p.is_file()})  # fmt: skip
    bad = 0
    for name in names:
        pa, pb = a / name, b / name
        if not pa.exists() or not pb.exists():
            print(f"{name}: only in {'b' if not pa.exists() else 'a'}")
            bad += 1
            continue
        da = _mask(name, pa.read_bytes()).replace(str(a.resolve()).encode(), b"<dir>")
        db = _mask(name, pb.read_bytes()).replace(str(b.resolve()).encode(), b"<dir>")
        if da != db:
            print(f"{name}: differs")
            bad += 1
    print(f"{len(names)} files compared, {bad} differ")
    return 1 if bad else 0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="write every case's outputs into OUTDIR")
    r.add_argument("outdir", type=Path)
    d = sub.add_parser("diff", help="compare two run folders byte for byte")
    d.add_argument("a", type=Path)
    d.add_argument("b", type=Path)
    args = ap.parse_args()
    if args.command == "run":
        run(args.outdir)
    else:
        sys.exit(diff(args.a, args.b))


if __name__ == "__main__":
    main()
