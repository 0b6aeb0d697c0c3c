"""`vantage serve` as a browser sees it: where the time of one edit goes, measured.

Starts the app on the demo (environment map off unless --env-map), opens one headless chromium
page (1400 x 900 unless --viewport), and for each trial types a new focal length into its box
and presses Enter. Measured per edit:

- in the browser (its own clock, so no polling error): from the Enter key until the results'
  summary first changes (the first visible result) and until it shows the optimised result;
- the server: CPU seconds of this process (optimizer, drawing, message encoding: the browser is
  other processes) and the time spent drawing the scene (`SceneView.draw`);
- the messages: how many the server queued and their encoded size by kind, and the bytes the
  page received on its websocket;
- the browser: CPU seconds of all chromium processes, and at the end its CPU share over a
  few idle seconds (nothing changing) and its frame rate.

Then a slider drag at 5 steps a second (the thumb moved every 0.2 s, 10 steps): per step, how
long until the server had the new value and until the page showed a result for it.

Usage: python bench/bench_browser.py [--trials N] [--viewport 1400x900] [--env-map]
"""

from __future__ import annotations

import argparse
import collections
import os
import shutil
import socket
import statistics
import threading
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # DESIGN.md section 8

from vantage.app.server import VantageApp  # noqa: E402
from vantage.core.io.demo import demo_scene  # noqa: E402

MARKER = "--vantage-bench-browser"  # finds our chromium among the machine's processes
CLK = os.sysconf("SC_CLK_TCK")

# Records when Enter goes down in a box and when the summary's text changes (page clock).
PAGE_PROBE = """
() => {
  window.__events = [];
  document.addEventListener("keydown", (e) => {
    if (e.key === "Enter") window.__events.push(["enter", performance.now(), ""]);
  }, true);
  let last = "";
  const look = () => {
    const el = Array.from(document.querySelectorAll("strong")).find(
      (n) => /^Normalized observability: \\d/.test(n.textContent || ""));
    const text = el && el.parentElement ? el.parentElement.textContent : "";
    if (text !== last) { last = text; window.__events.push(["summary", performance.now(), text]); }
  };
  new MutationObserver(look).observe(document.body, {subtree: true, childList: true,
                                                      characterData: true});
  look();
}
"""


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _chromium_cpu() -> float:
    """CPU seconds of our chromium and all its descendants (from /proc)."""
    parents: dict[int, int] = {}
    ours: set[int] = set()
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
            cmd = (entry / "cmdline").read_bytes()
        except OSError:
            continue
        pid = int(entry.name)
        parents[pid] = int(stat.rsplit(")", 1)[1].split()[1])
        if MARKER.encode() in cmd:
            ours.add(pid)
    grown = True
    while grown:
        grown = False
        for pid, ppid in parents.items():
            if ppid in ours and pid not in ours:
                ours.add(pid)
                grown = True
    total = 0
    for pid in ours:
        try:
            fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        total += int(fields[11]) + int(fields[12])  # utime + stime
    return total / CLK


class MessageCounter:
    """Counts the messages the server queues (by kind) and their msgpack-encoded size."""

    def __init__(self, app: VantageApp) -> None:
        import msgspec

        server = app.server._websock_server
        original = server.queue_message
        self.counts: collections.Counter[str] = collections.Counter()
        self.sizes: collections.Counter[str] = collections.Counter()
        self.lock = threading.Lock()

        def counting(message) -> None:
            buffers: list = []
            body = len(msgspec.msgpack.encode(message.as_serializable_dict(buffers)))
            size = body + sum(memoryview(b).nbytes for b in buffers)
            with self.lock:
                self.counts[type(message).__name__] += 1
                self.sizes[type(message).__name__] += size
            original(message)

        server.queue_message = counting

    def take(self) -> tuple[collections.Counter[str], collections.Counter[str]]:
        with self.lock:
            out = (self.counts.copy(), self.sizes.copy())
            self.counts.clear()
            self.sizes.clear()
        return out


def _focal_box(page):
    return page.locator(
        "xpath=//label[normalize-space()='Focal length (mm)']"
        "/ancestor::div[contains(@class,'mantine-Flex-root')][1]"
        "//input[not(@type='hidden') and not(@type='checkbox')]"
    ).first


