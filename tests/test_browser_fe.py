"""Browser test of the FE tab (issue 10): run the CCM FE on the designer's design from the
browser and see the stress-coloured deformed solid, then "Make compliant joint" and see the
Wing tab's CJ take the FE's stiffness."""
from __future__ import annotations

import re

import pytest

from _apputil import copy_examples, wait_until, open_app
from test_browser import _fill, _page, _shot, browser  # noqa: F401  (fixture re-used)
from workbench import bridge

pytestmark = [pytest.mark.browser, pytest.mark.slow,
              pytest.mark.skipif(not bridge.fe_available() or not bridge.cj_job_available(),
                                 reason="needs solvers.fe and geometry.mesh")]


def test_fe_run_and_make_compliant_joint_in_the_browser(browser, tmp_path):
    folder = copy_examples(tmp_path / "sessions")
    app = open_app(folder / "ga10-41-wing.json")
    try:
        f, w = app.fe, app.wing
        page = _page(browser, app.url)
        page.get_by_role("tab", name="FE").click()
        f.mesh.value = "coarse"
        _fill(page, "Load steps", "3")
        wait_until(lambda: f.steps.value == 3, "load steps typed")
        page.get_by_role("button", name="Run FE").click()
        page.get_by_text(re.compile(r"^Meshing and solving")).first.wait_for()      # shown at once
        wait_until(lambda: f.job is not None and f.job.finished, "the FE job", timeout=1800)
        assert f.job.state.value == "done", f.job.error
        wait_until(lambda: f.result is not None and f._mesh_h is not None, "the FE result drawn")
        peak = f.result["cases"]["upstroke"]["peak_von_mises_pa"]
        page.get_by_text(re.compile(re.escape(f"{peak / 1e6:.1f} MPa"))).first.wait_for()
        page.get_by_text(re.compile(r"Colour: nodal von Mises")).first.wait_for()
        _shot(page, "tour-fe.png")
        page.get_by_role("button", name="Make compliant joint").click()
        page.get_by_text(re.compile(r"^Making the compliant joint")).first.wait_for()
        wait_until(lambda: f.cj_job is not None and f.cj_job.finished, "the CJ job", timeout=1800)
        assert f.cj_job.state.value == "done", f.cj_job.error
        wait_until(lambda: f.cj_result is not None, "the CJ placed")
        k = f.cj_result["joint"]["ks_nm_per_rad"][0][0]
        page.get_by_text(re.compile(re.escape(f"kφφ {k:.4g}"))).first.wait_for()
        assert w.layout.placements[w.selected].cj.k_phiphi == k
        page.get_by_role("tab", name="Wing").click()
        _shot(page, "browser-fe-cj-in-wing.png")
        page.close()
    finally:
        app.stop()
