"""A small version of the benchmark suite (issue 8 acceptance, slow): top finding ≥ 90 %, parameter within
25 %, RMSE after the fix within 1.3× the noise floor, controls get no finding.

The CCM's effects run on a rigid spar, truth and model alike (``spar_flex=False``: the issue-8 setting
these cases were built on; ~⅓ of the cost of a 3R run); the mis-set modulus needs the 3R spar. Every
diagnosis has a CPU budget (~3× what it takes) so none can hang."""
from __future__ import annotations

import math
import os
import sys

import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from solvers.identify import diagnose  # noqa: E402
from solvers.identify.cases import make_case  # noqa: E402

CASES = [   # name, concealed, mis-set, expected top finding, spar_flex
    ("control-misset", {}, {"ks_nm_per_rad": 1.5, "beta_c_s": 0.0045}, None, False),
    ("clamp", {"clamp_compliance_rad_per_nm": 0.02}, {}, "clamp_compliance", False),
    ("driver-lag", {"driver_lag_s": 0.0025}, {"ks_nm_per_rad": 1.85}, "driver_lag", False),
    ("friction", {"friction_nm": 0.008}, {}, "joint_friction", False),
    ("neutral-offset", {"neutral_offset_rad": math.radians(1.5)}, {"phi_sc_rad": math.radians(-4.5)},
     "contact_angle_offset", False),
    # the spar's flexibility is baseline (issue 16): a mis-set modulus is re-tuned, not an effect
    ("control-misset-es", {}, {"spar_es_rel": 0.85}, None, True),
]
#: CPU budget of each diagnosis (s): rigid spar, 3R spar
BUDGET_S = {False: 300.0, True: 600.0}
PARAM = {"clamp_compliance": "clamp_compliance_rad_per_nm", "driver_lag": "driver_lag_s",
         "joint_friction": "friction_nm", "contact_angle_offset": "neutral_offset_rad"}


@pytest.fixture(scope="module")
def results():
    out = {}
    for i, (name, conc, mis, expect, flex) in enumerate(CASES):
        case = make_case(name, conc, mis, n_cycles=6, seed=100 + i, dropout=0.05, spar_flex=flex)
        out[name] = (conc, expect, diagnose(case.recording, case.rig, spar_flex=flex, cpu_budget_s=BUDGET_S[flex]))
    return out


@pytest.mark.slow
def test_small_suite(results):
    top_ok = 0
    for name, (conc, expect, d) in results.items():
        assert d.stopped is None, (name, d.stopped)      # finished within its CPU budget
        found = [f.effect for f in d.findings]
        if expect is None:
            assert found == [], (name, d.note())
            top_ok += 1
            continue
        if found and found[0] == expect:
            top_ok += 1
            pn = PARAM[expect]
            v = d.findings[0].params[pn]["si"]
            assert abs(v / conc[pn] - 1) < 0.25, (name, v, conc[pn])
        assert d.rmse_pct_final <= 1.3 * d.noise_floor_pct, (name, d.note())
    assert top_ok / len(results) >= 0.9, {n: [f.effect for f in r[2].findings] for n, r in results.items()}
