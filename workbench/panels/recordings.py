"""Recordings tab (issue 10): load a benchtop recording (.c3d/.csv) and its rig (rig/1),
watch the markers move, calibrate the DSNM to it and diagnose what the model misses —
both as background jobs — and compare recorded and model markers.

Scene (view "Wing" area, node ``/rec``, beside the rig and spar the wing view draws): the
recorded markers (black) play at the recording's own time scale × speed; after a diagnosis
the averaged cycle plays beside the model's markers (red) on the same τ grid, with or without
the found effect ("Apply the found effect"), each recorded marker coloured by its residual
|recorded − model| (viridis, scale in the panel) and both with short trails. Plots (plotly, folder "Overlays"): x, y, z of one marker
over the cycle or one phase segment (A–B … D–A), recorded vs model, for the last fit (the
FitReport's overlay, relative to the root marker as eq. 3.34) or the diagnosis (the model
without / with the found effect); for a fit also the RMSE per phase and per marker.
"""
from __future__ import annotations

import threading
import time
from typing import TYPE_CHECKING, Optional

import numpy as np

from .. import bridge
from ..views.meshes import colormap

if TYPE_CHECKING:  # pragma: no cover
    from ..app import PanelContext
    from ..jobs import Job

FPS = 25.0
TRAIL_FRAMES = 10             # short marker trails: the last this many frames of each marker
PHASE_CHOICES = ("whole cycle", "A-B", "B-C", "C-D", "D-A")
OFFSET_M = (-0.3, 0.0, 0.0)   # the recording is drawn beside the wing model (rig frame shifted by this)


def matching_rig(recording: str, rigs) -> str:
    """The rig offered with a recording: the one sharing the longest name prefix before
    ``-recording``/the extension (``benchtop-ccm-recording.c3d`` → ``benchtop-ccm-rig.json``),
    else the first rig."""
    rigs = tuple(rigs)
    stem = recording.rsplit(".", 1)[0]
    stem = stem[: -len("-recording")] if stem.endswith("-recording") else stem
    for r in rigs:
        if r.rsplit(".", 1)[0] in (f"{stem}-rig", stem):
            return r
    for r in rigs:      # a rig shared by several recordings: freeflight-rig.json for freeflight-solid.c3d
        base = r.rsplit(".", 1)[0]
        base = base[: -len("-rig")] if base.endswith("-rig") else None
        if base and stem.startswith(base + "-"):
            return r
    return rigs[0]


