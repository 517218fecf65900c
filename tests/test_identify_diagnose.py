"""End-to-end diagnosis on synthetic benchtop recordings with concealed effects (issue 8 acceptance).

The truth (the DSNM of the CSA-40 benchtop with a concealed effect and mis-set nominal
values) goes through the kinematics room's recording generator (400 Hz, 0.9 mm noise,
dropouts); the diagnosis (on the DSNM) sees only the recording and the rig a user would
write. Each diagnosis is a few hundred DSNM runs, so these are slow tests (they run in CI).

Cost (issue 16): every diagnosis here has a CPU budget (``cpu_budget_s``, ~3× what it takes), so
none can hang; the claims about the CCM's effects run on a rigid spar (``spar_flex=False``, truth
and model alike — the claim is about the CJ and the drag, not the spar; ~⅓ of a 3R run), the
claims about the spar (solid rig, the example sessions, the CLI's rig file) on the 3R baseline.
"""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from solvers.identify import diagnose
from solvers.identify.cases import make_case
from solvers.kinematics import Recording

#: cost bounds of the diagnoses below (process CPU seconds, ~3× what each takes on the compiled BDF)
BUDGET_RIGID_S = 300.0
BUDGET_3R_S = 600.0


def _start_mid_cycle(rec: Recording, frac: float = 0.37) -> Recording:
    """Cut the recording so it starts ``frac`` of a cycle after its first sample."""
    t = rec.times_s
    keep = t >= t[0] + frac / 4.3
    return Recording(t[keep] - t[keep][0], rec.labels, rec.positions_m[keep], rec.source)


@pytest.fixture(scope="module")
def drag_case():
    case = make_case("drag", {"drag_cd": 2.5}, {"ks_nm_per_rad": 1.9, "beta_c_s": 0.0035}, n_cycles=8,
                     seed=11, dropout=0.05, spar_flex=False)
    rec = _start_mid_cycle(case.recording)
    return case, rec, diagnose(rec, case.rig, spar_flex=False, cpu_budget_s=BUDGET_RIGID_S)


@pytest.fixture(scope="module")
def control_case():
    case = make_case("control", {}, {"ks_nm_per_rad": 2.05, "phi_sc_rad": math.radians(-3.3), "ka_rel": 3.2},
                     n_cycles=6, seed=12, dropout=0.05, spar_flex=False)
    return case, diagnose(case.recording, case.rig, spar_flex=False, cpu_budget_s=BUDGET_RIGID_S)


@pytest.mark.slow
def test_concealed_drag_is_the_top_finding(drag_case):
    case, rec, d = drag_case
    assert d.stopped is None, d.stopped              # finished within its CPU budget
    assert d.findings, d.note()
    assert d.findings[0].effect == "aero_drag", d.note()
    assert [f.effect for f in d.findings] == ["aero_drag"], d.note()


@pytest.mark.slow
def test_drag_parameter_recovered_within_25_percent(drag_case):
    case, rec, d = drag_case
    cd = d.findings[0].params["drag_cd"]["si"]
    assert abs(cd / 2.5 - 1) < 0.25, d.note()
    hw = d.findings[0].params["drag_cd"]["half_width_95"]
    assert hw is not None and 0 < hw < 2.5


@pytest.mark.slow
def test_drag_not_absorbed_by_damping_and_report_says_why(drag_case):
    case, rec, d = drag_case
    f = d.findings[0]
    alts = {a["effect"]: a for a in f.alternatives}
    # the damping-only refits are shown: mass-proportional damping (and βc was re-tuned in every fit)
    assert "mass_damping" in alts, f.alternatives
    assert alts["mass_damping"]["verdict"].startswith("rejected")
    assert f.delta_bic < alts["mass_damping"]["delta_bic"] - 10
    assert f.heldout_delta_chi2 < alts["mass_damping"]["heldout_delta_chi2"]
    note = d.note()
    assert "mass-proportional damping" in note and "βc" in note and "ΔBIC" in note and "held-out" in note


@pytest.mark.slow
def test_after_the_fix_rmse_within_1_3_noise_floor(drag_case):
    case, rec, d = drag_case
    assert d.rmse_pct_final <= 1.3 * d.noise_floor_pct
    assert d.findings[0].rmse_pct_after < d.findings[0].rmse_pct_before
    assert d.at_noise_floor and d.unexplained is None