def _median(values: list[float]) -> float:
    return statistics.median(values) if values else float("nan")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=8)
    parser.add_argument("--viewport", default="1400x900")
    parser.add_argument("--env-map", action="store_true")
    parser.add_argument("--steps", type=int, default=10, help="slider steps at 5 per second")
    args = parser.parse_args()
    width, height = (int(v) for v in args.viewport.split("x"))
    from playwright.sync_api import sync_playwright

    app = VantageApp(demo_scene(), port=_free_port(), env_map=args.env_map)
    counter = MessageCounter(app)
    draw_s: list[float] = []
    draw = app.view.draw

    def timed_draw(snap) -> None:
        t0 = time.perf_counter()
        draw(snap)
        draw_s.append(time.perf_counter() - t0)

    app.view.draw = timed_draw  # type: ignore[method-assign]
    assert app.state.wait_idle(600), "start-up optimisation did not finish"
    received = [0]
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(
                executable_path=shutil.which("chromium"),
                headless=True,
                args=["--no-sandbox", "--disable-gpu", MARKER],
            )
            page = browser.new_page(viewport={"width": width, "height": height})

            def on_ws(ws) -> None:
                def on_frame(payload) -> None:
                    received[0] += len(payload)

                ws.on("framereceived", on_frame)

            page.on("websocket", on_ws)
            page.goto(app.url)
            page.get_by_text("Normalized observability").first.wait_for(timeout=120_000)
            page.evaluate(PAGE_PROBE)
            time.sleep(3.0)  # objects fade in for ~3 s (DESIGN.md section 8)
            box = _focal_box(page)
            focals = [3.0, 5.0, 3.6, 6.0, 4.2, 8.0, 2.8, 4.0]
            rows = []
            for k in range(args.trials):
                focal = focals[k % len(focals)]
                if app.state.scene.sensor.focal_length_mm == focal:
                    focal += 0.1
                counter.take()
                draw_s.clear()
                received[0] = 0
                page.evaluate("() => { window.__events = []; }")
                cpu0, chrome0, wall0 = time.process_time(), _chromium_cpu(), time.perf_counter()
                box.fill(f"{focal:g}")
                box.press("Enter")
                deadline = time.monotonic() + 120
                while app.state.scene.sensor.focal_length_mm != focal:
                    assert time.monotonic() < deadline, "the edit never reached the server"
                    time.sleep(0.01)
                assert app.state.wait_idle(120)
                final = app.state.shown()
                expected = f"Normalized observability: {final.placements.normalized:.3f}"
                while True:
                    events = page.evaluate("() => window.__events")
                    done = [e for e in events if e[0] == "summary" and "optimised" in e[2]]
                    if any(expected in e[2] for e in done):
                        break
                    assert time.monotonic() < deadline, "the page never showed the result"
                    time.sleep(0.05)
                cpu, chrome = time.process_time() - cpu0, _chromium_cpu() - chrome0
                wall = time.perf_counter() - wall0
                enter = next(e[1] for e in events if e[0] == "enter")
                changes = [e for e in events if e[0] == "summary" and e[1] > enter]
                first = (changes[0][1] - enter) / 1000 if changes else float("nan")
                last = next(
                    (e[1] for e in changes if expected in e[2] and "optimised" in e[2]), None
                )
                if last is None:  # the page showed these figures before the edit: no timing
                    print(f"focal {focal:4.1f}: the summary did not change; not timed")
                    continue
                counts, sizes = counter.take()
                rows.append(
                    {
                        "focal": focal,
                        "first_s": first,
                        "optimised_s": (last - enter) / 1000,
                        "server_cpu_s": cpu,
                        "draw_s": sum(draw_s),
                        "draws": len(draw_s),
                        "messages": sum(counts.values()),
                        "message_bytes": sum(sizes.values()),
                        "by_kind": sizes,
                        "count_by_kind": counts,
                        "received_bytes": received[0],
                        "browser_cpu_s": chrome,
                        "wall_s": wall,
                    }
                )
                r = rows[-1]
                print(
                    f"focal {focal:4.1f}: first {r['first_s']:.2f} s, optimised "
                    f"{r['optimised_s']:.2f} s | server CPU {cpu:.2f} s (drawing "
                    f"{r['draw_s'] * 1000:.0f} ms in {r['draws']}) | {r['messages']} messages, "
                    f"{r['message_bytes'] / 1024:.0f} KiB queued, {received[0] / 1024:.0f} KiB "
                    f"received | browser CPU {chrome:.2f} s over {wall:.2f} s",
                    flush=True,
                )
                time.sleep(1.0)
            kinds: collections.Counter[str] = collections.Counter()
            kind_counts: collections.Counter[str] = collections.Counter()
            for r in rows:
                kinds.update(r["by_kind"])
                kind_counts.update(r["count_by_kind"])
            print("\nper edit (median):")
            for key in ("first_s", "optimised_s", "server_cpu_s", "draw_s", "browser_cpu_s"):
                print(f"  {key:<14} {_median([r[key] for r in rows]):.3f}")
            for key in ("messages", "message_bytes", "received_bytes"):
                print(f"  {key:<14} {_median([r[key] for r in rows]):.0f}")
            print("  queued bytes by kind (mean per edit):")
            for kind, size in kinds.most_common(8):
                print(
                    f"    {kind:<32} {size / len(rows) / 1024:8.1f} KiB "
                    f"({kind_counts[kind] / len(rows):.1f} messages)"
                )

            # Idle: nothing changes; what does the browser cost?
            chrome0, t0 = _chromium_cpu(), time.perf_counter()
            frames = page.evaluate(
                "() => new Promise((done) => { let n = 0; const t = performance.now();"
                " const f = () => { n++; if (performance.now() - t < 3000)"
                " requestAnimationFrame(f); else done(n); }; requestAnimationFrame(f); })"
            )
            idle = (_chromium_cpu() - chrome0) / (time.perf_counter() - t0)
            print(f"\nidle: browser CPU {100 * idle:.0f} % of one core, {frames / 3:.1f} frames/s")

            # A slider drag at 5 steps a second.
            drag(page, app, args.steps)
            browser.close()
    finally:
        app.stop()
    return 0