class RecordingsPanel:
    def __init__(self, ctx: "PanelContext") -> None:
        self.ctx = ctx
        gui = ctx.gui
        self.available = bridge.kinematics_module() is not None
        folder = ctx.store.folder
        recs = bridge.recording_files(folder) or ("(none)",)
        rigs = bridge.rig_files(folder) or ("(none)",)
        self.rec_file = gui.add_dropdown("Recording", recs, initial_value=recs[0])
        self.rig_file = gui.add_dropdown("Rig", rigs, initial_value=matching_rig(recs[0], rigs))
        self.rec_file.on_update(lambda _: setattr(self.rig_file, "value",
                                                  matching_rig(self.rec_file.value, self.rig_file.options)))
        self.load_btn = gui.add_button("Load recording", disabled=not self.available)
        self.info = gui.add_markdown("No recording loaded." if self.available else
                                     "The recordings module (solvers.kinematics) is not available.")
        self.play = gui.add_checkbox("Play markers", initial_value=True)
        self.speed = gui.add_slider("Marker speed (× real time)", min=0.02, max=2.0, step=0.01, initial_value=0.25)
        with gui.add_folder("Calibration (eq. 3.34)"):
            self.pop = gui.add_number("GA population", initial_value=12, min=4, max=1000, step=1)
            self.gens = gui.add_number("GA generations", initial_value=6, min=1, max=1000, step=1)
            self.polish = gui.add_number("Polish model runs", initial_value=40, min=0, max=10000, step=1)
            self.max_cycles = gui.add_number("Max DSNM cycles", initial_value=10, min=3, max=200, step=1)
            self.fit_btn = gui.add_button("Run fit", disabled=True)
            self.fit_md = gui.add_markdown("")
        with gui.add_folder("Diagnosis"):
            self.candidates = gui.add_text("Candidate effects (comma-separated; empty: all)", initial_value="")
            self.diag_btn = gui.add_button("Diagnose", disabled=True)
            self.effect = gui.add_checkbox("Apply the found effect", initial_value=True, disabled=True)
            self.diag_rmse_md = gui.add_markdown("")
            self.diag_md = gui.add_markdown("")
            self.residual_md = gui.add_markdown("")
        self.plots = gui.add_folder("Overlays")
        with self.plots:
            self.source = gui.add_dropdown("Overlay of", ("(none)",), initial_value="(none)")
            self.marker = gui.add_dropdown("Overlay marker", ("(none)",), initial_value="(none)")
            self.phase = gui.add_dropdown("Overlay phase", PHASE_CHOICES, initial_value=PHASE_CHOICES[0])
        self.flight = FreeFlightMode(self)   # issue 19: recordings with a free_flight rig
        self._plot = None
        self._bars = None
        self.overlay_fig = None      # the plotly figures shown (tests read them)
        self.bars_fig = None
        self.view: Optional[bridge.RecordingView] = None
        self.fit_job: Optional["Job"] = None
        self.diag_job: Optional["Job"] = None
        self.fit_result: Optional[dict] = None
        self.diagnosis: Optional[dict] = None
        self.frame = 0
        self.frames_shown = 0
        self._t = 0.0
        self._rec_pc = None
        self._avg_pc = None
        self._mod_pc = None
        self._trails = None            # (recorded, model) line segments of the last TRAIL_FRAMES frames
        self._rig = None               # the rig drawn with the markers: {"spar": recorded spar line,
        #                                "model": the model's spar line (after a diagnosis), "ccm": the CCM}
        self.rig_segments: Optional[np.ndarray] = None   # the recorded spar's segments now drawn (tests read them)
        self.residual_max_m: Optional[float] = None   # top of the residual colour scale (tests read it)
        self.residual_colors = None                   # the recorded markers' colours now drawn
        self._lock = threading.RLock()
        self._stop = threading.Event()
        self.load_btn.on_click(lambda _: self.load(self.rec_file.value, self.rig_file.value))
        self.fit_btn.on_click(lambda _: self.run_fit())
        self.diag_btn.on_click(lambda _: self.run_diagnosis())
        self.effect.on_update(lambda _: self._on_effect())
        self._quiet = 0      # > 0 while _offer_overlay sets the overlay controls (one plot at the end)
        for h in (self.source, self.marker, self.phase):
            h.on_update(lambda _: None if self._quiet else self._overlay_plot())
        self.root = ctx.scene.add_frame("/rec", show_axes=False, position=OFFSET_M)
        self._thread = threading.Thread(target=self._playback, name="rec-playback", daemon=True)
        self._thread.start()

    # ------------------------------------------------------------------ load
    def _paths(self, rec: str, rig: str):
        from solvers.io import confined_path
        if rec == "(none)" or rig == "(none)":
            raise ValueError("put a recording (.c3d/.csv) and a rig (rig/1 JSON) in the sessions folder")
        return confined_path(self.ctx.store.folder, rec), confined_path(self.ctx.store.folder, rig)

    def load(self, rec: str, rig: str) -> None:
        """Read the recording and rig (in this thread: a few seconds at most) and show the markers."""
        try:
            rp, gp = self._paths(rec, rig)
            from ..bridges.flight import rig_kind
            if rig_kind(gp) == "free_flight":
                with self._lock:
                    self.view = None
                    self._paths_loaded = (str(rp), str(gp))
                self.flight.load(rp, gp, rec, rig)
                return
            self.flight.deactivate()
            self.info.content = "Reading…"
            view = bridge.load_recording_view(rp, gp)
        except (ValueError, OSError) as e:
            self.info.content = f"**Could not load:** {e}"
            return
        with self._lock:
            self.view, self._paths_loaded = view, (str(rp), str(gp))
            self.fit_result = self.diagnosis = None
            self._t = 0.0
            for h in (self._avg_pc, self._mod_pc):
                if h is not None:
                    h.remove()
            self._avg_pc = self._mod_pc = None
            p0 = np.nan_to_num(view.positions_m[0])
            if self._rec_pc is not None:
                self._rec_pc.remove()
            self._rec_pc = self.ctx.scene.add_point_cloud("/rec/markers", points=p0.astype(np.float32),
                                                                 colors=(20, 20, 20), point_size=0.008,
                                                                 point_shape="circle", precision="float32")
            self._start_rig(model=False)
            self._draw_rig(view.positions_m[0], view.labels)
        what = ("the spar (grey line through its markers)" + (f" with its CCM {view.ccm_name} (orange)"
                                                              if view.ccm_station_m is not None else ""))
        self.info.content = (f"**{rec}** with rig **{rig}** ({view.rig_kind}), drawn as {what}: "
                             f"{len(view.labels)} markers, "
                             f"{len(view.times_s)} frames over {view.times_s[-1] - view.times_s[0]:.2f} s; "
                             f"{view.cycles} cycles at {view.frequency_hz:.3f} Hz; cycle-to-cycle noise floor "
                             f"{view.noise_floor_pct:.3f} % of the spar length.")
        self.fit_btn.disabled = view.rig_kind != "benchtop"
        self.diag_btn.disabled = view.rig_kind != "benchtop"
        self.fit_md.content = self.diag_md.content = ""
        self.ctx.show_view("Wing")

    # ------------------------------------------------------------------ jobs
    def run_fit(self) -> Optional["Job"]:
        if self.view is None or (self.fit_job is not None and not self.fit_job.finished):
            return None
        rec, rig = self._paths_loaded
        self.fit_md.content = "Fitting… (a GA over the model, then a local polish)"

        def done(job: "Job") -> None:
            if job.state.value != "done":
                self.fit_md.content = f"**Fit {job.state.value}:** {job.error}"
                return
            self.show_fit(job.result)

        self.fit_job = self.ctx.submit(bridge.run_fit_job, rec, rig, int(self.pop.value), int(self.gens.value),
                                       int(self.polish.value), int(self.max_cycles.value), name="fit to recording",
                                       on_done=done)
        return self.fit_job

    def show_fit(self, r: dict) -> None:
        """Show a fit job's result (``bridge.run_fit_job``): numbers, then its overlay plots."""
        self.fit_result = r
        rows = "\n".join(f"| {k} | {v['value']:.5g} {v['unit']} |" for k, v in r["params_display"].items())
        ph = " · ".join(f"{k} {v:.3f} %" for k, v in r["rmse_pct_per_phase"].items())
        worst = sorted(r["rmse_pct_per_marker"].items(), key=lambda kv: -kv[1])[:4]
        self.fit_md.content = (f"**RMSE before {r['rmse_pct_before']:.3f} % → after {r['rmse_pct_after']:.3f} %** "
                               f"of the spar length (eq. 3.34; noise floor {r['noise_floor_pct']:.3f} %), "
                               f"{r['evaluations']} model runs.\n\n| parameter | tuned |\n|---|---|\n{rows}\n\n"
                               f"Per phase: {ph}\n\nWorst markers: "
                               + ", ".join(f"{k} {v:.3f} %" for k, v in worst))
        if "overlay" in r:
            self._offer_overlay("fit", tuple(r["overlay"]["labels"]))

    def _offer_overlay(self, source: str, labels: tuple) -> None:
        """Add ``source`` ("fit"/"diagnosis") to the overlay choices and show it."""
        with self.ctx.programmatic():
            self._quiet += 1
            try:
                opts = tuple(o for o in self.source.options if o not in ("(none)", source)) + (source,)
                self.source.options = opts
                self.source.value = source
                keep = self.marker.value if self.marker.value in labels else labels[-1]
                self.marker.options = labels
                self.marker.value = keep
            finally:
                self._quiet -= 1
        self._overlay_plot()

    def run_diagnosis(self) -> Optional["Job"]:
        if self.view is None or (self.diag_job is not None and not self.diag_job.finished):
            return None
        rec, rig = self._paths_loaded
        try:
            cands = bridge.diagnosis_candidates(self.candidates.value)
        except ValueError as e:
            self.diag_md.content = f"**Cannot diagnose:** {e}"
            return None
        self.diag_md.content = "Diagnosing… (retune, then screen each candidate effect)"
        self.diag_rmse_md.content = ""

        def done(job: "Job") -> None:
            if job.state.value != "done":
                self.diag_md.content = f"**Diagnosis {job.state.value}:** {job.error}"
                return
            self.show_diagnosis(job.result)

        self.diag_job = self.ctx.submit(bridge.run_diagnosis_job, rec, rig, cands, name="diagnosis", on_done=done)
        return self.diag_job

    def show_diagnosis(self, d: dict) -> None:
        """Show a diagnosis job's result (``bridge.run_diagnosis_job``): the note, the findings,
        the fit RMSE with/without the found effect, the scene overlay and the plots."""
        with self._lock:
            self.diagnosis = d
            self._t = 0.0
            sc = self.ctx.scene
            for h in (self._avg_pc, self._mod_pc):
                if h is not None:
                    h.remove()
            self._avg_pc = sc.add_point_cloud("/rec/avg", points=np.zeros((1, 3), np.float32),
                                              colors=(20, 20, 20), point_size=0.011, precision="float32")
            self._mod_pc = sc.add_point_cloud("/rec/model", points=np.zeros((1, 3), np.float32),
                                              colors=(220, 40, 40), point_size=0.008, precision="float32")
            if self._rec_pc is not None:
                self._rec_pc.visible = False
            self._start_trails()
            self._start_rig(model=True)
        self.effect.disabled = not d["findings"]
        fr = "\n".join(f"| {f['effect']} | {f['where']} | {f['rmse_pct_before']:.3f} → {f['rmse_pct_after']:.3f} "
                       f"| {f['delta_bic']:.1f} |" for f in d["findings"])
        self.diag_md.content = (f"{d['note']}\n\n| effect | where | RMSE % | ΔBIC |\n|---|---|---|---|\n{fr}"
                                if d["findings"] else d["note"])
        self._show_diag_rmse()
        self._offer_overlay("diagnosis", tuple(d["overlay"]["labels"]))

    def displayed_rmse_pct(self) -> Optional[float]:
        """The diagnosis' held-out fit RMSE [%] for the model now drawn: with the found effects
        (``rmse_pct_final``) or re-tuned without them (``rmse_pct_retuned``)."""
        d = self.diagnosis
        if d is None:
            return None
        return float(d["rmse_pct_final"] if self._model_key() == "model_final_m" else d["rmse_pct_retuned"])

    def _show_diag_rmse(self) -> None:
        d = self.diagnosis
        if d is None:
            return
        with_effect = self._model_key() == "model_final_m"
        what = ("with the found effect" + ("s" if len(d["findings"]) > 1 else "") if with_effect
                else "re-tuned, without the found effect" if d["findings"] else "re-tuned (nothing found)")
        self.diag_rmse_md.content = (f"**Fit RMSE {self.displayed_rmse_pct():.3f} %** ({what}; held-out cycles, "
                                     f"noise floor {d['noise_floor_pct']:.3f} %)")

    def _on_effect(self) -> None:
        self._show_diag_rmse()
        self._overlay_plot()

    # ------------------------------------------------------------------ display
    def _model_key(self) -> str:
        return "model_final_m" if self.effect.value and not self.effect.disabled else "model_retuned_m"

    def _overlay_data(self):
        """(tau, labels, recorded (K, M, 3), model (K, M, 3), phase (K,) or None, model name, phase_tau or None)
        of the chosen source."""
        if self.source.value == "fit" and self.fit_result is not None and "overlay" in self.fit_result:
            ov = self.fit_result["overlay"]
            return (ov["tau"], ov["labels"], ov["recorded_m"], ov["model_m"], ov["phase"], "tuned model",
                    ov.get("phase_tau"))
        if self.source.value == "diagnosis" and self.diagnosis is not None:
            ov = self.diagnosis["overlay"]
            name = "model + effect" if self._model_key() == "model_final_m" else "model re-tuned"
            return ov["tau"], ov["labels"], ov["recorded_mean_m"], ov[self._model_key()], None, name, None
        return None

    def _overlay_plot(self) -> None:
        data = self._overlay_data()
        if data is None or self.marker.value not in data[1]:
            return
        tau, labels, rec, mod, phase, name, phase_tau = data
        fig = overlay_figure(tau, rec[:, list(labels).index(self.marker.value)],
                             mod[:, list(labels).index(self.marker.value)], phase, self.phase.value, phase_tau,
                             f"{self.source.value}: {self.marker.value}", name)
        bars = rmse_bars_figure(self.fit_result["overlay"]) if self.source.value == "fit" else None
        with self._lock:
            for h in (self._plot, self._bars):
                if h is not None:
                    h.remove()
            self._plot = self._bars = None
            with self.plots:
                self._plot = self.ctx.gui.add_plotly(fig, aspect=1.1)
                if bars is not None:
                    self._bars = self.ctx.gui.add_plotly(bars, aspect=1.5)
            self.overlay_fig, self.bars_fig = fig, bars

    def _playback(self) -> None:
        period = 1.0 / FPS
        last = time.perf_counter()
        while not self._stop.wait(period):
            now = time.perf_counter()
            dt, last = now - last, now
            if not self.play.value:
                continue
            try:
                self._step(dt)
            except Exception:  # a client leaving mid-update must not stop playback
                pass

    def _start_trails(self) -> None:
        if self._trails is not None:
            for h in self._trails:
                h.remove()
        sc = self.ctx.scene
        z = np.zeros((1, 2, 3), np.float32)
        self._trails = (sc.add_line_segments("/rec/trail_recorded", z, colors=(60, 60, 60), line_width=2.0),
                        sc.add_line_segments("/rec/trail_model", z, colors=(220, 40, 40), line_width=2.0))

    def _clear_rig(self) -> None:
        if self._rig is not None:
            for h in self._rig.values():
                if h is not None:
                    h.remove()
        self._rig = None
        self.rig_segments = None

    def _start_rig(self, model: bool) -> None:
        """The rig's drawing: the recorded spar as a line through its markers (root → tip), its CCM as an
        orange dot at the rig's station, and with ``model`` the model's spar (red) through its markers."""
        self._clear_rig()
        v = self.view
        if v is None:
            return
        sc = self.ctx.scene
        z = np.zeros((1, 2, 3), np.float32)
        px = max(2.0, min(8.0, 1000.0 * v.spar_diameter_m))       # a line about as wide as the spar looks
        self._rig = {"spar": sc.add_line_segments("/rec/spar", z, colors=(90, 90, 90), line_width=px),
                     "model": sc.add_line_segments("/rec/spar_model", z, colors=(220, 40, 40), line_width=px / 2)
                     if model else None,
                     "ccm": sc.add_point_cloud("/rec/ccm", points=np.zeros((1, 3), np.float32), colors=(240, 130, 20),
                                               point_size=0.02, point_shape="rounded", precision="float32")
                     if v.ccm_station_m is not None else None}

    def _draw_rig(self, rec_pts, labels: tuple, model_pts=None) -> None:
        """Move the rig's drawing to one frame (recorded markers ``rec_pts`` with ``labels``)."""
        if self._rig is None or self.view is None:
            return
        v = self.view
        seg = v.spar_segments(rec_pts, labels)
        self.rig_segments = seg
        if len(seg):
            self._rig["spar"].points = seg.astype(np.float32)
        if self._rig["model"] is not None and model_pts is not None:
            ms = v.spar_segments(model_pts, labels)
            if len(ms):
                self._rig["model"].points = ms.astype(np.float32)
        if self._rig["ccm"] is not None:
            c = v.ccm_point(rec_pts, labels)
            self._rig["ccm"].visible = c is not None
            if c is not None:
                self._rig["ccm"].points = c[None].astype(np.float32)

    def _model_pair(self):
        """(recorded (K, M, 3), model (K, M, 3), tau (K,)) of the shown comparison: the diagnosis'
        averaged cycle and model, else the fit's; None before either."""
        d = self.diagnosis
        if d is not None:
            ov = d["overlay"]
            return np.asarray(ov["recorded_mean_m"], float), np.asarray(ov[self._model_key()], float), \
                np.asarray(ov["tau"], float)
        return None

    def _step(self, dt: float) -> None:
        with self._lock:
            if self.flight.active:
                i = self.flight.step(dt)
                if i is not None:
                    self.frame = i
                    self.frames_shown += 1
                return
            v = self.view
            if v is None:
                return
            self._t += dt * float(self.speed.value)
            pair = self._model_pair()
            if pair is not None and self._avg_pc is not None:
                rec, mod, tau = pair
                period = 1.0 / v.frequency_hz
                i = int(np.searchsorted(tau, (self._t / period) % 1.0)) % len(tau)
                r_i, m_i = np.nan_to_num(rec[i]), np.nan_to_num(mod[i])
                # residual at each marker: |recorded − model| (m), coloured on one scale over the cycle
                res_all = np.linalg.norm(np.nan_to_num(rec) - np.nan_to_num(mod), axis=-1)
                self.residual_max_m = top = max(float(res_all.max()), 1e-12)
                self.residual_colors = colormap(np.linalg.norm(r_i - m_i, axis=-1) / top)
                self._avg_pc.points = r_i.astype(np.float32)
                self._avg_pc.colors = self.residual_colors
                self._mod_pc.points = m_i.astype(np.float32)
                self._draw_rig(rec[i], tuple(self.diagnosis["overlay"]["labels"]), mod[i])
                if self._trails is not None:
                    idx = [(i - k) % len(tau) for k in range(TRAIL_FRAMES, -1, -1)]
                    for h, arr in zip(self._trails, (rec, mod)):
                        path = np.nan_to_num(arr[idx])                            # (T, M, 3)
                        h.points = np.stack([path[:-1], path[1:]], axis=2).reshape(-1, 2, 3).astype(np.float32)
                self.residual_md.content = (f"Markers: recorded (dots, coloured by the residual |recorded − model| "
                                            f"at each marker: viridis 0 → {top * 1e3:.2f} mm) beside the model's "
                                            f"(red), with their last {TRAIL_FRAMES} frames as trails.")
            elif self._rec_pc is not None:
                t = v.times_s[0] + self._t % max(1e-9, v.times_s[-1] - v.times_s[0])
                i = int(np.searchsorted(v.times_s, t)) % len(v.times_s)
                self._rec_pc.points = np.nan_to_num(v.positions_m[i]).astype(np.float32)
                self._draw_rig(v.positions_m[i], v.labels)
            else:
                return
            self.frame = i
            self.frames_shown += 1

    def set_visible(self, visible: bool) -> None:
        self.root.visible = visible

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(2.0)


