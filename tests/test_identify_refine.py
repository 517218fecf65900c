"""Refinements (issue 16, session 11): a correction of the *shape* of an accepted effect's law competes with
new unrelated named effects, and is reported as part of the effect it refines.

On a linear stand-in of the DSNM (``tests.test_identify_select.LinearProblem``: predictions = base +
Σ value × signature, on real noisy cycle samples) the truth is P + R: a named effect P whose law, in the
recording's form, differs from the registry's by R (a structural candidate that refines P). A named effect U
unrelated to P has the signature R + D (D not in the truth), so it pays once P is in; before session 11 the
search accepted U there (structural candidates were screened only when no named one paid) — "an effect
whose form differs from the registry's parametrisation was explained by two unrelated candidates".
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from solvers.identify import build_diagnosis, search
from solvers.identify.effects import compound
from tests.test_identify_select import LinearProblem, _samples


def _shape(s, axis: int, f) -> np.ndarray:
    out = np.zeros_like(s.mean_m)
    out[:, :, axis] = 1.5e-3 * (s.distance_m[None, :] / 0.5) * f
    return out


def _signatures(s):
    tau = s.tau[:, None]
    P = _shape(s, 2, np.sin(2 * np.pi * tau))
    R = _shape(s, 2, 0.6 * np.cos(4 * np.pi * tau))
    D = _shape(s, 0, 0.5 * np.sin(6 * np.pi * tau))
    es = _shape(s, 1, 0.2 * np.cos(2 * np.pi * tau))
    return P, R, D, es


class _PartsProblem(LinearProblem):
    """LinearProblem whose compound candidates predict the sum of their parts' signatures."""

    def _cycle(self, values, effects):
        flat = [q for e in effects for q in (self.effects[e].parts or (e,))]
        return super()._cycle(values, flat)


def test_a_shape_refinement_is_chosen_over_an_unrelated_named_effect_and_reported_with_its_effect(monkeypatch):
    import solvers.identify.select as sel

    monkeypatch.setattr(sel, "CHALLENGE", 0.0)     # the refinement mechanism alone (no structural challengers)
    s = _samples()
    P, R, D, es = _signatures(s)
    sig = {"es": es, "eff_P": P, "eff_R": R, "eff_U": R + D}

    def problem():
        p = LinearProblem(s, sig, s.mean_m - P - R)
        p.effects["eff_R"] = replace(p.effects["eff_R"], kind="structural", refines=("eff_P",))
        return p

    p = problem()
    res = search(p, structural=True, nonparametric=False)
    acc = [st.accepted for st in res.steps if st.accepted]
    assert acc[:2] == ["eff_P", "eff_R"], acc
    assert set(res.accepted) == {"eff_P", "eff_R"} and res.refinements == {"eff_R": "eff_P"}
    assert res.final.values["eff_R.p"] == pytest.approx(1.0, abs=0.1)
    d = build_diagnosis(p, res, 0.0)
    assert [f.effect for f in d.findings] == ["eff_P"]          # one finding: P, its shape corrected by R
    f = d.findings[0]
    assert "its shape corrected by" in f.title and [r["effect"] for r in f.refined_by] == ["eff_R"]
    assert "eff_R.p" in f.params and f.refined_by[0]["delta_bic"] < -10
    # the behaviour before: the unrelated named effect is accepted once P is in
    old = search(problem(), structural=True, nonparametric=False, refinements=False)
    assert [st.accepted for st in old.steps if st.accepted][:2] == ["eff_P", "eff_U"]


def test_an_effect_with_its_own_law_competes_from_the_first_round_as_one_candidate():
    """The truth is a mount-like effect M with its own law L (L needs M in the model: ``requires``); a named
    rival X explains more of M + L than M alone does. As a compound (M with L) it wins the first round and
    enters the model as M and L; without compounds X is accepted first."""
    s = _samples()
    M, L, D, es = _signatures(s)
    sig = {"es": es, "eff_M": M, "eff_L": L, "eff_X": 0.9 * (M + L) + 0.6 * D}

    def problem():
        p = _PartsProblem(s, sig, s.mean_m - M - L)
        p.effects["eff_L"] = replace(p.effects["eff_L"], kind="structural", requires=("eff_M",), refines=("eff_M",))
        p.add_effects([compound(p.effects["eff_M"], p.effects["eff_L"])])
        return p

    p = problem()
    res = search(p, structural=True, nonparametric=False)
    first = next(st for st in res.steps if st.accepted)
    assert first.accepted == "eff_M+eff_L", [st.accepted for st in res.steps]
    assert res.accepted[:2] == ("eff_M", "eff_L") and "eff_X" not in res.accepted
    assert res.refinements == {"eff_L": "eff_M"}
    assert res.final.values["eff_M.p"] == pytest.approx(1.0, abs=0.1)
    assert res.final.values["eff_L.p"] == pytest.approx(1.0, abs=0.1)
    d = build_diagnosis(p, res, 0.0)
    assert [f.effect for f in d.findings] == ["eff_M"]
    assert d.findings[0].refined_by[0]["how"] == "fitted together with it"
    old = search(problem(), structural=True, nonparametric=False, refinements=False)
    assert next(st.accepted for st in old.steps if st.accepted) == "eff_X"


