"""Browser tests (issue 6 acceptance), Playwright driving Debian's headless chromium.

One user story, two tabs: open the app, change a CCM slider and see the server's solid
change (and the other tab follow), place a CJ, run a short DSNM, see the animation frames
advance, save the session, reopen it in a fresh server and find the same state.
Screenshots go to tests/artifacts/. Waits are on state, never on sleeps.
"""
from __future__ import annotations

import json
import re
import shutil

import numpy as np
import pytest

from _apputil import ARTIFACTS, CHROMIUM_ARGS, copy_examples, wait_until, open_app
from workbench import bridge

pytestmark = pytest.mark.browser

DRT = 0.1  # mm: the Rt change made in the browser
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"


@pytest.fixture(scope="module")
def browser():
    sync_api = pytest.importorskip("playwright.sync_api")
    if not shutil.which(CHROMIUM):
        pytest.skip("chromium is not installed")
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        yield b
        b.close()


def _page(browser, url):
    page = browser.new_page(viewport={"width": 1100, "height": 720})
    page.set_default_timeout(180_000)   # a GPU-less chromium on a loaded machine draws the 3D scene slowly
    page.goto(url)
    page.get_by_role("tab", name="Designer").wait_for()
    return page


def _open_tab(page, name: str, tries: int = 4) -> None:
    """Click the panel tab ``name`` and check that it is the selected one (aria-selected), clicking again if
    not. A forced click (no wait for the element to be stable over two animation frames, which a GPU-less
    chromium drawing the 3D wing takes long to give) goes to the coordinates the tab had when it was located;
    the panel above the tabs fills in after the page connects (the camera row, the session line), the tab
    rows move, and the click then lands on the tab below (seen: "Wing" → "Recordings")."""
    tab = page.get_by_role("tab", name=name)
    for _ in range(tries):
        tab.click(force=True)
        try:
            page.wait_for_function("el => el.getAttribute('aria-selected') === 'true'", arg=tab.element_handle(),
                                   timeout=15_000)
            return
        except Exception:
            continue
    raise AssertionError(f"the {name!r} tab did not become the selected one after {tries} clicks")


def _control_id(page, label: str) -> str:
    lab = page.locator("label", has_text=label).first
    lab.wait_for()
    return lab.get_attribute("for")


def _slider_thumb(page, label: str):
    return page.locator(f'[id="{_control_id(page, label)}"] [role=slider]')


def _row_input(page, label: str):
    """The input in the GUI row labelled ``label`` (viser does not tie every label to its input)."""
    lab = page.locator("label", has_text=label).first
    lab.wait_for()
    return page.locator(".mantine-Flex-root", has=lab).locator("input").first


def _fill(page, label: str, value: str) -> None:
    box = _row_input(page, label)
    box.fill(value)
    box.press("Enter")


def _shot(page, name: str) -> None:
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / name))


def _doc_shot(page, path) -> None:
    """A README screenshot: as ``page.screenshot``, without viser's "Software WebGL rendering detected"
    toast (true of this GPU-less test browser, not of what a user sees); other notifications stay."""
    page.evaluate("""() => { for (const el of document.querySelectorAll('.mantine-Notification-root')) {
        if (el.textContent.includes('Software WebGL')) el.style.visibility = 'hidden'; } }""")
    page.screenshot(path=str(path))


_T0 = [0.0]


def _log(msg: str) -> None:
    import time
    print(f"[{time.monotonic() - _T0[0]:7.1f} s] {msg}", flush=True)


def _frame_no(page) -> int:
    txt = page.locator("p", has_text=re.compile(r"^Frame \d+ /")).first.inner_text()
    return int(re.match(r"Frame (\d+)", txt).group(1))


@pytest.mark.skipif(bridge.ccm_module() is None or bridge.dsnm_module() is None,
                    reason="needs geometry.ccm and solvers.dsnm")