def overlay_figure(tau, recorded_m, model_m, phase, phase_sel: str, phase_tau: Optional[dict], title: str,
                   model_name: str = "model"):
    """Plotly figure: x, y, z [mm] of one marker over τ, recorded (black) vs model (red).

    recorded_m, model_m: (K, 3) [m]; phase: (K,) segment name per τ or None (no phases known);
    phase_sel: "whole cycle" or one of 'A-B'…'D-A' (only that segment's samples are drawn);
    phase_tau: τ of A–D marked by dotted lines over the whole cycle."""
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots
    tau = np.asarray(tau, float)
    mask = np.ones(tau.size, bool)
    if phase is not None and phase_sel != "whole cycle":
        mask = np.asarray(phase) == phase_sel
    rec = np.asarray(recorded_m, float)[mask] * 1e3
    mod = np.asarray(model_m, float)[mask] * 1e3
    fig = make_subplots(rows=3, cols=1, shared_xaxes=True, vertical_spacing=0.04)
    for k, ax in enumerate("xyz"):
        fig.add_trace(go.Scatter(x=tau[mask], y=rec[:, k], mode="lines", name="recorded", legendgroup="rec",
                                 showlegend=k == 0, line=dict(color="#222", width=2)), row=k + 1, col=1)
        fig.add_trace(go.Scatter(x=tau[mask], y=mod[:, k], mode="lines", name=model_name, legendgroup="mod",
                                 showlegend=k == 0, line=dict(color="#d62728", width=2)), row=k + 1, col=1)
        fig.update_yaxes(title_text=f"{ax} (mm)", row=k + 1, col=1)
    if phase_tau and (phase is None or phase_sel == "whole cycle"):
        for name, t in sorted(phase_tau.items(), key=lambda kv: kv[1]):
            fig.add_vline(x=float(t), line=dict(color="#888", dash="dot", width=1), annotation_text=name,
                          annotation_position="top")
    sel = "" if phase is None or phase_sel == "whole cycle" else f", phase {phase_sel}"
    fig.update_xaxes(title_text="τ (fraction of the cycle)", row=3, col=1)
    fig.update_layout(title=dict(text=f"{title}{sel}", font=dict(size=13), y=0.98), height=500,
                      margin=dict(l=55, r=10, t=70, b=40),
                      legend=dict(orientation="h", yanchor="bottom", y=1.04, xanchor="right", x=1.0))
    return fig


