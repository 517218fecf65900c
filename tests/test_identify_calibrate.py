"""Calibration machinery: eq. 3.34, FitReport, GA + polish on models with known answers.

The DSNM-based acceptance checks (parameter recovery, the Table 3.4 story) are in
tests/test_calibrate_dsnm.py; here the optimiser and the error measure are
checked on a cheap parametric spar whose true parameters are known.
"""
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from solvers.identify import Parameter
from solvers.identify.calibrate import ModelCycle, calibrate, evaluate, rmse_eq334
from solvers.identify.synthetic import synthesize
from solvers.kinematics.cycles import cycle_average

MD = {"WR": 0.0, **{f"S{d:03d}": d / 1000 for d in range(60, 501, 20)}}
D = np.array(list(MD.values()))


def _driver():
    c0, A = math.radians(-8), math.radians(28)
    g = lambda s: c0 + A * np.sin(2 * np.pi * s)  # noqa: E731
    s0 = brentq(g, 0.3, 0.7)
    return lambda tau: g(np.asarray(tau, float) + s0), c0


DRV, C0 = _driver()


def _spar(k_bend, offset_rad):
    """A spar bent in proportion to the driver's angular acceleration (inertial lag), plus an angle offset."""
    def f(tau):
        phi = DRV(tau)
        acc = -(2 * np.pi) ** 2 * (phi - C0)
        ang = phi[..., None] + k_bend * acc[..., None] * (D / 0.5) ** 2 + offset_rad * (D > 0.25)
        out = np.zeros(np.shape(phi) + (D.size, 3))
        out[..., 1] = np.cos(ang) * D
        out[..., 2] = np.sin(ang) * D
        return out
    return f


@pytest.fixture(scope="module")
def recorded():
    S = synthesize(_spar(0.002, math.radians(2.0)), list(MD), DRV, n_cycles=12, noise_m=0.9e-3,
                   dropout=0.01, jitter=0.005, seed=7)
    return cycle_average(S.recording, ("WR", "S060"), MD, reference_length_m=0.5)


def _model(ca):
    return lambda p: ModelCycle(tuple(MD), _spar(p["k"], p["offset"])(ca.tau))


def test_rmse_eq334_trapezoid_in_span():
    # error growing linearly along the span, e(Y) = c·Y: (1/Yt)∫ c²Y² dY = c² Yt² / 3
    Y = np.linspace(0, 0.5, 26)
    diff = np.zeros((10, Y.size, 3))
    diff[:, :, 2] = 0.01 * Y / 0.5
    assert rmse_eq334(diff, Y) == pytest.approx(0.01 / math.sqrt(3), rel=2e-3)
    # a time mask selects part of the cycle
    diff[5:] *= 3
    assert rmse_eq334(diff, Y, np.arange(10) >= 5) == pytest.approx(0.03 / math.sqrt(3), rel=2e-3)


def test_calibrate_recovers_known_parameters(recorded):
    ca = recorded
    specs = [Parameter("k", 0.0, 0.008, 0.005), Parameter("offset", math.radians(-5), math.radians(5), 0.0)]
    rep = calibrate(ca, _model(ca), specs, pop_size=10, generations=6, polish_evals=40, seed=1)
    assert rep.params["k"] == pytest.approx(0.002, rel=0.05)
    assert math.degrees(rep.params["offset"]) == pytest.approx(2.0, abs=0.2)
    assert rep.rmse_pct_after < rep.rmse_pct_before
    # the tuned model is as good as the truth: its RMSE is within the recording's noise
    truth = evaluate(ca, _model(ca), {"k": 0.002, "offset": math.radians(2.0)})
    assert rep.rmse_pct_after <= truth.rmse_pct_after * 1.05 + 1e-3
    assert rep.rmse_pct_after < 1.3 * ca.noise_floor_pct
    assert set(rep.rmse_pct_per_phase) == {"A-B", "B-C", "C-D", "D-A"}
    assert rep.rmse_pct_per_marker["WR"] == pytest.approx(0.0, abs=1e-12)
    assert rep.driver_rmse_deg < 1.0
    assert rep.evaluations <= 10 * 6 + 40 + 2
    s = rep.summary()
    assert s["cycles"] == 12 and set(s) >= {"rmse_pct_before", "rmse_pct_after", "params", "driver_rmse_deg"}
    ov = rep.overlay
    assert ov["recorded_m"].shape == ov["model_m"].shape == (ca.tau.size, len(MD), 3)


