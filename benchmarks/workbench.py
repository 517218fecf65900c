"""Workbench speed: slider change → new mesh sent, and the full wing's animation frame rate.

    python benchmarks/workbench.py [--changes 20] [--seconds 4] [--browser]

Prints, measured in this run, on the GA10-41 full-wing session (membrane, tubes, trails):
- the median time from a CCM slider change to the new mesh being queued on the
  websocket (target ≤ 100 ms), and the same work done the naive way (rebuild,
  export GLB with trimesh, send with ``scene.add_glb``) as a peer ratio;
- the playback frame rate of the full wing with membrane (target ≥ 30 frames/s): frames
  sent per second by the server and, with ``--browser``, frames the headless chromium tab
  drew per second (requestAnimationFrame) while it played and with the wing paused (each
  once the tab has digested the run's geometry: a settled rate), the CPU the chromium processes
  spent per frame it drew (the GPU process is the software WebGL rasteriser, the renderer runs the
  page's JavaScript), and both again with the wing hidden but still updated every frame (what
  handling the updates costs without drawing them); and the server CPU per frame of our updates
  (the batched tube mesh's instance poses, the membrane's vertices, the CJ frames' poses) against
  re-sending every tube and the membrane each frame (the peer).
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
    return pw, b, page


def _settled_raf(page, timeout_s: float = 60.0) -> float:
    """The tab's requestAnimationFrame rate once it has digested the scene just sent: 2 s windows
    until two in a row agree within 25 % (a GPU-less chromium needs several seconds after a new
    run's geometry; measuring at once reads that backlog, not the drawing)."""
    t0, last = time.perf_counter(), page.evaluate(_RAF_JS, 2000)
    while time.perf_counter() - t0 < timeout_s:
        r = page.evaluate(_RAF_JS, 2000)
        if abs(r - last) <= 0.25 * max(r, last):
            return r
        last = r
    return last


def _chromium_cpu_s() -> dict:
    """CPU seconds (user + system) so far of the chromium processes this process started, by kind
    ("gpu": the software WebGL rasteriser; "renderer": the page; "other")."""
    try:
        import psutil
    except ImportError:
        return {}
    out: dict = {}
    for c in psutil.Process().children(recursive=True):
        try:
            cl, t = " ".join(c.cmdline()), c.cpu_times()
        except psutil.Error:
            continue
        if "chrom" not in cl:
            continue
        kind = "gpu" if "--type=gpu" in cl else "renderer" if "--type=renderer" in cl else "other"
        out[kind] = out.get(kind, 0.0) + t.user + t.system
    return out


def _raf_and_cpu(page, seconds: float) -> tuple[float, dict]:
    """(frames/s the tab drew over ``seconds``, chromium CPU ms per drawn frame by process kind)."""
    c0, t0 = _chromium_cpu_s(), time.perf_counter()
    raf = page.evaluate(_RAF_JS, int(seconds * 1000))
    c1, n = _chromium_cpu_s(), raf * (time.perf_counter() - t0)
    return raf, {k: (c1[k] - c0.get(k, 0.0)) / max(n, 1.0) * 1e3 for k in c1}


def _load() -> str:
    return "load average " + " ".join(open("/proc/loadavg").read().split()[:3])


_RAF_JS = """(ms) => new Promise(res => { let n = 0; const t0 = performance.now();
  function f() { n++; if (performance.now() - t0 < ms) requestAnimationFrame(f); else res(n * 1000 / (performance.now() - t0)); }
  requestAnimationFrame(f); })"""


def bench_slider(app, changes: int) -> None:
    from workbench import bridge
    d = app.designer
    if not d.available:
        print("slider → mesh: geometry.ccm not available; skipped")
        return
    s = d.sliders["rt_mm"]
    base = float(s.value)
    times, naive, cpu = [], [], []
    for i in range(changes):
        n0 = d.mesh_version
        t0 = time.perf_counter()
        c0 = time.process_time()
        s.value = round(base - 0.05 * (i % 2 + 1), 3)  # a real change; runs the GUI callback
        while d.mesh_version == n0:
            time.sleep(0.0005)
            if time.perf_counter() - t0 > 30:
                break
        times.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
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
          f"(target 100 ms: ratio {med / 0.100:.2f}; ≤ 1 meets it)")
    print(f"  process CPU time per change: median {statistics.median(cpu) * 1e3:.1f} ms (the wall time above "
          f"includes waiting for a core on a shared machine)")
    print(f"  peer (rebuild + trimesh GLB + add_glb): median {med_n * 1e3:.1f} ms; ours / peer = {med / med_n:.2f}")


