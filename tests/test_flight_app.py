"""The Recordings tab's free-flight mode (issue 19), headless: a free_flight rig sends the recording to
the free-flight analysis job (workbench.bridges.flight, the `workbench flight` entry point); the body and
both spars drawn are the recording's markers; the per-cycle plots are the analysis' numbers; a recording
without a free-flight window gives a message naming it and the tab keeps working."""
from __future__ import annotations

import shutil

import numpy as np
import pytest

from _apputil import ROOT, copy_examples, wait_until, open_app
from workbench import bridge

pytestmark = pytest.mark.skipif(bridge.kinematics_module() is None, reason="needs solvers.kinematics")


def test_free_flight_mode_draws_body_and_wings_and_plots_c34(tmp_path):
    from solvers.kinematics import read_recording
    from workbench.panels.recordings import matching_rig
    folder = copy_examples(tmp_path, extra=("freeflight-solid.c3d", "benchtop-recording.c3d"))
    app = open_app(folder / "benchtop-csa40.json")
    try:
        r = app.recordings
        assert matching_rig("freeflight-solid.c3d", r.rig_file.options) == "freeflight-rig.json"
        r.flight.replicates.value = 4
        r.load("freeflight-solid.c3d", "freeflight-rig.json")
        assert r.flight.active and r.fit_btn.disabled and r.diag_btn.disabled
        wait_until(lambda: r.flight.job is not None and r.flight.job.finished, "the free-flight job", timeout=300)
        assert r.flight.job.state.value == "done", r.flight.job.error
        wait_until(lambda: r.flight.cycles_fig is not None
                   and "RS470" in r.flight.cycles_fig.layout.annotations[1].text, "the result shown")
        s, v = r.flight.result["summary"], r.flight.result["view"]
        assert len(s["windows"]) == 2 and "C3 + C4 at RS470" in r.flight.md.content
        # what is drawn at frame i is the recording's body and spar markers (relative to the CM)
        f0 = r.frames_shown
        wait_until(lambda: r.frames_shown > f0 + 3, "playback")
        rec = read_recording(folder / "freeflight-solid.c3d")
        with r._lock:
            i, seg = r.flight.frame, np.array(r.flight.segments)
        ix = {lab: k for k, lab in enumerate(rec.labels)}
        a, b = v["labels"].index("HEAD"), v["labels"].index("NOSE")
        e = [tuple(x) for x in v["edges"]].index((a, b))
        for got, lab in ((seg[e, 0], "HEAD"), (seg[e, 1], "NOSE")):
            assert np.allclose(got, v["rel_m"][i, v["labels"].index(lab)], atol=1e-6)   # the analysis' frame i
            # and those positions are the recording's: smoothed minus raw over every frame is the camera
            # noise (0.9 mm per axis in the example), not a lag or an offset (one frame's 3-D difference
            # exceeds 3 mm in ~2 % of frames by chance, so no single frame is compared with the raw data)
            d = v["rel_m"][:, v["labels"].index(lab)] - (rec.positions_m[:, ix[lab]] - v["cm_m"])
            d = d[np.isfinite(d).all(axis=1)]
            assert len(d) > 0.9 * len(rec.positions_m)
            assert np.all(np.sqrt(np.mean(d ** 2, axis=0)) < 1.5e-3) and np.all(np.abs(d.mean(axis=0)) < 0.3e-3)
        assert len(v["edges"]) == 6 + 2 * 8 + 4                # body outline, two spars of 8 markers, 4 chords
        # the per-cycle plot shows the analysis' C3 + C4 range of the chosen marker
        fig = r.flight.cycles_fig
        c = s["cycles"]
        for k, st in ((3, "mean"), (4, "min"), (5, "max")):
            assert np.allclose(np.asarray(fig.data[k].y, float), [cy["c3_plus_c4_m"]["RS470"][st] for cy in c])
        r.flight.marker.value = "LS240"
        wait_until(lambda: "LS240" in r.flight.cycles_fig.layout.annotations[1].text, "marker switched")
        assert len(r.flight.timeline_fig.layout.shapes) >= 2               # the kept windows shaded
        # back to a benchtop recording: the benchtop view returns
        r.load("benchtop-recording.c3d", "benchtop-rig.json")
        assert not r.flight.active and r.view is not None and "24 markers" in r.info.content
    finally:
        app.stop()


def test_free_flight_without_a_window_names_it_and_the_tab_keeps_working(tmp_path):
    import importlib.util
    import sys
    from solvers.kinematics import Recording, write_c3d
    spec = importlib.util.spec_from_file_location("flight_synth", ROOT / "benchmarks" / "flight" / "synth.py")
    S = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("flight_synth", S)
    spec.loader.exec_module(S)
    folder = copy_examples(tmp_path)
    t, labels, P, _ = S.make("solid", seed=2, tethered_only=True, duration_s=1.0)
    write_c3d(Recording(t, tuple(labels), P), folder / "freeflight-tethered.c3d")
    shutil.copy(ROOT / "sessions" / "freeflight-solid.c3d", folder)
    app = open_app(folder / "benchtop-csa40.json")
    try:
        r = app.recordings
        r.flight.replicates.value = 2
        r.load("freeflight-tethered.c3d", "freeflight-rig.json")
        wait_until(lambda: r.flight.job is not None and r.flight.job.finished, "the job", timeout=120)
        wait_until(lambda: "no free-flight window" in r.flight.md.content, "the message")
        assert "tether test" in r.flight.md.content
        r.load("freeflight-solid.c3d", "freeflight-rig.json")               # and the next one works
        wait_until(lambda: r.flight.result is not None, "the second analysis", timeout=300)
        assert r.flight.job.state.value == "done"
    finally:
        app.stop()
