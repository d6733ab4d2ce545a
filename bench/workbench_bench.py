"""Workbench benchmarks: layout update latency, and scene updates reaching a browser during a run.

0. Playback (``updates_per_s``, the headline number): headless Chromium (software WebGL, coarse
   arm meshes) opens the workbench while a run plays at 1x: a recorded run (the synthetic
   run's recording, 30 frames per simulated second, replayed) and the synthetic run live. The
   page itself counts the updates that reach it: once per animation frame it reads the
   Execution panel's "frame i/N" readout and counts each new i. The readout travels in the
   same atomic message batch as that frame's arm, cable and clip edits, so a new i on the
   page means a whole scene update arrived and was applied. ``updates_per_s`` is the lower
   of the two runs' counts per second of wall time. ``renders_per_s`` counts the frames the
   page actually drew (WebGL ``clear`` calls: three.js clears once per rendered frame); on a
   software-rendered page it is far below ``updates_per_s``, since the page applies several
   updates between two drawn frames (docs/results/workbench.md).
1. Latency: with the loop running, a planner parameter is changed (as a slider callback does)
   and the time until the new layout's scene edits have been sent is measured, for a 1 m shape.
2. Streaming: headless Chromium (software WebGL) opens the workbench and the real simulated
   clip-fixing run streams at real time. The page counts how often the Execution panel's frame
   readout changes (each change arrives in the same atomic message batch as that frame's arm,
   cable and clip updates) and its animation frames; the run's source measures the simulator's
   real-time factor while streaming (simulated over wall time spent simulating, pauses
   excluded). The same run without server or browser gives the simulator's own factor.
   Done for the coarse (collision) and the full (visual) arm meshes. Needs Debian ``chromium``.

Usage: ``python bench/workbench_bench.py [--json] [--repeats 40] [--seconds 5]
[--arms collision visual] [--frame-rate 100] [--camera] [--playback-only]``
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import tempfile
import time

import numpy as np

from core.shape.curve import arc_length
from workbench.app import Workbench
from workbench.clip_run import CLIP_FIXING_RUN, ClipRunConfig, clip_fixing_producer
from workbench.headless_chromium import CHROMIUM_ARGS, chromium_executable
from workbench.live_source import LiveSource
from workbench.run_source import ReplaySource, frames_producer
from workbench.state import Request
from workbench.synthetic_run import synthetic_frames, synthetic_recording

# Count distinct "frame i/N" readouts of the Execution panel, and animation frames, for a time.
_COUNT_JS = """
(ms) => new Promise((resolve) => {
  // The mutation observer notes the readout's latest text from the nodes that changed
  // (textContent needs no layout); once per animation frame, the most often a browser can show
  // a change, the value on the page is counted. Reading document.body.innerText per frame, as
  // an earlier version did, forced a layout of the whole page each frame and so slowed the
  // very thing it measured.
  const seen = new Set();
  const pattern = /frame (\\d+)\\//;
  let animationFrames = 0;
  let latest = null;
  let done = false;
  const initial = document.body.textContent.match(pattern);
  if (initial) latest = initial[1];
  const tick = () => {
    animationFrames += 1;
    if (latest !== null) seen.add(latest);
    if (!done) requestAnimationFrame(tick);
  };
  requestAnimationFrame(tick);
  const obs = new MutationObserver((records) => {
    for (const record of records) {
      const node = record.target;
      const text = node.nodeType === Node.TEXT_NODE ? node.data : node.textContent;
      const m = text && text.match(pattern);
      if (m) latest = m[1];
    }
  });
  obs.observe(document.body, {subtree: true, childList: true, characterData: true});
  setTimeout(() => {
    done = true;
    obs.disconnect();
    resolve({updates: seen.size, animation_frames: animationFrames});
  }, ms);
})
"""


# Counts the frames the page draws: three.js clears the canvas once per frame it renders, so
# every WebGL clear() call is one drawn frame (shadow maps, which would clear too, are off).
_RENDER_COUNT_JS = """
window.__clipwrightClears = 0;
for (const C of [WebGL2RenderingContext, WebGLRenderingContext]) {
  const clear = C.prototype.clear;
  C.prototype.clear = function (mask) {
    window.__clipwrightClears += 1;
    return clear.call(this, mask);
  };
}
"""


def one_metre_shape() -> np.ndarray:
    """A 1 m wavy shape that fits the 0.7 x 0.4 m board, as (K, 2) control points."""
    x = np.linspace(0.05, 0.65, 60)
    for amplitude in np.linspace(0.02, 0.15, 200):
        pts = np.column_stack([x, 0.2 + amplitude * np.sin(x * 2 * np.pi / 0.2)])
        if arc_length(pts)[-1] >= 1.0:
            return pts
    raise RuntimeError("no 1 m shape found on the board")


def bench_latency(repeats: int) -> dict:
    """Median, p95 and max seconds from a parameter change to its layout in the scene."""
    with tempfile.TemporaryDirectory() as sessions:
        wb = Workbench(port=0, sessions_dir=sessions, arm_detail=None).start()
        try:
            wb.state.set_shape(one_metre_shape(), "drawn")
            while wb.state.layout is None:
                time.sleep(0.01)
            length = wb.state.layout.length
            latencies, plans = [], []
            for k in range(repeats):
                t0 = time.perf_counter()
                wb.state.set_params(window=9 + 2 * (k % 2), sag_limit=0.005 + 0.001 * (k % 3))
                while wb.layout_shown_at < t0:
                    time.sleep(0.0005)
                latencies.append(wb.layout_shown_at - t0)
                plans.append(wb.state.layout.plan_s)
                time.sleep(0.02)
        finally:
            wb.stop()
    lat = sorted(latencies)
    return {
        "shape_length_m": round(length, 3),
        "latency_median_s": statistics.median(lat),
        "latency_p95_s": lat[int(0.95 * (len(lat) - 1))],
        "latency_max_s": lat[-1],
        "plan_median_s": statistics.median(plans),
    }


def _wait_for(predicate, timeout_s: float) -> None:
    deadline = time.monotonic() + timeout_s
    while not predicate():
        if time.monotonic() > deadline:
            raise TimeoutError(f"no result within {timeout_s:g} s")
        time.sleep(0.01)


def bench_simulator_alone(config: ClipRunConfig) -> dict:
    """The clip-fixing run with no server and no browser: the simulator's own speed."""
    source = LiveSource(clip_fixing_producer(config), "alone", paced=False)
    t0 = time.perf_counter()
    _wait_for(lambda: source.finished, 600.0)
    if source.error:
        return {"error": source.error}
    rec = source.recording()
    return {
        "frames": len(rec),
        "sim_s": rec.duration,
        "wall_s_with_setup": time.perf_counter() - t0,
        "real_time_factor": source.real_time_factor,
    }


