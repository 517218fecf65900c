"""Recordings tab (issue 10): load a benchtop recording (.c3d/.csv) and its rig (rig/1),
watch the markers move, calibrate the DSNM to it and diagnose what the model misses —
both as background jobs — and compare recorded and model markers.

Scene (view "Wing" area, node ``/rec``): the recorded markers (black) play at the
recording's own time scale × speed; after a diagnosis the averaged cycle (black)
plays beside the model's markers (red) on the same τ grid, with or without the found
effect ("Apply the found effect"). Plots: marker z over the cycle, recorded vs model.
"""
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

FPS = 25.0
OFFSET_M = (-0.3, 0.0, 0.0)   # the recording is drawn beside the wing model (rig frame shifted by this)


class RecordingsPanel:
    def __init__(self, app: "WorkbenchApp") -> None:
        self.app = app
        gui = app.server.gui
        self.available = bridge.kinematics_module() is not None
        folder = app.store.folder
        recs = bridge.recording_files(folder) or ("(none)",)
        rigs = bridge.rig_files(folder) or ("(none)",)
        self.rec_file = gui.add_dropdown("Recording", recs, initial_value=recs[0])
        self.rig_file = gui.add_dropdown("Rig", rigs, initial_value=rigs[0])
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
            self.diag_btn = gui.add_button("Diagnose", disabled=True)
            self.effect = gui.add_checkbox("Apply the found effect", initial_value=True, disabled=True)
            self.diag_md = gui.add_markdown("")
            self.marker = gui.add_dropdown("Overlay marker", ("(none)",), initial_value="(none)")
        self.plots = gui.add_folder("Overlays")
        self._plot = None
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
        self.effect.on_update(lambda _: self._overlay_plot())
        self.marker.on_update(lambda _: self._overlay_plot())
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
            self.fit_result = r = job.result
            rows = "\n".join(f"| {k} | {v['value']:.5g} {v['unit']} |" for k, v in r["params_display"].items())
            ph = " · ".join(f"{k} {v:.3f} %" for k, v in r["rmse_pct_per_phase"].items())
            worst = sorted(r["rmse_pct_per_marker"].items(), key=lambda kv: -kv[1])[:4]
            self.fit_md.content = (f"**RMSE before {r['rmse_pct_before']:.3f} % → after {r['rmse_pct_after']:.3f} %** "
                                   f"of the spar length (eq. 3.34; noise floor {r['noise_floor_pct']:.3f} %), "
                                   f"{r['evaluations']} model runs.\n\n| parameter | tuned |\n|---|---|\n{rows}\n\n"
                                   f"Per phase: {ph}\n\nWorst markers: "
                                   + ", ".join(f"{k} {v:.3f} %" for k, v in worst))

        self.fit_job = self.app.submit(bridge.run_fit_job, rec, rig, int(self.pop.value), int(self.gens.value),
                                       int(self.polish.value), int(self.max_cycles.value), name="fit to recording",
                                       on_done=done)
        return self.fit_job

    def run_diagnosis(self) -> Optional["Job"]:
        if self.view is None or (self.diag_job is not None and not self.diag_job.finished):
            return None
        rec, rig = self._paths_loaded
        self.diag_md.content = "Diagnosing… (retune, then screen each candidate effect)"

        def done(job: "Job") -> None:
            if job.state.value != "done":
                self.diag_md.content = f"**Diagnosis {job.state.value}:** {job.error}"
                return
            d = job.result
            with self._lock:
                self.diagnosis = d
                ov = d["overlay"]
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
                labels = tuple(ov["labels"])
                self.marker.options = labels
                self.marker.value = labels[-1]
            self.effect.disabled = not d["findings"]
            fr = "\n".join(f"| {f['effect']} | {f['where']} | {f['rmse_pct_before']:.3f} → {f['rmse_pct_after']:.3f} "
                           f"| {f['delta_bic']:.1f} |" for f in d["findings"])
            self.diag_md.content = (f"{d['note']}\n\n| effect | where | RMSE % | ΔBIC |\n|---|---|---|---|\n{fr}"
                                    if d["findings"] else d["note"])
            self._overlay_plot()

        self.diag_job = self.app.submit(bridge.run_diagnosis_job, rec, rig, name="diagnosis", on_done=done)
        return self.diag_job

    # ------------------------------------------------------------------ display
    def _model_key(self) -> str:
        return "model_final_m" if self.effect.value and not self.effect.disabled else "model_retuned_m"

    def _overlay_plot(self) -> None:
        d = self.diagnosis
        if d is None or self.marker.value == "(none)":
            return
        ov = d["overlay"]
        j = list(ov["labels"]).index(self.marker.value)
        tau = np.asarray(ov["tau"], float)
        rec = np.asarray(ov["recorded_mean_m"], float)[:, j, 2] * 1e3
        mod = np.asarray(ov[self._model_key()], float)[:, j, 2] * 1e3
        if self._plot is not None:
            self._plot.remove()
        with self.plots:
            self._plot = self.app.server.gui.add_uplot(
                (tau, rec, mod), (uplot.Series(label="τ"), uplot.Series(label="recorded", stroke="#222", width=1.5),
                                  uplot.Series(label="model" + (" + effect" if self._model_key() == "model_final_m"
                                                                else ""), stroke="#d62728", width=1.5)),
                title=f"{self.marker.value}: z over the cycle (mm)", aspect=1.6, scales={"x": {"time": False}})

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
