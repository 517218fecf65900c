"""An FE study's design picked in the Study tab (issue 18): its FE result, its CJ and its wing.

A tiny BTSCM FE study (4 designs, coarse mesh, 4 load steps: ``sessions/btscm-fe.study.json``
without surrogate or confirmation) is run by ``solvers.optimize``; a front design picked in the
Study tab puts its design into the Designer and its archive record, as the session's FE
result, into the FE tab, and (as its button "Wing kinematics of this design") makes its CJ with the real FE
(``solvers.fe.joint_from_design``) and runs the wing's DSNM; colour "stress" is then offered and
colours that CJ by its peak von Mises on the FE tab's scale, with a legend.
"""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from _apputil import copy_examples, open_app, wait_until
from workbench import bridge

pytestmark = pytest.mark.skipif(bridge.optimize_module() is None or not bridge.fe_available()
                                or bridge.dsnm_module() is None, reason="needs solvers.optimize, fe and dsnm")


def _tiny_fe_study(folder):
    from solvers.optimize import run_study_file
    doc = json.loads((folder / "btscm-fe.study.json").read_text())
    for k in ("surrogate", "confirm", "cache"):
        doc.pop(k, None)
    doc.update(name="tiny-fe", archive="tiny-fe.archive.jsonl", convergence=None,
               budget={"population": 4, "generations": 0})
    (folder / "tiny-fe.study.json").write_text(json.dumps(doc))
    run_study_file(folder / "tiny-fe.study.json", workers=1)
    return doc


@pytest.mark.slow
def test_fe_study_design_brings_its_fe_result_cj_wing_and_stress_colour(tmp_path):
    from workbench.views.meshes import YIELD_CUTOFF_PA, stress_colors
    folder = copy_examples(tmp_path)
    doc = _tiny_fe_study(folder)
    app = open_app(folder / "ga10-41-wing.json")
    try:
        p, fe, dsnm = app.study, app.fe, app.dsnm
        assert "stress" not in dsnm.color_by.options          # no FE result known yet
        app.update_session(dsnm={**app.session.dsnm, "cycles": 1})
        p.load_file("tiny-fe.study.json")
        wait_until(lambda: p.front, "the front")
        rec = p.front[0]
        p.select(int(rec["id"]))
        # the design is the record's (deg/mm → SI) and the FE tab shows the record's FE numbers
        d = app.session.design
        assert d["kind"] == "btscm" and d["rc_m"] == pytest.approx(rec["inputs"]["rc_mm"] * 1e-3)
        assert d["phi_c_rad"] == pytest.approx(math.radians(rec["inputs"]["phi_c_deg"]))
        ref = app.session.results["fe"]
        assert ref["kind"] == "fe-study" and ref["file"] == "tiny-fe.archive.jsonl"
        sm = fe.study_result
        assert sm is not None and sm["design"] == d and sm["design_id"] == rec["id"]
        assert sm["peak_von_mises_pa"] == rec["outputs"]["peak_von_mises_pa"]
        assert sm["mesh_mm"] == [4.0, 2.0, 2.0] and sm["n_steps"] == 4
        assert f"{rec['outputs']['phi_tip_deg']:.2f}°" in fe.md.content
        assert f"{rec['outputs']['peak_von_mises_pa'] / 1e6:.1f} MPa" in fe.md.content
        # the saved session keeps the reference (its file is the study's archive)
        app.store.save_as(app.session, "picked.json")
        assert app.store.open("picked.json").results["fe"]["summary"]["design_id"] == rec["id"]
        # its wing kinematics, started by the selection: the CJ from the FE (coarse mesh, as the
        # study), then the DSNM
        assert not p.kin_btn.disabled
        job = p.dsnm_job
        assert job is not None and job.name == "CJ from the designer's CCM (FE)"
        assert p.wing_kinematics() is None                  # one run at a time
        wait_until(lambda: p.dsnm_job is not job and p.dsnm_job is not None and p.dsnm_job.finished,
                   "its CJ and its DSNM run", timeout=900)
        assert job.state.value == "done", job.error
        assert p.dsnm_job.state.value == "done", p.dsnm_job.error
        wait_until(lambda: dsnm.anim is not None and dsnm.playing, "playback")
        i = int(app.session.ui.get("selected_cj", 0))
        cj = app.session.wing["placements"][i]["cj"]
        k_fe = job.result["joint"]["ks_nm_per_rad"][0][0]
        assert cj["ks_nm_per_rad"][0][0] == pytest.approx(k_fe)
        # the joint's bending stiffness and the record's tip rotation come from one FE model and mesh:
        # the secant 0.635 N·m / φtip of the record's upstroke case lies within 25 % of the CJ's kφφ
        # (the upstroke adds 0.1 N·m sweep and the bilinear fit softens past φsc)
        k_sec = 0.635 / math.radians(abs(rec["outputs"]["phi_tip_deg"]))
        assert k_sec == pytest.approx(k_fe, rel=0.25), (k_sec, k_fe)
        # colour "stress": offered now; that CJ's solid takes its peak stress's colour, legend 0 → cutoff
        wait_until(lambda: "stress" in dsnm.color_by.options, "colour 'stress' offered")
        wv = app.views["wing"]
        assert wv.stress == {i: rec["outputs"]["peak_von_mises_pa"]}
        dsnm.color_by.value = "stress"
        assert wv.color_by == "stress"
        m = [k for k, pi in enumerate(wv.anim.cj_placements) if pi == i][0]
        assert wv.cj_kinds[m] == "ccm"          # drawn as the design's solid
        want = tuple(int(c) for c in stress_colors([rec["outputs"]["peak_von_mises_pa"]], YIELD_CUTOFF_PA)[0])
        assert wv.cj_colors[m] == want
        others = [c for k, c in enumerate(wv.cj_colors) if wv.anim.cj_placements[k] != i]
        assert all(c != want for c in others)
        lg = wv.legend
        assert lg["scale"] == "stress" and lg["low"] == 0.0 and lg["high"] == pytest.approx(YIELD_CUTOFF_PA / 1e6)
        assert lg["values"] == {i: pytest.approx(rec["outputs"]["peak_von_mises_pa"] / 1e6)}
        assert lg["bottom_color"] == tuple(int(c) for c in stress_colors([0.0], 1.0)[0])
        assert "MPa" in dsnm.legend_md.content
        assert not app.errors, app.errors
    finally:
        app.stop()
