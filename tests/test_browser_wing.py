"""Browser test of issue 18: the GA10-41 wing as a wing, Playwright + Debian's chromium.

In the Wing tab the user loads the FSCM474A joint into the GA10-41 wing (a CJ that comes from a
reference design, so it is drawn as that design's CCM solid on its spar); a 1-cycle DSNM run from
the DSNM tab then animates the whole wing — spar tubes, the membrane following the links, the
CCM solid, both wings, the tip trails of the steady cycle with their colour bar — and the frames
advance in the browser. The README tour's wing screenshots are taken here (docs/img/).
"""
from __future__ import annotations

import re

import numpy as np
import pytest

from _apputil import ROOT, copy_examples, open_app, wait_until
from test_browser import _doc_shot, _control_id, _fill, _frame_no, _log, _open_tab, _page, browser  # noqa: F401  (fixture re-used)
from workbench import bridge

pytestmark = pytest.mark.browser
DOCS_IMG = ROOT / "docs" / "img"


def _select(page, label: str, option: str) -> None:
    page.locator(f'[id="{_control_id(page, label)}"]').click(force=True)
    page.get_by_role("option", name=option, exact=True).click(force=True)


def _dismiss_notifications(page) -> None:
    """Close the toasts (the software-WebGL warning of a GPU-less chromium, job notices) before a
    screenshot for the README."""
    for b in page.locator(".mantine-Notification-closeButton").all():
        try:
            b.click(force=True, timeout=5000)
        except Exception:
            pass


def _click(locator) -> None:
    """Click without waiting for the element to be "stable" over two animation frames: a
    software-rendered (GPU-less, loaded) chromium draws the 3D wing at a few frames per second."""
    locator.click(force=True)


@pytest.mark.skipif(bridge.ccm_module() is None or bridge.dsnm_module() is None,
                    reason="needs geometry.ccm and solvers.dsnm")
@pytest.mark.slow      # 82 s wall at load ~12 on 2 cores
def test_ga10_41_wing_animates_with_membrane_ccm_solid_and_trails(browser, tmp_path):
    import time
    from test_browser import _T0
    _T0[0] = time.monotonic()
    folder = copy_examples(tmp_path / "sessions")
    app = open_app(folder / "ga10-41-wing.json")
    try:
        page = _page(browser, app.url)
        page.set_default_timeout(180_000)
        wv = app.views["wing"]
        _log("wing at rest")
        _open_tab(page, "Wing")
        assert wv._membrane is not None and wv.cj_kinds == ["joint"]      # GA10-41's CJ: a labelled joint
        _select(page, "Load CJ preset", "fscm474a")
        wait_until(lambda: app.wing.layout.placements[0].cj.name == "FSCM474A", "the FSCM474A joint placed")
        wait_until(lambda: wv.cj_kinds == ["ccm"], "the CJ drawn as its CCM solid")
        _click(page.get_by_role("button", name="3/4"))
        _dismiss_notifications(page)
        page.wait_for_timeout(3000)
        DOCS_IMG.mkdir(parents=True, exist_ok=True)
        _doc_shot(page, DOCS_IMG / "wing.png")

        _log("DSNM run")
        _open_tab(page, "DSNM")
        _fill(page, "Cycles", "1")
        wait_until(lambda: app.session.dsnm["cycles"] == 1, "cycles set")
        _click(page.get_by_role("button", name="Run DSNM"))
        wait_until(lambda: app.dsnm.job is not None and app.dsnm.job.finished, "the DSNM job", timeout=1200)
        assert app.dsnm.job.state.value == "done", app.dsnm.job.error
        wait_until(lambda: app.dsnm.playing and wv.running, "playback")
        anim = wv.anim
        assert wv.cj_kinds == ["ccm"] and wv._membrane is not None and wv.legend is not None
        # the membrane follows the links: its LES edge is the trajectory's LES points in every frame
        n = bridge.MEMBRANE_POINTS
        for i in (anim.loop_start, (anim.loop_start + anim.loop_end) // 2):
            assert np.allclose(wv._membrane_v[i, :n], anim.les_edge_m[i])
        assert np.ptp(anim.les_edge_m[:, -1, 2]) > 0.05                    # and it flaps (z of its outer corner)
        f0 = wv.stats["frames"]
        page.locator("p", has_text=re.compile(r"^Frame \d+ /")).first.wait_for()
        f1 = _frame_no(page)
        wait_until(lambda: _frame_no(page) != f1, "frames to advance in the browser")
        assert wv.stats["frames"] > f0
        page.get_by_text("Trails:").first.wait_for()
        app.dsnm.set_playing(False)
        app.dsnm.frame_slider.value = anim.loop_start + (anim.loop_end - anim.loop_start) // 4
        app.dsnm._apply_frame(int(app.dsnm.frame_slider.value))
        _click(page.get_by_role("button", name="3/4"))
        _dismiss_notifications(page)
        page.wait_for_timeout(3000)
        _doc_shot(page, DOCS_IMG / "wing-animated.png")
    finally:
        app.stop()
