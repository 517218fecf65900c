"""Browser test of the Recordings tab's free-flight mode (issue 19): open the example free-flight
recording in headless Chromium, see the body and wings move, read C3 + C4 per cycle."""
from __future__ import annotations

import re
import shutil

import numpy as np
import pytest

from _apputil import ROOT, copy_examples, wait_until, open_app
from test_browser import _fill, _page, _shot, browser  # noqa: F401  (fixture re-used)
from workbench import bridge

pytestmark = [pytest.mark.browser,
              pytest.mark.skipif(bridge.kinematics_module() is None, reason="needs solvers.kinematics")]


def test_open_free_flight_recording_see_body_and_wings_move_read_c34(browser, tmp_path):
    folder = copy_examples(tmp_path / "sessions")
    shutil.copy(ROOT / "sessions" / "freeflight-solid.c3d", folder)
    app = open_app(folder / "benchtop-csa40.json")
    try:
        r = app.recordings
        page = _page(browser, app.url)
        page.get_by_role("tab", name="Recordings").click()
        r.rec_file.value = "freeflight-solid.c3d"                      # its rig follows (freeflight-rig.json)
        wait_until(lambda: r.rig_file.value == "freeflight-rig.json", "the matching rig offered")
        _fill(page, "Bootstrap replicates", "4")
        wait_until(lambda: r.flight.replicates.value == 4, "replicates typed")
        page.get_by_role("button", name="Load recording").click()
        page.get_by_text(re.compile(r"^Analysing the free flight")).first.wait_for()     # shown at once
        wait_until(lambda: r.flight.job is not None and r.flight.job.finished, "the free-flight job", timeout=600)
        assert r.flight.job.state.value == "done", r.flight.job.error
        wait_until(lambda: r.flight.result is not None, "the result shown")          # on_done runs in a thread
        s = r.flight.result["summary"]
        tip = s["cycles"][0]["c3_plus_c4_m"]["RS470"]
        page.get_by_text(re.compile(rf"C3 \+ C4 at RS470: {s['summary']['c3_plus_c4_m:RS470:mean']['mean']:.4f} m"))\
            .first.wait_for()
        page.get_by_text(re.compile(r"cycles in 2 windows kept by the tether test")).first.wait_for()
        # the body and wings move: the drawn segments change between frames
        f0 = r.frames_shown
        with r._lock:
            seg0 = np.array(r.flight.segments) if r.flight.segments is not None else None
        wait_until(lambda: r.frames_shown > f0 + 5, "playback")
        with r._lock:
            seg1 = np.array(r.flight.segments)
        assert seg1.shape == (6 + 16 + 4, 2, 3)
        assert seg0 is None or np.max(np.abs(seg1 - seg0)) > 1e-3
        # the per-cycle C3 + C4 plot is drawn in the page, with the first cycle's numbers
        page.locator(".js-plotly-plot").first.wait_for()
        fig = r.flight.cycles_fig
        assert np.asarray(fig.data[3].y, float)[0] == pytest.approx(tip["mean"])
        assert np.asarray(fig.data[5].y, float)[0] == pytest.approx(tip["max"])
        page.locator(".js-plotly-plot").last.scroll_into_view_if_needed()
        _shot(page, "browser-free-flight.png")
        page.close()
    finally:
        app.stop()
