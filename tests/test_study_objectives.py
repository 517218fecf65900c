"""Scaling, duality and penalty of F = f·κ·Λ + w·Ω reproduce Tables 2.2, 4.1, 5.2 on
hand-computed examples, read from the example study files themselves."""
import json
import math
from pathlib import Path

import numpy as np
import pytest

from solvers.optimize import ObjectiveSpec, compose, parse_study

SESSIONS = Path(__file__).resolve().parents[1] / "sessions"


def _spec(name):
    return parse_study(json.loads((SESSIONS / name).read_text()))


def test_table_2_2_btscm_penalised_and_not():
    s = _spec("btscm.study.json")
    # Table 2.2 as declared: duality (-1, 1, -1, 1, 1), weights (10, 5, 10, 0, 1), stress cutoff 1 on σ/45 MPa
    assert [o.duality for o in s.objectives] == [-1, 1, -1, 1, 1]
    assert [o.weight for o in s.objectives] == [10, 5, 10, 0, 1]
    out = {"phi_tip_deg": 8.0, "theta_tip_deg": -2.0, "psi_tip_deg": 3.0, "peak_von_mises_pa": 54e6, "mass_kg": 0.0087}
    F, om = compose(out, s.objectives)
    # by hand: Ω = 54/45 − 1 = 0.2; F = (−8+2, −2+1, −3+2, 1.2+0, 0.6+0.2)
    assert om == pytest.approx(0.2)
    assert F == pytest.approx([-6.0, -1.0, -1.0, 1.2, 0.8])
    out["peak_von_mises_pa"] = 40e6          # below the cutoff: no penalty
    F, om = compose(out, s.objectives)
    assert om == 0.0
    assert F == pytest.approx([-8.0, -2.0, -3.0, 40 / 45, 0.6])


def test_table_4_1_dsnm_duality_and_sweep_cutoff():
    objs = [ObjectiveSpec("phi_tip_deg", 1, 1, math.inf, 5), ObjectiveSpec("theta_tip_deg", 1, 1, math.inf, 2.5),
            ObjectiveSpec("x_tip_us_pct", 1, 1, math.inf, 2), ObjectiveSpec("x_tip_ds_pct", 1, -1, 3.0, 0)]
    path = SESSIONS / "dsnm-config1.study.json"
    if path.exists():
        assert _spec(path.name).objectives == tuple(objs)
    # GA10-41 (Table 4.8): 2.2°, 0.79°, 0.77 %, 2.38 % — under 3 %: not penalised, F4 = −2.38
    F, om = compose({"phi_tip_deg": 2.2, "theta_tip_deg": 0.79, "x_tip_us_pct": 0.77, "x_tip_ds_pct": 2.38}, objs)
    assert om == 0 and F == pytest.approx([2.2, 0.79, 0.77, -2.38])
    # 3.6 % forward sweep: Ω = 3.6/3 − 1 = 0.2 → F = (2.2+1, 0.79+0.5, 0.77+0.4, −3.6)
    F, om = compose({"phi_tip_deg": 2.2, "theta_tip_deg": 0.79, "x_tip_us_pct": 0.77, "x_tip_ds_pct": 3.6}, objs)
    assert om == pytest.approx(0.2) and F == pytest.approx([3.2, 1.29, 1.17, -3.6])


def test_table_5_2_fscm():
    s = _spec("fscm.study.json")
    assert [o.duality for o in s.objectives] == [1] * 5
    assert [o.weight for o in s.objectives] == [10, 5, 10, 0, 1]
    assert [o.cutoff for o in s.objectives] == [math.inf] * 3 + [1.0, math.inf]
    out = {"abs_phi_tip_deg": 5.0, "abs_theta_tip_deg": 1.0, "psi_tip_deg": -2.0, "stress_ratio": 1.5, "mass_ratio": 0.5}
    F, om = compose(out, s.objectives)
    # Ω = 1.5/1 − 1 = 0.5: "if the stress is double the cutoff the other objectives increase by their magnitudes"
    assert om == pytest.approx(0.5)
    assert F == pytest.approx([10.0, 3.5, 3.0, 1.5, 1.0])


def test_bad_objective_values_named():
    with pytest.raises(ValueError, match="duality"):
        ObjectiveSpec("f", duality=2)
    with pytest.raises(ValueError, match="weight"):
        ObjectiveSpec("f", weight=-1)
    with pytest.raises(ValueError, match="missing"):
        compose({"a": 1.0}, [ObjectiveSpec("b")])


def test_bad_study_files_name_the_field(tmp_path):
    from tests._study_util import zdt1_doc
    doc = zdt1_doc()
    doc["variables"][0]["lower"] = float("nan")
    with pytest.raises(ValueError, match="variable x1: lower"):
        parse_study(doc)
    doc = zdt1_doc(); doc["budget"]["population"] = 2
    with pytest.raises(ValueError, match="budget/population"):
        parse_study(doc)
    doc = zdt1_doc(); doc["objectives"] = [{"output": "stress"}]
    with pytest.raises(ValueError, match="not produced by family"):
        parse_study(doc)
    doc = zdt1_doc(); doc["family"] = "nope"
    with pytest.raises(ValueError, match="family = 'nope'"):
        parse_study(doc)
    doc = zdt1_doc(archive="../escape.jsonl")
    from solvers.optimize import load_study
    p = tmp_path / "s.json"
    p.write_text(json.dumps(doc))
    with pytest.raises(ValueError, match="outside the allowed folder"):
        load_study(p)