def test_rigid_model_errs_most_at_stroke_transitions(recorded):
    """Inertial bending peaks where the driver's acceleration does: at B (UDT) and D (DUT), §3.7.2."""
    ca = recorded
    rigid = evaluate(ca, _model(ca), {"k": 0.0, "offset": math.radians(2.0)})
    ph = ca.phase_of(ca.tau)
    d = np.linalg.norm(rigid.overlay["model_m"] - rigid.overlay["recorded_m"], axis=-1)[:, -1]
    near = np.zeros(ca.tau.size, bool)
    for p in ("B", "D"):
        near |= np.abs(((ca.tau - ca.phase_tau[p]) + 0.5) % 1 - 0.5) < 0.08
    mid = np.zeros(ca.tau.size, bool)
    for p in ("A", "C"):
        mid |= np.abs(((ca.tau - ca.phase_tau[p]) + 0.5) % 1 - 0.5) < 0.08
    assert d[near].mean() > 2 * d[mid].mean()
    assert len(set(ph)) == 4


def test_param_spec_validation():
    with pytest.raises(ValueError, match="lower bound"):
        Parameter("ks", 2.0, 1.0, 1.5)
    with pytest.raises(ValueError, match="nominal"):
        Parameter("ks", 1.0, 2.0, 3.0)
    with pytest.raises(ValueError, match="log search"):
        Parameter("beta", 0.0, 1.0, 0.5, log=True)
    s = Parameter("beta", 1e-4, 1e-2, 1e-3, log=True)
    assert s.from_unit(s.to_unit(1e-3)) == pytest.approx(1e-3)
    assert s.from_unit(0.5) == pytest.approx(1e-3)


def test_residual_vector_norm_is_the_eq334_rmse(recorded):
    from solvers.identify.calibrate import _measures, _residual_vector

    ca = recorded
    mc = _model(ca)({"k": 0.001, "offset": 0.01})
    assert np.linalg.norm(_residual_vector(ca, mc, "WR")) == pytest.approx(
        _measures(ca, mc, "WR", None)["rmse_pct"], rel=1e-9)


def test_polish_uses_the_models_polish_model(recorded):
    """A model whose cheap runs carry parameter-dependent error (as a loosely integrated DSNM's
    start-up residue) misleads a finite-difference polish; the polish runs on ``model.polish_model``
    (exact here), and the nominal and final RMSE are scored with it."""
    ca = recorded

    def rough(p):   # the truth plus an error of up to 1 mm at the tip that jumps with p
        mc = _spar(p["k"], p["offset"])(ca.tau)
        ripple = 1e-3 * np.sin(3e5 * p["k"] + 7e3 * p["offset"]) * (D / 0.5)
        mc = mc + ripple[None, :, None] * np.array([0.0, 0.0, 1.0])
        return ModelCycle(tuple(MD), mc)

    specs = [Parameter("k", 0.0, 0.008, 0.005), Parameter("offset", math.radians(-5), math.radians(5), 0.0)]
    coarse_only = calibrate(ca, rough, specs, pop_size=10, generations=4, polish_evals=30, seed=1)
    rough.polish_model = _model(ca)
    rep = calibrate(ca, rough, specs, pop_size=10, generations=4, polish_evals=30, seed=1)
    assert rep.params["k"] == pytest.approx(0.002, rel=0.02)
    assert math.degrees(rep.params["offset"]) == pytest.approx(2.0, abs=0.1)
    assert abs(coarse_only.params["k"] - 0.002) > 3 * abs(rep.params["k"] - 0.002)
    stages = [h[0]["_stage"] for h in rep.history]
    assert stages[0] == "global" and stages[-1] == "polish" and "_stage" not in coarse_only.history[0][0]
    exact = _model(ca)
    assert rep.rmse_pct_before == pytest.approx(evaluate(ca, exact, {"k": 0.005, "offset": 0.0}).rmse_pct_after)
    assert rep.rmse_pct_after == pytest.approx(evaluate(ca, exact, rep.params).rmse_pct_after)
    # an explicit polish_model argument wins over the attribute
    rep2 = calibrate(ca, rough, specs, pop_size=10, generations=4, polish_evals=30, seed=1, polish_model=rough)
    assert rep2.params == coarse_only.params