def rmse_bars_figure(ov: dict):
    """Plotly bars of a fit's RMSE [% of the spar length] per phase segment and per marker (eq. 3.34)."""
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots
    ph, mk = ov["rmse_pct_per_phase"], ov["rmse_pct_per_marker"]
    fig = make_subplots(rows=1, cols=2, column_widths=[0.3, 0.7], subplot_titles=("per phase", "per marker"))
    fig.add_trace(go.Bar(x=list(ph), y=list(ph.values()), name="phase", marker_color="#1f77b4"), row=1, col=1)
    fig.add_trace(go.Bar(x=list(mk), y=list(mk.values()), name="marker", marker_color="#ff7f0e"), row=1, col=2)
    fig.update_yaxes(title_text="RMSE (% spar)", row=1, col=1)
    fig.update_layout(showlegend=False, height=300, margin=dict(l=55, r=10, t=30, b=60))
    return fig


# ---------------------------------------------------------------------- free flight (issue 19)
class FreeFlightMode:
    """Free-flight mode of the Recordings tab (issue 19, dissertation §5.6–5.7): a recording whose rig
    says ``kind: "free_flight"`` is analysed in the background by ``workbench.bridges.flight`` (the
    ``workbench flight`` entry point); then the body outline and both leading-edge spars are drawn from
    the markers (relative to the CM, inertial axes; green while the tether test says free flight, grey
    while tethered), and the plots show the attitude over time with the kept windows shaded and, per
    cycle, the attitude and C3 + C4 of one wing marker with their 95 % intervals."""

    def __init__(self, panel: "RecordingsPanel") -> None:
        self.panel = panel
        gui = panel.ctx.gui
        self.folder = gui.add_folder("Free flight (§5.6–5.7)")
        with self.folder:
            self.replicates = gui.add_number("Bootstrap replicates", initial_value=20, min=0, max=500, step=1)
            self.marker = gui.add_dropdown("C3 + C4 marker", ("(none)",), initial_value="(none)")
            self.md = gui.add_markdown("Load a recording with a free-flight rig (kind free_flight) to analyse it.")
        self.active = False
        self.job: Optional["Job"] = None
        self.result: Optional[dict] = None
        self.timeline_fig = self.cycles_fig = None   # the plotly figures shown (tests read them)
        self._plots: list = []
        self._lines = None
        self.frame = 0
        self.segments = None                          # the (S, 2, 3) segments now drawn (tests read them)
        self._quiet = 0
        self.marker.on_update(lambda _: self._plot_cycles() if self.result is not None and not self._quiet else None)

    def load(self, rec_path, rig_path, rec: str, rig: str) -> Optional["Job"]:
        """Start the analysis job of a free-flight recording; the result is drawn when it ends."""
        from ..bridges import flight as fb
        p = self.panel
        self.active, self.result = True, None
        p.fit_btn.disabled = p.diag_btn.disabled = True
        if p._rec_pc is not None:
            p._rec_pc.visible = False
        p._clear_rig()
        p.info.content = f"**{rec}** with rig **{rig}** (free_flight): analysing… (tether test, cycles, C3 + C4)"
        self.md.content = "Analysing the free flight… (attitude, windows, cycles, bootstrap intervals)"

        def done(job: "Job") -> None:
            if job.state.value != "done":
                self.md.content = f"**Free-flight analysis {job.state.value}:** {job.error}"
                p.info.content = f"**{rec}**: free-flight analysis {job.state.value} — {job.error}"
                return
            self.show(job.result, rec, rig)

        self.job = p.ctx.submit(fb.run_flight_job, str(rec_path), str(rig_path), int(self.replicates.value),
                                name="free-flight analysis", on_done=done)
        return self.job

    def deactivate(self) -> None:
        self.active = False
        if self._lines is not None:
            self._lines.visible = False

    def show(self, r: dict, rec: str = "", rig: str = "") -> None:
        """Show a finished analysis (``bridges.flight.run_flight_job``'s result)."""
        s, v = r["summary"], r["view"]
        with self.panel._lock:
            self.result = r
            if self._lines is None:
                self._lines = self.panel.ctx.scene.add_line_segments(
                    "/rec/flight", np.zeros((1, 2, 3), np.float32), colors=(40, 160, 60), line_width=3.0)
            self._lines.visible = True
        wins = ", ".join(f"{w['start_s']:.2f}–{w['end_s']:.2f} s ({w['cycles']} cycles)" for w in s["windows"])
        sm = s["summary"]
        tip = v["tip"]["R"]
        c = sm.get(f"c3_plus_c4_m:{tip}:mean", {})
        ci = c.get("ci95") or [float("nan")] * 2

        def row(key, label, unit, k=1.0):
            q = sm[key]
            lo, hi = (q["ci95"] or [float("nan")] * 2)
            return f"| {label} | {k * q['mean']:.4g} | {k * lo:.4g} … {k * hi:.4g} {unit} |"
        rows = "\n".join([row("frequency_hz", "flapping frequency", "Hz"), row("pitch_deg", "pitch θ", "°"),
                          row("roll_deg", "roll φ", "°"), row("yaw_deg", "yaw ψ", "°"),
                          row("jx", "advance ratio J_x", ""), row("jz", "advance ratio J_z", "")])
        warn = ("\n\n**Warnings:** " + " · ".join(s["warnings"])) if s["warnings"] else ""
        self.md.content = (f"**Free flight:** {len(s['cycles'])} cycles in {len(s['windows'])} windows kept by the "
                           f"tether test ({wins}); marker accuracy {s['marker_accuracy_mm']:.2f} mm.\n\n"
                           f"| per cycle | mean | 95 % |\n|---|---|---|\n{rows}\n\n"
                           f"**C3 + C4 at {tip}: {c.get('mean', float('nan')):.4f} m** per cycle "
                           f"(95 % {ci[0]:.4f} … {ci[1]:.4f} m){warn}")
        if rec:
            self.panel.info.content = (f"**{rec}** with rig **{rig}** (free_flight): {len(v['labels'])} markers, "
                                       f"{len(v['times_s'])} frames; {len(s['cycles'])} free-flight cycles at "
                                       f"{s['frequency_hz']:.3f} Hz.")
        with self.panel.ctx.programmatic():
            self._quiet += 1
            try:
                labs = tuple(v["wing_labels"])
                self.marker.options = labs
                self.marker.value = tip if tip in labs else labs[-1]
            finally:
                self._quiet -= 1
        self._plot_cycles()
        self.panel.ctx.show_view("Wing")

    def _plot_cycles(self) -> None:
        r = self.result
        if r is None or self.marker.value not in r["view"]["c34"]:
            return
        tl = flight_timeline_figure(r["view"])
        cy = flight_cycles_figure(r["view"], self.marker.value)
        gui = self.panel.ctx.gui
        with self.panel._lock:
            for h in self._plots:
                h.remove()
            with self.folder:
                self._plots = [gui.add_plotly(tl, aspect=1.3), gui.add_plotly(cy, aspect=1.1)]
            self.timeline_fig, self.cycles_fig = tl, cy

    def step(self, dt: float) -> Optional[int]:
        """Advance the drawing by dt × speed of real time (called under the panel's lock)."""
        r = self.result
        if r is None or self._lines is None:
            return None
        v = r["view"]
        t = v["times_s"]
        self.panel._t += dt * float(self.panel.speed.value)
        tt = t[0] + self.panel._t % max(1e-9, t[-1] - t[0])
        i = int(np.searchsorted(t, tt)) % len(t)
        e = np.asarray(v["edges"], int)
        p = np.nan_to_num(v["rel_m"][i])
        seg = np.stack([p[e[:, 0]], p[e[:, 1]]], axis=1).astype(np.float32)
        self._lines.points = seg
        col = np.array((40, 160, 60) if v["free"][i] else (150, 150, 150), np.uint8)
        self._lines.colors = np.broadcast_to(col, seg.shape).copy()
        self.segments, self.frame = seg, i
        return i


