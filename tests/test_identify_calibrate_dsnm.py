"""Calibration of the DSNM against synthetic benchtop recordings (issue 7 acceptance).

Truth comes from the DSNM itself with known parameters, laid out as a camera
would record it (400 Hz, 0.9 mm noise, dropouts, frequency jitter); the
calibration sees only the recording and the nominal rig values.
"""
import math

import numpy as np
import pytest

from geometry.wing import layout_preset
from solvers.identify import Parameter, calibrate, calibrate_dsnm, corrected_driver, dsnm_model, evaluate
from solvers.identify.synthetic import default_driver, synthetic_benchtop
from solvers.kinematics.cycles import cycle_average

pytestmark = pytest.mark.slow


def _rms(d):
    return float(np.sqrt(np.mean(np.sum(d ** 2, axis=-1))))


def _near(ca, phases, width=0.08):
    m = np.zeros(ca.tau.size, bool)
    for p in phases:
        m |= np.abs(((ca.tau - ca.phase_tau[p]) + 0.5) % 1 - 0.5) < width
    return m


def _csa40_ccm_case(n_cycles: int, seed: int):
    """CSA-40 with ks, ka, φsc off their FE-nominal values as Table 3.5 reports (ks under-, ka
    over-predicted, φsc 3° too far): (layout, truth, nominal, cycle average of the recording)."""
    lay = layout_preset("csa-40")
    truth = {"ks": 2.3, "ka": 3.2, "phi_sc": math.radians(-2.0)}
    nominal = {"ks": 1.7, "ka": 3.88, "phi_sc": math.radians(-5.0)}
    syn = synthetic_benchtop(lay, truth, driver=default_driver(4.2), n_cycles=n_cycles, seed=seed)
    cj = lay.placements[0]
    ca = cycle_average(syn.recording, ("WR", lay.markers[1][0]), dict(lay.markers), reference_length_m=0.5,
                       ccm_center_m=cj.center_frac * lay.les_reach_m, ccm_length_m=cj.cj.length_m)
    return lay, truth, nominal, ca


def test_table_3_4_story_on_a_flexible_spar():
    """§3.7.2 / Table 3.4: rigid errs most at the transitions; nominal 3R joints reduce the RMSE;
    tuning Es, βs reduces it further, to within 1.3× the recording's noise floor."""
    lay = layout_preset("benchtop-solid")
    E0 = lay.les.modulus_pa
    truth = {"Es": 0.8 * E0, "beta_s": 6.8e-4}          # Table 3.4 GA: 80 % of nominal, 6.8e-4
    syn = synthetic_benchtop(lay, truth, driver=default_driver(5.3), n_cycles=10, seed=2)
    ca = cycle_average(syn.recording, ("WR", "S060"), dict(lay.markers), reference_length_m=0.5)

    rigid = evaluate(ca, dsnm_model(lay, ca, spar_flex=False), {})
    nominal = evaluate(ca, dsnm_model(lay, ca), {"Es": E0, "beta_s": 1.0e-3})
    specs = [Parameter("Es", 0.5 * E0, 1.5 * E0, E0), Parameter("beta_s", 1e-5, 1e-2, 1e-3, log=True)]
    tuned = calibrate(ca, dsnm_model(lay, ca), specs, pop_size=6, generations=3, polish_evals=16, seed=0)

    assert rigid.rmse_pct_after > 1.5 * nominal.rmse_pct_after > 1.5 * tuned.rmse_pct_after
    assert tuned.rmse_pct_after <= 1.3 * ca.noise_floor_pct
    assert tuned.rmse_pct_before == pytest.approx(nominal.rmse_pct_after, rel=1e-2)
    assert tuned.params["Es"] == pytest.approx(truth["Es"], rel=0.10)
    # rigid spar: the tip error is largest at the stroke transitions B and D (the spar flexes by inertia)
    d = np.linalg.norm(rigid.overlay["model_m"] - rigid.overlay["recorded_m"], axis=-1)[:, -1]
    assert d[_near(ca, "BD")].mean() > 1.5 * d[_near(ca, "AC")].mean()
    # the driver is reproduced within the camera's angular uncertainty (Table 3.4: 0.67°)
    assert tuned.driver_rmse_deg < 1.0