@pytest.mark.slow      # 155 s wall at load ~12 on 2 cores
def test_user_story_two_tabs_save_and_reopen(browser, tmp_path):
    import time
    _T0[0] = time.monotonic()
    folder = copy_examples(tmp_path / "sessions")
    # the benchtop rig: its DSNM (LES only) runs in seconds
    app = open_app(folder / "benchtop-csa40.json")
    try:
        a = _page(browser, app.url)
        b = _page(browser, app.url)
        assert a.get_by_role("button", name=re.compile("share", re.I)).count() == 0   # offline: no share tunnel

        _log("designer")
        # --- designer: a slider change in tab A rebuilds the server's solid; tab B follows
        a.get_by_role("tab", name="Designer").click()
        b.get_by_role("tab", name="Designer").click()
        wait_until(lambda: app.designer.last_view is not None, "the first solid")
        v0, n0 = app.designer.last_view, app.designer.mesh_version
        thumb = _slider_thumb(a, "Rt hinge thickness")
        rt0 = float(thumb.get_attribute("aria-valuenow"))
        thumb.focus()
        for _ in range(2):
            thumb.press("ArrowLeft")        # two 0.05 mm steps thinner
        wait_until(lambda: abs(app.designer.sliders["rt_mm"].value - (rt0 - DRT)) < 1e-6, "server sees Rt")
        wait_until(lambda: app.designer.last_view is not v0
                   and abs(app.designer.last_view.design.rt_m - (rt0 - DRT) * 1e-3) < 1e-9, "the new solid")
        assert abs(app.session.design["rt_m"] - (rt0 - DRT) * 1e-3) < 1e-9
        v1 = app.designer.last_view
        assert v1.vertices_m.shape != v0.vertices_m.shape or not np.allclose(v1.vertices_m, v0.vertices_m)
        # a thinner hinge ring has less material (same block): the solid is lighter
        assert v1.mass_kg < v0.mass_kg
        txt = f"{v1.mass_kg * 1e3:.2f} g"
        a.get_by_text(txt).first.wait_for()
        b.get_by_text(txt).first.wait_for()
        b_thumb = _slider_thumb(b, "Rt hinge thickness")
        wait_until(lambda: abs(float(b_thumb.get_attribute("aria-valuenow")) - (rt0 - DRT)) < 1e-6,
                   "tab B shows tab A's slider")
        _shot(a, "browser-designer.png")

        _log("wing")
        # --- wing: tab B places a CJ; tab A sees it
        for p in (a, b):
            p.get_by_role("tab", name="Wing").click()
        n_cj = len(app.wing.layout.placements)
        b.get_by_role("button", name="Add CJ").click()
        wait_until(lambda: len(app.wing.layout.placements) == n_cj + 1, "the CJ placed on the server")
        # the layout is set before the handler refreshes the dropdown: wait for the handler to end
        wait_until(lambda: app.wing.cj_select.value.startswith(f"{n_cj + 1}:"), "the new CJ selected on the server")
        sel_a = a.locator(f'[id="{_control_id(a, "Compliant joint")}"]')
        wait_until(lambda: sel_a.input_value().startswith(f"{n_cj + 1}:"), "tab A shows tab B's new CJ")
        _shot(b, "browser-wing.png")

        _log("DSNM")
        # --- DSNM: a short run from tab A, then the animation plays
        for p in (a, b):
            p.get_by_role("tab", name="DSNM").click()
        _fill(a, "Cycles", "1")
        wait_until(lambda: app.session.dsnm["cycles"] == 1, "cycles set")
        a.get_by_role("button", name="Run DSNM").click()
        wait_until(lambda: app.dsnm.job is not None and app.dsnm.job.finished, "the DSNM job", timeout=600)
        assert app.dsnm.job.state.value == "done", app.dsnm.job.error
        wait_until(lambda: app.dsnm.anim is not None and app.dsnm.playing, "playback")
        a.locator("p", has_text=re.compile(r"^Frame \d+ /")).first.wait_for()
        f1 = _frame_no(a)
        wait_until(lambda: _frame_no(a) != f1, "frames to advance in the browser")
        fb = _frame_no(b)
        wait_until(lambda: _frame_no(b) != fb, "frames to advance in the other tab")
        assert app.dsnm.frames_shown > 1
        a.get_by_text("f1").first.wait_for()
        _shot(a, "browser-dsnm.png")
        a.get_by_role("button", name="Pause").click()
        wait_until(lambda: not app.dsnm.playing, "paused")

        _log("save")
        # --- save under a new name from the Session tab
        a.get_by_role("tab", name="Session").click()
        _fill(a, "Save as file", "story.json")
        wait_until(lambda: app.session_panel.save_as_name.value == "story.json", "name typed")
        a.get_by_role("button", name="Save as", exact=True).click()
        saved = folder / "story.json"
        wait_until(lambda: saved.exists() and not app.dirty, "the saved file")
        state = app.session
        data = json.loads(saved.read_text())
        assert data["schema"] == "session/1" and "dsnm" in data["results"]
        _shot(a, "browser-saved.png")
        a.close()
        b.close()
    finally:
        app.stop()

    # --- a fresh server on the saved file shows the same state
    _log("fresh server")
    app2 = open_app(saved)
    try:
        assert app2.session == state
        c = _page(browser, app2.url)
        c.get_by_role("tab", name="Designer").click()
        th = _slider_thumb(c, "Rt hinge thickness")
        wait_until(lambda: abs(float(th.get_attribute("aria-valuenow")) - (rt0 - DRT)) < 1e-6, "Rt restored")
        c.get_by_text(txt).first.wait_for()
        c.get_by_role("tab", name="Wing").click()
        sel_c = c.locator(f'[id="{_control_id(c, "Compliant joint")}"]')
        wait_until(lambda: sel_c.input_value().startswith(f"{n_cj + 1}:"), "the CJ restored")
        assert len(app2.wing.layout.placements) == n_cj + 1
        c.get_by_role("tab", name="DSNM").click()
        wait_until(lambda: app2.dsnm.anim is not None, "the saved run reloaded")
        c.get_by_text("f1").first.wait_for()
        _shot(c, "browser-reopened.png")
        c.close()
    finally:
        app2.stop()
