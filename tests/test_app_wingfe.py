"""The wing FE model runs from the app as a background job (issue 9 item 4): the panel's
result is the same computation as a direct ``solvers.wingfe.simulate`` on the session's wing,
and it is shown beside the DSNM's objectives (Table 6.3 style)."""
from __future__ import annotations

import pytest

from _apputil import copy_examples, wait_until, open_app
from workbench import bridge

pytestmark = pytest.mark.skipif(not bridge.wingfe_available(), reason="solvers.wingfe not in this build")


@pytest.fixture
def app(tmp_path):
    folder = copy_examples(tmp_path / "sessions")
    a = open_app(folder / "benchtop-csa40.json")
    yield a
    a.stop()


def test_wing_fe_job_from_the_panel_matches_a_direct_run(app):
    from solvers.wingfe import simulate
    job = app.dsnm.run_wingfe(cycles=1)
    assert job is not None
    wait_until(lambda: job.finished, "the wing FE job", timeout=600)
    assert job.state.value == "done", job.error
    direct = simulate(bridge.layout_from_dict(app.session.wing), cycles=1)
    for key, value in direct.objectives.items():
        assert job.result["objectives"][key] == pytest.approx(float(value), rel=1e-9, abs=1e-12)
    phi = job.result["objectives"]["phi_tip_deg"]
    assert phi > 0.1                      # the benchtop spar really bends under the ±28° driver
    wait_until(lambda: "wing FE" in app.dsnm.wingfe_md.content and "| f1 |" in app.dsnm.wingfe_md.content,
               "the comparison table")
    assert f"{phi:.3f}" in app.dsnm.wingfe_md.content


def test_wing_fe_summary_is_kept_in_the_session(app):
    """The wing FE summary is stored in the session (results.wingfe → a JSON file under
    results/), survives save and reopen, and is marked stale once the wing changes."""
    import json
    from workbench.session import load_session
    job = app.dsnm.run_wingfe(cycles=1)
    wait_until(lambda: job.finished, "the wing FE job", timeout=600)
    assert job.state.value == "done", job.error
    wait_until(lambda: "wingfe" in app.session.results, "the summary stored")
    ref = app.session.results["wingfe"]
    assert ref["kind"] == "wingfe" and ref["file"].startswith("results/")
    on_disk = json.loads(app.store.result_path(ref["file"]).read_text())
    assert on_disk["objectives"] == job.result["objectives"] == ref["summary"]["objectives"]
    assert on_disk["wing_sha256"] == bridge.wing_digest(app.session.wing)
    app.session_panel.save_as("with-fe.json")
    s = load_session(app.store.folder / "with-fe.json")
    assert s.results["wingfe"]["summary"]["objectives"] == job.result["objectives"]
    app.dsnm.wingfe_md.content = ""
    app.session_panel.open("with-fe.json")
    phi = job.result["objectives"]["phi_tip_deg"]
    assert f"{phi:.3f}" in app.dsnm.wingfe_md.content and "earlier version" not in app.dsnm.wingfe_md.content
    # another wing: the stored numbers are shown as belonging to the earlier one
    w = dict(app.session.wing)
    w["name"] = (w.get("name") or "") + " (edited)"
    app.update_session(wing=w)
    app.dsnm.show_wingfe(app.session.results["wingfe"]["summary"])
    assert "earlier version" in app.dsnm.wingfe_md.content
