"""Table 6.8 through the chain geometry → CCM FE → CJ → wing FE (issue 15 acceptance).

The CJs of the three Table 6.7 designs come from the committed cache tests/wingfe_table68_fe_cjs.json
(coarse CCM mesh, 5 load steps; regenerate with
``python examples/63_table_6_8_fscm_sensitivity.py --regenerate-cache``); the wing FE runs here.
"""
import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _example():
    spec = importlib.util.spec_from_file_location("ex63", ROOT / "examples" / "63_table_6_8_fscm_sensitivity.py")
    m = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(m)
    return m


def test_cache_holds_the_three_table_6_7_designs_from_the_fe():
    from solvers.wingfe.sensitivity import CJCache, FSCM474A_DESIGN, TABLE_6_7
    c = CJCache(ROOT / "tests" / "wingfe_table68_fe_cjs.json", "coarse", 5, offline=True)
    base = c(FSCM474A_DESIGN)
    thin = c({**FSCM474A_DESIGN, "rt_mm": 3.1})
    skew = c({**FSCM474A_DESIGN, "phi_j_deg": 115.0})
    assert thin.k_phiphi < 0.85 * base.k_phiphi            # a thinner hinge is softer (~Rt³ · width)
    assert skew.k_thetaphi > base.k_thetaphi > 0             # a more skewed hinge couples more bending to twist
    assert skew.length_m > base.length_m                     # eq. 5.1: 2(Rc + Rt/2)·sin φj + lw·|cos φj| + …
    assert {p.name for p in TABLE_6_7} == {"phi_j_deg", "rt_mm", "ll_pct"}


@pytest.mark.slow
def test_table_6_8_every_row_sign_and_factor_2():
    """Every Table 6.8 entry as printed (y(x_pert)/|Δx|) within a factor 2 with the seed's sign,
    and every eq. 6.1 rate within its tolerance of the rate implied by Tables 6.8 and 6.4; the
    lL row: a joint moved 1 cm inboard changes the tip bending by < 0.1°/cm (DSNM, Table 6.6:
    0.02 °/cm) while the printed 1.8 °/cm is y(40 %)/1.04 cm."""
    m = _example()
    rows = m.rows(quick=True)
    assert len(rows) == 24
    printed = [r for r in rows if "as printed" in r["quantity"]]
    assert len(printed) == 12
    for r in printed:
        assert r["seed"] > 0 and 0.5 <= r["ours"] / r["seed"] <= 2.0, r
    for r in rows:
        if "atol" in r or "rtol" in r:
            tol = max(r.get("atol") or 0.0, (r.get("rtol") or 0.0) * abs(r["seed"]))
            assert abs(r["ours"] - r["seed"]) <= tol, r
    lb = next(r for r in rows if r["quantity"].startswith("Location lL: bending (eq. 6.1"))
    assert abs(lb["ours"]) < 0.1
    rt = next(r for r in rows if r["quantity"].startswith("Joint radial thickness Rt: bending (eq. 6.1"))
    assert 0.19 < rt["ours"] < 0.57                          # seed implied 0.38 ± 0.06 °/mm
