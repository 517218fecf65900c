"""Workbench speed: slider change → new mesh sent, and animation frame rate during playback.

    python benchmarks/workbench.py [--changes 20] [--seconds 4] [--browser]

Prints, measured in this run:
- the median time from a CCM slider change to the new mesh being queued on the
  websocket (target ≤ 300 ms), and the same work done the naive way (rebuild,
  export GLB with trimesh, send with ``scene.add_glb``) as a peer ratio;
- the playback frame rate of a DSNM animation (target ≥ 25 frames/s), and the
  per-frame cost of our pose-only updates against re-sending every link's
  geometry each frame (the peer).
With ``--browser`` a headless chromium tab is connected so messages really go out.
"""
from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")


def _connect_browser(url: str):
    from playwright.sync_api import sync_playwright
    from _apputil import CHROMIUM_ARGS
    pw = sync_playwright().start()
    b = pw.chromium.launch(executable_path="/usr/bin/chromium", args=CHROMIUM_ARGS)
    page = b.new_page()
    page.goto(url)
    page.get_by_role("tab", name="Designer").wait_for()
    return pw, b


def bench_slider(app, changes: int) -> None:
    from workbench import bridge
    d = app.designer
    if not d.available:
        print("slider → mesh: geometry.ccm not available; skipped")
        return
    s = d.sliders["rt_mm"]
    base = float(s.value)
    times, naive = [], []
    for i in range(changes):
        n0 = d.mesh_version
        t0 = time.perf_counter()
        s.value = round(base - 0.05 * (i % 2 + 1), 3)  # a real change; runs the GUI callback
        while d.mesh_version == n0:
            time.sleep(0.0005)
            if time.perf_counter() - t0 > 30:
                break
        times.append(time.perf_counter() - t0)
        if d.last_error:
            print(f"slider → mesh: design refused ({d.last_error}); benchmark invalid")
            return
        # peer on the same design: rebuild + GLB export + add_glb
        design = bridge.design_from_ui(d.kind.value, d.values())
        t1 = time.perf_counter()
        solid = bridge.ccm_module().build_solid(design)
        glb = solid.export_bytes(".glb")
        app.server.scene.add_glb("/bench/glb", glb, visible=False)
        app.server.flush()
        naive.append(time.perf_counter() - t1)
    med, med_n = statistics.median(times), statistics.median(naive)
    print(f"slider → mesh sent: median {med * 1e3:.1f} ms over {changes} changes "
          f"(target 300 ms: ratio {med / 0.300:.2f}; ≤ 1 meets it)")
    print(f"  peer (rebuild + trimesh GLB + add_glb): median {med_n * 1e3:.1f} ms; ours / peer = {med / med_n:.2f}")


def bench_playback(app, seconds: float) -> None:
    import numpy as np
    from _apputil import wait_until
    from workbench.panels.dsnm import PLAYBACK_FPS
    p = app.dsnm
    if not p.available:
        print("playback: solvers.dsnm not available; skipped")
        return
    p.cycles.value = 1
    job = p.run()
    wait_until(lambda: job.finished, "the DSNM job", 600)
    if job.state.value != "done":
        print(f"playback: the DSNM run failed: {job.error}")
        return
    wait_until(lambda: p.anim is not None, "the animation")
    p.speed.value = 0.1
    p.set_playing(True)
    n0, t0 = p.frames_shown, time.perf_counter()
    time.sleep(seconds)
    fps = (p.frames_shown - n0) / (time.perf_counter() - t0)
    p.set_playing(False)
    print(f"playback: {fps:.1f} frames/s during playback (target 25: ratio {fps / 25:.2f}; ≥ 1 meets it; "
          f"loop rate cap {PLAYBACK_FPS:.0f}/s)")
    # per-frame cost: pose-only updates vs re-sending link geometry
    anim = p.anim
    n = 200
    t1 = time.perf_counter()
    for i in range(n):
        p._apply_frame(i % len(anim.t_s))
    ours = (time.perf_counter() - t1) / n
    sc = app.server.scene
    t2 = time.perf_counter()
    for i in range(n):
        f = i % len(anim.t_s)
        with app.server.atomic():
            for k, seg in enumerate(anim.link_segments_m):
                R = bridge_rot(anim.wxyz[f, k])
                pts = (seg @ R.T) + anim.pos_m[f, k]
                sc.add_line_segments(f"/bench/link{k}", pts[None], colors=(0, 0, 0), line_width=4.0, visible=False)
    peer = (time.perf_counter() - t2) / n
    print(f"  per frame: pose updates {ours * 1e3:.2f} ms (max {1 / ours:.0f} frames/s); peer (re-send geometry) "
          f"{peer * 1e3:.2f} ms; ours / peer = {ours / peer:.2f}")


def bridge_rot(q):
    import numpy as np
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--changes", type=int, default=20)
    ap.add_argument("--seconds", type=float, default=4.0)
    ap.add_argument("--browser", action="store_true", help="connect a headless chromium tab")
    args = ap.parse_args()
    from _apputil import copy_examples, free_port
    from workbench.app import WorkbenchApp
    with tempfile.TemporaryDirectory() as tmp:
        folder = copy_examples(Path(tmp) / "sessions")
        app = WorkbenchApp(folder / "benchtop-csa40.json", port=free_port(), autosave=False)
        pw = b = None
        try:
            if args.browser:
                pw, b = _connect_browser(app.url)
            bench_slider(app, args.changes)
            bench_playback(app, args.seconds)
        finally:
            if b is not None:
                b.close()
                pw.stop()
            app.stop()


if __name__ == "__main__":
    main()