def bench_playback(
    seconds: float, arms: str | None = "collision", fixed_dpr: float | None = None
) -> dict:
    """Scene updates per second that reach the browser while a recorded / synthetic run plays.

    ``fixed_dpr`` opens the page with viser's ``?fixedDpr=`` (canvas pixels per CSS pixel);
    None keeps viser's own adaptive resolution.
    """
    from playwright.sync_api import sync_playwright

    executable = chromium_executable()
    if executable is None:
        return {"error": "Debian chromium is not installed"}
    rows = {}
    with tempfile.TemporaryDirectory() as sessions:
        wb = Workbench(port=0, sessions_dir=sessions, arm_detail=arms).start()
        try:
            wb.state.set_shape(one_metre_shape(), "drawn")
            _wait_for(lambda: wb.state.layout is not None, 30.0)
            layout = wb.state.layout
            recording = synthetic_recording(layout)
            with sync_playwright() as pw:
                browser = pw.chromium.launch(executable_path=executable, args=list(CHROMIUM_ARGS))
                page = browser.new_page(viewport={"width": 1280, "height": 800})
                page.add_init_script(_RENDER_COUNT_JS)
                query = "" if fixed_dpr is None else f"?fixedDpr={fixed_dpr:g}"
                page.goto(f"http://127.0.0.1:{wb.port}/{query}")
                page.get_by_text("Execution", exact=True).first.wait_for(timeout=60_000)
                page.wait_for_timeout(3000)  # first draw and shader compilation
                rows["recorded"] = _measure_playback(
                    wb, page, ReplaySource(recording, "recorded"), seconds)
                producer = frames_producer(lambda: synthetic_frames(layout))
                rows["synthetic"] = _measure_playback(
                    wb, page, LiveSource(producer, "synthetic"), seconds)
                browser.close()
        finally:
            wb.stop()
    return {
        "arms": arms,
        "fixed_dpr": fixed_dpr,
        "updates_per_s": min(r["browser_updates_per_s"] for r in rows.values()),
        "renders_per_s": min(r["browser_renders_per_s"] for r in rows.values()),
        **rows,
    }


def _measure_playback(wb: Workbench, page, source, seconds: float) -> dict:
    """Play ``source`` at 1x for ``seconds`` and count what the page received and drew."""
    wb.state.set_source(source)
    wb.state.set_speed(1.0)
    wb.state.set_playing(True)
    page.wait_for_timeout(500)
    shown0, t0 = wb.frames_shown, time.perf_counter()
    clears0 = page.evaluate("window.__clipwrightClears")
    counts = page.evaluate(_COUNT_JS, int(seconds * 1000))
    wall = time.perf_counter() - t0
    clears = page.evaluate("window.__clipwrightClears") - clears0
    wb.state.set_playing(False)
    return {
        "run_frames_per_sim_s": 30.0,
        "server_frames_per_s": (wb.frames_shown - shown0) / wall,
        "browser_updates_per_s": counts["updates"] / wall,
        "browser_renders_per_s": clears / wall,
        "browser_animation_frames_per_s": counts["animation_frames"] / wall,
    }


