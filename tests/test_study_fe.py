"""Family (b) ``fscm_fe`` end to end on the real FE (solvers.fe): `workbench study` runs a
small FSCM study on a coarse mesh with two load increments; the archived objectives
equal a direct solvers.fe run of the same design, and a design the geometry refuses
(inner radius below 1 mm; the study deliberately omits eq. 5.3 so the design reaches
the model) is archived as ``failed`` without stopping the study.
"""
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from solvers.optimize import load_study, read_archive

pytestmark = pytest.mark.slow
ROOT = Path(__file__).resolve().parents[1]
COARSE = {"size_mm": 4.0, "hinge_size_mm": 2.0, "gap_size_mm": 2.0}
PARAMS = {"case": "downstroke", "moment_nm": 0.635, "sweep_moment_nm": 0.1, "n_steps": 2, "gap_mm": 0.75, **COARSE}


def _doc() -> dict:
    base = json.loads((ROOT / "sessions" / "fscm.study.json").read_text())
    base.pop("constraints")                    # eq. 5.3 left out: one design below ri = 1 mm reaches the FE
    base.update(name="fscm-fe-small", family="fscm_fe", family_params=PARAMS, convergence=None,
                budget={"population": 4, "generations": 0}, seed=4, archive="fe.archive.jsonl",
                variables=[{"name": "phi_c_deg", "lower": 40, "upper": 140},
                           {"name": "phi_j_deg", "lower": 60, "upper": 140},
                           {"name": "theta_a_deg", "lower": 100, "upper": 170},
                           {"name": "rc_mm", "lower": 2.6, "upper": 3.6},
                           {"name": "rt_mm", "lower": 2.5, "upper": 4.0}])
    return base


def test_fscm_fe_study_matches_direct_fe_and_records_failures(tmp_path):
    pytest.importorskip("solvers.fe.solver")
    from geometry.ccm import CCMDesign
    from geometry.mesh import mesh_ccm
    from solvers.fe.solver import solve_ccm, standard_cases
    study = tmp_path / "fe.study.json"
    study.write_text(json.dumps(_doc()))
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", PYTHONPATH=str(ROOT))
    p = subprocess.run([sys.executable, "-m", "workbench", "study", str(study), "--workers", "2", "--json"],
                       cwd=ROOT, env=env, capture_output=True, text=True)
    assert p.returncode == 0, p.stderr[-2000:]
    out = json.loads(p.stdout)
    assert out["evaluations"] == 4
    spec, archive = load_study(study)
    recs = read_archive(archive).records
    assert len(recs) == 4
    small_hole = [r for r in recs if r["inputs"]["rc_mm"] - r["inputs"]["rt_mm"] / 2 < 1.0]
    built = [r for r in recs if r not in small_hole]
    assert small_hole and built, "the seed must give both kinds of design"
    for r in small_hole:
        assert r["status"] == "failed" and r["F"] is None and "inner radius" in r["error"], r
    for r in built:
        assert r["status"] == "ok", r["error"]
        assert r["outputs"]["dofs"] > 1000
    # the first built design, solved directly with solvers.fe
    r = built[0]
    x = r["inputs"]
    d = CCMDesign.from_deg_mm("fscm", x["phi_c_deg"], x["phi_j_deg"], x["rc_mm"], x["rt_mm"],
                              theta_a_deg=x["theta_a_deg"], gap_mm=0.75)
    mesh = mesh_ccm(d, size_m=4e-3, hinge_size_m=2e-3, gap_size_m=2e-3)
    resp = solve_ccm(mesh, standard_cases(0.635, 0.1, 2, which="downstroke"))
    c = resp.cases["downstroke"]
    assert c.converged
    phi, theta, psi = np.degrees(c.tip_rad)
    stress = c.peak_von_mises_pa / 45e6
    mass = resp.mass_kg / (1420.0 * 12.7e-3 ** 2 * 63.5e-3)
    om = max(0.0, stress - 1.0)                                  # Table 5.2: stress cutoff 1 (yield)
    want = [abs(phi) + 10 * om, abs(theta) + 5 * om, psi + 10 * om, stress, mass + om]
    assert r["F"] == pytest.approx(want, rel=1e-6, abs=1e-9)
    assert r["penalty"] == pytest.approx(om, abs=1e-12)
    # FE physics, not a number copied: downstroke (−Mx) bends the tip the negative way
    assert phi < 0 and math.isfinite(psi)
