"""Browser test of the Recordings tab (issue 10): load the example benchtop recording and
rig, see the markers move, run a short fit in the background and read RMSE before/after."""
from __future__ import annotations

import re
import shutil

import numpy as np
import pytest

from _apputil import ROOT, copy_examples, wait_until, write_yawed_case, open_app
from test_browser import _fill, _page, _shot, browser  # noqa: F401  (fixture re-used)
from workbench import bridge

pytestmark = pytest.mark.browser


@pytest.mark.skipif(bridge.kinematics_module() is None or bridge._module("solvers.calibrate") is None,
                    reason="needs solvers.kinematics and solvers.calibrate")
def test_load_example_recording_short_fit_shows_rmse(browser, tmp_path):
    from solvers.kinematics import read_recording
    folder = copy_examples(tmp_path / "sessions")
    shutil.copy(ROOT / "sessions" / "benchtop-recording.c3d", folder)
    app = open_app(folder / "benchtop-csa40.json")
    try:
        page = _page(browser, app.url)
        page.get_by_role("tab", name="Recordings").click()
        page.get_by_role("button", name="Load recording").click()
        page.get_by_text(re.compile(r"24 markers")).first.wait_for()
        r = app.recordings
        # the markers move, and what is drawn is the recording's own frame
        n0 = r.frames_shown
        wait_until(lambda: r.frames_shown > n0 + 5, "marker playback")
        rec = read_recording(folder / "benchtop-recording.c3d")
        with r._lock:
            i, pts = r.frame, np.array(r._rec_pc.points)
        assert np.allclose(pts, np.nan_to_num(rec.positions_m[i]), atol=1e-6)
        for label, v in (("GA population", "4"), ("GA generations", "1"), ("Polish model runs", "0"),
                         ("Max DSNM cycles", "3")):
            _fill(page, label, v)
        wait_until(lambda: (r.pop.value, r.gens.value, r.polish.value, r.max_cycles.value) == (4, 1, 0, 3),
                   "fit settings typed")
        page.get_by_role("button", name="Run fit").click()
        page.get_by_text(re.compile(r"^Fitting")).first.wait_for()       # shown at once
        wait_until(lambda: r.fit_job is not None and r.fit_job.finished, "the fit job", timeout=900)
        assert r.fit_job.state.value == "done", r.fit_job.error
        res = r.fit_job.result
        # the tuned model is no worse than the nominal one (the GA keeps its best), both shown
        assert res["rmse_pct_after"] <= res["rmse_pct_before"] + 1e-12
        txt = f"RMSE before {res['rmse_pct_before']:.3f} % → after {res['rmse_pct_after']:.3f} %"
        page.get_by_text(txt).first.wait_for()
        _shot(page, "tour-recordings.png")
        # the overlay plots are the fit's: the chosen marker's recorded and model z over the cycle
        wait_until(lambda: r.overlay_fig is not None and r.source.value == "fit", "the fit overlay")
        ov = res["overlay"]
        tip = ov["labels"][-1]
        r.marker.value = tip
        j = list(ov["labels"]).index(tip)

        def shows_tip() -> bool:
            fig = r.overlay_fig
            return (fig.layout.title.text == f"fit: {tip}"
                    and np.allclose(np.asarray(fig.data[4].y, float), 1e3 * ov["recorded_m"][:, j, 2], equal_nan=True)
                    and np.allclose(np.asarray(fig.data[5].y, float), 1e3 * ov["model_m"][:, j, 2], equal_nan=True))
        wait_until(shows_tip, "the tip marker's overlay")
        assert np.ptp(1e3 * ov["recorded_m"][:, j, 2]) > 1.0          # the tip moves by more than a millimetre
        assert list(r.bars_fig.data[0].x) == list(res["rmse_pct_per_phase"])
        page.locator(".js-plotly-plot").first.wait_for()
        page.locator(".js-plotly-plot").first.scroll_into_view_if_needed()
        _shot(page, "tour-recordings-overlay.png")
        page.close()
    finally:
        app.stop()


@pytest.mark.skipif(bridge._module("solvers.discrepancy") is None, reason="needs solvers.discrepancy")
def test_diagnosis_in_the_browser_and_effect_toggle(browser, tmp_path):
    """Diagnose a synthetic recording with a concealed 1.2° camera yaw from the browser: the
    finding is shown, and unticking "Apply the found effect" shows the re-tuned model's RMSE."""
    folder = copy_examples(tmp_path / "sessions")
    write_yawed_case(folder)
    app = open_app(folder / "benchtop-csa40.json")
    try:
        r = app.recordings
        page = _page(browser, app.url)
        page.get_by_role("tab", name="Recordings").click()
        r.rec_file.value, r.rig_file.value = "yawed.c3d", "yawed-rig.json"
        page.get_by_role("button", name="Load recording").click()
        page.get_by_text(re.compile(r"yawed.c3d")).first.wait_for()
        _fill(page, "Candidate effects", "camera_misalignment, aero_drag")
        wait_until(lambda: r.candidates.value == "camera_misalignment, aero_drag", "candidates typed")
        page.get_by_role("button", name="Diagnose").click()
        page.get_by_text(re.compile(r"^Diagnosing")).first.wait_for()     # shown at once
        wait_until(lambda: r.diag_job is not None and r.diag_job.finished, "the diagnosis job", timeout=900)
        assert r.diag_job.state.value == "done", r.diag_job.error
        d = r.diag_job.result
        assert d["findings"][0]["effect"] == "camera_misalignment"
        page.get_by_text(f"Fit RMSE {d['rmse_pct_final']:.3f} %").first.wait_for()
        page.get_by_text(re.compile("Missing: camera-frame misalignment")).first.wait_for()
        _shot(page, "tour-diagnosis.png")
        page.get_by_text("Apply the found effect").first.click()
        page.get_by_text(f"Fit RMSE {d['rmse_pct_retuned']:.3f} %").first.wait_for()
        assert r.effect.value is False and r.displayed_rmse_pct() == pytest.approx(d["rmse_pct_retuned"])
        _shot(page, "browser-diagnosis-effect-off.png")
        page.close()
    finally:
        app.stop()