def flight_timeline_figure(v: dict):
    """Plotly: body attitude φ, θ, ψ [deg] per frame over time, the free-flight windows the tether test
    kept shaded and the cycle starts (mid upstroke) dotted."""
    import plotly.graph_objects as go
    t = v["times_s"]
    fig = go.Figure()
    for key, name, col in (("roll_deg", "roll φ", "#1f77b4"), ("pitch_deg", "pitch θ", "#d62728"),
                           ("yaw_deg", "yaw ψ", "#2ca02c")):
        fig.add_trace(go.Scatter(x=t, y=v[key], mode="lines", name=name, line=dict(color=col, width=1.5)))
    for a, b in v["windows"]:
        fig.add_vrect(x0=a, x1=b, fillcolor="#2ca02c", opacity=0.12, line_width=0)
    for s in v["per_cycle"]["start_s"]:
        fig.add_vline(x=float(s), line=dict(color="#888", dash="dot", width=1))
    fig.update_layout(title=dict(text="Attitude; shaded: free flight (tether test, eq. 5.12)", font=dict(size=13)),
                      xaxis_title="time (s)", yaxis_title="angle (°)", height=330,
                      margin=dict(l=55, r=10, t=50, b=40), legend=dict(orientation="h", y=1.12, x=1, xanchor="right"))
    return fig


