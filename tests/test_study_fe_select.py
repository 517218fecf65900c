"""The §2.6 selection (solvers.insight.select_designs with SELECTION_2_6) on records made by
the real FE family ``btscm_fe``: BTSCM456A and BTSCM354B (Table 2.4) in one set, each run in
downstroke by the selection itself, and the dissertation's two numbers it can fail on —
ζUD of 456A 1.24 and of 354B 1.86 (§2.6, ±15 % as tests/test_repro_ccm.py), and 354B, the
larger, chosen. A third design that both dominate is kept out of the APOF, and the
dissertation's own bounds (7.5° ≤ φtip ≤ 15°) are applied and counted as they stand.
Coarse mesh (4/2/2 mm), six increments, the fitted gap 0.38 mm of the presets (issue 15).
"""
import dataclasses
import math

import pytest

from solvers.insight import SELECTION_2_6, FunnelStep, select_designs
from solvers.optimize.families.base import evaluate_design

pytestmark = pytest.mark.slow
PARAMS = {"case": "upstroke", "moment_nm": 0.635, "sweep_moment_nm": 0.1, "n_steps": 6, "gap_mm": 0.38,
          "size_mm": 4.0, "hinge_size_mm": 2.0, "gap_size_mm": 2.0}


def _inputs(preset):
    from geometry.ccm import design_preset
    d = design_preset(preset)
    return {"phi_c_deg": math.degrees(d.phi_c_rad), "phi_j_deg": math.degrees(d.phi_j_rad),
            "rc_mm": d.rc_m * 1e3, "rt_mm": d.rt_m * 1e3}


def _record(i, inputs):
    out = evaluate_design("btscm_fe", PARAMS, inputs)
    assert out["status"] == "ok", out["error"]
    o = out["outputs"]
    # the study's composed objectives (all minimised): −φ, θ, −ψ, σ, m (btscm-fe.study.json)
    F = [-o["phi_tip_deg"], o["theta_tip_deg"], -o["psi_tip_deg"], o["peak_von_mises_pa"] / 45e6, o["mass_kg"]]
    return {"id": i, "status": "ok", "inputs": dict(inputs), "outputs": o, "F": F, "penalty": 0.0}


def test_section_2_6_selection_on_fe_records_picks_354b_by_zeta_ud():
    recs = [_record(0, _inputs("btscm456a")), _record(1, _inputs("btscm354b"))]
    # dominated by both: the same records with every objective worse (not an FE result, a
    # bookkeeping check that the APOF step drops it)
    recs.append(dict(recs[0], id=2, F=[f + abs(f) + 1.0 for f in recs[0]["F"]],
                     inputs=dict(recs[0]["inputs"], rc_mm=3.3)))
    calls, done = [], {}

    def other(rec):
        calls.append(rec["id"])
        if rec["id"] not in done:                            # one downstroke run a design
            out = evaluate_design("btscm_fe", dict(PARAMS, case="downstroke"), rec["inputs"])
            assert out["status"] == "ok", out["error"]
            done[rec["id"]] = out["outputs"]
        return done[rec["id"]]

    # one set holding every APOF design (the stress band opened), no kinematic filter
    spec = dataclasses.replace(SELECTION_2_6, filters=(),
                               sets={"all": (FunnelStep("stress_ratio", 0.0, 1.0, "σvM ≤ cutoff"),)})
    sel = select_designs(recs, spec, other)
    assert [r["remaining"] for r in sel.rows] == [3, 3, 2]
    assert sorted(calls) == [0, 1]                           # only set members run in downstroke
    del calls[:]
    z = {r["id"]: s for r, _, s in sel.sets["all"]["members"]}
    assert z[0] == pytest.approx(1.24, rel=0.15)             # §2.6: ζUD BTSCM456A
    assert z[1] == pytest.approx(1.86, rel=0.15)             # §2.6: ζUD BTSCM354B
    assert sel.chosen["all"][0]["id"] == 1                   # the larger ζUD: BTSCM354B
    # the dissertation's bounds as they stand: each count is what the filter leaves of these two
    sel26 = select_designs(recs[:2], SELECTION_2_6, other)
    phi = [r["outputs"]["phi_tip_deg"] for r in recs[:2]]
    assert sel26.rows[3]["remaining"] == sum(7.5 <= p <= 15.0 for p in phi)
    table = sel.table(spec, ["phi_c_deg", "phi_j_deg", "rc_mm", "rt_mm"])
    assert table[0]["ours"]["phi_c_deg"] == pytest.approx(74.2)
