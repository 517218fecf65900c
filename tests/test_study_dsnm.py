"""Family (c): CJ stiffness and placement on the DSNM (§4.3–4.4, Configuration 1).

The acceptance archive ``tests/data/dsnm-config1-small.archive.jsonl`` was produced by
``workbench study tests/data/dsnm-config1-small.study.json`` on the real DSNM (3 cycles
per design, see docs/decisions.md); the slow test re-runs an archived design to prove it.
"""
import json
import math
from pathlib import Path

import numpy as np
import pytest

from solvers.insight import apof, forests, unique_unpenalised
from solvers.optimize import load_study, read_archive
from solvers.optimize.families import get_family

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data"
STUDY = DATA / "dsnm-config1-small.study.json"


def test_config1_study_file_is_tables_4_1_and_4_3():
    spec, _ = load_study(ROOT / "sessions" / "dsnm-config1.study.json")
    b = {v.name: (v.lower, v.upper) for v in spec.variables}
    assert b == {"l_L1_pct": (37.5, 60), "phi_sc_deg": (-15, 15), "k_phiphi": (1.5, 7), "k_thetatheta": (1.5, 7),
                 "k_psipsi": (1.5, 7), "k_thetaphi": (-4, 4), "k_psiphi": (-4, 4), "ka_phiphi_pct": (0, 1000)}
    assert [(o.duality, o.weight, o.cutoff) for o in spec.objectives] == \
        [(1, 5, math.inf), (1, 2.5, math.inf), (1, 2, math.inf), (-1, 0, 3)]
    assert spec.nonlinear == ("coupling_theta", "coupling_psi")


def test_coupling_constraints_eq_4_3():
    fam = get_family("dsnm_cj")
    x = {"k_thetatheta": 3.0, "k_thetaphi": -3.5, "k_psipsi": 2.0, "k_psiphi": 1.0}
    assert fam.constraints["coupling_theta"](x, {}) == pytest.approx(0.5)      # |−3.5| > 3 → violated
    assert fam.constraints["coupling_psi"](x, {}) == pytest.approx(-1.0)
    x2 = {**x, "k_thetatheta_2": 5.0, "k_thetaphi_2": 5.5}
    assert fam.constraints["coupling_theta"](x2, {}) == pytest.approx(0.5)     # max over CJs


def _records():
    spec, archive = load_study(STUDY)
    c = read_archive(archive)
    assert not c.problems, c.message()
    return spec, c.records


def test_config1_apof_has_forward_sweep_designs_and_forests_rank_stiffness():
    spec, recs = _records()
    ok = [r for r in recs if r["status"] == "ok"]
    assert len(ok) >= 30, "the acceptance archive must hold a real study"
    assert all(r["outputs"]["cycles_run"] == 3 for r in ok)
    lo = np.array([v.lower for v in spec.variables]); hi = np.array([v.upper for v in spec.variables])
    front = apof(recs, spec.duplicate_tolerance, lo, hi)
    good = [r for r in front if 2 < r["outputs"]["x_tip_ds_pct"] < 4 and abs(r["outputs"]["x_tip_us_pct"]) < 2]
    assert good, "§4.4.1: the APOF holds designs with 2 % < x_tip,DS < 4 % and |x_tip,US| < 2 %"
    # infeasible (eq. 4.3) designs were never run; every run design obeys eq. 4.3
    for r in ok:
        x = r["inputs"]
        assert abs(x["k_thetaphi"]) <= x["k_thetatheta"] and abs(x["k_psiphi"]) <= x["k_psipsi"]
    uniq = [recs[i] for i in unique_unpenalised(recs, spec.duplicate_tolerance, lo, hi, penalised_too=True)]
    rep = forests(uniq, ["x_tip_ds_pct"], n_trees=100, seed=0)
    assert rep.ranking("x_tip_ds_pct")[0] in ("k_psiphi", "k_phiphi"), rep.importance


@pytest.mark.slow
def test_archived_dsnm_design_reproduces():
    """Re-run the best forward-sweep design of the archive through the DSNM."""
    pytest.importorskip("solvers.dsnm")
    spec, recs = _records()
    ok = [r for r in recs if r["status"] == "ok"]
    best = max(ok, key=lambda r: r["outputs"]["x_tip_ds_pct"] if r["outputs"]["x_tip_ds_pct"] < 4 else -1)
    out = get_family("dsnm_cj").evaluate(best["inputs"], spec.family_params)
    for k in ("phi_tip_deg", "theta_tip_deg", "x_tip_us_pct", "x_tip_ds_pct"):
        assert out[k] == pytest.approx(best["outputs"][k], rel=1e-6, abs=1e-9)


@pytest.mark.slow
def test_stored_archive_is_what_the_current_dsnm_produces(tmp_path):
    """Re-run the whole small study live (about 20 s on 2 idle cores): every design and
    output equals the stored acceptance archive, so the archive cannot go stale when the
    DSNM changes, and the §4.4.1 checks above are checks of today's model."""
    pytest.importorskip("solvers.dsnm")
    import shutil
    from solvers.optimize import run_study_file
    study = tmp_path / STUDY.name
    shutil.copy(STUDY, study)
    run_study_file(study, workers=2)
    spec, archive = load_study(study)
    live = read_archive(archive)
    assert not live.problems, live.message()
    _, stored = _records()
    key = lambda r: tuple(round(float(v), 9) for v in r["inputs"].values())  # noqa: E731
    live_by = {key(r): r for r in live.records}
    assert len(live_by) == len(stored)
    for r in stored:
        got = live_by[key(r)]
        assert got["status"] == r["status"]
        for k, v in (r.get("outputs") or {}).items():
            if isinstance(v, float) and k == "max_constraint_error":
                # a drift diagnostic at the integrator's atol level (stored 2e-6 where another CPU gives 6e-6)
                assert got["outputs"][k] <= 10 * v + 1e-5, (k, r["inputs"])
            elif isinstance(v, float):
                # equal to what the adaptive integrator defines (rtol 1e-4, atol 1e-6 on the states; tip outputs
                # are differences of states): the same code on another CPU and its wheels (session 10: AMD EPYC,
                # numpy 2.4.6, scipy 1.17.1, numba 0.68.1) takes other steps and differs by up to 2e-4 in
                # x_tip_us (% R, ≈ 1 µm at the tip) and 8e-5° in φtip, so the 1e-6 relative this test had asked
                # for was bit-level reproducibility. 1e-3 relative / 5e-4 absolute (° or % R) still fails on the
                # DSNM change that last made the archive stale (objectives moved up to 0.3 %, commit 139a96b).
                assert got["outputs"][k] == pytest.approx(v, rel=1e-3, abs=5e-4), (k, r["inputs"])
