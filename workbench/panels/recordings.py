"""Recordings tab (issue 10): load a benchtop recording (.c3d/.csv) and its rig (rig/1),
watch the markers move, calibrate the DSNM to it and diagnose what the model misses —
both as background jobs — and compare recorded and model markers.

Scene (view "Wing" area, node ``/rec``): the recorded markers (black) play at the
recording's own time scale × speed; after a diagnosis the averaged cycle (black)
plays beside the model's markers (red) on the same τ grid, with or without the found
effect ("Apply the found effect"). Plots (plotly, folder "Overlays"): x, y, z of one marker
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

if TYPE_CHECKING:  # pragma: no cover
    from ..app import WorkbenchApp
    from ..jobs import Job

FPS = 25.0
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
    return rigs[0]


class RecordingsPanel:
    def __init__(self, app: "WorkbenchApp") -> None:
        self.app = app
        gui = app.server.gui
        self.available = bridge.kinematics_module() is not None
        folder = app.store.folder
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
        self.plots = gui.add_folder("Overlays")
        with self.plots:
            self.source = gui.add_dropdown("Overlay of", ("(none)",), initial_value="(none)")
            self.marker = gui.add_dropdown("Overlay marker", ("(none)",), initial_value="(none)")
            self.phase = gui.add_dropdown("Overlay phase", PHASE_CHOICES, initial_value=PHASE_CHOICES[0])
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
        self._lock = threading.RLock()
        self._stop = threading.Event()
        self.load_btn.on_click(lambda _: self.load(self.rec_file.value, self.rig_file.value))
        self.fit_btn.on_click(lambda _: self.run_fit())
        self.diag_btn.on_click(lambda _: self.run_diagnosis())
        self.effect.on_update(lambda _: self._on_effect())
        self._quiet = 0      # > 0 while _offer_overlay sets the overlay controls (one plot at the end)
        for h in (self.source, self.marker, self.phase):
            h.on_update(lambda _: None if self._quiet else self._overlay_plot())
        self.root = app.server.scene.add_frame("/rec", show_axes=False, position=OFFSET_M)
        self._thread = threading.Thread(target=self._playback, name="rec-playback", daemon=True)
        self._thread.start()

    # ------------------------------------------------------------------ load
    def _paths(self, rec: str, rig: str):
        from solvers.io import confined_path
        if rec == "(none)" or rig == "(none)":
            raise ValueError("put a recording (.c3d/.csv) and a rig (rig/1 JSON) in the sessions folder")
        return confined_path(self.app.store.folder, rec), confined_path(self.app.store.folder, rig)

    def load(self, rec: str, rig: str) -> None:
        """Read the recording and rig (in this thread: a few seconds at most) and show the markers."""
        try:
            rp, gp = self._paths(rec, rig)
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
            self._rec_pc = self.app.server.scene.add_point_cloud("/rec/markers", points=p0.astype(np.float32),
                                                                 colors=(20, 20, 20), point_size=0.008,
                                                                 point_shape="circle", precision="float32")
        self.info.content = (f"**{rec}** with rig **{rig}** ({view.rig_kind}): {len(view.labels)} markers, "
                             f"{len(view.times_s)} frames over {view.times_s[-1] - view.times_s[0]:.2f} s; "
                             f"{view.cycles} cycles at {view.frequency_hz:.3f} Hz; cycle-to-cycle noise floor "
                             f"{view.noise_floor_pct:.3f} % of the spar length.")
        self.fit_btn.disabled = view.rig_kind != "benchtop"
        self.diag_btn.disabled = view.rig_kind != "benchtop"
        self.fit_md.content = self.diag_md.content = ""
        self.app.show_view("Wing")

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

        self.fit_job = self.app.submit(bridge.run_fit_job, rec, rig, int(self.pop.value), int(self.gens.value),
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
        self.app._applying += 1
        self._quiet += 1
        try:
            opts = tuple(o for o in self.source.options if o not in ("(none)", source)) + (source,)
            self.source.options = opts
            self.source.value = source
            keep = self.marker.value if self.marker.value in labels else labels[-1]
            self.marker.options = labels
            self.marker.value = keep
        finally:
            self.app._applying -= 1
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

        self.diag_job = self.app.submit(bridge.run_diagnosis_job, rec, rig, cands, name="diagnosis", on_done=done)
        return self.diag_job

    def show_diagnosis(self, d: dict) -> None:
        """Show a diagnosis job's result (``bridge.run_diagnosis_job``): the note, the findings,
        the fit RMSE with/without the found effect, the scene overlay and the plots."""
        with self._lock:
            self.diagnosis = d
            self._t = 0.0
            sc = self.app.server.scene
            for h in (self._avg_pc, self._mod_pc):
                if h is not None:
                    h.remove()
            self._avg_pc = sc.add_point_cloud("/rec/avg", points=np.zeros((1, 3), np.float32),
                                              colors=(20, 20, 20), point_size=0.008, precision="float32")
            self._mod_pc = sc.add_point_cloud("/rec/model", points=np.zeros((1, 3), np.float32),
                                              colors=(220, 40, 40), point_size=0.008, precision="float32")
            if self._rec_pc is not None:
                self._rec_pc.visible = False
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
                self._plot = self.app.server.gui.add_plotly(fig, aspect=1.1)
                if bars is not None:
                    self._bars = self.app.server.gui.add_plotly(bars, aspect=1.5)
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

    def _step(self, dt: float) -> None:
        with self._lock:
            v = self.view
            if v is None:
                return
            self._t += dt * float(self.speed.value)
            d = self.diagnosis
            if d is not None and self._avg_pc is not None:
                ov = d["overlay"]
                tau = np.asarray(ov["tau"], float)
                period = 1.0 / v.frequency_hz
                i = int(np.searchsorted(tau, (self._t / period) % 1.0)) % len(tau)
                self._avg_pc.points = np.nan_to_num(np.asarray(ov["recorded_mean_m"])[i]).astype(np.float32)
                self._mod_pc.points = np.nan_to_num(np.asarray(ov[self._model_key()])[i]).astype(np.float32)
            elif self._rec_pc is not None:
                t = v.times_s[0] + self._t % max(1e-9, v.times_s[-1] - v.times_s[0])
                i = int(np.searchsorted(v.times_s, t)) % len(v.times_s)
                self._rec_pc.points = np.nan_to_num(v.positions_m[i]).astype(np.float32)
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
