"""Browser tests of issue 10 (Study tab and APOF browser), Playwright + Debian's chromium.

1. A tiny DSNM study (4 designs, 1 cycle each) runs to completion from the GUI; a
   click on an APOF sphere in the 3D scene shows that design's parameters in the
   panel and its wing animating (frames advance in the browser).
2. A ZDT1 study runs in its job process: the tab is closed while it runs, a new
   tab shows it still advancing; Pause stops it (the generation stays put), Resume
   continues it to the budget, and the resumed archive is the study's whole history.
Waits are on state, never on sleeps; screenshots go to tests/artifacts/.
"""
from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest

from _apputil import ROOT, copy_examples, wait_until, open_app
from test_browser import _doc_shot, _fill, _log, _open_tab, _page, _shot, browser  # noqa: F401  (fixture re-used)
from workbench import bridge

pytestmark = pytest.mark.browser

needs = pytest.mark.skipif(bridge.optimize_module() is None or bridge.dsnm_module() is None,
                           reason="needs solvers.optimize and solvers.dsnm")


def _screen_xy(app, page, world):
    """Pixel position in the page of scene point ``world`` (m) seen by the only client's camera."""
    cam = next(iter(app.server.get_clients().values())).camera
    pos, look, up = (np.asarray(v, float) for v in (cam.position, cam.look_at, cam.up_direction))
    f = look - pos
    f /= np.linalg.norm(f)
    r = np.cross(f, up)
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    d = np.asarray(world, float) - pos
    xc, yc, zc = d @ r, d @ u, d @ f
    box = page.locator("canvas").first.bounding_box()
    t = math.tan(cam.fov / 2)
    nx = xc / (zc * t * (box["width"] / box["height"]))
    ny = yc / (zc * t)
    return box["x"] + (nx + 1) / 2 * box["width"], box["y"] + (1 - ny) / 2 * box["height"]


def _open_study(page, name):
    _open_tab(page, "Study")
    sel = page.locator(f'[id="{page.locator("label", has_text="Study file").first.get_attribute("for")}"]')
    sel.click()
    page.get_by_role("option", name=name).click()
    page.get_by_role("button", name="Load study file").click()


@needs
@pytest.mark.slow      # 177 s on the loaded 2-core machine (most of it the GPU-less chromium drawing)
def test_small_dsnm_study_click_apof_point_animates(browser, tmp_path):
    folder = copy_examples(tmp_path / "sessions")
    doc = json.loads((folder / "dsnm-config1.study.json").read_text())
    doc.update(name="tiny-dsnm", archive="tiny-dsnm.archive.jsonl",
               family_params={"cj_preset": "ga10-41", "cycles": 1}, convergence=None)
    (folder / "tiny-dsnm.study.json").write_text(json.dumps(doc))
    app = open_app(folder / "benchtop-csa40.json")
    try:
        page = _page(browser, app.url)
        _open_study(page, "tiny-dsnm.study.json")
        wait_until(lambda: app.study.spec is not None and app.study.spec.name == "tiny-dsnm", "study loaded")
        _fill(page, "Population", "4")
        _fill(page, "Generations", "0")
        wait_until(lambda: app.study.population.value == 4 and app.study.generations.value == 0, "budget typed")
        page.get_by_role("button", name="Run study").click()
        page.get_by_text(re.compile(r"Starting|running")).first.wait_for()     # shown at once
        wait_until(lambda: app.study.job is not None and app.study.job.finished, "the study", timeout=600)
        assert app.study.job.state.value == "done", app.study.job.error
        # the monitor reads the archive twice a second: wait for it to hold the whole generation
        wait_until(lambda: app.study.state is not None and len(app.study.state.records) == 4, "the archive read")
        wait_until(lambda: len(app.study._nodes) > 0, "the front drawn")
        st = app.study.state
        assert st.evaluations + st.infeasible == 4
        page.get_by_text("Aggregated Pareto-optimal front").first.wait_for()
        # the front, seen in view "Front": click the sphere of one APOF design in the 3D scene
        page.get_by_text(re.compile(r"designs shown")).first.wait_for()
        app.view.value = "Front"
        rid = int(app.study.front[0]["id"])
        h = app.study._nodes[rid]
        wait_until(lambda: app.server.get_clients() and np.allclose(
            next(iter(app.server.get_clients().values())).camera.look_at, (0.15, 0.15, -0.12), atol=1e-3),
            "the camera on the front")
        _shot(page, "browser-study-front.png")
        x, y = _screen_xy(app, page, h.position)
        page.mouse.click(x, y)
        wait_until(lambda: app.study.selected_id is not None, "the sphere click reached the server")
        rid = app.study.selected_id
        rec = app.study.selected_record
        # the panel shows that design's parameters, and the session's wing is that design
        page.get_by_text(f"Design {rid}").first.wait_for()
        k = rec["inputs"]["k_phiphi"]
        page.get_by_text(f"{k:.5g}").first.wait_for()
        wait_until(lambda: abs(app.session.wing["placements"][0]["cj"]["ks_nm_per_rad"][0][0] - k) < 1e-9,
                   "the design in the session's wing")
        # the dashboard shares the selection (issue 18): the trial table marks it, the Design list
        # holds it, Insight's parallel coordinates draw it as the one red line
        assert f"| ▶ | {rid} |" in app.study.table_md.content and app.study.point.value == str(rid)
        ins = app.insight
        wait_until(lambda: ins.pc_fig is not None and ins.pc_pick.value == str(rid), "the parallel coordinates")
        ids = [int(r["id"]) for r in app.study.state.records if r["status"] == "ok" and r.get("outputs")]
        assert list(ins.pc_fig.data[0].line.color) == [1.0 if i == rid else 0.0 for i in ids]
        # its kinematics animate: the DSNM of that design runs, then frames advance in the browser
        wait_until(lambda: app.study.dsnm_job is not None and app.study.dsnm_job.finished, "its DSNM run",
                   timeout=900)
        assert app.study.dsnm_job.state.value == "done", app.study.dsnm_job.error
        wait_until(lambda: app.dsnm.anim is not None and app.dsnm.playing, "playback")
        assert app.views["wing"]._membrane is not None        # the design's whole wing, membrane included
        _open_tab(page, "DSNM")
        loc = page.locator("p", has_text=re.compile(r"^Frame \d+ /")).first
        loc.wait_for()
        f1 = loc.inner_text()
        wait_until(lambda: loc.inner_text() != f1, "frames to advance")
        _shot(page, "tour-dsnm-from-study.png")
        _doc_shot(page, ROOT / "docs" / "img" / "dsnm-from-study.png")
        # a trial picked in Insight's parallel coordinates is the Study's selection (and sphere)
        other = next(i for i in app.study.table_ids if i != rid)
        _open_tab(page, "Insight")
        ins.pc_pick.value = str(other)
        wait_until(lambda: app.study.selected_id == other and app.study.point.value == str(other), "the pick")
        assert tuple(app.study._nodes[other].color) == (230, 30, 30)
        page.get_by_text(re.compile(rf"design \*\*{other}\*\* in red|design {other} in red")).first.wait_for()
        _doc_shot(page, ROOT / "docs" / "img" / "study-dashboard.png")
        page.close()
    finally:
        app.stop()