@pytest.mark.slow
def test_robust_to_dropouts_and_mid_cycle_start(drag_case):
    case, rec, d = drag_case
    assert 0.03 < rec.dropout_fraction() < 0.08
    # the recording does not start at a cycle boundary, and partial cycles are dropped
    assert d.cycles in (7, 8)
    assert d.held_out_cycles >= 3


@pytest.mark.slow
def test_controls_with_only_mis_set_parameters_get_no_finding(control_case):
    case, d = control_case
    assert d.stopped is None, d.stopped
    assert d.findings == [], d.note()
    assert d.unexplained is None
    assert d.rmse_pct_retuned <= 1.3 * d.noise_floor_pct
    # the re-tuned stiffness moved toward the truth (2.05) from the rig's 1.7
    ks = d.retuned_params["ks_nm_per_rad"]["si"]
    assert abs(ks - 2.05) < 0.1
    assert "No omitted effect is needed" in d.note()


@pytest.mark.slow
def test_two_concealed_effects_both_found():
    case = make_case("two", {"drag_cd": 2.5, "camera_yaw_rad": math.radians(1.0)}, {}, n_cycles=8, seed=13,
                     dropout=0.05, spar_flex=False)
    d = diagnose(case.recording, case.rig, spar_flex=False, cpu_budget_s=BUDGET_RIGID_S)
    assert {f.effect for f in d.findings} == {"aero_drag", "camera_misalignment"}, d.note()
    cam = next(f for f in d.findings if f.effect == "camera_misalignment")
    assert abs(cam.params["camera_yaw_rad"]["si"] / math.radians(1.0) - 1) < 0.25
    assert d.rmse_pct_final <= 1.3 * d.noise_floor_pct


@pytest.mark.slow
def test_json_follows_spec_section_9(control_case):
    case, d = control_case
    out = d.to_dict()
    for k in ("findings", "noise_floor_pct", "unexplained"):
        assert k in out
    json.dumps(out, allow_nan=False)