def test_calibration_recovers_ccm_parameters():
    """CSA-40 benchtop (§3.7.3) with known ks, ka, φsc (the FE-nominal values are off as Table 3.5
    reports: ks under-, ka over-predicted, φsc too far by 3°): GA + polish recovers ks and ka within
    10 % and the contact angle within 1° from a noisy (0.9 mm, 400 Hz, dropouts, jitter) 100-cycle
    recording (the solid-spar run of §3.7.1 recorded 107 cycles).

    ka is the weakest parameter (contact is shallow: the CJ passes φsc by 0.4° for 28 % of the
    cycle; 10 % in ka moves the markers 0.04 mm rms). What it took (docs/decisions.md): the polish
    on a DSNM integrated to a tight steady state (the loose runs' start-up residue is 0.06 mm); the
    driver corrected at each polish point's own parameters (a correction at the nominal parameters
    is off by 0.05–0.1°, which ka absorbed: −22 % on one recording); a long recording (at 20 cycles
    the noise alone leaves ka ±7–10 %, at 60 cycles up to −9 %)."""
    lay, truth, nominal, ca = _csa40_ccm_case(n_cycles=100, seed=4)
    specs = [Parameter("ks", 1.0, 3.5, nominal["ks"], log=True), Parameter("ka", 1.5, 6.0, nominal["ka"]),
             Parameter("phi_sc", math.radians(-8), math.radians(-0.5), nominal["phi_sc"])]
    rep = calibrate_dsnm(lay, ca, specs, driver_rounds=1, pop_size=8, generations=2, polish_evals=40, seed=0)
    print("tuned", rep.params, "RMSE", rep.rmse_pct_before, "->", rep.rmse_pct_after)
    assert rep.params["ks"] == pytest.approx(truth["ks"], rel=0.10)
    assert rep.params["ka"] == pytest.approx(truth["ka"], rel=0.10)
    assert abs(math.degrees(rep.params["phi_sc"] - truth["phi_sc"])) < 1.0
    assert rep.rmse_pct_after < 0.5 * rep.rmse_pct_before
    assert rep.ccm_rmse_deg is not None and rep.ccm_rmse_deg < 2.0     # Table 3.5: 1.3–2.0° after tuning
    # the tuned model is as close to the recording as the truth is (the minimum is not an artefact)
    reach = 0.13
    d_truth = corrected_driver(lay, ca, truth, iterations=2, max_distance_m=reach)
    truth_rep = evaluate(ca, dsnm_model(lay, ca, driver=d_truth).polish_model, truth)
    assert rep.rmse_pct_after <= 1.02 * truth_rep.rmse_pct_after


def test_polish_settings_resolve_ka():
    """Why the polish runs on :data:`POLISH_SIM`: with the loose calibration settings the CSA-40
    cycle carries more start-up residue (vs a tight reference run) than a 10 % change of ka moves
    the markers; with the polish settings the residue is ≥ 5× below that change."""
    from solvers.identify import simulate_cycle
    from solvers.identify.dsnm_model import CALIBRATION_SIM, POLISH_SIM

    lay = layout_preset("csa-40")
    truth = {"ks": 2.3, "ka": 3.2, "phi_sc": math.radians(-2.0)}
    drv, tau = default_driver(4.2), np.arange(200) / 200
    run = lambda p, **kw: simulate_cycle(lay, drv, tau, params=p, **kw)[1]  # noqa: E731
    ref = run(truth, rtol=1e-8, atol=1e-10, steady_tol_m=1e-7, max_cycles=60)
    signal = _rms(run({**truth, "ka": 1.1 * truth["ka"]}, **POLISH_SIM) - ref)
    loose = _rms(run(truth, **CALIBRATION_SIM) - ref)
    fine = _rms(run(truth, **POLISH_SIM) - ref)
    assert loose > signal > 5 * fine


def test_driver_update_makes_the_polish_model_independent_of_the_driver_it_starts_from():
    """dsnm_model(driver_update=True): the polish model corrects the driver at its own parameters,
    so its cycle hardly depends on the parameters the given driver was corrected at (the driver
    correction is a contraction: a second pass changes the driver by ~0.01–0.02° after 0.22°)."""
    lay, truth, nominal, ca = _csa40_ccm_case(n_cycles=10, seed=3)
    reach = 0.13
    d_nom = corrected_driver(lay, ca, nominal, max_distance_m=reach)
    d_true = corrected_driver(lay, ca, truth, max_distance_m=reach)
    stale = [dsnm_model(lay, ca, driver=d).polish_model(truth) for d in (d_nom, d_true)]
    upd = [dsnm_model(lay, ca, driver=d, driver_update=True, driver_max_distance_m=reach).polish_model(truth)
           for d in (d_nom, d_true)]
    gap_stale = _rms(stale[0].positions_m - stale[1].positions_m)
    gap_upd = _rms(upd[0].positions_m - upd[1].positions_m)
    assert gap_upd < 0.35 * gap_stale
    assert upd[0].info["driver_update_rms_deg"] > upd[1].info["driver_update_rms_deg"]