def drag(page, app: VantageApp, steps: int) -> None:
    """Move the focal slider's thumb one step every 0.2 s; per step, when the server had it and
    when the page showed a result after it."""
    row = (
        "xpath=//label[normalize-space()='Focal length (mm)']"
        "/ancestor::div[contains(@class,'mantine-Flex-root')][1]"
    )
    thumb = page.locator(f"{row}//*[@role='slider']").first
    track = page.locator(f"{row}//div[contains(@class,'mantine-Slider-track')]").first
    tb, tr = thumb.bounding_box(), track.bounding_box()
    y = tb["y"] + tb["height"] / 2
    page.mouse.move(tb["x"] + tb["width"] / 2, y)
    page.mouse.down()
    page.evaluate("() => { window.__events = []; }")
    seen: list[tuple[float, float]] = []  # (server time it arrived, value)
    stop = threading.Event()

    def watch() -> None:
        last = None
        while not stop.is_set():
            f = app.state.scene.sensor.focal_length_mm
            if f != last:
                seen.append((time.perf_counter(), f))
                last = f
            time.sleep(0.005)

    watcher = threading.Thread(target=watch, daemon=True)
    watcher.start()
    moved = []
    start = time.perf_counter()
    for k in range(steps):
        target = start + 0.2 * k
        while time.perf_counter() < target:
            time.sleep(0.002)
        frac = 0.15 + 0.05 * k
        t = time.perf_counter()
        page.mouse.move(tr["x"] + frac * tr["width"], y)
        moved.append(t)
    page.mouse.up()
    assert app.state.wait_idle(120)
    time.sleep(0.5)
    stop.set()
    watcher.join()
    arrivals = [t for t, _ in seen[1:]]
    lags = []
    for t in moved:
        later = [a for a in arrivals if a >= t]
        lags.append(later[0] - t if later else float("nan"))
    events = page.evaluate("() => window.__events")
    results = len([e for e in events if e[0] == "summary"])
    print(
        f"\nslider drag, {steps} steps at 5/s: values reaching the server {len(arrivals)}; "
        f"step -> server median {_median([v for v in lags if v == v]):.2f} s, "
        f"max {max((v for v in lags if v == v), default=float('nan')):.2f} s; "
        f"{results} summary updates on the page during and after the drag"
    )


if __name__ == "__main__":
    raise SystemExit(main())