def bench_streaming(seconds: float, arms: str, config: ClipRunConfig, camera: bool) -> dict:
    """Scene updates per second counted in the browser while the clip-fixing run streams."""
    from playwright.sync_api import sync_playwright

    executable = chromium_executable()
    if executable is None:
        return {"error": "Debian chromium is not installed"}
    with tempfile.TemporaryDirectory() as sessions:
        wb = Workbench(port=0, sessions_dir=sessions, arm_detail=arms, clip_run=config).start()
        try:
            with sync_playwright() as pw:
                browser = pw.chromium.launch(executable_path=executable, args=list(CHROMIUM_ARGS))
                page = browser.new_page(viewport={"width": 1280, "height": 800})
                messages = []
                page.on(
                    "websocket", lambda ws: ws.on("framereceived", lambda _: messages.append(1))
                )
                page.goto(f"http://127.0.0.1:{wb.port}/")
                page.get_by_text("Execution", exact=True).first.wait_for(timeout=60_000)
                page.wait_for_timeout(3000)  # first draw and shader compilation
                wb.state.set_camera(camera)
                wb.state.request(Request("start_run", None, CLIP_FIXING_RUN))
                _wait_for(lambda: wb.state.source is not None, 10.0)
                source = wb.state.source
                _wait_for(lambda: source.count() > 0 or source.finished, 120.0)
                shown0, msg0, t0 = wb.frames_shown, len(messages), time.perf_counter()
                sim0 = source.frame(source.count() - 1).t
                counts = page.evaluate(_COUNT_JS, int(seconds * 1000))
                wall = time.perf_counter() - t0
                shown, msgs = wb.frames_shown - shown0, len(messages) - msg0
                sim = source.frame(source.count() - 1).t - sim0
                finished_early = source.finished
                rtf = source.real_time_factor
                browser.close()
        finally:
            wb.stop()
    return {
        "arms": arms,
        "camera": camera,
        "run_frames_per_sim_s": config.frame_rate_hz,
        "window_s": wall,
        "run_finished_in_window": finished_early,
        "sim_s_in_window": sim,
        "sim_real_time_factor": rtf,
        "server_frames_per_s": shown / wall,
        "browser_updates_per_s": counts["updates"] / wall,
        "browser_animation_frames_per_s": counts["animation_frames"] / wall,
        "websocket_messages_per_s": msgs / wall,
    }


def main() -> None:
    """Run the benchmarks and print tables (or JSON)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--repeats", type=int, default=40, help="parameter changes to time")
    parser.add_argument("--seconds", type=float, default=5.0, help="streaming window [s]")
    parser.add_argument(
        "--arms", nargs="+", default=["collision", "visual"], choices=("visual", "collision")
    )
    parser.add_argument("--frame-rate", type=float, default=100.0, help="run frames per sim s")
    parser.add_argument("--camera", action="store_true", help="overhead camera image on")
    parser.add_argument(
        "--playback-only", action="store_true", help="only the playback measurement (fast)"
    )
    parser.add_argument(
        "--dpr",
        type=float,
        default=None,
        help="open the page with viser's ?fixedDpr= (default: adaptive)",
    )
    args = parser.parse_args()
    config = ClipRunConfig(frame_rate_hz=args.frame_rate)
    # Other processes on the machine slow everything here: say how busy it was.
    result = {"load_average_1min_before": os.getloadavg()[0]}
    playback = bench_playback(args.seconds, fixed_dpr=args.dpr)
    result["updates_per_s"] = playback.get("updates_per_s")
    result["renders_per_s"] = playback.get("renders_per_s")
    result["playback"] = playback
    if not args.playback_only:
        result["latency"] = bench_latency(args.repeats)
        result["simulator_alone"] = bench_simulator_alone(config)
        result["streaming"] = [
            bench_streaming(args.seconds, a, config, args.camera) for a in args.arms
        ]
    result["load_average_1min_after"] = os.getloadavg()[0]
    if args.json:
        print(json.dumps(result, indent=1))
        return
    print(
        f"machine load (1 min average) {result['load_average_1min_before']:.1f} before, "
        f"{result['load_average_1min_after']:.1f} after, on {os.cpu_count()} cores"
    )
    print("scene updates reaching the browser while a run plays at 1x (coarse arms)")
    _print_rows({k: v for k, v in playback.items() if not isinstance(v, dict)})
    for kind in ("recorded", "synthetic"):
        if kind in playback:
            print(f"  {kind} run")
            _print_rows(playback[kind])
    if args.playback_only:
        return
    print("layout update latency (1 m shape, parameter change -> scene edits sent)")
    for key, value in result["latency"].items():
        print(
            f"  {key:<26} {value * 1e3:8.1f} ms" if key.endswith("_s") else f"  {key:<26} {value}"
        )
    print("the clip-fixing run alone (no server, no browser)")
    _print_rows(result["simulator_alone"])
    for row in result["streaming"]:
        print(f"scene updates reaching the browser while the run streams ({row.get('arms')} arms)")
        _print_rows(row)


def _print_rows(values: dict) -> None:
    for key, value in values.items():
        print(f"  {key:<32} {value:8.2f}" if isinstance(value, float) else f"  {key:<32} {value}")


if __name__ == "__main__":
    main()
