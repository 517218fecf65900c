"""The wing FE model runs from the app as a background job (issue 9 item 4): the panel's
result is the same computation as a direct ``solvers.wingfe.simulate`` on the session's wing,
and it is shown beside the DSNM's objectives (Table 6.3 style)."""
from __future__ import annotations

import pytest

from _apputil import copy_examples, free_port, wait_until
from workbench import bridge

pytestmark = pytest.mark.skipif(not bridge.wingfe_available(), reason="solvers.wingfe not in this build")


@pytest.fixture
def app(tmp_path):
    from workbench.app import WorkbenchApp
    folder = copy_examples(tmp_path / "sessions")
    a = WorkbenchApp(folder / "benchtop-csa40.json", port=free_port(), autosave=False)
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