def bench_playback(app, seconds: float, page=None) -> None:
    from _apputil import wait_until
    from workbench.panels.dsnm import PLAYBACK_FPS
    p = app.dsnm
    if not p.available:
        print("playback: solvers.dsnm not available; skipped")
        return
    job = p.run(cycles=1)
    wait_until(lambda: job.finished, "the DSNM job", 900)
    if job.state.value != "done":
        print(f"playback: the DSNM run failed: {job.error}")
        return
    wait_until(lambda: p.anim is not None, "the animation")
    wv = app.views["wing"]
    assert wv._membrane is not None, "the full wing has a membrane"
    p.speed.value = 0.1
    paused = None
    if page is not None:
        p.set_playing(False)
        paused = _settled_raf(page)
    p.set_playing(True)
    if page is not None:
        time.sleep(1.0)
        _settled_raf(page)
    n0, t0 = p.frames_shown, time.perf_counter()
    raf, cpu = _raf_and_cpu(page, seconds) if page is not None else (None, None)
    if page is None:
        time.sleep(seconds)
    dt = time.perf_counter() - t0
    fps = (p.frames_shown - n0) / dt
    hidden = None
    if page is not None:               # the wing hidden, its updates still sent: the cost of handling them
        wv.set_visible(False)
        _settled_raf(page)
        hidden = _raf_and_cpu(page, seconds)
        wv.set_visible(True)
    p.set_playing(False)
    print(f"playback, full GA10-41 wing with membrane ({wv.anim.pos_m.shape[1]} links × 2 wings, "
          f"{wv._membrane_v.shape[1]} membrane vertices): {fps:.1f} frames/s sent (target 30: ratio {fps / 30:.2f}; "
          f"≥ 1 meets it; loop cap {PLAYBACK_FPS:.0f}/s)")
    if raf is not None:
        def ms(c: dict) -> str:
            return ", ".join(f"{k} {v:.0f}" for k, v in sorted(c.items()))
        print(f"  headless chromium (software WebGL) drew {raf:.1f} frames/s while it played (target 30: ratio "
              f"{raf / 30:.2f}) and {paused:.1f} frames/s with the same wing paused (nothing to redraw); {_load()}")
        print(f"  chromium CPU per drawn frame while playing, ms: {ms(cpu)} (30 frames/s needs each ≤ 33)")
        print(f"  wing hidden, its updates still sent: {hidden[0]:.1f} frames/s; chromium CPU per drawn frame, ms: "
              f"{ms(hidden[1])}")
    print(f"  scene messages per frame: the tube mesh's instance positions + orientations "
          f"({len(wv.tube_instances)} instances) + membrane vertices + {len(wv._posed)} CJ frames × 2 "
          f"(position, orientation)")
    # per-frame cost: batched pose updates vs re-sending every tube and the membrane
    anim = wv.anim
    n = 100
    t1 = time.process_time()
    for i in range(n):
        p._apply_frame(i % len(anim.t_s))
    ours = (time.process_time() - t1) / n
    sc = app.server.scene
    from workbench.views.meshes import tube_y
    t2 = time.process_time()
    for i in range(n):
        f = i % len(anim.t_s)
        with app.server.atomic():
            for k, seg in enumerate(anim.link_segments_m):
                R = bridge_rot(anim.wxyz[f, k])
                v, fc = tube_y(float(seg[0, 1]), float(seg[1, 1]), 0.002)
                sc.add_mesh_simple(f"/bench/link{k}", (v @ R.T + anim.pos_m[f, k]).astype("float32"), fc,
                                   visible=False)
            sc.add_mesh_simple("/bench/membrane", wv._membrane_v[f], wv._membrane.faces, visible=False)
    peer = (time.process_time() - t2) / n
    print(f"  per frame, server CPU: our updates {ours * 1e3:.2f} ms (max {1 / ours:.0f} frames/s); peer (re-send "
          f"geometry) {peer * 1e3:.2f} ms; ours / peer = {ours / peer:.2f}")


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
    ap.add_argument("--slider-only", action="store_true", help="skip the playback part (no DSNM run)")
    args = ap.parse_args()
    from _apputil import copy_examples, free_port
    from workbench.app import WorkbenchApp
    with tempfile.TemporaryDirectory() as tmp:
        folder = copy_examples(Path(tmp) / "sessions")
        app = WorkbenchApp(folder / "ga10-41-wing.json", port=free_port(), autosave=False)
        pw = b = page = None
        try:
            if args.browser:
                pw, b, page = _connect_browser(app.url)
            bench_slider(app, args.changes)
            if not args.slider_only:
                bench_playback(app, args.seconds, page)
        finally:
            if b is not None:
                b.close()
                pw.stop()
            app.stop()


if __name__ == "__main__":
    main()
