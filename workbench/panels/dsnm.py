"""DSNM tab: run the Dynamic Spar Numerical Model on the wing as a background job; when it
is done, animate the wing in 3D (play, pause, scrub, speed, loop over the steady cycle,
phase labels A–D) with plots of joint angles and tip motion and the objectives f1–f4."""
from __future__ import annotations

import threading
import time
from pathlib import Path
from typing import TYPE_CHECKING, Optional

import numpy as np
import viser.uplot as uplot

from .. import bridge
from ..session import SESSION_FIELDS
from ..views.wing import COLOR_QUANTITIES

if TYPE_CHECKING:  # pragma: no cover
    from ..app import PanelContext
    from ..jobs import Job

WINGFE_INTRO = ("Spars as co-rotational beams with the CCM as a nonlinear joint (Ch. 6); its objectives "
                "appear beside the DSNM's.")

PLAYBACK_FPS = 40.0  # scene updates per second while playing (target ≥ 25 frames/s)
GUI_UPDATE_HZ = 5.0  # frame slider and frame text updates per second while playing (GUI re-renders)


class DsnmPanel:
    """Owns the run controls, the playback thread and the ``/wing/anim`` scene nodes.

    ``frame`` is the index shown; ``frames_shown`` counts frames pushed to the scene.
    """

    def __init__(self, ctx: "PanelContext") -> None:
        self.ctx = ctx
        gui = ctx.gui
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
            self.color_by = gui.add_dropdown("Colour by", COLOR_QUANTITIES[:2], initial_value=COLOR_QUANTITIES[0],
                                             hint="what the tip trails of the steady cycle are coloured by; "
                                                  "'stress' (the CJ solids) where a CJ's FE result is known")
            self.legend_md = gui.add_markdown("")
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
        self._gui_t = 0.0                          # when the frame slider/text were last sent
        self.view = ctx.views["wing"]
        self._shown_file: Optional[str] = None     # the results/ file of the run shown
        self._stop = threading.Event()
        self._anim_lock = threading.RLock()
        self._thread = threading.Thread(target=self._playback, name="playback", daemon=True)
        self._thread.start()
        self.run_btn.on_click(lambda _: self.run())
        self.cancel_btn.on_click(lambda _: self.cancel())
        self.wingfe_btn.on_click(lambda _: self.run_wingfe())
        self.play_btn.on_click(lambda _: self.toggle_play())
        self.frame_slider.on_update(self._on_scrub)
        self.speed.on_update(lambda _: None if ctx.applying else ctx.set_ui(playback_speed=float(self.speed.value)))
        self.loop.on_update(lambda _: None if ctx.applying else ctx.set_ui(loop=bool(self.loop.value)))
        self.cycles.on_update(self._on_cycles)
        self.color_by.on_update(self._on_color_by)
        ctx.on_session(self._on_session)

    # ------------------------------------------------------------------ session
    def _on_session(self, session, changed: frozenset) -> None:
        """A file opened: show all of it. Another panel stored a DSNM run (a study design's): play it."""
        if changed == SESSION_FIELDS:
            self.load(session)
            return
        if "dsnm" in changed:
            self.cycles.value = int(session.dsnm.get("cycles", 6))
        if changed & {"results", "ui", "wing"}:
            self._offer_colours(session)
        if "results" in changed:
            ref = session.results.get("dsnm")
            if ref is not None and ref.get("file") != self._shown_file:
                self.show_result(self.ctx.store.result_path(ref["file"]), ref.get("summary", {}))
                self.set_playing(True)

    def load(self, session) -> None:
        """Show the session's run settings, its DSNM run (paused) and wing-FE summary."""
        self.cycles.value = int(session.dsnm.get("cycles", 6))
        self.speed.value = float(min(2.0, max(0.02, session.ui.get("playback_speed", 0.1))))
        self.loop.value = bool(session.ui.get("loop", True))
        self._offer_colours(session)
        if session.ui.get("color_by") in self.color_by.options:
            self.color_by.value = session.ui["color_by"]
            self.view.color_by = session.ui["color_by"]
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
            self.show_result(self.ctx.store.result_path(ref["file"]), ref.get("summary", {}))
        except Exception as e:  # a damaged result file must not stop the session from opening
            self._clear_animation()
            self.objectives.content = f"**The saved run could not be read:** {e}"

    def _on_cycles(self, _) -> None:
        if self.ctx.applying:
            return
        try:
            n = int(self.cycles.value)
        except (TypeError, ValueError):
            return
        if 1 <= n <= 200:
            self.ctx.change(dsnm={**self.ctx.session.dsnm, "cycles": n})

    def _on_color_by(self, _) -> None:
        with self._anim_lock:
            self.view.set_color_by(self.color_by.value)
            self._show_legend()
        if not self.ctx.applying:
            self.ctx.set_ui(color_by=self.color_by.value)

    def _offer_colours(self, session) -> None:
        """Offer colour "stress" only where a CJ's FE result is known (``bridges.ccm.cj_stresses``)."""
        known = bool(bridge.cj_stresses(session.wing, session.ui.get("cj_designs"), session.results))
        opts = COLOR_QUANTITIES if known else COLOR_QUANTITIES[:2]
        if tuple(self.color_by.options) != opts:
            with self.ctx.programmatic():
                cur = self.color_by.value
                self.color_by.options = opts
                self.color_by.value = cur if cur in opts else opts[0]
            if cur not in opts:
                self.view.color_by = opts[0]

    def _show_legend(self) -> None:
        lg = self.view.legend if self.view.running else None
        if lg is not None and lg.get("scale") == "stress":
            vals = ", ".join(f"CJ {p + 1} {v:.1f} MPa" for p, v in sorted(lg["values"].items()))
            self.legend_md.content = (f"CJ solids: **{lg['quantity']}** ({vals}), blue 0 → green → yellow → red "
                                      f"{lg['high']:.0f} MPa (the cutoff); colour bar beside the right wing.")
            return
        self.legend_md.content = ("" if lg is None else
                                  f"Trails: **{lg['quantity']}** over the steady cycle, viridis from "
                                  f"{lg['low']:.3g} (purple) to {lg['high']:.3g} {lg['unit']} (yellow); "
                                  f"colour bar beside the right wing.")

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
        path, rel = result if result is not None else self.ctx.store.new_result_file(
            self.ctx.store.current.name if self.ctx.store.current is not None else "untitled", "dsnm")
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
            results = {**self.ctx.session.results, "dsnm": {"kind": "dsnm", "file": rel, "summary": summary}}
            self.show_result(path, summary)
            self.ctx.change(results=results)
            self.ctx.show_view("Wing")
            self.set_playing(True)

        self.job = self.ctx.submit(bridge.run_dsnm_job, wing, cycles, str(path), name=f"DSNM, {cycles} cycles",
                                   on_done=done)
        return self.job

    def _wing_if_free(self, job: Optional["Job"], busy: str, hint: str) -> Optional[dict]:
        """The session's wing if ``job`` is not running and a wing is chosen; else notify and None."""
        if job is not None and not job.finished:
            self.ctx.notify(busy, hint, color="yellow")
            return None
        wing = self.ctx.session.wing
        if wing is None:
            self.ctx.notify("No wing", "choose a wing layout in the Wing tab first", color="yellow")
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

        self.wingfe_job = self.ctx.submit(bridge.run_wingfe_job, wing, cycles, name=f"wing FE, {cycles} cycles",
                                          on_done=done)
        return self.wingfe_job

    def store_wingfe(self, wing: dict, summary: dict) -> None:
        """Keep a wing FE summary in the session: ``results.wingfe`` → a JSON file under results/
        (the session holds result files by reference) with the summary and the digest of the
        wing it was computed for."""
        from solvers.io import atomic_write_json
        summary = {**summary, "wing_sha256": bridge.wing_digest(wing)}
        path, rel = self.ctx.store.new_result_file(
            self.ctx.store.current.name if self.ctx.store.current is not None else "untitled", "wingfe", ".json")
        atomic_write_json(path, summary)
        old = self.ctx.session.results.get("wingfe")
        self.ctx.change(results={**self.ctx.session.results,
                                         "wingfe": {"kind": "wingfe", "file": rel, "summary": summary}})
        if old is not None and old.get("file") != rel:
            try:
                self.ctx.store.result_path(old["file"]).unlink(missing_ok=True)
            except (ValueError, OSError):
                pass

    def show_wingfe(self, summary: Optional[dict]) -> None:
        """The wing FE objectives beside the last DSNM run's (Table 6.3 style); says so when the
        summary belongs to another wing than the session's."""
        if summary is None:
            return
        dsnm = self.ctx.session.results.get("dsnm", {}).get("summary")
        md = bridge.comparison_markdown(dsnm, summary)
        dig = summary.get("wing_sha256")
        if dig is not None and self.ctx.session.wing is not None and dig != bridge.wing_digest(self.ctx.session.wing):
            md += "\n\n*(computed for an earlier version of the wing; run again for the current one)*"
        self.wingfe_md.content = md

    def cancel(self) -> None:
        if self.job is not None and not self.job.finished:
            self.job.cancel(wait=False)

    # ------------------------------------------------------------------ result display
    def show_result(self, npz_path, summary: dict) -> None:
        """Animate a saved run of the session's wing in the wing view (membrane, CCM solids, trails)."""
        s = self.ctx.session
        layout = bridge.layout_from_dict(s.wing) if s.wing is not None else None
        anim = bridge.load_animation(npz_path, layout)
        with self._anim_lock:
            self.view.show_animation(anim, layout, bridge.cj_solids(s.wing, s.ui.get("cj_designs")),
                                     bridge.cj_stresses(s.wing, s.ui.get("cj_designs"), s.results))
            self.anim = anim
            try:
                self._shown_file = str(Path(npz_path).resolve().relative_to(self.ctx.store.folder))
            except ValueError:
                self._shown_file = str(npz_path)
            n = len(anim.t_s)
            self.frame_slider.max = n - 1
            self.frame_slider.disabled = False
            self.play_btn.disabled = False
            self._pos = float(anim.loop_start)
            self._apply_frame(anim.loop_start)
        self.objectives.content = bridge.objectives_markdown(summary, anim)
        self._show_legend()
        self._plots(anim)

    def _plots(self, anim) -> None:
        x = anim.cycle_frac
        if self.plot_angles is not None:
            self.plot_angles.remove()
            self.plot_tip.remove()
        gui = self.ctx.gui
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
            self.view.clear_animation()
            self.anim = None
            self._shown_file = None
            self.playing = False
            self.play_btn.label = "Play"
            self.play_btn.disabled = True
            self.frame_slider.disabled = True
            self.frame_md.content = ""
            self.legend_md.content = ""

    # ------------------------------------------------------------------ playback
    def set_playing(self, playing: bool) -> None:
        was = self.playing
        self.playing = bool(playing) and self.anim is not None
        self.play_btn.label = "Pause" if self.playing else "Play"
        if was and not self.playing:
            with self._anim_lock:       # the slider and text show the frame it stopped at
                self._apply_frame(self.frame)

    def toggle_play(self) -> None:
        self.set_playing(not self.playing)

    def _on_scrub(self, event) -> None:
        if self.anim is None or getattr(event, "client", None) is None:
            return  # our own slider updates during playback
        with self._anim_lock:
            self._pos = float(self.frame_slider.value)
            self._apply_frame(int(self.frame_slider.value), update_slider=False)

    def _apply_frame(self, i: int, update_slider: bool = True, playing: bool = False) -> None:
        """Show frame ``i``: the wing's poses every frame; the panel's frame slider and text at most
        GUI_UPDATE_HZ times a second while playing (each is a GUI message the browser re-renders)."""
        anim = self.anim
        if anim is None:
            return
        i = self.view.apply_frame(i, self.ctx.server)
        self.frame = i
        self.frames_shown += 1
        now = time.perf_counter()
        if playing and now - self._gui_t < 1.0 / GUI_UPDATE_HZ:
            return
        self._gui_t = now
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
            self._apply_frame(int(self._pos), playing=True)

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
