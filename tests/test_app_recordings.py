"""Headless tests of the Recordings tab (issue 10): the drawn markers are the recording's,
and after a diagnosis the effect toggle switches the drawn model between the retuned model
and the model with the found effect (the Diagnosis overlay arrays)."""
from __future__ import annotations

import shutil

import numpy as np
import pytest

from _apputil import ROOT, copy_examples, wait_until, write_yawed_case, open_app
from workbench import bridge

pytestmark = pytest.mark.skipif(bridge.kinematics_module() is None, reason="needs solvers.kinematics")


def test_recording_loads_and_effect_toggle_switches_model(tmp_path):
    from solvers.kinematics import cycle_average_for_rig, read_recording, read_rig
    folder = copy_examples(tmp_path)
    shutil.copy(ROOT / "sessions" / "benchtop-recording.c3d", folder)
    app = open_app(folder / "benchtop-csa40.json")
    try:
        r = app.recordings
        assert "benchtop-recording.c3d" in r.rec_file.options and "benchtop-rig.json" in r.rig_file.options
        assert "benchtop-csa40.json" not in r.rig_file.options          # only rig/1 files are offered
        r.load("benchtop-recording.c3d", "benchtop-rig.json")
        rec = read_recording(folder / "benchtop-recording.c3d")
        ca = cycle_average_for_rig(rec, read_rig(folder / "benchtop-rig.json"))
        assert r.view.frequency_hz == pytest.approx(ca.frequency_hz)
        assert f"{len(rec.labels)} markers" in r.info.content
        # a diagnosis result as the job returns it: two model variants on the averaged grid
        K, M = ca.tau.size, len(ca.labels)
        base = np.nan_to_num(ca.positions_m)
        ov = {"tau": ca.tau, "labels": list(ca.labels), "recorded_mean_m": base,
              "model_retuned_m": base + 0.01, "model_final_m": base + 0.002}
        d = {"findings": [{"effect": "spar_drag", "where": "outer spar", "rmse_pct_before": 1.0,
                           "rmse_pct_after": 0.5, "delta_bic": -20.0}], "note": "Spar drag explains it.",
             "overlay": ov, "rmse_pct_retuned": 1.0, "rmse_pct_final": 0.5, "noise_floor_pct": 0.4}
        job = type("J", (), {"state": type("S", (), {"value": "done"})(), "result": d, "error": None})()
        r._paths_loaded = (str(folder / "benchtop-recording.c3d"), str(folder / "benchtop-rig.json"))
        # run the job's completion path directly (the diagnosis itself is solvers.identify.s, tested there)
        captured = {}
        r.ctx.submit = lambda fn, *a, name, on_done=None, **k: captured.setdefault("cb", on_done) or job
        r.run_diagnosis()
        captured["cb"](job)
        assert "Spar drag explains it." in r.diag_md.content and "spar_drag" in r.diag_md.content
        wait_until(lambda: r._mod_pc is not None and r.frames_shown > 2, "overlay playback")
        r.effect.value = True
        with r._lock:
            r._step(0.0)
            i, pts = r.frame, np.array(r._mod_pc.points)
        assert np.allclose(pts, ov["model_final_m"][i], atol=1e-6)
        r.effect.value = False
        with r._lock:
            r._step(0.0)
            i, pts = r.frame, np.array(r._mod_pc.points)
        assert np.allclose(pts, ov["model_retuned_m"][i], atol=1e-6)
        assert np.allclose(np.array(r._avg_pc.points), base[i], atol=1e-6)
        # the residual at each marker as a colour: |recorded − model| = 0.01·√3 m for every marker of the
        # re-tuned model (base + 0.01), the top of the scale → all yellow; with the effect 0.002·√3 m → 1/5
        from workbench.views.meshes import colormap
        assert r.residual_max_m == pytest.approx(0.01 * np.sqrt(3))
        assert (np.asarray(r.residual_colors) == colormap(1.0)).all()
        r.effect.value = True
        with r._lock:
            r._step(0.0)
        assert r.residual_max_m == pytest.approx(0.002 * np.sqrt(3))
        # short trails: the last frames of each marker, recorded and model
        i = r.frame
        seg = np.asarray(r._trails[0].points)
        from workbench.panels.recordings import TRAIL_FRAMES
        assert seg.shape == (TRAIL_FRAMES * M, 2, 3)
        assert np.allclose(seg[-M:, 1], base[i], atol=1e-6)             # the trail ends at the marker now
        assert "residual" in r.residual_md.content
    finally:
        app.stop()


