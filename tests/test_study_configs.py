"""Example study files of DSNM Configurations 2 and 3 (§4.4.2–4.4.3, Table 4.3).

Each file is loaded and checked against Table 4.3 / §4.4.2, the dissertation's chosen
design of that configuration (GA20-15, Tables 4.6; GA21-42, Table 4.7) must be a
feasible point of it, and one evaluation through the study machinery must equal a
direct DSNM run of the geometry preset of that design (an independent path:
geometry.wing presets, not the study family's layout builder).
"""
import json
import math
from pathlib import Path

import numpy as np
import pytest

from geometry.joint import cj_preset
from solvers.optimize import Study, load_study, read_archive

ROOT = Path(__file__).resolve().parents[1]
CYCLES = 2


def _cj_inputs(preset: str, suf: str) -> dict:
    cj = cj_preset(preset)
    k = np.asarray(cj.ks_nm_per_rad)
    return {f"k_phiphi{suf}": k[0, 0], f"k_thetatheta{suf}": k[1, 1], f"k_psipsi{suf}": k[2, 2],
            f"k_thetaphi{suf}": -k[1, 0], f"k_psiphi{suf}": -k[2, 0]}


CHOSEN = {  # Tables 4.6–4.7 stations (% of R; DS: % of the DS from its tip) and CJ presets
    2: ("configuration-2", {"l_L1_pct": 40.0, "l_L2_pct": 53.0,
                            **_cj_inputs("ga20-15-l1", ""), **_cj_inputs("ga20-15-l2", "_2")}),
    3: ("configuration-3", {"l_L1_pct": 49.0, "l_L2_pct": 60.0, "l_D1_pct": 55.0,
                            **_cj_inputs("ga21-42-l1", ""), **_cj_inputs("ga21-42-l2", "_2"),
                            **_cj_inputs("ga21-42-d1", "_3")}),
}


def _bounds(n: int) -> dict:
    b = {"l_L1_pct": (37.5, 50), "l_L2_pct": (40, 60)}
    if n == 3:
        b["l_D1_pct"] = (37.5, 65)
    cjs = [("", 3, -4), ("_2", 2, 0)] + ([("_3", 2, -4)] if n == 3 else [])
    for suf, lo, psiphi_lo in cjs:
        b.update({f"k_phiphi{suf}": (lo, 7), f"k_thetatheta{suf}": (lo, 7), f"k_psipsi{suf}": (lo, 7),
                  f"k_thetaphi{suf}": (-4, 4), f"k_psiphi{suf}": (psiphi_lo, 4)})
    return b


@pytest.mark.parametrize("n", [2, 3])
def test_config_study_file_is_table_4_3(n):
    spec, archive = load_study(ROOT / "sessions" / f"dsnm-config{n}.study.json")
    assert archive.parent == ROOT / "sessions"
    assert {v.name: (v.lower, v.upper) for v in spec.variables} == _bounds(n)
    assert len(spec.variables) == (12 if n == 2 else 18)            # §4.4.2 "twelve", §4.4.3 "18"
    assert spec.family_params["phi_sc_deg"] == 2.4 and spec.family_params["ka_phiphi_pct"] == 400
    base = cj_preset(spec.family_params["cj_preset"])
    assert base.length_m == pytest.approx(0.0508) and base.mass_kg == pytest.approx(0.007)
    assert [(o.output, o.duality, o.weight, o.cutoff) for o in spec.objectives] == \
        [("phi_tip_deg", 1, 5, math.inf), ("theta_tip_deg", 1, 2.5, math.inf),
         ("x_tip_us_pct", 1, 2, math.inf), ("x_tip_ds_pct", -1, 0, 3)]   # Table 4.1
    assert spec.population == 300
    # eq. 4.2 on the LES: l_L2 − l_L1 ≥ l_CJ (10 % of R); the chosen design obeys every constraint
    st = Study(spec, archive)
    x = np.array([CHOSEN[n][1][k] for k in spec.names])
    assert np.all(st.constraint_values(x) <= 0)
    too_close = dict(CHOSEN[n][1], l_L1_pct=45.0, l_L2_pct=50.0)
    assert st.constraint_values(np.array([too_close[k] for k in spec.names]))[0] > 0


@pytest.mark.slow
@pytest.mark.parametrize("n", [2, 3])
def test_config_study_evaluates_the_chosen_design_like_the_preset(n, tmp_path):
    """One evaluation of the configuration's chosen design through Study.evaluate_batch equals
    solvers.dsnm.simulate of the geometry preset ``configuration-n`` (same cycles)."""
    pytest.importorskip("solvers.dsnm")
    from geometry.wing import layout_preset
    from solvers.dsnm.simulate import simulate
    from solvers.optimize.archive import ArchiveWriter
    from solvers.optimize.parallel import make_executor
    doc = json.loads((ROOT / "sessions" / f"dsnm-config{n}.study.json").read_text())
    doc["family_params"] = dict(doc["family_params"], cycles=CYCLES)
    study_file = tmp_path / "s.study.json"
    study_file.write_text(json.dumps(doc))
    spec, archive = load_study(study_file)
    st = Study(spec, archive, workers=1)
    st._load_archive()
    preset_name, inputs = CHOSEN[n]
    X = np.array([[inputs[k] for k in spec.names]])
    with ArchiveWriter(archive, st.header(), True) as w, make_executor(1) as ex:
        F, G = st.evaluate_batch(0, X, ex, w)
    rec = read_archive(archive).records[0]
    assert rec["status"] == "ok", rec["error"]
    want = simulate(layout_preset(preset_name), cycles=CYCLES).objectives()
    for k, v in want.items():
        assert rec["outputs"][k] == pytest.approx(v, rel=1e-6, abs=1e-9), k
    om = max(0.0, want["x_tip_ds_pct"] / 3.0 - 1.0)            # Table 4.1: penalised above 3 %
    assert F[0] == pytest.approx([want["phi_tip_deg"] + 5 * om, want["theta_tip_deg"] + 2.5 * om,
                                  want["x_tip_us_pct"] + 2 * om, -want["x_tip_ds_pct"]], rel=1e-9)
    assert np.all(G[0] <= 0)