def test_a_compound_needs_a_refinement_that_requires_its_parent():
    from solvers.identify.effects import REGISTRY
    from solvers.identify.effects.structural import mount_compound_candidates

    with pytest.raises(ValueError, match="must require its parent"):
        compound(REGISTRY["clamp_compliance"], REGISTRY["aero_drag"])
    (c,) = mount_compound_candidates()
    assert c.parts == ("clamp_compliance", "law@mount:phi:cubic") and c.kind == "compound"
    assert dict(c.probe_with) == {"clamp_compliance_rad_per_nm": REGISTRY["clamp_compliance"].params[0].probe}
    assert [p.name for p in c.params] == ["clamp_compliance_rad_per_nm", "law@mount:phi:cubic.x"]


def test_a_refinement_that_makes_its_effects_registry_form_redundant_reports_that_effect_in_its_form(monkeypatch):
    """The truth is R alone (the effect's law in another form); P, the registry's form, explains part of it and
    is accepted first; R is accepted next and P no longer pays: the finding is P, in R's form. (With the
    structural challengers R, which explains clearly more, is accepted in the first round instead.)"""
    import solvers.identify.select as sel

    s = _samples()
    P, R, D, es = _signatures(s)
    sig = {"es": es, "eff_P": R + 0.8 * D, "eff_R": R}
    p = LinearProblem(s, sig, s.mean_m - R)
    p.effects["eff_R"] = replace(p.effects["eff_R"], kind="structural", refines=("eff_P",))
    res = search(p, structural=True, nonparametric=False)
    assert [st.accepted for st in res.steps if st.accepted] == ["eff_R"] and res.accepted == ("eff_R",)
    monkeypatch.setattr(sel, "CHALLENGE", 0.0)
    P, R, D, es = _signatures(s)
    sig = {"es": es, "eff_P": R + 0.8 * D, "eff_R": R}
    p = LinearProblem(s, sig, s.mean_m - R)
    p.effects["eff_R"] = replace(p.effects["eff_R"], kind="structural", refines=("eff_P",))
    res = search(p, structural=True, nonparametric=False)
    assert [st.accepted for st in res.steps if st.accepted][:2] == ["eff_P", "eff_R"]
    assert res.accepted == ("eff_R",) and "eff_P" in res.dropped and res.forms == {"eff_R": "eff_P"}
    d = build_diagnosis(p, res, 0.0)
    (f,) = d.findings
    assert f.effect == "eff_P" and "in the form of" in f.title and "eff_R.p" in f.params
    assert f.refined_by[0]["how"] == "in place of its registry form"


def test_an_effect_whose_refit_ends_at_its_no_effect_bound_is_not_accepted():
    """A parameter whose no-effect value lies outside its bounds (a mount compliance: 0 is a rigid mount, the
    bound 1e-3 rad/(N·m)) at that bound: the refit went as far toward absent as it could."""
    from solvers.identify.select import at_absent_bound

    s = _samples()
    P, R, D, es = _signatures(s)
    p = LinearProblem(s, {"es": es, "eff_P": P}, s.mean_m - P)
    p.effects["eff_P"] = replace(p.effects["eff_P"], params=(replace(p.effects["eff_P"].params[0], lower=0.01,
                                                                      upper=5.0, nominal_in_bounds=False),))
    base = search(p, structural=False, nonparametric=False).retuned
    at_low = replace(base, values={**base.values, "eff_P.p": 0.01})
    inside = replace(base, values={**base.values, "eff_P.p": 1.0})
    assert at_absent_bound(p, at_low, "eff_P") and not at_absent_bound(p, inside, "eff_P")
    # an effect whose no-effect value is inside its bounds is never "at its absent bound"
    q = LinearProblem(s, {"es": es, "eff_P": P}, s.mean_m - P)
    assert not at_absent_bound(q, replace(base, values={**base.values, "eff_P.p": -5.0}), "eff_P")


def test_an_effect_whose_interval_includes_its_absence_is_not_a_finding():
    """The truth is P; U's signature is orthogonal to everything in the truth except a hair of it, so it may
    "pay" on a base fit left short of its optimum but its interval includes 0: indistinct, not accepted."""
    from solvers.identify.select import indistinct

    s = _samples()
    P, R, D, es = _signatures(s)
    p = LinearProblem(s, {"es": es, "eff_P": P}, s.mean_m - P)
    base = search(p, structural=False, nonparametric=False).final
    hw = dict(base.half_width)
    wide = replace(base, half_width={**hw, "eff_P.p": 2.0})         # 1.0 ± 2.0: includes 0
    assert "includes its no-effect value" in indistinct(p, wide, "eff_P")
    assert indistinct(p, base, "eff_P") is None                     # 1.0 ± ~0.05
    assert indistinct(p, replace(base, half_width={**hw, "eff_P.p": float("nan")}), "eff_P") is None
