"""Headless tests of the Recordings tab (issue 10): the drawn markers are the recording's,
and after a diagnosis the effect toggle switches the drawn model between the retuned model
and the model with the found effect (the Diagnosis overlay arrays)."""
from __future__ import annotations

import shutil

import numpy as np
import pytest

from _apputil import ROOT, copy_examples, free_port, wait_until
from workbench import bridge

pytestmark = pytest.mark.skipif(bridge.kinematics_module() is None, reason="needs solvers.kinematics")


def test_recording_loads_and_effect_toggle_switches_model(tmp_path):
    from solvers.kinematics import cycle_average_for_rig, read_recording, read_rig
    from workbench.app import WorkbenchApp
    folder = copy_examples(tmp_path)
    shutil.copy(ROOT / "sessions" / "benchtop-recording.c3d", folder)
    app = WorkbenchApp(folder / "benchtop-csa40.json", port=free_port(), autosave=False)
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
             "overlay": ov}
        job = type("J", (), {"state": type("S", (), {"value": "done"})(), "result": d, "error": None})()
        r._paths_loaded = (str(folder / "benchtop-recording.c3d"), str(folder / "benchtop-rig.json"))
        # run the job's completion path directly (the diagnosis itself is solvers.discrepancy's, tested there)
        captured = {}
        r.app.submit = lambda fn, *a, name, on_done=None, **k: captured.setdefault("cb", on_done) or job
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
    finally:
        app.stop()