def flight_cycles_figure(v: dict, marker: str):
    """Plotly, per cycle: mean attitude [deg] with 95 % intervals (top); C3 + C4 [m] of ``marker``
    — mean, min and max over the cycle (§5.7.1's range) with 95 % intervals (bottom)."""
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots
    pc = v["per_cycle"]
    n = np.arange(1, len(pc["mid_s"]) + 1)
    fig = make_subplots(rows=2, cols=1, shared_xaxes=True, vertical_spacing=0.08,
                        subplot_titles=("attitude per cycle", f"C3 + C4 per cycle at {marker}"))
    for key, name, col in (("roll", "roll φ", "#1f77b4"), ("pitch", "pitch θ", "#d62728"), ("yaw", "yaw ψ", "#2ca02c")):
        fig.add_trace(go.Scatter(x=n, y=pc[key + "_deg"], mode="markers+lines", name=name, line=dict(color=col),
                                 error_y=dict(type="data", array=pc[key + "_ci_deg"], visible=True)), row=1, col=1)
    c = v["c34"][marker]
    for i, (st, col) in enumerate((("mean", "#222"), ("min", "#9467bd"), ("max", "#ff7f0e"))):
        fig.add_trace(go.Scatter(x=n, y=np.asarray(c["value"])[:, i], mode="markers+lines", name=f"C3+C4 {st}",
                                 line=dict(color=col), error_y=dict(type="data", array=np.asarray(c["ci"])[:, i],
                                                                    visible=True)), row=2, col=1)
    fig.update_yaxes(title_text="angle (°)", row=1, col=1)
    fig.update_yaxes(title_text="C3 + C4 (m)", row=2, col=1)
    fig.update_xaxes(title_text="cycle", row=2, col=1)
    fig.update_layout(height=520, margin=dict(l=55, r=10, t=50, b=40),
                      legend=dict(orientation="h", y=-0.15, x=1, xanchor="right"))
    return fig
