"""Wing FE model on benchtop layouts: markers, contact asymmetry through the switch, CLI."""
import json
import math
from dataclasses import replace

import numpy as np
import pytest

from geometry.joint import cj_preset
from geometry.wing import CJPlacement, layout_preset
from solvers.wingfe import WingFEOptions, build_wing, simulate
from solvers.wingfe.wing import objectives_eq45
from workbench.cli import main


def _csa(phi_sc_deg, ka=None):
    cj = replace(cj_preset("csa"), phi_sc_rad=math.radians(phi_sc_deg))
    if ka is not None:
        cj = replace(cj, ka_rel=ka)
    return replace(layout_preset("csa-40"), placements=(CJPlacement("les", 0.4, cj),))


def test_model_sizes_masses_and_marker_stations():
    lay = layout_preset("csa-40")
    m = build_wing(lay)
    s = m.structure
    cj = lay.placements[0].cj
    rod = lay.les.mass_per_length_kg_m * (lay.les.length_m - cj.length_m)
    carried = s.M[np.ix_(s.dof[m.root_node, :3], s.dof[m.root_node, :3])].trace() / 3
    assert s.mass_total == pytest.approx(rod + cj.mass_kg, rel=1e-9)  # spar + CCM, nothing lost
    assert carried > 0
    q = np.zeros(s.ndof)
    for st in (0.0, 0.1234, 0.2, 0.5):
        assert np.allclose(m.point(q, st), lay.les_point(st), atol=1e-12)
    # the CCM joint sits at 40 % of the spar, between two coincident nodes sharing translation
    a, b, c, _ = m.joints[0]
    assert c == pytest.approx(0.2) and np.array_equal(s.dof[a, :3], s.dof[b, :3])


def test_objectives_eq45_on_a_known_signal():
    T = 0.25
    t = np.linspace(0, T, 201)
    ang = np.zeros((t.size, 3))
    ang[:, 0] = np.radians(2.0) * np.sin(2 * np.pi * t / T)
    x = 0.01 * np.sin(2 * np.pi * t / T - np.pi / 2)  # max at T/2
    o = objectives_eq45(t, ang, x, np.array([0, T / 4, T / 2, 3 * T / 4]), 0.5)
    assert o["phi_tip_deg"] == pytest.approx(2.0 * 2 / np.pi, rel=1e-3)
    assert o["x_tip_ds_pct"] == pytest.approx(100 * 0.01 / 0.5, rel=1e-6)
    # mean |x| over MDS → next UDT (3/4 of the cycle)
    tt = np.linspace(T / 2, 5 * T / 4, 20001)
    ref = np.mean(np.abs(0.01 * np.sin(2 * np.pi * tt / T - np.pi / 2))) * 100 / 0.5
    assert o["x_tip_us_pct"] == pytest.approx(ref, rel=2e-3)


def test_contact_limits_one_side_of_the_ccm_swing_and_steps_adapt():
    """§3.5.1 Case A vs B: with self-contact at φsc = −2° the CCM barely passes −2°
    (stiff side) while the other side swings freely; the integrator gets through
    every contact switch."""
    opt = WingFEOptions(samples_per_cycle=100)
    rc = simulate(_csa(-2.0), cycles=2, options=opt)
    rl = simulate(_csa(-2.0, ka=0.0), cycles=2, options=opt)  # same CJ without contact stiffening
    sl = rc.cycle_slice(-1)
    ph_c = np.degrees(rc.joint_angles_rad[sl, 0, 0])
    ph_l = np.degrees(rl.joint_angles_rad[sl, 0, 0])
    assert ph_l.min() < -4.0                      # linear spring goes well past −2°
    assert -3.5 < ph_c.min() < -2.0               # contact: stiff beyond φsc
    assert ph_c.max() > 0.8 * ph_l.max()          # the flexible side is unaffected
    assert rc.stats["steps"] > 0 and np.all(np.isfinite(rc.node_xyz_m))
    # markers at any station: the layout's S500 equals the tip node; S300 agrees with points()
    assert np.allclose(rc.markers_m["S500"], rc.node_xyz_m[:, -1], atol=1e-12)
    assert np.allclose(rc.points([0.3])[:, 0], rc.markers_m["S300"], atol=1e-12)
    # the tip moves the same way as the driver (rigid part dominates) and lags it a little
    z = rc.markers_m["S500"][:, 2]
    assert np.corrcoef(z, rc.driver_rad)[0, 1] > 0.95


def test_cli_wingfe_json_and_bad_input(capsys):
    code = main(["wingfe", "--preset", "csa-40", "--cycles", "1", "--steps-per-cycle", "60", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0, out
    assert set(out["objectives"]) == {"phi_tip_deg", "theta_tip_deg", "x_tip_us_pct", "x_tip_ds_pct"}
    assert out["objectives"]["phi_tip_deg"] > 0.5 and out["dof"] > 20 and out["seconds"] > 0
    code = main(["wingfe", "--preset", "csa-40", "--cycles", "0", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 2 and "cycles" in out["error"]
    code = main(["wingfe", "--preset", "nope", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 2 and "nope" in out["error"]


def test_progress_callback_can_cancel_a_run():
    from solvers.progress import Cancelled
    seen = []

    def cb(frac, msg):
        seen.append(frac)
        if len(seen) > 3:
            raise Cancelled()

    with pytest.raises(Cancelled):
        simulate(layout_preset("csa-40"), cycles=3, progress=cb)
    assert 0 < seen[-1] < 0.2 and all(b >= a for a, b in zip(seen, seen[1:]))


def test_bad_options_are_refused_by_name():
    with pytest.raises(ValueError, match="refine"):
        WingFEOptions(refine=0)
    with pytest.raises(ValueError, match="rho_inf"):
        WingFEOptions(rho_inf=float("nan"))
    with pytest.raises(ValueError, match="cycles"):
        simulate(layout_preset("csa-40"), cycles=0)


def test_cli_wingfe_reads_a_session_file(tmp_path, capsys):
    lay = _csa(-14.0)
    f = tmp_path / "s.json"
    f.write_text(json.dumps({"schema": "session/1", "wing": lay.to_dict()}))
    code = main(["wingfe", str(f), "--cycles", "1", "--steps-per-cycle", "60", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0, out
    assert out["ccm_phi_range_deg"]["CSA"][1] > 1.0
    f.write_text(json.dumps({"schema": "session/1"}))
    assert main(["wingfe", str(f), "--json"]) == 2