def test_fit_overlay_plots_are_the_fit_reports_data(tmp_path):
    """The Recordings tab's overlay plots (per marker, per phase A–B … D–A) and RMSE bars show
    exactly a FitReport's overlay arrays and per-phase / per-marker numbers."""
    from solvers.identify import ModelCycle, evaluate
    from solvers.kinematics import cycle_average_for_rig, read_recording, read_rig
    folder = copy_examples(tmp_path)
    shutil.copy(ROOT / "sessions" / "benchtop-recording.c3d", folder)
    ca = cycle_average_for_rig(read_recording(folder / "benchtop-recording.c3d"), read_rig(folder / "benchtop-rig.json"))
    # a model that is the recorded mean cycle scaled along y and lagging by 3 samples: a real, non-trivial misfit
    pos = np.roll(np.nan_to_num(ca.positions_m) * np.array([1.0, 1.02, 0.97]), 3, axis=0)
    rep = evaluate(ca, lambda p: ModelCycle(tuple(ca.labels), pos))
    assert rep.rmse_pct_after > 0
    out = {**rep.summary(), "params_display": {}, "overlay": bridge.fit_overlay(rep, ca)}
    app = open_app(folder / "benchtop-csa40.json")
    try:
        r = app.recordings
        r.load("benchtop-recording.c3d", "benchtop-rig.json")
        r.show_fit(out)
        assert r.source.value == "fit"
        ov = rep.overlay
        tau = np.asarray(ov["tau"])
        phases = ca.phase_of(tau)
        assert set(phases) == {"A-B", "B-C", "C-D", "D-A"}
        for marker in (ov["labels"][-1], ov["labels"][len(ov["labels"]) // 2]):
            j = list(ov["labels"]).index(marker)
            r.marker.value = marker
            for ph in ("whole cycle", "A-B", "C-D", "D-A"):
                r.phase.value = ph
                fig = r.overlay_fig
                mask = np.ones(tau.size, bool) if ph == "whole cycle" else phases == ph
                assert 0 < mask.sum() <= tau.size
                for k in range(3):
                    rec_tr, mod_tr = fig.data[2 * k], fig.data[2 * k + 1]
                    assert rec_tr.name == "recorded" and mod_tr.name == "tuned model"
                    assert np.array_equal(np.asarray(rec_tr.x), tau[mask])
                    assert np.allclose(np.asarray(rec_tr.y, float), 1e3 * ov["recorded_m"][mask, j, k], equal_nan=True)
                    assert np.allclose(np.asarray(mod_tr.y, float), 1e3 * ov["model_m"][mask, j, k], equal_nan=True)
        bars = r.bars_fig
        assert list(bars.data[0].x) == list(rep.rmse_pct_per_phase)
        assert np.allclose(bars.data[0].y, list(rep.rmse_pct_per_phase.values()))
        assert list(bars.data[1].x) == list(rep.rmse_pct_per_marker)
        assert np.allclose(bars.data[1].y, list(rep.rmse_pct_per_marker.values()))
        assert r._plot is not None and r._bars is not None
        assert f"after {rep.rmse_pct_after:.3f} %" in r.fit_md.content
    finally:
        app.stop()


@pytest.mark.skipif(bridge._module("solvers.identify") is None, reason="needs solvers.identify")
@pytest.mark.slow   # a real diagnosis; on the 3R baseline of issue 16 about 5× the rigid-CCM cost
def test_real_diagnosis_from_the_gui_and_effect_toggle_changes_fit_rmse(tmp_path):
    """A real diagnosis as a background job from the Recordings tab, on a synthetic benchtop
    recording with a concealed camera yaw of 1.2° (solvers.identify.cases, built on
    solvers.identify.synthetic): the finding and note are shown, and toggling the found effect
    switches the displayed fit RMSE between the Diagnosis' re-tuned and final numbers and the
    drawn model between its overlays."""
    folder = copy_examples(tmp_path)
    write_yawed_case(folder, n_cycles=4, solid=True)   # solid spar: the CCM rig's 3R diagnosis is > 900 s
    app = open_app(folder / "benchtop-csa40.json")
    try:
        r = app.recordings
        r.load("yawed.c3d", "yawed-rig.json")
        assert not r.diag_btn.disabled
        r.candidates.value = "gremlins"
        assert r.run_diagnosis() is None and "gremlins" in r.diag_md.content      # refused, named
        r.candidates.value = "camera_misalignment, aero_drag"
        job = r.run_diagnosis()
        assert job is not None and r.diag_md.content.startswith("Diagnosing")
        job.wait(1200)
        assert job.state.value == "done", job.error
        d = job.result
        wait_until(lambda: r.diagnosis is d and r.overlay_fig is not None and r.source.value == "diagnosis"
                   and r.overlay_fig.layout.title.text == f"diagnosis: {r.marker.value}", "the diagnosis shown")
        assert d["findings"] and d["findings"][0]["effect"] == "camera_misalignment"
        assert "camera_misalignment" in r.diag_md.content and d["note"].splitlines()[0] in r.diag_md.content
        # the fix brings the held-out RMSE to within 1.3× the noise floor (what the dissertation's §3.7 asks)
        assert d["rmse_pct_final"] < 1.3 * d["noise_floor_pct"] < d["rmse_pct_retuned"]
        assert not r.effect.disabled and r.effect.value
        assert r.displayed_rmse_pct() == pytest.approx(d["rmse_pct_final"])
        assert f"Fit RMSE {d['rmse_pct_final']:.3f} %" in r.diag_rmse_md.content
        assert r.overlay_fig.data[1].name == "model + effect"
        ov, j = d["overlay"], list(d["overlay"]["labels"]).index(r.marker.value)
        assert np.allclose(np.asarray(r.overlay_fig.data[1].y, float), 1e3 * ov["model_final_m"][:, j, 0])
        r.effect.value = False
        wait_until(lambda: r.overlay_fig.data[1].name == "model re-tuned", "the re-tuned model plotted")
        assert r.displayed_rmse_pct() == pytest.approx(d["rmse_pct_retuned"])
        assert f"Fit RMSE {d['rmse_pct_retuned']:.3f} %" in r.diag_rmse_md.content
        assert r.overlay_fig.data[1].name == "model re-tuned"
        assert np.allclose(np.asarray(r.overlay_fig.data[1].y, float), 1e3 * ov["model_retuned_m"][:, j, 0])
        with r._lock:
            r._step(0.0)
            i, pts = r.frame, np.array(r._mod_pc.points)
        assert np.allclose(pts, np.nan_to_num(ov["model_retuned_m"][i]), atol=1e-6)
    finally:
        app.stop()


def test_rig_dropdown_follows_the_recording():
    from workbench.panels.recordings import matching_rig
    rigs = ("benchtop-ccm-rig.json", "benchtop-rig.json", "yawed-rig.json")
    assert matching_rig("benchtop-recording.c3d", rigs) == "benchtop-rig.json"
    assert matching_rig("benchtop-ccm-recording.c3d", rigs) == "benchtop-ccm-rig.json"
    assert matching_rig("yawed.c3d", rigs) == "yawed-rig.json"
    assert matching_rig("other.csv", rigs) == "benchtop-ccm-rig.json"


def test_gui_fit_and_diagnose_call_the_cli_entry_points(tmp_path, monkeypatch):
    """The app's fit and diagnose jobs and the CLI commands call the same functions,
    ``solvers.identify.fit`` and ``solvers.identify.diagnose``, with the same recording and rig."""
    import argparse
    import solvers.identify as ident
    from workbench.commands import diagnose as diag_cmd, fit as fit_cmd

    rec, rig = str(ROOT / "sessions" / "benchtop-ccm-recording.c3d"), str(ROOT / "sessions" / "benchtop-ccm-rig.json")
    calls = []

    class _Stop(Exception):
        pass

    def spy(kind):
        def f(recording, rig_, **kw):
            calls.append((kind, type(recording).__name__, len(recording.times_s), rig_.kind, kw.get("pop"),
                          kw.get("candidates")))
            raise _Stop()
        return f

    monkeypatch.setattr(ident, "fit", spy("fit"))
    monkeypatch.setattr(ident, "diagnose", spy("diagnose"))
    for job in (lambda: bridge.run_fit_job(rec, rig, 6, 2, 5, 8),
                lambda: fit_cmd.run(argparse.Namespace(recording=rec, rig=rig, params=None, pop=6, generations=2,
                                                       polish=5, seed=0, rigid=False, max_cycles=8,
                                                       no_driver_correction=False, driver_rounds=1, report=None),
                                    None),
                lambda: bridge.run_diagnosis_job(rec, rig, None),
                lambda: diag_cmd.run(argparse.Namespace(recording=rec, rig=rig, candidates=None, overlay=False))):
        with pytest.raises(_Stop):
            job()
    assert [c[0] for c in calls] == ["fit", "fit", "diagnose", "diagnose"]
    assert calls[0] == calls[1] and calls[2] == calls[3], calls


def test_rig_drawn_with_the_markers_spar_line_and_ccm(tmp_path):
    """The recording's rig is drawn where its markers are: the spar as a line joining the spar markers
    root → tip in the order of the rig's stations (a dropout leaves a gap), its CCM as a dot on that line
    at the rig's station (centre_frac × spar length)."""
    import json
    from solvers.kinematics import read_recording
    folder = copy_examples(tmp_path, extra=("benchtop-ccm-recording.c3d",))
    app = open_app(folder / "benchtop-csa40.json")
    try:
        r = app.recordings
        r.load("benchtop-ccm-recording.c3d", "benchtop-ccm-rig.json")
        assert "CCM CSA" in r.info.content
        rig = json.loads((folder / "benchtop-ccm-rig.json").read_text())
        rec = read_recording(folder / "benchtop-ccm-recording.c3d")
        st = rig["markers"]
        order = sorted((lab for lab in rec.labels if lab in st), key=st.get)
        k = next(i for i in range(len(rec.times_s))
                 if np.all(np.isfinite(rec.positions_m[i, [rec.labels.index(l) for l in order]])))
        with r._lock:
            r._t = rec.times_s[k] - rec.times_s[0]
            r._step(0.0)
            i = r.frame
            seg = np.asarray(r.rig_segments)
            c = np.asarray(r._rig["ccm"].points)[0]
        P = {lab: rec.positions_m[i, rec.labels.index(lab)] for lab in order}
        want = np.array([(P[a], P[b]) for a, b in zip(order[:-1], order[1:])
                         if np.all(np.isfinite(P[a])) and np.all(np.isfinite(P[b]))])
        assert seg.shape == want.shape and np.allclose(seg, want)
        s_c = rig["ccm"]["center_frac"] * rig["spar"]["length_m"]
        a = max((l for l in order if st[l] <= s_c), key=st.get)
        b = min((l for l in order if st[l] >= s_c), key=st.get)
        w = (s_c - st[a]) / (st[b] - st[a])
        assert np.allclose(c, (1 - w) * P[a] + w * P[b], atol=1e-6)
    finally:
        app.stop()
