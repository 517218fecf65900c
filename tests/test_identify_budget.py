"""The diagnosis' CPU budget bounds the search, not the one-off first model run (issue 16).

On a fresh install the first DSNM run compiles the numba kernels (≈ 2 min of CPU, once). ``diagnose``
makes that run before the budget starts (it is cached, so the search does not repeat it); a user's
``--cpu-budget 120`` on a fresh checkout then still gets a diagnosis. The stand-in: the synthetic linear
problem of test_identify_select whose first 'simulation' burns more CPU than the whole budget.
"""
from __future__ import annotations

import time

import pytest

import solvers.identify.diagnosis as diagnosis_mod
from solvers.identify import diagnose
from solvers.identify.select import BudgetExhausted, search

from test_identify_select import _samples, _shapes, _SlowProblem


class _CompilingProblem(_SlowProblem):
    """_SlowProblem whose very first simulation costs ``first_s`` of CPU (the kernels compiling)."""
    first_s = 1.5

    def _cycle(self, values, effects):
        if not self.__dict__.get("_compiled"):
            self._compiled = True
            c = time.process_time()
            while time.process_time() - c < self.first_s:
                pass
        return super()._cycle(values, effects)


def _problem():
    s = _samples()
    sh = _shapes(s)
    return _CompilingProblem(s, {"es": sh["es"], "eff_B": sh["B"]}, s.mean_m - sh["B"])


def test_the_first_model_run_is_outside_the_search_budget(monkeypatch):
    # the search alone: the compile-like first run eats the 1 s budget before the re-tuning
    with pytest.raises(BudgetExhausted, match="before the nominal parameters were re-tuned"):
        search(_problem(), structural=False, cpu_budget_s=1.0)
    # diagnose: the same problem and budget give a diagnosis (re-tuned, then B screened and refitted)
    p = _problem()
    monkeypatch.setattr(diagnosis_mod, "problem_for", lambda *a, **k: p)
    c0 = time.process_time()
    d = diagnose(None, None, structural=False, cpu_budget_s=1.0)
    spent = time.process_time() - c0
    assert p._compiled and spent > p.first_s             # the first run was made (and paid) ...
    assert d.rmse_pct_retuned is not None and "eff_B" in d.note(), d.note()
    assert d.stopped is None or "ran out while refitting with eff_B" in d.stopped, d.stopped
    assert spent < p.first_s + 1.0 + 0.5                 # ... and the search kept to its own budget


def test_a_winner_that_paid_is_kept_when_the_budget_runs_out_later_in_its_round(monkeypatch):
    """Truth B + C. Round 1 accepts B; in round 2 C's refit pays, then the budget runs out while B is
    re-tested with C in the model (the backward step). C is kept in the model — it paid on BIC and held-out
    χ² — but reported apart from the findings as unconfirmed, and the note says which checks were not made;
    B stays. Before (session 11) the whole round was thrown away and
    the search ended with B alone (hardening-onesided of the blind suite lost its one-sided form that way)."""
    import solvers.identify.select as sel
    from test_identify_select import LinearProblem

    s = _samples()
    sh = _shapes(s)
    real_refit = sel.refit

    def refit(problem, effects=(), *a, **k):
        # the re-test of B: a refit without B once C is in
        if "eff_B" not in effects and problem.__dict__.get("_c_paid"):
            raise BudgetExhausted("the CPU budget of the diagnosis is spent")
        fr = real_refit(problem, effects, *a, **k)
        if "eff_C" in effects:
            problem._c_paid = True
        return fr

    monkeypatch.setattr(sel, "refit", refit)
    p = LinearProblem(s, {"es": sh["es"], "eff_B": sh["B"], "eff_C": sh["C"]}, s.mean_m - sh["B"] - 0.6 * sh["C"])
    res = search(p, structural=False, cpu_budget_s=60.0)
    assert set(res.accepted) == {"eff_B", "eff_C"}, res.accepted
    assert res.final.values["eff_C.p"] == pytest.approx(0.6, abs=0.1)
    assert "eff_C had already paid in that round and is kept" in res.stopped, res.stopped
    assert [st.accepted for st in res.steps][:2] == ["eff_B", "eff_C"]
    assert res.unconfirmed == ("eff_C",)
    # the diagnosis reports it apart: in the final model, not a finding
    from solvers.identify import build_diagnosis

    d = build_diagnosis(p, res, 0.0)
    assert [f.effect for f in d.findings] == ["eff_B"]
    assert [f.effect for f in d.unconfirmed] == ["eff_C"]
    j = d.to_dict()
    assert [f["effect"] for f in j["unconfirmed"]] == ["eff_C"] and "Paid but unconfirmed" in j["note"]