@needs
def test_study_survives_tab_close_pause_resume(browser, tmp_path):
    from solvers.optimize.archive import read_archive
    folder = copy_examples(tmp_path / "sessions")
    doc = json.loads((folder / "zdt1.study.json").read_text())
    # 20 designs a generation, 50 ms each (the family's test delay): about 1 s a generation;
    # the budget is never reached: the test cancels the study after it resumed
    doc.update(name="zdt1-long", archive="zdt1-long.archive.jsonl", convergence=None,
               family_params={"delay_s": 0.05}, budget={"population": 20, "generations": 500})
    (folder / "zdt1-long.study.json").write_text(json.dumps(doc))
    app = open_app(folder / "benchtop-csa40.json")
    try:
        a = _page(browser, app.url)
        _open_study(a, "zdt1-long.study.json")
        wait_until(lambda: app.study.spec is not None and app.study.spec.name == "zdt1-long", "study loaded")
        _log("loaded")
        a.get_by_role("button", name="Run study").click()
        wait_until(lambda: app.study.state is not None and app.study.state.generation >= 1, "first generations")
        _log("running")
        a.close()                                    # the tab goes away; the study does not
        g_closed = app.study.state.generation
        b = _page(browser, app.url)
        b.get_by_role("tab", name="Study").click()
        b.get_by_text(re.compile(r"^running")).first.wait_for()
        wait_until(lambda: app.study.state.generation > g_closed, "the study advancing with the tab closed")
        _log("new tab sees it")
        b.get_by_role("button", name="Pause").click()
        wait_until(lambda: app.study.job.finished and app.study.paused, "paused")
        b.get_by_text("Paused").first.wait_for()
        g_paused = read_archive(app.study.archive_path).records[-1]["gen"]
        assert g_paused < 500, "the study finished before it could be paused: raise the budget"
        n_paused = len(read_archive(app.study.archive_path).records)
        app.study.refresh()
        assert len(read_archive(app.study.archive_path).records) == n_paused   # nothing runs while paused
        _shot(b, "browser-study-paused.png")
        b.get_by_role("button", name="Resume").click()
        _log("resumed")
        wait_until(lambda: app.study.running and app.study.state.generation >= g_paused + 2, "resumed, advancing")
        b.get_by_text(re.compile(r"^running")).first.wait_for()
        b.get_by_role("button", name="Cancel study").click()
        wait_until(lambda: app.study.job.finished, "cancelled")
        assert app.study.job.state.value == "cancelled"
        recs = read_archive(app.study.archive_path).records
        gens = sorted({r["gen"] for r in recs})
        assert gens == list(range(gens[-1] + 1)) and gens[-1] > g_paused   # no generation lost at the pause
        assert [r["id"] for r in recs] == list(range(len(recs)))           # one history across the resume
        slots = [(r["gen"], r["slot"]) for r in recs]
        assert len(slots) == len(set(slots))                               # nothing evaluated twice
        b.get_by_text("Cancelled").first.wait_for()
        # the tour view: the front of this ZDT1 run in the scene and its projection in the panel
        app.view.value = "Front"
        b.get_by_role("tab", name="Study").click()
        b.get_by_text("Aggregated Pareto-optimal front").first.scroll_into_view_if_needed()
        _shot(b, "tour-study.png")
        _shot(b, "browser-study-cancelled.png")
        b.close()
    finally:
        app.stop()
