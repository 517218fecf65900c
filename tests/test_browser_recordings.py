"""Browser test of the Recordings tab (issue 10): load the example benchtop recording and
rig, see the markers move, run a short fit in the background and read RMSE before/after."""
from __future__ import annotations

import re
import shutil

import numpy as np
import pytest

from _apputil import ROOT, copy_examples, free_port, wait_until
from test_browser import _fill, _page, _shot, browser  # noqa: F401  (fixture re-used)
from workbench import bridge

pytestmark = pytest.mark.browser


@pytest.mark.skipif(bridge.kinematics_module() is None or bridge._module("solvers.calibrate") is None,
                    reason="needs solvers.kinematics and solvers.calibrate")
def test_load_example_recording_short_fit_shows_rmse(browser, tmp_path):
    from solvers.kinematics import read_recording
    from workbench.app import WorkbenchApp
    folder = copy_examples(tmp_path / "sessions")
    shutil.copy(ROOT / "sessions" / "benchtop-recording.c3d", folder)
    app = WorkbenchApp(folder / "benchtop-csa40.json", port=free_port(), autosave=False)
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
        page.close()
    finally:
        app.stop()
