"""`vantage serve` responsiveness: server-side time from a control change to the scene update.

Drives the running app's `DesignState` directly (no browser): each trial changes one control the
way a GUI callback would (focal length, camera count 1-4, mount height) and times, from the edit,
until the quick and then the global result has been drawn into viser's scene and panels (the
app's own listener runs first, so the time includes optimise, surface and queuing the messages).
Prints medians and 90th percentiles.

Usage: python bench/bench_app.py [--trials N] [--port P]
"""

from __future__ import annotations

import argparse
import os
import socket
import statistics
import threading
import time
from dataclasses import replace

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # DESIGN.md section 8

from vantage.app.server import VantageApp  # noqa: E402
from vantage.core.io.demo import demo_scene  # noqa: E402


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _edits(trials: int):
    """A varied stream of single-control edits, keeping the demo at <= 4 cameras."""
    focal = [3.0, 3.6, 4.2, 5.0, 6.0, 2.8]
    for k in range(trials):
        kind = k % 3
        if kind == 0:
            f = focal[k % len(focal)]
            yield (
                f"focal {f}",
                lambda s, f=f: replace(s, sensor=replace(s.sensor, focal_length_mm=f)),
            )
        elif kind == 1:
            n = 1 + (k // 3) % 4
            yield f"cameras {n}", lambda s, n=n: replace(s, cameras=replace(s.cameras, count=n))
        else:
            h = 2.5 + 0.5 * ((k // 3) % 4)
            yield (
                f"mount {h}",
                lambda s, h=h: replace(s, cameras=replace(s.cameras, mount_height_m=h)),
            )


def _pct(values: list[float], q: float) -> float:
    values = sorted(values)
    return values[min(len(values) - 1, int(round(q * (len(values) - 1))))]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=24)
    parser.add_argument("--port", type=int, default=0)
    args = parser.parse_args()

    app = VantageApp(demo_scene(), port=args.port or _free_port(), env_map=False)
    state = app.state
    pushed: list[tuple[str, float]] = []
    lock = threading.Lock()

    def record(snap) -> None:
        with lock:
            pushed.append((snap.stage, time.perf_counter() - snap.requested_at))

    state.add_listener(record)  # after the app's own listener: drawing is included
    try:
        assert state.wait_idle(300), "start-up optimisation did not finish"
        # Warm-up: numba kernels and caches.
        for _, change in _edits(3):
            state.edit(change)
            state.wait_idle(300)
        quick, best, rows = [], [], []
        for label, change in _edits(args.trials):
            with lock:
                pushed.clear()
            if not state.edit(change):
                continue
            assert state.wait_idle(300)
            with lock:
                stages = dict(pushed)  # last time per stage
            if "quick" in stages:
                quick.append(stages["quick"])
            if "global" in stages:
                best.append(stages["global"])
            rows.append((label, stages.get("quick"), stages.get("global")))
        for label, q, g in rows:
            qs = f"{q * 1000:7.1f}" if q is not None else "      –"
            gs = f"{g * 1000:7.1f}" if g is not None else "      –"
            print(f"{label:<14} quick {qs} ms   global {gs} ms")
        print()
        print(f"demo: {len(state.scene.walks)} walks, <= 4 cameras, {len(rows)} edits")
        if quick:
            print(
                f"first (quick) result: median {statistics.median(quick) * 1000:.1f} ms, "
                f"p90 {_pct(quick, 0.9) * 1000:.1f} ms  (target <= 100 ms median)"
            )
        print(
            f"global result:        median {statistics.median(best) * 1000:.1f} ms, "
            f"p90 {_pct(best, 0.9) * 1000:.1f} ms  (target <= 1000 ms)"
        )
    finally:
        app.stop()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
