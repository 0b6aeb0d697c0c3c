"""The paper's active-vision experiment over several seeds, and what the robot link costs.

1. `vantage active-vision` (6 trials per seed) for each seed on `sim://`, and optionally on
   `vantage robot-sim` over rosbridge (`--rosbridge`): per seed the mean and worst final
   observability of both methods (the paper's normalisation: each trial's maximum is 1.0) and
   the camera's error; then medians over the seeds and the ratio ours / paper.
2. One 1 m goal, 100x time, over each endpoint (sim://, ws:// rosbridge, http:// JSON API):
   median wall time from send to succeeded, and the ratio to sim:// (the protocol's overhead).

    python bench/bench_robot.py [--seeds 0 1 2 3 4] [--rosbridge | --rosbridge-only] [--quick]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # as the CLI (DESIGN.md section 8)

from vantage.core.experiments.active_vision import (  # noqa: E402
    ExperimentSetup,
    run_experiment,
    summary,
)
from vantage.core.robot import GoalStatus, Pose2D, SimOptions, connect  # noqa: E402
from vantage.core.robot.simulator import BackgroundSimulator  # noqa: E402


def experiment(seed: int, trials: int, rosbridge: bool) -> dict[str, dict[str, float]]:
    setup = ExperimentSetup(seed=seed, trials=trials)
    t0 = time.perf_counter()
    if rosbridge:
        options = SimOptions(seed=seed, time_scale=50)
        with BackgroundSimulator(options, port=0) as sim, connect(sim.ws_url) as client:
            result = run_experiment(client, setup)
    else:
        with connect(f"sim://?seed={seed}&time_scale=50") as client:
            result = run_experiment(client, setup)
    out = {m: summary(result.results[m]) for m in ("paper", "ours")}
    out["wall"] = {"s": time.perf_counter() - t0}
    return out


def link_times(repeats: int) -> dict[str, float]:
    times: dict[str, list[float]] = {"sim://": [], "ws://": [], "http://": []}
    with BackgroundSimulator(SimOptions(time_scale=100), port=0, http_port=0) as sim:
        urls = {"sim://": "sim://?time_scale=100", "ws://": sim.ws_url,
                "http://": sim.http_url + "?poll=0.02"}  # fmt: skip
        for name, url in urls.items():
            with connect(url) as client:
                client.wait_connected()
                for k in range(repeats + 1):
                    goal = Pose2D(1.0 if k % 2 == 0 else 0.0, 0.0, 0.0)
                    t0 = time.perf_counter()
                    state = client.send_goal(goal).wait(60.0)
                    assert state.status == GoalStatus.SUCCEEDED, state
                    if k:  # the first one connects and warms up
                        times[name].append(time.perf_counter() - t0)
    return {name: statistics.median(v) for name, v in times.items()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    ap.add_argument("--trials", type=int, default=6)
    ap.add_argument("--rosbridge", action="store_true", help="also over rosbridge (robot-sim)")
    ap.add_argument("--rosbridge-only", action="store_true", help="only over rosbridge")
    ap.add_argument("--quick", action="store_true", help="2 seeds, 3 link repeats")
    args = ap.parse_args()
    seeds = args.seeds[:2] if args.quick else args.seeds
    transports = [] if args.rosbridge_only else ["sim://"]
    if args.rosbridge or args.rosbridge_only:
        transports.append("ws:// (robot-sim)")
    for transport in transports:
        print(f"\nactive vision on {transport}, {args.trials} trials per seed")
        print("seed | paper mean / worst | ours mean / worst | camera error paper / ours (cm, "
              "mean) | goals ours | wall (s)")  # fmt: skip
        rows = []
        for seed in seeds:
            r = experiment(seed, args.trials, transport != "sim://")
            rows.append(r)
            p, o = r["paper"], r["ours"]
            print(f"{seed:4d} | {p['mean_final']:.3f} / {p['min_final']:.3f} | "
                  f"{o['mean_final']:.3f} / {o['min_final']:.3f} | "
                  f"{100 * p['mean_position_error_m']:.1f} / "
                  f"{100 * o['mean_position_error_m']:.1f} | {o['goals']:.0f} | "
                  f"{r['wall']['s']:.0f}", flush=True)  # fmt: skip

        def med(method: str, key: str, rows: list[dict[str, dict[str, float]]] = rows) -> float:
            return statistics.median(r[method][key] for r in rows)

        print(f"median over seeds: paper {med('paper', 'mean_final'):.3f} (worst trial "
              f"{min(r['paper']['min_final'] for r in rows):.3f}), ours "
              f"{med('ours', 'mean_final'):.3f} (worst trial "
              f"{min(r['ours']['min_final'] for r in rows):.3f}); ratio ours / paper "
              f"{med('ours', 'mean_final') / med('paper', 'mean_final'):.2f}")  # fmt: skip
    link = link_times(3 if args.quick else 9)
    base = link["sim://"]
    print("\none 1 m goal at 100x time, send -> succeeded (median wall s)")
    for name, t in link.items():
        print(f"{name:8s} {t:.3f}  ({t / base:.2f}x sim://)")


if __name__ == "__main__":
    main()
