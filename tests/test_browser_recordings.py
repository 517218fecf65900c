"""Browser test of the Recordings tab (issue 10): load the example benchtop recording and
rig, see the markers move, run a short fit in the background and read RMSE before/after."""
from __future__ import annotations

import re
import shutil

import numpy as np
import pytest

from _apputil import ROOT, copy_examples, wait_until, write_yawed_case, open_app
from test_browser import _doc_shot, _fill, _page, _shot, browser  # noqa: F401  (fixture re-used)
from workbench import bridge

pytestmark = pytest.mark.browser


@pytest.mark.skipif(bridge.kinematics_module() is None or bridge._module("solvers.identify") is None,
                    reason="needs solvers.kinematics and solvers.identify")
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


@pytest.mark.skipif(bridge._module("solvers.identify") is None, reason="needs solvers.identify")
@pytest.mark.slow
def test_diagnosis_in_the_browser_and_effect_toggle(browser, tmp_path):
    """Diagnose a synthetic recording with a concealed 1.2° camera yaw from the browser: the
    finding is shown, the recorded markers play beside the model's coloured by their residual,
    and unticking "Apply the found effect" shows the re-tuned model's RMSE. The rig is the solid
    spar (no CCM) and the recording 3 cycles long, one candidate effect: a diagnosis of about
    25 s CPU (the CCM rig's 3R baseline takes > 900 s on 2 cores). The GUI's diagnosis is the
    CLI's: ``solvers.identify.diagnose`` on the same files gives the same numbers."""
    folder = copy_examples(tmp_path / "sessions")
    write_yawed_case(folder, n_cycles=3, solid=True)
    app = open_app(folder / "benchtop-csa40.json")
    try:
        r = app.recordings
        page = _page(browser, app.url)
        page.get_by_role("tab", name="Recordings").click()
        r.rec_file.value, r.rig_file.value = "yawed.c3d", "yawed-rig.json"
        page.get_by_role("button", name="Load recording").click()
        page.get_by_text(re.compile(r"yawed.c3d")).first.wait_for()
        _fill(page, "Candidate effects", "camera_misalignment")
        wait_until(lambda: r.candidates.value == "camera_misalignment", "candidates typed")
        page.get_by_role("button", name="Diagnose").click()
        page.get_by_text(re.compile(r"^Diagnosing")).first.wait_for()     # shown at once
        wait_until(lambda: r.diag_job is not None and r.diag_job.finished, "the diagnosis job", timeout=900)
        assert r.diag_job.state.value == "done", r.diag_job.error
        d = r.diag_job.result
        assert d["findings"][0]["effect"] == "camera_misalignment"
        assert d["rmse_pct_final"] < d["rmse_pct_retuned"]          # the found effect pays
        page.get_by_text(f"Fit RMSE {d['rmse_pct_final']:.3f} %").first.wait_for()
        page.get_by_text(re.compile("Missing: camera-frame misalignment")).first.wait_for()
        _shot(page, "tour-diagnosis.png")
        # the averaged recorded markers play beside the model's, each coloured by its residual (issue 18)
        from workbench.views.meshes import colormap
        f0 = r.frames_shown
        wait_until(lambda: r.frames_shown > f0 + 2 and r.residual_colors is not None, "marker playback")
        with r._lock:
            rec, mod, _ = r._model_pair()
            i, cols = r.frame, np.asarray(r.residual_colors)
        res = np.linalg.norm(np.nan_to_num(rec[i]) - np.nan_to_num(mod[i]), axis=-1)
        assert (cols == colormap(res / r.residual_max_m)).all() and len(set(map(tuple, cols))) > 1
        page.get_by_text(re.compile("coloured by the residual")).first.wait_for()
        _doc_shot(page, ROOT / "docs" / "img" / "diagnosis.png")
        page.get_by_text("Apply the found effect").first.click()
        page.get_by_text(f"Fit RMSE {d['rmse_pct_retuned']:.3f} %").first.wait_for()
        assert r.effect.value is False and r.displayed_rmse_pct() == pytest.approx(d["rmse_pct_retuned"])
        _shot(page, "browser-diagnosis-effect-off.png")
        page.close()
    finally:
        app.stop()
    # one entry point: the CLI's solvers.identify.diagnose on the same files, in this process
    from solvers.identify import diagnose
    from solvers.kinematics import read_recording, read_rig
    ref = diagnose(read_recording(folder / "yawed.c3d"), read_rig(folder / "yawed-rig.json"),
                   candidates=["camera_misalignment"]).to_dict()
    assert [f["effect"] for f in ref["findings"]] == [f["effect"] for f in d["findings"]]
    assert ref["rmse_pct_final"] == pytest.approx(d["rmse_pct_final"], rel=1e-6)
    assert ref["rmse_pct_retuned"] == pytest.approx(d["rmse_pct_retuned"], rel=1e-6)
