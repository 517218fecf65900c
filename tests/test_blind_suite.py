"""The blind Exudyn suite of issue 16 (benchmarks/blind): its committed recordings read and validate,
its data are what the manifest says, the generator is independent of the code under test, and (slow)
the generator's physics checks out against beam theory and its own joint law."""
import ast
import importlib.util
import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from solvers.kinematics import read_recording, read_rig

BLIND = Path(__file__).resolve().parent.parent / "benchmarks" / "blind"
MANIFEST = json.loads((BLIND / "manifest.json").read_text())
CASES = MANIFEST["cases"]


def _make():
    """The generator module (benchmarks/ is no package: load it from its file)."""
    if "blind_make" in sys.modules:
        return sys.modules["blind_make"]
    spec = importlib.util.spec_from_file_location("blind_make", BLIND / "make.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules["blind_make"] = mod             # dataclasses look their module up
    spec.loader.exec_module(mod)
    return mod


def test_manifest_covers_the_issue():
    """≥ 20 recordings: ≥ 4 controls with only mis-set parameters, ≥ 4 effects outside the library,
    ≥ 2 pairs, contact cases whose CCM really reaches its contact angle, the rest never does."""
    assert len(CASES) >= 20
    ctrl = [c for c in CASES if c["category"] == "control"]
    assert len(ctrl) >= 4 and all(not c["effects"] and c["mis_set"] for c in ctrl)
    outside = [e for c in CASES for e in c["effects"] if not e["in_library"]]
    assert len(outside) >= 4 and all(e["place"] and e["axis"] for e in outside)
    assert sum(len(c["effects"]) == 2 for c in CASES) >= 2
    contact = [c for c in CASES if c["contact"]]
    assert len(contact) >= 3
    for c in CASES:
        if c["kind"] != "ccm":
            continue
        if c["contact"]:
            assert 0.02 < c["contact_fraction"] < 0.6, (c["name"], c["contact_fraction"])
        else:
            assert c["contact_fraction"] == 0.0, c["name"]
    assert len({c["name"] for c in CASES}) == len(CASES)


@pytest.mark.parametrize("case", CASES, ids=[c["name"] for c in CASES])
def test_recording_reads_and_rig_validates(case):
    """Each committed C3D reads with the project's reader (20 markers, 400 Hz, ≥ 25 whole cycles at the
    driver frequency, dropouts as NaN) and its rig file validates (schema rig/1, markers = labels)."""
    rec = read_recording(BLIND / case["recording"])
    rig = read_rig(BLIND / case["rig"])
    assert len(rec.labels) == 20 and set(rec.labels) == set(rig.markers)
    assert rec.sample_rate_hz == pytest.approx(400.0, rel=1e-6)
    assert rec.times_s[-1] * case["driver"]["f_hz"] > 25.0
    assert 0.005 < rec.dropout_fraction() < 0.1
    assert rec.dropout_fraction() == pytest.approx(case["dropout_fraction"], abs=1e-9)
    assert rig.kind == "benchtop" and (rig.ccm is None) == (case["kind"] == "solid")
    assert rig.driver_pair() == ("WR", "S020")
    # the rig carries the nominal values, not the truth (controls: the mis-set ones differ)
    if case["kind"] == "ccm":
        assert rig.ccm.ks_nm_per_rad == pytest.approx(case["rig_nominal"]["ks"])
    # the WR marker sits still at the pivot: its scatter is the camera noise (0.9 mm per axis)
    wr = rec.marker("WR")
    if not any(e["effect"] == "camera_misalignment" for e in case["effects"]):   # that one shifts the origin
        assert np.nanmax(np.abs(np.nanmean(wr, axis=0))) < 2e-4
    sd = np.nanstd(wr, axis=0)
    assert np.all(np.abs(sd / (case["noise_mm"] * 1e-3) - 1) < 0.1), sd
    # the spar tip flaps (hundreds of mm) and stays 0.5 m from the pivot within noise and bending
    tip = rec.marker("S500")
    assert np.nanmax(tip[:, 2]) - np.nanmin(tip[:, 2]) > 0.3
    r = np.linalg.norm(tip, axis=1)
    assert abs(np.nanmedian(r) - 0.5) < 0.01


def test_generator_never_imports_the_code_under_test():
    """make.py imports neither solvers, workbench nor geometry (the diagnosis must not share its physics)."""
    tree = ast.parse((BLIND / "make.py").read_text())
    mods = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            mods |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module:
            mods.add(node.module.split(".")[0])
    assert not mods & {"solvers", "workbench", "geometry"}, mods


def test_ccm_law_contact_onset_where_written():
    """The generator's CCM law (a C¹ ramp, not the unit step of eq. 3.26): torque ks·φ on the open side
    and up to φsc, tangent ks(1 + ka) past φsc + δ, continuous slope at the onset; resistive damping."""
    mk = _make()
    case = mk.Case("t", "ccm", "control", truth={"phisc_deg": -3.0})
    truth, _ = mk.defaults(case)
    uf = mk.ccm_law(truth, {})
    ks, ka, phisc, d = truth["ks"], truth["ka"], math.radians(-3.0), math.radians(0.15)

    def T(phi, w=0.0):
        return uf(None, 0.0, 0, [0, 0, 0], [phi, 0, 0], [0, 0, 0], [w, 0, 0], None, None, None, None, None)[3]

    for phi in (0.05, 0.01, -0.02, phisc):
        assert T(phi) == pytest.approx(ks * phi, rel=1e-12)
    h = 1e-6
    beyond = phisc - 2 * d
    assert (T(beyond + h) - T(beyond - h)) / (2 * h) == pytest.approx(ks * (1 + ka), rel=1e-6)
    assert T(beyond) == pytest.approx(ks * beyond + ks * ka * (beyond - phisc + d / 2), rel=1e-9)
    # C¹: the slope just inside the onset is ks, just past δ it is ks(1 + ka), continuous in between
    s_in = (T(phisc + h) - T(phisc - h)) / (2 * h)
    assert s_in == pytest.approx(ks, rel=1e-3)
    assert T(0.02, w=1.0) - T(0.02) == pytest.approx(truth["beta_c"] * ks, rel=1e-12)


@pytest.mark.slow
def test_exudyn_spar_statics_match_beam_theory():
    """The Exudyn Hencky spar (20 segments, midpoint joints) clamped at the hub: tip sag under its own
    weight vs qL⁴/8EI and under a tip force vs PL³/3EI within 0.3 % (the chain's O(1/N²) error is
    −0.06 %); a CCM spar under a tip force: the hinge angle is M/ks off contact and follows the written
    contact branch φ = (M/ks + ka(φsc − δ/2))/(1 + ka) past it."""
    mk = _make()
    solid = mk.Case("s", "solid", "control")
    truth, _ = mk.defaults(solid)
    EI = mk.E_NOM * math.pi * mk.SPAR_D ** 4 / 64
    q = mk.SPAR_RHO * math.pi * (mk.SPAR_D / 2) ** 2 * 9.81
    sag = mk.solve_static(solid, truth, gravity=True)["tip_m"][2]
    assert sag == pytest.approx(q * mk.SPAR_L ** 4 / (8 * EI), rel=3e-3)
    P = 0.05
    tip = mk.solve_static(solid, truth, gravity=False, tip_force=[0, 0, P])["tip_m"][2]
    assert tip == pytest.approx(P * mk.SPAR_L ** 3 / (3 * EI), rel=3e-3)
    ccm = mk.Case("c", "ccm", "control", truth={"phisc_deg": -3.0})
    truth, _ = mk.defaults(ccm)
    lever = mk.SPAR_L * (1 - mk.CCM_CENTRE)
    ks, ka, phisc, d = truth["ks"], truth["ka"], math.radians(-3.0), math.radians(0.15)
    phi = mk.solve_static(ccm, truth, gravity=False, tip_force=[0, 0, 0.1])["ccm_phi"]
    assert phi == pytest.approx(0.1 * lever / ks, rel=5e-3)
    M = -0.6 * lever
    phi = mk.solve_static(ccm, truth, gravity=False, tip_force=[0, 0, -0.6])["ccm_phi"]
    assert phi < phisc - d
    assert phi == pytest.approx((M / ks + ka * (phisc - d / 2)) / (1 + ka), rel=1e-2)
    assert abs(phi - M / ks) > math.radians(2)      # far from the no-contact answer (−6.1° vs −3.7°)


@pytest.mark.slow
def test_exudyn_recording_is_deterministic_and_converged():
    """One blind case re-made from the seed gives the committed C3D byte for byte; its Exudyn step
    (5e-4 s) is converged: halving it moves no marker by more than 0.05 mm over two cycles."""
    import tempfile

    mk = _make()
    case = next(c for c in mk.CASES if c.name == "ctrl-ccm-ks")
    entry = next(c for c in CASES if c["name"] == case.name)
    with tempfile.TemporaryDirectory() as tmp:
        mk.make_case(case, MANIFEST["seed"], entry["cycles"], entry["step_s"], Path(tmp))
        assert (Path(tmp) / f"{case.name}.c3d").read_bytes() == (BLIND / entry["recording"]).read_bytes()
    truth, _ = mk.defaults(case)
    drv = mk.make_driver(np.random.default_rng(3))
    t_end = 2.0 / drv.f_hz
    t1, _, p1, _ = mk.simulate(case, truth, drv, t_end, 5e-4)
    t2, _, p2, _ = mk.simulate(case, truth, drv, t_end, 2.5e-4)
    p2i = np.stack([np.interp(t1, t2, p2[:, j, k]) for j in range(p2.shape[1]) for k in range(3)], axis=1)
    assert np.max(np.abs(p2i.reshape(p1.shape) - p1)) < 5e-5


def _score():
    if "blind_score" in sys.modules:
        return sys.modules["blind_score"]
    spec = importlib.util.spec_from_file_location("blind_score", BLIND / "score.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules["blind_score"] = mod
    spec.loader.exec_module(mod)
    return mod


def test_scoring_reads_both_finding_shapes_and_judges_place_and_axis():
    """score.py: a named library effect counts by name, an effect outside the library by place and axis;
    a finding on a control is spurious; params as {name: {si}} or [{name, value}] are both read."""
    sc = _score()
    by = {c["name"]: c for c in CASES}
    ok = {"status": "ok", "wall_s": 1.0}
    drag = by["drag-ccm"]
    d1 = {"findings": [{"effect": "aero_drag", "where": "outboard", "params": {"drag_cd": {"si": 2.0}}}],
          "noise_floor_pct": 0.3, "rmse_pct_final": 0.32,
          "final_params": {"spar_es_rel": {"si": drag["truth"]["es_rel"] * 1.1}, "ks_nm_per_rad": {"si": 1.7}}}
    r = sc.score_case(drag, {**ok, "json": d1})
    assert r["top_ok"] and r["all_found"] and not r["spurious"]
    assert r["rmse_over_noise"] == pytest.approx(0.32 / 0.3)
    assert all(c["ok"] for c in r["params"] if c["ok"] is not None) and r["params"][0]["param"] == "spar_es_rel"
    skew = by["mount-skew-ccm"]
    d2 = {"findings": [{"effect": "mount_compliance_rz", "where": "mount (spar root), about z",
                        "params": [{"name": "k", "value": 50.0}]}], "noise_floor_pct": 0.3}
    assert sc.score_case(skew, {**ok, "json": d2})["top_ok"]
    d3 = {"findings": [{"effect": "nonparametric", "where": "CCM, bending about x"}], "noise_floor_pct": 0.3}
    r3 = sc.score_case(skew, {**ok, "json": d3})
    assert not r3["top_ok"] and r3["spurious"] == ["nonparametric"]
    # a station "… mm from the root" is not the mount (every structural title has one; session 11)
    d4 = {"findings": [{"effect": "skew@CCM:phi-psi", "title": "the CCM hinge (200 mm from the root): its "
                        "compliant axis tilted toward sweep (about z)"}], "noise_floor_pct": 0.3}
    assert not sc.score_case(skew, {**ok, "json": d4})["top_ok"]
    assert sc.score_case(by["ccm-skew-hinge"], {**ok, "json": d4})["top_ok"]
    ctrl = by["ctrl-ccm-ks"]
    assert sc.score_case(ctrl, {**ok, "json": {"findings": [], "noise_floor_pct": 0.3}})["top_ok"]
    assert not sc.score_case(ctrl, {**ok, "json": d1})["top_ok"]
    hung = sc.score_case(ctrl, {"status": "hung", "wall_s": 600.0, "json": None})
    assert hung["top"] == "hung" and not hung["top_ok"]
