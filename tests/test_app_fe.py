"""FE tab (issue 10), headless: the drawn solid is the FE mesh moved by the FE displacement,
coloured by its nodal von Mises stress, and the panel reports the FE's peak against the cutoff."""
from __future__ import annotations

import numpy as np
import pytest

from _apputil import copy_examples, open_app
from workbench import bridge
from workbench.panels.fe import YIELD_CUTOFF_PA, stress_colors


def test_stress_colors_scale():
    c = stress_colors(np.array([0.0, 0.5, 1.0, 2.0]), 1.0)
    assert tuple(c[0]) == (40, 60, 200) and tuple(c[2]) == (220, 30, 30) and tuple(c[3]) == (220, 30, 30)
    assert c.dtype == np.uint8


@pytest.mark.slow
@pytest.mark.skipif(not bridge.fe_available() or bridge.ccm_module() is None, reason="needs solvers.fe, geometry")
def test_fe_panel_shows_deformed_stress_solid(tmp_path):
    folder = copy_examples(tmp_path)
    app = open_app(folder / "ga10-41-wing.json")
    try:
        f = app.fe
        f.mesh.value, f.steps.value, f.case.value = "coarse", 4, "upstroke"
        f.run().wait(3000)
        from _apputil import wait_until
        wait_until(lambda: f._plot is not None and f._mesh_h is not None, "the FE result drawn")
        r = f.result
        fld = r["fields"]["upstroke"]
        f.scale.value = 1.0
        f._draw()
        pts = r["points_m"] + fld["displacement_m"]
        # the FE moved the tip: the drawn solid is not the undeformed one
        assert np.max(np.linalg.norm(fld["displacement_m"], axis=1)) > 1e-5
        assert np.allclose(f.drawn_vertices_m, pts)
        peak = r["cases"]["upstroke"]["peak_von_mises_pa"]
        assert 0 < peak and f"{peak / 1e6:.1f} MPa ({100 * peak / YIELD_CUTOFF_PA:.0f} % of the cutoff)" in f.md.content
        # the hottest node is red, the coolest bluest (colour follows the FE's stress)
        col = f.drawn_colors
        assert tuple(col[np.argmax(fld["nodal_von_mises_pa"])]) == (220, 30, 30)
        assert r["faces"].max() < len(r["points_m"]) and r["faces"].shape[1] == 3
    finally:
        app.stop()


@pytest.mark.slow
@pytest.mark.skipif(not bridge.fe_available() or not bridge.cj_job_available(), reason="needs solvers.fe.cj")
def test_make_compliant_joint_fills_the_wing_cj(tmp_path):
    """FE tab → "Make compliant joint" end to end: the real CCM FE (coarse mesh, 3 load steps)
    runs as a job, and the Wing tab's selected CJ becomes exactly solvers.fe.cj's CJ of the
    response the job computed (re-extracted here from the same moment–angle curves)."""
    from types import SimpleNamespace

    import math
    from _apputil import wait_until
    from solvers.fe.cj import cj_from_response
    folder = copy_examples(tmp_path)
    app = open_app(folder / "ga10-41-wing.json")
    try:
        f, w = app.fe, app.wing
        w.cj_select.value = w.cj_select.options[0]
        before = w.layout.placements[0]
        f.mesh.value, f.steps.value = "coarse", 3
        job = f.make_cj()
        assert job is not None and f.cj_md.content.startswith("Making the compliant joint")
        job.wait(3000)
        assert job.state.value == "done", job.error
        res = job.result
        assert res["mesh"] == "coarse" and res["steps"] == 3
        wait_until(lambda: f.cj_result is res, "the CJ placed")
        rs = res["response"]
        resp = SimpleNamespace(cases={n: SimpleNamespace(**c) for n, c in rs["cases"].items()},
                               mass_kg=rs["mass_kg"], inertia_kg_m2=rs["inertia_kg_m2"])
        # the CJ load cases of solvers.fe.joint_from_design (both signs of twist and sweep, §5.6.1)
        from solvers.fe.results import cj_cases
        assert sorted(resp.cases) == sorted(c.name for c in cj_cases())
        want = cj_from_response(resp, length_m=rs["length_m"], beta_s=0.0014).joint
        got = w.layout.placements[0].cj
        assert got.to_dict() == want.to_dict()          # every number, exactly
        assert got.phi_sc_rad == want.phi_sc_rad and got.mass_kg == want.mass_kg > 0
        # the placement kept its spar and position; only its CJ changed, and the panel shows it
        p = w.layout.placements[0]
        assert (p.spar, p.center_frac) == (before.spar, before.center_frac) and p.cj.to_dict() != before.cj.to_dict()
        assert w.fields["k_phiphi"].value == pytest.approx(want.k_phiphi, abs=1e-6)
        assert w.fields["phi_sc_deg"].value == pytest.approx(math.degrees(want.phi_sc_rad), abs=1e-6)
        assert app.session.wing == w.layout.to_dict()
        assert f"kφφ {want.k_phiphi:.4g}" in f.cj_md.content
        # a bending stiffness of the order of the dissertation's CCMs (Table 5.2: 1–10 N·m/rad)
        assert 0.3 < want.k_phiphi < 30
    finally:
        app.stop()
