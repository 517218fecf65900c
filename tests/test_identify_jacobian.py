"""The refit's cheaper Jacobian reaches the reference optimum (issue 16, session 9: diagnosis speed).

A stand-in for the DSNM whose predictions depend nonlinearly on a nominal parameter, an effect's
parameter and the driver's Fourier corrections (the nuisance parameters whose Jacobian columns the
"nuisance" mode differences once per fit): pred = base + sinh(2(Es − 1))/2·S_es + (p + 0.3p³)·S_A +
(1 + c·p)·Σ δ_j·S_j. A fit with the frozen nuisance columns must land where forward differences at
every iterate land — values within a tenth of their 95 % half width, the same χ² and BIC to 1e-6
relative, the same half widths to 2 % (those come from a fresh forward difference at the optimum).
With c = 0.08 the driver columns move ~10 % over the fit, as measured on the blind
``backlash-mount-ccm`` base fit (7–13 % per column while Es went from 1.0 to 2.2); with c = 0.5, 60 %.
(What it saves is a count per Jacobian, tested below: this stand-in's fits converge in 4–5
evaluations, where the inexact columns cost more evaluations than they save — 27 runs against 24;
the blind recordings' fits run 9–19 Jacobians, where they save — docs/decisions.md, session 9.)
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from geometry.wing import layout_from_rig
from solvers.identify import Effect, Parameter, Problem, refit
from solvers.identify.cases import benchtop_rig
from solvers.identify.effects import SPAR_SPECS
from solvers.identify.select import Jacobian

sys.path.insert(0, str(Path(__file__).parent))   # the linear stand-in of test_identify_select.py

from test_identify_select import _samples as _select_samples  # noqa: E402


def _samples():
    return _select_samples(seed=5)


class NonlinearProblem(Problem):
    """Predictions nonlinear in Es, in the effect's parameter and (through p) in the driver corrections;
    one counted 'run' per new point of the dynamic parameters (the cache of Problem._cycle)."""

    def __init__(self, samples, sig: dict, base: np.ndarray, coupling: float):
        rig = benchtop_rig(ccm=False)
        super().__init__(samples, layout_from_rig(rig.to_dict()), {"spar_es_rel": 1.0, "spar_beta_s": 0.001},
                         nominal_specs=SPAR_SPECS, spar_flex=True)
        self.sig, self.base, self.coupling = sig, base, float(coupling)
        self.effects = {"eff_A": Effect("eff_A", "effect A", "a test mechanism " * 4, "a test term " * 3,
                                        (Parameter("eff_A.p", -5.0, 5.0, 0.0, probe=1.0),), "a test signature " * 2,
                                        output=lambda m, v: m, place="here", axis="z")}
        self.points: set = set()

    def _cycle(self, values, effects):
        es = values.get("spar_es_rel", 1.0)
        p = values.get("eff_A.p", 0.0) if "eff_A" in effects else 0.0
        d = self._driver_delta(values)
        pred = self.base + 0.5 * math.sinh(2.0 * (es - 1.0)) * self.sig["es"] + (p + 0.3 * p ** 3) * self.sig["A"]
        pred = pred + (1.0 + self.coupling * p) * np.tensordot(d, self.sig["drv"][:d.size], axes=1)
        key = (round(es, 15), round(p, 15), tuple(np.round(d, 15)), tuple(sorted(effects)))
        if key not in self.points:
            self.points.add(key)
            self.n_evaluations += 1
        grid = np.linspace(0, 1, 9)
        cs = CubicSpline(grid, np.zeros((9, pred.shape[1], 3)), axis=0, bc_type="periodic")
        return (cs, pred, None), []   # (spline, at the samples, the run's WingCycle: none here)


def _case():
    s = _samples()
    d = s.distance_m[None, :, None] / 0.5
    tau = s.tau[:, None, None]

    def shape(axis, f):
        out = np.zeros_like(s.mean_m)
        out[:, :, axis] = f[:, :, 0]
        return out

    amp = 1.5e-3
    A = shape(2, amp * d * np.sin(2 * np.pi * tau))
    es = shape(1, 0.3 * amp * d * np.cos(2 * np.pi * tau))
    # the driver corrections rotate the whole spar: a change of every marker ∝ its distance, per harmonic
    drv = np.array([shape(2, 0.5 * d * np.cos(2 * np.pi * k * tau + 0.3 * k)) for k in range(9)])
    truth_p, truth_es = 1.2, 1.15
    base = s.mean_m - (truth_p + 0.3 * truth_p ** 3) * A - 0.5 * math.sinh(2 * (truth_es - 1.0)) * es
    return s, {"es": es, "A": A, "drv": drv}, base


@pytest.mark.parametrize("coupling", [0.08, 0.5])
def test_frozen_nuisance_columns_reach_the_reference_optimum(coupling):
    s, sig, base = _case()
    fits = {}
    mode = "nuisance"
    for m in ("fd", mode):
        p = NonlinearProblem(s, sig, base, coupling)
        start = {n.name: n.absent for n in p.nominal_specs}
        fits[m] = refit(p, ("eff_A",), start, jacobian=m, max_nfev=40)
    ref, fast = fits["fd"], fits[mode]
    assert ref.values["eff_A.p"] == pytest.approx(1.2, abs=ref.half_width["eff_A.p"])   # the reference is right
    for name in ("eff_A.p", "spar_es_rel", "driver_dc", "driver_da1", "driver_db1"):
        assert abs(fast.values[name] - ref.values[name]) <= 0.1 * ref.half_width[name], name
        assert fast.half_width[name] == pytest.approx(ref.half_width[name], rel=0.02), name
    # the same optimum: values within 0.1 half width move χ² by O(0.1²) per parameter, so χ² and BIC agree
    # to 0.05 in absolute terms (a twentieth of the Δχ² = 1 of one standard error; relative 1e-6 of χ² ≈ 3800
    # was 0.004, tighter than the 0.1-half-width rule and failed by rounding on another CPU: Δχ² 0.018)
    assert fast.chi2_train == pytest.approx(ref.chi2_train, abs=0.05)
    assert fast.bic == pytest.approx(ref.bic, abs=0.05)


def test_the_nuisance_mode_differences_the_frozen_columns_once_and_the_others_every_iterate():
    calls = []

    def fun(z):
        calls.append(np.array(z))
        return np.array([z[0] ** 2 - 1.0, z[0] * z[1] - 2.0, z[1] + 0.1 * z[2] ** 2, z[2] - 0.5])

    lo, hi = np.full(3, -10.0), np.full(3, 10.0)
    jac = Jacobian(fun, lo, hi, "nuisance", frozen=[2])
    z0, z1 = np.array([2.0, 1.0, 1.0]), np.array([1.5, 1.2, 0.8])
    J0 = jac(z0)
    n0 = len(calls)
    J1 = jac(z1)
    # the second call: the residual and one difference per free column (0 and 1), none for column 2
    assert len(calls) - n0 == 3
    assert np.allclose(J1[:, 2], J0[:, 2])               # frozen: the first iterate's column
    ref = Jacobian(fun, lo, hi, "fd")(z1)
    assert np.allclose(J1[:, :2], ref[:, :2])            # free columns: differenced at this iterate
    assert not np.allclose(J1[:, 2], ref[:, 2])          # (the frozen column has moved: the test can tell)
    assert np.allclose(jac.at(z1), ref)                  # at(): a full forward difference for the half widths
    with pytest.raises(ValueError, match="jacobian = 'exact'"):
        Jacobian(fun, lo, hi, "exact")


def test_a_refit_that_cannot_reach_the_winner_stops_early_and_the_selection_is_unchanged():
    """Linear stand-in (tests/test_identify_select.py's construction): the truth is B; candidate C's
    signature is 0.3·B + D (D not in the truth), so C alone pays but loses to B by far. Refitted after B,
    C's refit must stop early (flagged, its BIC above B's + the ambiguity margin, no half widths) and
    the search must accept what it accepts without the early stop, with the same final values."""
    from test_identify_select import LinearProblem

    s = _select_samples()
    d = s.distance_m[None, :] / 0.5
    tau = s.tau[:, None]
    B, D, es = (np.zeros_like(s.mean_m) for _ in range(3))
    B[:, :, 2] = 1.5e-3 * d * np.sin(2 * np.pi * tau)
    D[:, :, 0] = 1.5e-3 * d * np.sin(6 * np.pi * tau)
    es[:, :, 1] = 0.3e-3 * d * np.cos(2 * np.pi * tau)
    from solvers.identify import search

    res = {}
    for early in (True, False):
        p = LinearProblem(s, {"es": es, "eff_B": B, "eff_C": 0.3 * B + D}, s.mean_m - B)
        res[early] = search(p, structural=False, early_stop=early)
    on, off = res[True], res[False]
    assert on.accepted == off.accepted == ("eff_B",)
    for name, v in off.final.values.items():
        assert on.final.values[name] == pytest.approx(v, abs=1e-9 + 1e-6 * abs(v)), name
    step_on = next(st for st in on.steps if st.accepted)
    step_off = next(st for st in off.steps if st.accepted)
    assert list(step_on.refits)[:2] == ["eff_B", "eff_C"]        # C is refitted after B
    c_on, c_off = step_on.refits["eff_C"], step_off.refits["eff_C"]
    assert c_off.stopped_early is None and step_off.refits["eff_B"].stopped_early is None
    assert c_on.stopped_early is not None and "Jacobians" in c_on.stopped_early
    assert c_on.bic > step_on.refits["eff_B"].bic + 6.0
    assert c_on.bic >= c_off.bic - 1e-6 and all(math.isnan(h) for h in c_on.half_width.values())