@pytest.mark.slow
def test_cli_diagnose(tmp_path, capsys):
    from solvers.kinematics import write_c3d, write_rig
    from workbench.cli import main

    case = make_case("cli", {"camera_yaw_rad": math.radians(1.2)}, {}, n_cycles=6, seed=14, dropout=0.02)
    write_c3d(case.recording, tmp_path / "rec.c3d")
    write_rig(case.rig, tmp_path / "rig.json")
    code = main(["diagnose", str(tmp_path / "rec.c3d"), "--rig", str(tmp_path / "rig.json"), "--json",
                 "--candidates", "camera_misalignment,aero_drag,driver_lag", "--cpu-budget", str(BUDGET_3R_S)])
    out = json.loads(capsys.readouterr().out)
    assert code == 0, out
    assert out["findings"][0]["effect"] == "camera_misalignment"
    f = out["findings"][0]
    for k in ("effect", "evidence", "where", "params", "rmse_pct_before", "rmse_pct_after", "delta_bic"):
        assert k in f
    assert out["noise_floor_pct"] > 0
    # bad input: exit 2 with the reason
    code = main(["diagnose", str(tmp_path / "rec.c3d"), "--rig", str(tmp_path / "rig.json"), "--json",
                 "--candidates", "gremlins"])
    out = json.loads(capsys.readouterr().out)
    assert code == 2 and "gremlins" in out["error"]
    code = main(["diagnose", str(tmp_path / "missing.c3d"), "--rig", str(tmp_path / "rig.json"), "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 2 and "missing.c3d" in out["error"]
    code = main(["diagnose", str(tmp_path / "rec.c3d"), "--rig", str(tmp_path / "rig.json"), "--json",
                 "--cpu-budget", "-5"])
    out = json.loads(capsys.readouterr().out)
    assert code == 2 and "--cpu-budget" in out["error"]


@pytest.mark.slow
def test_solid_spar_rig_drag_found_and_control_clean():
    """A solid spar (rig ``ccm: null``) is diagnosed on its 3R model with Es and βs re-tuned: a
    concealed drag (with Es mis-set by −15 %) is found and its Cd recovered within 25 %; with only
    mis-set spar parameters and a crank-rocker driver (2° second harmonic, whose measured noise once
    biased Es by −14 % and produced a false finding) nothing is found, and Es is re-tuned to the
    truth within its interval."""
    case = make_case("solid-drag", {"drag_cd": 2.5}, {"spar_es_rel": 0.85}, n_cycles=6, seed=7, dropout=0.05,
                     solid=True)
    assert case.rig.ccm is None
    d = diagnose(case.recording, case.rig, cpu_budget_s=BUDGET_3R_S)
    assert [f.effect for f in d.findings] == ["aero_drag"], d.note()
    assert abs(d.findings[0].params["drag_cd"]["si"] / 2.5 - 1) < 0.25
    assert "Es/Enominal" in d.note() and d.rmse_pct_final <= 1.3 * d.noise_floor_pct
    ctl = make_case("solid-control", {}, {"spar_es_rel": 0.8, "spar_beta_s": 6.8e-4}, n_cycles=8, seed=7,
                    dropout=0.01, solid=True, frequency_hz=5.3, second_harmonic_deg=2.0)
    dc = diagnose(ctl.recording, ctl.rig, cpu_budget_s=BUDGET_3R_S)
    assert dc.findings == [], dc.note()
    es = dc.retuned_params["spar_es_rel"]
    assert abs(es["si"] - 0.8) < max(es["half_width_95"], 0.02), es


def test_a_missed_crossing_does_not_break_the_cycles():
    """A dropout burst on the driver marker at a mid-upstroke crossing (the crossing is missed):
    cycles stay whole and the scatter stays at the 0.9 mm marker noise."""
    from solvers.identify import samples_from_recording
    from solvers.kinematics.cycles import driver_angle, mid_upstroke_crossings

    case = make_case("gap", {}, {}, n_cycles=8, seed=15)
    rec = case.recording
    raw = mid_upstroke_crossings(rec.times_s, driver_angle(rec, ("WR", "S020")))
    p = np.array(rec.positions_m)
    hole = np.abs(rec.times_s - raw[4]) < 0.03
    p[hole, 1, :] = np.nan                      # S020 lost around the 5th crossing
    rec2 = Recording(rec.times_s, rec.labels, p, rec.source)
    raw2 = mid_upstroke_crossings(rec2.times_s, driver_angle(rec2, ("WR", "S020")))
    assert raw2.size < raw.size                 # the crossing really is missed
    s = samples_from_recording(rec2, ("WR", "S020"), case.rig.markers, reference_length_m=0.5)
    assert s.n_cycles == raw.size - 1
    assert np.all(s.sigma_m < 1.1e-3), s.sigma_m


@pytest.mark.slow   # the CCM example's baseline is the 3R spar now (issue 16): ~5× the cost of the rigid one
def test_example_sessions_for_diagnose():
    """The out-of-box examples: the solid-spar rig becomes a 3R problem whose re-tuned parameters are
    the spar's and whose candidates leave out the CCM's effects (asking for one is refused, named);
    the CCM example loads and its untuned DSNM misses the recording well above the noise floor."""
    from pathlib import Path

    from solvers.identify.diagnosis import problem_for
    from solvers.identify.effects import SPAR_SPECS
    from solvers.identify.select import _fit_fixed, at_noise_floor, search
    from solvers.kinematics import read_recording, read_rig

    root = Path(__file__).resolve().parents[1] / "sessions"
    ps = problem_for(read_recording(root / "benchtop-recording.c3d"), read_rig(root / "benchtop-rig.json"))
    assert ps.kind == "solid" and ps.spar_flex and [s.name for s in ps.nominal_specs] == [s.name for s in SPAR_SPECS]
    with pytest.raises(ValueError, match="joint_friction.*does not apply to a solid rig"):
        search(ps, candidates=["joint_friction"])
    p = problem_for(read_recording(root / "benchtop-ccm-recording.c3d"), read_rig(root / "benchtop-ccm-rig.json"))
    fr = _fit_fixed(p, {s.name: s.absent for s in p.nominal_specs})
    assert p.samples.n_cycles >= 5
    assert not at_noise_floor(fr), fr.chi2_train / fr.n_train     # the nominal model is off beyond the noise
