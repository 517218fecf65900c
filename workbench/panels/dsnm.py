"""DSNM tab: run the Dynamic Spar Numerical Model on the wing as a background job; when it
is done, animate the wing in 3D (play, pause, scrub, speed, loop over the steady cycle,
phase labels A–D) with plots of joint angles and tip motion and the objectives f1–f4."""
from __future__ import annotations

import threading
import time
from typing import TYPE_CHECKING, Optional

import numpy as np
import viser.uplot as uplot

from .. import bridge

if TYPE_CHECKING:  # pragma: no cover
    from ..app import WorkbenchApp
    from ..jobs import Job

WINGFE_INTRO = ("Spars as co-rotational beams with the CCM as a nonlinear joint (Ch. 6); its objectives "
                "appear beside the DSNM's.")

PLAYBACK_FPS = 40.0  # scene updates per second while playing (target ≥ 25 frames/s)


class DsnmPanel:
    """Owns the run controls, the playback thread and the ``/wing/anim`` scene nodes.

    ``frame`` is the index shown; ``frames_shown`` counts frames pushed to the scene.
    """

    def __init__(self, app: "WorkbenchApp") -> None:
        self.app = app
        gui = app.server.gui
        self.available = bridge.dsnm_module() is not None and bridge.wing_module() is not None
        self.cycles = gui.add_number("Cycles", initial_value=6, min=1, max=200, step=1)
        self.run_btn = gui.add_button("Run DSNM", icon=None)
        self.cancel_btn = gui.add_button("Cancel run", color="red", disabled=True)
        self.objectives = gui.add_markdown("No run yet." if self.available else
                                           "The DSNM solver is not available in this build.")
        if not self.available:
            self.run_btn.disabled = True
        with gui.add_folder("Wing FE (beams)", expand_by_default=False):
            self.wingfe_btn = gui.add_button("Run wing FE", disabled=not bridge.wingfe_available())
            self.wingfe_md = gui.add_markdown(WINGFE_INTRO)
        self.wingfe_job: Optional["Job"] = None
        with gui.add_folder("Animation"):
            self.play_btn = gui.add_button("Play", disabled=True)
            self.frame_slider = gui.add_slider("Frame", min=0, max=1, step=1, initial_value=0, disabled=True)
            self.speed = gui.add_slider("Speed (× real time)", min=0.02, max=2.0, step=0.01, initial_value=0.1)
            self.loop = gui.add_checkbox("Loop the steady cycle", initial_value=True)
            self.frame_md = gui.add_markdown("")
        self.plots_folder = gui.add_folder("Plots")
        self.plot_angles = None
        self.plot_tip = None
        self.anim: Optional[bridge.Animation] = None
        self.job: Optional["Job"] = None
        self.frame = 0
        self.frames_shown = 0
        self.playing = False
        self._pos = 0.0
        self._link_handles: list = []
        self._marker_handles: list = []
        self._label = None
        self._stop = threading.Event()
        self._anim_lock = threading.RLock()
        self._thread = threading.Thread(target=self._playback, name="playback", daemon=True)
        self._thread.start()
        self.run_btn.on_click(lambda _: self.run())
        self.cancel_btn.on_click(lambda _: self.cancel())
        self.wingfe_btn.on_click(lambda _: self.run_wingfe())
        self.play_btn.on_click(lambda _: self.toggle_play())
        self.frame_slider.on_update(self._on_scrub)
        self.speed.on_update(lambda _: None if app.applying else app.set_ui(playback_speed=float(self.speed.value)))
        self.loop.on_update(lambda _: None if app.applying else app.set_ui(loop=bool(self.loop.value)))
        self.cycles.on_update(self._on_cycles)

    # ------------------------------------------------------------------ session
    def load(self, session) -> None:
        self.cycles.value = int(session.dsnm.get("cycles", 6))
        self.speed.value = float(min(2.0, max(0.02, session.ui.get("playback_speed", 0.1))))
        self.loop.value = bool(session.ui.get("loop", True))
        self.set_playing(False)
        wref = session.results.get("wingfe")
        if wref is not None:
            self.show_wingfe(wref.get("summary"))
        else:
            self.wingfe_md.content = WINGFE_INTRO
        ref = session.results.get("dsnm")
        if ref is None:
            self._clear_animation()
            self.objectives.content = "No run yet." if self.available else self.objectives.content
            return
        try:
            self.show_result(self.app.store.result_path(ref["file"]), ref.get("summary", {}))
        except Exception as e:  # a damaged result file must not stop the session from opening
            self._clear_animation()
            self.objectives.content = f"**The saved run could not be read:** {e}"

    def _on_cycles(self, _) -> None:
        if self.app.applying:
            return
        try:
            n = int(self.cycles.value)
        except (TypeError, ValueError):
            return
        if 1 <= n <= 200:
            self.app.update_session(dsnm={**self.app.session.dsnm, "cycles": n})

    # ------------------------------------------------------------------ run
    def run(self, cycles: Optional[int] = None, result: Optional[tuple] = None) -> Optional["Job"]:
        """Start a DSNM job on the current wing (refused while one is running).

        cycles: default the Cycles box; result: (path, relative reference) to save the
        run to (default a fresh file under results/), e.g. a study design's cache file.
        """
        wing = self._wing_if_free(self.job, "A run is in progress", "cancel it or wait for it to finish")
        if wing is None:
            return None
        cycles = int(self.cycles.value) if cycles is None else int(cycles)
        path, rel = result if result is not None else self.app.store.new_result_file(
            self.app.store.current.name if self.app.store.current is not None else "untitled", "dsnm")
        self.objectives.content = f"Running {cycles} cycles…"
        self.cancel_btn.disabled = False
        self.run_btn.disabled = True

        def done(job: "Job") -> None:
            self.cancel_btn.disabled = True
            self.run_btn.disabled = False
            if job.state.value != "done":
                self.objectives.content = f"**Run {job.state.value}:** {job.error}"
                if path.exists() and job.state.value != "done":
                    path.unlink()
                return
            summary = job.result
            results = {**self.app.session.results, "dsnm": {"kind": "dsnm", "file": rel, "summary": summary}}
            self.app.update_session(results=results)
            self.show_result(path, summary)
            self.app.show_view("Wing")
            self.set_playing(True)

        self.job = self.app.submit(bridge.run_dsnm_job, wing, cycles, str(path), name=f"DSNM, {cycles} cycles",
                                   on_done=done)
        return self.job

    def _wing_if_free(self, job: Optional["Job"], busy: str, hint: str) -> Optional[dict]:
        """The session's wing if ``job`` is not running and a wing is chosen; else notify and None."""
        if job is not None and not job.finished:
            self.app.notify(busy, hint, color="yellow")
            return None
        wing = self.app.session.wing
        if wing is None:
            self.app.notify("No wing", "choose a wing layout in the Wing tab first", color="yellow")
        return wing

    def run_wingfe(self, cycles: Optional[int] = None) -> Optional["Job"]:
        """Start the dynamic wing FE model on the current wing as a background job (Cycles box)."""
        wing = self._wing_if_free(self.wingfe_job, "A wing FE run is in progress", "wait for it to finish")
        if wing is None:
            return None
        cycles = int(self.cycles.value) if cycles is None else int(cycles)
        self.wingfe_md.content = f"Running the wing FE for {cycles} cycles…"
        self.wingfe_btn.disabled = True

        def done(job: "Job") -> None:
            self.wingfe_btn.disabled = False
            if job.state.value != "done":
                self.wingfe_md.content = f"**Wing FE run {job.state.value}:** {job.error}"
                return
            self.store_wingfe(wing, job.result)
            self.show_wingfe(job.result)

        self.wingfe_job = self.app.submit(bridge.run_wingfe_job, wing, cycles, name=f"wing FE, {cycles} cycles",
                                          on_done=done)
        return self.wingfe_job

    def store_wingfe(self, wing: dict, summary: dict) -> None:
        """Keep a wing FE summary in the session: ``results.wingfe`` → a JSON file under results/
        (the session holds result files by reference) with the summary and the digest of the
        wing it was computed for."""
        from solvers.io import atomic_write_json
        summary = {**summary, "wing_sha256": bridge.wing_digest(wing)}
        path, rel = self.app.store.new_result_file(
            self.app.store.current.name if self.app.store.current is not None else "untitled", "wingfe", ".json")
        atomic_write_json(path, summary)
        old = self.app.session.results.get("wingfe")
        self.app.update_session(results={**self.app.session.results,
                                         "wingfe": {"kind": "wingfe", "file": rel, "summary": summary}})
        if old is not None and old.get("file") != rel:
            try:
                self.app.store.result_path(old["file"]).unlink(missing_ok=True)
            except (ValueError, OSError):
                pass

    def show_wingfe(self, summary: Optional[dict]) -> None:
        """The wing FE objectives beside the last DSNM run's (Table 6.3 style); says so when the
        summary belongs to another wing than the session's."""
        if summary is None:
            return
        dsnm = self.app.session.results.get("dsnm", {}).get("summary")
        md = bridge.comparison_markdown(dsnm, summary)
        dig = summary.get("wing_sha256")
        if dig is not None and self.app.session.wing is not None and dig != bridge.wing_digest(self.app.session.wing):
            md += "\n\n*(computed for an earlier version of the wing; run again for the current one)*"
        self.wingfe_md.content = md

    def cancel(self) -> None:
        if self.job is not None and not self.job.finished:
            self.job.cancel(wait=False)

    # ------------------------------------------------------------------ result display
    def show_result(self, npz_path, summary: dict) -> None:
        anim = bridge.load_animation(npz_path)
        with self._anim_lock:
            self._clear_animation()
            self.anim = anim
            sc = self.app.server.scene
            self._link_handles = []
            for k, seg in enumerate(anim.link_segments_m):
                fr = sc.add_frame(f"/wing/anim/link{k}", show_axes=False)
                sc.add_line_segments(f"/wing/anim/link{k}/rod", seg[None], colors=anim.link_colors[k],
                                     line_width=4.0)
                self._link_handles.append(fr)
            for m, (k, off) in enumerate(anim.cj_marks):
                sc.add_box(f"/wing/anim/link{k}/cj{m}", dimensions=(0.0127, 0.02, 0.0127), color=(230, 80, 60),
                           position=off)
            self._label = sc.add_label("/wing/anim/phase", "A", position=tuple(anim.label_pos_m))
            self._static_visible(False)
            n = len(anim.t_s)
            self.frame_slider.max = n - 1
            self.frame_slider.disabled = False
            self.play_btn.disabled = False
            self._pos = float(anim.loop_start)
            self._apply_frame(anim.loop_start)
        self.objectives.content = bridge.objectives_markdown(summary, anim)
        self._plots(anim)

    def _static_visible(self, visible: bool) -> None:
        """Hide the static (driver angle 0) wing while the animated one is shown."""
        self.app.wing.set_static_visible(visible)

    def _plots(self, anim) -> None:
        x = anim.cycle_frac
        if self.plot_angles is not None:
            self.plot_angles.remove()
            self.plot_tip.remove()
        gui = self.app.server.gui
        series_a = [uplot.Series(label="t / T")]
        data_a = [x]
        colors = ["#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b"]
        for k, (name, y) in enumerate(anim.angle_series.items()):
            series_a.append(uplot.Series(label=name, stroke=colors[k % len(colors)], width=1.5))
            data_a.append(y)
        series_t = [uplot.Series(label="t / T")]
        data_t = [x]
        for k, (name, y) in enumerate(anim.tip_series.items()):
            series_t.append(uplot.Series(label=name, stroke=colors[k % len(colors)], width=1.5))
            data_t.append(y)
        with self.plots_folder:
            self.plot_angles = gui.add_uplot(tuple(np.asarray(d, dtype=float) for d in data_a), tuple(series_a),
                                             title="Joint angles over the steady cycle (°)", aspect=1.6,
                                             scales={"x": {"time": False}})
            self.plot_tip = gui.add_uplot(tuple(np.asarray(d, dtype=float) for d in data_t), tuple(series_t),
                                          title="Tip relative to root (% of R)", aspect=1.6,
                                          scales={"x": {"time": False}})

    def _clear_animation(self) -> None:
        with self._anim_lock:
            for h in self._link_handles:
                h.remove()
            self._link_handles = []
            if self._label is not None:
                self._label.remove()
                self._label = None
            self.anim = None
            self.playing = False
            self.play_btn.label = "Play"
            self.play_btn.disabled = True
            self.frame_slider.disabled = True
            self.frame_md.content = ""
            try:
                self._static_visible(True)
            except AttributeError:
                pass

    # ------------------------------------------------------------------ playback
    def set_playing(self, playing: bool) -> None:
        self.playing = bool(playing) and self.anim is not None
        self.play_btn.label = "Pause" if self.playing else "Play"

    def toggle_play(self) -> None:
        self.set_playing(not self.playing)

    def _on_scrub(self, event) -> None:
        if self.anim is None or getattr(event, "client", None) is None:
            return  # our own slider updates during playback
        with self._anim_lock:
            self._pos = float(self.frame_slider.value)
            self._apply_frame(int(self.frame_slider.value), update_slider=False)

    def _apply_frame(self, i: int, update_slider: bool = True) -> None:
        anim = self.anim
        if anim is None:
            return
        i = int(min(max(i, 0), len(anim.t_s) - 1))
        with self.app.server.atomic():
            for k, h in enumerate(self._link_handles):
                h.position = anim.pos_m[i, k]
                h.wxyz = anim.wxyz[i, k]
            if self._label is not None:
                self._label.text = f"phase {anim.phase[i]}"
        self.frame = i
        self.frames_shown += 1
        if update_slider:
            self.frame_slider.value = i
        self.frame_md.content = (f"Frame {i} / {len(anim.t_s) - 1} · t = {anim.t_s[i]:.4f} s · "
                                 f"cycle {anim.cycle_index[i] + 1} · **phase {anim.phase[i]}**")

    def step(self, dt_s: float) -> None:
        """Advance playback by ``dt_s`` of wall time (called by the playback thread)."""
        anim = self.anim
        if anim is None or not self.playing:
            return
        with self._anim_lock:
            adv = float(self.speed.value) * dt_s / anim.dt_s
            self._pos += adv
            lo, hi = (anim.loop_start, anim.loop_end) if self.loop.value else (0, len(anim.t_s) - 1)
            if self._pos > hi:
                if self.loop.value:
                    self._pos = lo + (self._pos - lo) % max(1, hi - lo)
                else:
                    self._pos = hi
                    self.set_playing(False)
            if self._pos < lo and self.loop.value:
                self._pos = lo
            self._apply_frame(int(self._pos))

    def _playback(self) -> None:
        period = 1.0 / PLAYBACK_FPS
        last = time.perf_counter()
        while not self._stop.is_set():
            now = time.perf_counter()
            dt, last = now - last, now
            try:
                self.step(dt)
            except Exception:  # a client leaving mid-update must not kill playback
                pass
            self._stop.wait(max(0.0, period - (time.perf_counter() - now)))

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(5.0)
